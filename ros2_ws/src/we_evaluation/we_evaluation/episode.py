"""One closed-loop episode: operator, planner, filter and PyBullet arm until success, failure or the
time limit, with the traces recorded.

The planner, the filter and the arm are the sessions their nodes run (``robot_policy``,
``we_filter``, ``sim_robot``), fed the plain data the nodes convert their messages to, so what the
evaluation measures is what the nodes do. The clock of all three is the arm session's
(:meth:`sim_robot.session.SimSession.stamp_ns`, simulated time in ns): every input is stamped at
the tick it belongs to, so nothing is ever stale.

Per control tick (period ``1 / control_rate``), at simulated time ``t`` (``now`` in ns), in this
order:

1. the arm's observation is the one of the previous tick (the first: the settled scene);
2. the planner (:class:`robot_policy.session.PolicySession`) is handed the tool pose
   (``on_pose``, frame ``panda_link0``) and the finger opening (``on_opening``), both received at
   ``now``, and asked for ``u_R`` (``tick(now)``), with its ±2 cm goals;
3. the operator (:class:`~sim_operator.operator.SimulatedOperator`, or a recording) gives
   ``u_H`` from what it sees;
4. the filter (:class:`we_filter.session.FilterSession`) turns ``u_H`` and ``u_R``, both stamped
   ``now`` in ``panda_link0``, into ``u_con`` in one call (``on_action``; mode ``mig`` with the
   task-cost gradient of :func:`task_cost_gradient`). By default the session filters the node's
   two channels (the twist and the gripper, each its own filter); with ``whole_action`` one 7-DOF
   filter takes the paper's whole action vector ``u`` (so Eq. 1 of OCIP/MDA and MIG's test span
   the gripper too). Either way the node's velocity limits clamp the output. The node's output
   limiter (a bound on the command's rate of change, on by default in the node) is off: the
   paper's filter has none, and Table I measures the filter; ``output_limiter`` turns it on at the
   node's defaults (:func:`filter_session_config`), on the twist;
5. the arm (:class:`sim_robot.session.SimSession`) is handed ``u_con`` as the filter node
   publishes it (``command``: the twist in the output's frame and the gripper velocity, as its
   node's ``on_twist`` and ``on_gripper``), with the arm node's checks (frame, refusal beyond
   ``refuse_factor`` times a speed limit, clamping to the limits), and advances one tick
   (``tick``): observation, task status, the command the arm held and, when recording, a camera
   frame.

Mode ``autonomy`` skips the operator and the filter: ``u_con = u_R`` goes to the arm as the
planner node publishes it (the robot alone).

Whatever a session refuses (a pose, an opening, a command, no action or no filter step where one
is due) ends the episode with an :class:`~we_evaluation.errors.EvaluationError` naming the step and
the time: never a silently different command.
"""

from __future__ import annotations

import json
import math
import time
from collections import Counter
from dataclasses import dataclass, field, fields, replace

import numpy as np
import numpy.typing as npt
from robot_policy.config import PlannerConfig
from robot_policy.errors import PolicyError
from robot_policy.planner import Planner, PlannerOutput
from robot_policy.session import PolicySession
from sim_operator.errors import SimOperatorError
from sim_operator.operator import OperatorObservation, SimulatedOperator
from sim_operator.profiles import OperatorProfile, profile_by_name
from sim_operator.task import OperatorTask, scene_task
from sim_robot.config import SimConfig
from sim_robot.errors import SimRobotError
from sim_robot.monitor import TaskStatus
from sim_robot.observation import Observation
from sim_robot.session import SimSession, SimSessionConfig, SimTick
from sim_robot.sim import PandaSim
from we_common.episode_seeds import episode_seeds
from we_common.geometry import orientation_error, vector_norm
from we_common.interfaces import BASE_FRAME
from we_filter.diagnostics import NUMERIC_KEYS, numeric_counts
from we_filter.errors import WEFilterError
from we_filter.factory import MODES, mode_parameters
from we_filter.numeric import NumericStats
from we_filter.parameters import FilterSessionConfig
from we_filter.session import DiagnosticsReport, FilterDebug, FilterSession
from we_filter.stamped import StampedAction

from we_evaluation.errors import EvaluationError
from we_evaluation.metrics import action_acceptance, mean_cosine_distance, per_dof_acceptance
from we_evaluation.tempering import burst_tempering

__all__ = [
    "EPISODE_MODES",
    "FILTER_PARAMETERS",
    "OPERATOR_PARAMETERS",
    "EpisodeResult",
    "EpisodeSettings",
    "EpisodeSpec",
    "EpisodeTrace",
    "ClosedLoop",
    "TASK_PHASES",
    "episode_seeds",
    "filter_session_config",
    "make_filter_session",
    "make_operator",
    "mode_filter_parameters",
    "operator_profile",
    "operator_task",
    "run_episode",
    "task_cost_gradient",
    "task_phase",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: The filter modes of ``we_filter`` plus ``autonomy`` (the robot alone, no operator).
EPISODE_MODES: tuple[str, ...] = (*MODES, "autonomy")

#: The simulated operator's numeric profile fields an evaluation may override
#: (:attr:`EpisodeSettings.operator_params`).
OPERATOR_PARAMETERS: tuple[str, ...] = tuple(
    f.name for f in fields(OperatorProfile) if f.name not in ("name", "tracker")
)

#: The filter session's parameters an evaluation may set (:class:`EpisodeSettings`).
FILTER_PARAMETERS: tuple[str, ...] = ("m_r", "m_h", "e_bound", "tolerance")

#: Physics rate of the simulated arm (Hz); the control rate must divide it.
PHYSICS_RATE = 240.0
#: Seconds after both the planner and the operator have finished (released the object or given
#: up) without the monitor reporting success: nothing will move any more, the episode ends as
#: failed (``gave_up``) instead of idling to the time limit.
GIVE_UP_AFTER = 3.0
#: Rate (Hz) of the filter's diagnostics (as the node's timer) and of the recorded camera frames
#: (low, to keep a recorded bag small).
DIAGNOSTICS_RATE = 1.0
IMAGE_RATE = 2.0


@dataclass(frozen=True)
class EpisodeSettings:
    """Settings shared by every episode of an experiment.

    Attributes:
        control_rate: Control (and operator, planner, filter) rate in Hz; divides 240 Hz.
            30 Hz is the hand tracker's camera rate.
        time_limit: Simulated seconds after which an unfinished episode fails. 90 s: above
            the paper's slowest mean completion time (56 s, MDA) with room to spare.
        goal_noise: Bound (m) of the planner's uniform per-axis error on the pick and place
            positions (the paper's ±2 cm).
        operator_bag: A rosbag2 (directory or .mcap) to take ``u_H`` from instead of the
            simulated operator (``None``: the simulated operator).
        whole_action: Filter the 7-D action ``u`` as one vector with one 7-DOF filter (the
            paper's formulation) instead of the node's separate twist (6) and gripper (1)
            channels (default: the node's). Both run in the filter session.
        output_limiter: Apply the node's output limiter (``max_linear_accel``,
            ``max_angular_accel`` at the node's defaults) to the filtered twist. Off by default:
            Table I is the paper's filter, which has none. Mode ``autonomy`` has no filter and
            is never limited.
        adaptive: The simulated operator adapts to the robot after sustained rejection, seen
            as the arm not following (:mod:`sim_operator.operator`). Off by default: Table I
            without it is the operator that never adapts.
        m_r: Robot mass ``m_R`` (kg) of the impact model; ``None``: the filter node's default.
        m_h: Human mass ``m_H`` (kg) of the impact model; ``None``: the node's default.
        e_bound: Bound ``e_b`` on the coefficient of restitution (Eq. 2); ``None``: the node's.
        tolerance: Tolerance ``tol`` of Eq. 2 (m/s, rad/s); ``None``: the node's default.
        tolerance_per_second: ``tol`` given per second of control (m/s², rad/s²):
            ``tol = tolerance_per_second / control_rate``, the same per-second disagreement at any
            control rate. Excludes ``tolerance``.

        operator_params: ``(name, value)`` pairs that replace fields of every simulated
            operator profile (:data:`OPERATOR_PARAMETERS`: e.g. ``tremor`` m/s, the hand's
            jitter; ``overspeed_rate`` 1/s and ``overspeed_factor``, the over-fast bursts' rate
            and size; ``reaction_delay`` s); empty: the profiles as they are. The profile checks
            the values (:func:`operator_profile`).

    The four filter parameters go to the filter session of every mode that takes them
    (:func:`mode_filter_parameters`); the session checks their values
    (:func:`filter_session_config`).
    """

    control_rate: float = 30.0
    time_limit: float = 90.0
    goal_noise: float = 0.02
    operator_bag: str | None = None
    whole_action: bool = False
    output_limiter: bool = False
    adaptive: bool = False
    m_r: float | None = None
    m_h: float | None = None
    e_bound: float | None = None
    tolerance: float | None = None
    tolerance_per_second: float | None = None
    operator_params: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        names = [name for name, _ in self.operator_params]
        unknown = [n for n in names if n not in OPERATOR_PARAMETERS]
        if unknown or len(set(names)) != len(names):
            raise EvaluationError(
                f"operator_params {list(self.operator_params)!r}: each name once, from "
                f"{', '.join(OPERATOR_PARAMETERS)}"
            )
        for name, value in self.operator_params:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise EvaluationError(f"operator parameter {name}={value!r} must be a number")
        for name in (*FILTER_PARAMETERS, "tolerance_per_second"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and math.isfinite(value)
            ):
                raise EvaluationError(f"{name}={value!r} must be a finite number or None")
        if self.tolerance is not None and self.tolerance_per_second is not None:
            raise EvaluationError(
                f"tolerance={self.tolerance!r} and tolerance_per_second="
                f"{self.tolerance_per_second!r} exclude each other: give one"
            )
        rate, limit, noise = self.control_rate, self.time_limit, self.goal_noise
        if not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0.0):
            raise EvaluationError(f"control_rate={rate!r} Hz must be a finite number > 0")
        ratio = PHYSICS_RATE / rate
        if abs(ratio - round(ratio)) > 1e-9:
            raise EvaluationError(
                f"control_rate={rate!r} Hz must divide the {PHYSICS_RATE:g} Hz physics rate "
                "(e.g. 10, 20, 30, 40, 60)"
            )
        if not (isinstance(limit, int | float) and math.isfinite(limit) and limit > 0.0):
            raise EvaluationError(f"time_limit={limit!r} s must be a finite number > 0")
        if not (isinstance(noise, int | float) and math.isfinite(noise) and noise >= 0.0):
            raise EvaluationError(f"goal_noise={noise!r} m must be a finite number >= 0")

    @property
    def control_period(self) -> float:
        """Control period (s)."""
        return 1.0 / self.control_rate

    @property
    def filter_overrides(self) -> dict[str, float]:
        """The filter parameters given (name to value, in :data:`FILTER_PARAMETERS` order), ``tol``
        resolved from ``tolerance_per_second``; the ones left ``None`` are the node's defaults."""
        given = {name: getattr(self, name) for name in FILTER_PARAMETERS}
        if self.tolerance_per_second is not None:
            given["tolerance"] = self.tolerance_per_second / self.control_rate
        return {name: float(value) for name, value in given.items() if value is not None}


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run: a pure function of these fields."""

    mode: str
    index: int
    seed: int
    profile: str
    settings: EpisodeSettings = field(default_factory=EpisodeSettings)
    record: bool = False

    def __post_init__(self) -> None:
        if self.mode not in EPISODE_MODES:
            raise EvaluationError(f"unknown mode {self.mode!r}; choose from {list(EPISODE_MODES)}")
        for name in ("index", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise EvaluationError(f"episode {name}={value!r} must be an integer >= 0")


@dataclass(frozen=True)
class EpisodeTrace:
    """Per-tick traces of one episode (N ticks; base frame ``panda_link0``).

    ``t`` (N,) s of simulated time at the observation the tick acted on. ``u_h``, ``u_r``,
    ``u_con`` (N, 7) the operator's and the planner's action and the command handed to the arm
    session (the filter's output, ``u_R`` in mode ``autonomy``; m/s, rad/s, gripper m/s);
    ``accepted`` (N, 7) bool, ``e_r``, ``e_c`` (N, 7) and ``effort`` (N, 7, J) the filter's
    diagnostics (NaN and False in mode ``autonomy``, where ``u_h`` is NaN too). Poses after the
    tick: ``ee_position`` (N, 3) m, ``ee_orientation`` (N, 4) xyzw, ``gripper_opening`` (N,) m,
    ``object_position``/``object_orientation``, ``joint_positions``/``joint_velocities`` (N, 9)
    for ``joint_names``; ``status`` (N,) the task status as JSON after the tick. ``debug`` (N,)
    the filter session's :class:`~we_filter.session.FilterDebug` of each tick's step (the 7 DOF of
    the action), ``diagnostics`` its 1 Hz reports (both empty in mode ``autonomy``), ``images``
    ``(t, RGB)`` the arm session's camera frames at :data:`IMAGE_RATE`.
    """

    t: FloatArray
    u_h: FloatArray
    u_r: FloatArray
    u_con: FloatArray
    accepted: BoolArray
    e_r: FloatArray
    e_c: FloatArray
    effort: FloatArray
    ee_position: FloatArray
    ee_orientation: FloatArray
    gripper_opening: FloatArray
    object_position: FloatArray
    object_orientation: FloatArray
    joint_names: tuple[str, ...]
    joint_positions: FloatArray
    joint_velocities: FloatArray
    status: tuple[str, ...]
    debug: tuple[FilterDebug, ...] = ()
    diagnostics: tuple[DiagnosticsReport, ...] = ()
    images: tuple[tuple[float, npt.NDArray[np.uint8]], ...] = ()


@dataclass(frozen=True)
class EpisodeResult:
    """Outcome and per-trial figures of one episode.

    ``completion_time`` (s) is set only on success. Over the trial, the operator's action
    ``u_H`` against the command applied to the arm ``u_con`` (the filter session's output as its
    node publishes it, after the velocity clamp; :mod:`we_evaluation.metrics`), ``None`` in mode
    ``autonomy`` (no operator): ``cosine_distance_eq7`` (Eq. 7, mean cosine distance),
    ``action_acceptance_eq8`` (Eq. 8, the paper's acceptance ratio: share of steps with
    ``u_H·u_con > 0`` over the 7-D action, idle steps counting as not accepted) and
    ``per_dof_acceptance_eq5`` (share of DOF-steps the filter flagged ``accepted``, Eq. 5 for
    ``we``; idle steps left out). The names are those of the filter node's diagnostics, which
    take ``u_con`` before the clamp and the per-DOF flags of the twist alone, idle steps
    included. ``max_linear_step`` (m/s),
    ``max_angular_step`` (rad/s) and ``max_gripper_step`` (m/s) are the largest change of the
    applied command ``u_con`` from one control tick to the next (Euclidean norm of the linear and
    of the angular part; the arm starts at rest, so the first tick counts from zero).
    ``clamped_steps`` counts the ticks whose command the arm session clamped to the arm's speed
    limits (accepted, beyond a limit but within ``refuse_factor`` times it).
    ``burst_tempering`` (dimensionless, [0, 1]) is the share of the simulated operator's
    over-fast burst speed that the command did not carry (:mod:`we_evaluation.tempering`);
    ``None`` without an over-fast burst step (and with a recorded operator or no operator).
    ``numeric_solved``, ``numeric_converged``, ``numeric_returned_x0`` and ``numeric_violated``
    (mode ``we_numeric`` only, else ``None``) are the filter session's numeric solver counts over
    the episode (:meth:`~we_filter.session.FilterSession.solver_stats`, summed over its channels):
    the DOF-steps Eq. 5 rejected and SLSQP solved (Eq. 6), those it reported converged, those whose
    command is the initial value ``x0 = u_R``, those whose command breaks ``|e_c| <= e_b``.
    ``cosine_distance_eq7_sum`` is Eq. 7 as the paper writes it, the sum over the trial's steps
    (``Σ_t D_t``, the steps with an operator; ``cosine_distance_eq7`` is its mean, ours).
    ``phase_steps`` and ``phase_zero_steps`` count, per task phase of the simulated operator
    (:data:`TASK_PHASES`), its steps and those whose applied command ``u_con`` is zero in all 7
    DOF; ``end_phase`` is the phase the episode ended in (``None`` without a simulated operator).
    ``wall_time`` (s) is excluded from equality, so two runs of the same spec compare equal.
    """

    mode: str
    index: int
    seed: int
    profile: str
    success: bool
    failure_reason: str
    knocked_over: bool
    completion_time: float | None
    duration: float
    steps: int
    cosine_distance_eq7: float | None
    action_acceptance_eq8: float | None
    per_dof_acceptance_eq5: float | None
    regrasps: int
    stalls: int
    clamped_steps: int
    max_linear_step: float = 0.0
    max_angular_step: float = 0.0
    max_gripper_step: float = 0.0
    burst_tempering: float | None = None
    numeric_solved: int | None = None
    numeric_converged: int | None = None
    numeric_returned_x0: int | None = None
    numeric_violated: int | None = None
    cosine_distance_eq7_sum: float | None = None
    phase_steps: dict[str, int] = field(default_factory=dict)
    phase_zero_steps: dict[str, int] = field(default_factory=dict)
    end_phase: str | None = None
    trace: EpisodeTrace | None = field(default=None, compare=False)
    wall_time: float = field(default=0.0, compare=False)

    @property
    def outcome(self) -> str:
        """``success`` or the failure reason (``knocked_over``, ``dropped``, ``timeout``...)."""
        return "success" if self.success else (self.failure_reason or "failure")

    def summary(self) -> dict[str, object]:
        """The result without traces, as a JSON-ready dict."""
        return {
            "mode": self.mode,
            "index": self.index,
            "seed": self.seed,
            "profile": self.profile,
            "success": self.success,
            "outcome": self.outcome,
            "knocked_over": self.knocked_over,
            "completion_time": self.completion_time,
            "duration": self.duration,
            "steps": self.steps,
            "cosine_distance_eq7": self.cosine_distance_eq7,
            "action_acceptance_eq8": self.action_acceptance_eq8,
            "per_dof_acceptance_eq5": self.per_dof_acceptance_eq5,
            "regrasps": self.regrasps,
            "stalls": self.stalls,
            "clamped_steps": self.clamped_steps,
            "max_linear_step": self.max_linear_step,
            "max_angular_step": self.max_angular_step,
            "max_gripper_step": self.max_gripper_step,
            "burst_tempering": self.burst_tempering,
            "numeric_solved": self.numeric_solved,
            "numeric_converged": self.numeric_converged,
            "numeric_returned_x0": self.numeric_returned_x0,
            "numeric_violated": self.numeric_violated,
            "cosine_distance_eq7_sum": self.cosine_distance_eq7_sum,
            "phase_steps": dict(self.phase_steps),
            "phase_zero_steps": dict(self.phase_zero_steps),
            "end_phase": self.end_phase,
            "wall_time": self.wall_time,
        }


def task_cost_gradient(
    output: PlannerOutput,
    config: PlannerConfig,
    position: FloatArray,
    orientation: FloatArray,
    opening: float,
) -> FloatArray:
    """∇J (7,) of the planner's task cost at the current state, for the MIG filter.

    The task cost is the planner's own, built from its current sub-goal ``(p*, q*, w*)``
    (``output``) and its gains (``config``)::

        J = K_p/2 ‖p − p*‖² + K_R/2 ‖θ‖² + K_g/2 (w − w*)²,   θ = 2 log(q* q⁻¹)

    for the tool position ``p`` (m), orientation ``q`` (xyzw) and finger opening ``w`` (m).
    With ``ṗ = v``, ``ẇ = g`` and ``d/dt ½‖θ‖² = −θ·ω`` (θ is an eigenvector of the inverse
    left Jacobian of SO(3)), ``∇_v J = K_p (p − p*)``, ``∇_ω J = −K_R θ`` and
    ``∇_g J = K_g (w − w*)``: the planner's unsaturated action is ``−∇J``, its steepest descent.
    """
    theta = orientation_error(orientation, output.goal_orientation)
    return np.concatenate(
        [
            config.k_position * (np.asarray(position) - output.goal_position),
            -config.k_orientation * theta,
            [config.k_gripper * (float(opening) - output.goal_opening)],
        ]
    )


def mode_filter_parameters(mode: str) -> tuple[str, ...]:
    """The :data:`FILTER_PARAMETERS` that the filter of ``mode`` takes (none in ``autonomy``).

    Raises:
        EvaluationError: ``mode`` is not one of :data:`EPISODE_MODES`.
    """
    if mode == "autonomy":
        return ()
    try:
        taken = mode_parameters(mode)
    except WEFilterError as err:
        raise EvaluationError(f"unknown mode {mode!r}; choose from {list(EPISODE_MODES)}") from err
    return tuple(name for name in FILTER_PARAMETERS if name in taken)


def filter_session_config(mode: str, settings: EpisodeSettings) -> FilterSessionConfig:
    """The filter session of an episode: the node's defaults overridden by the settings' filter
    parameters that ``mode`` takes (:func:`mode_filter_parameters`; the others are left out), the
    base frame, and the output limiter off (Table I, the paper's filter) unless
    ``settings.output_limiter``.

    Raises:
        EvaluationError: the filter refuses ``mode`` or a parameter value (named).
    """
    limits = {} if settings.output_limiter else {"max_linear_accel": 0.0, "max_angular_accel": 0.0}
    taken = mode_filter_parameters(mode)
    params = {k: v for k, v in settings.filter_overrides.items() if k in taken}
    try:
        return FilterSessionConfig(mode=mode, frame_id=BASE_FRAME, **limits, **params)
    except WEFilterError as err:
        given = ", ".join(f"{k}={v!r}" for k, v in params.items())
        if settings.tolerance_per_second is not None and "tolerance" in params:
            given += (
                f" (tolerance_per_second={settings.tolerance_per_second!r} / control_rate="
                f"{settings.control_rate!r} Hz)"
            )
        with_given = f" with {given}" if given else ""
        raise EvaluationError(f"filter session refused mode {mode!r}{with_given}: {err}") from err


class ClosedLoop:
    """The sessions of one episode wired together; :meth:`run` runs it to the end, once.

    ``arm`` (:class:`~sim_robot.session.SimSession`), ``policy``
    (:class:`~robot_policy.session.PolicySession`), ``filter``
    (:class:`~we_filter.session.FilterSession`, ``None`` in mode ``autonomy``) and ``operator``
    (``None`` in mode ``autonomy``).

    Raises:
        EvaluationError: the arm, the planner or the filter refuses the episode's settings.
    """

    def __init__(self, spec: EpisodeSpec) -> None:
        self.spec = spec
        settings = spec.settings
        seeds = episode_seeds(spec.seed, spec.index)  # the live nodes derive the same
        try:
            sim = PandaSim(
                SimConfig(
                    seed=seeds.scene,
                    control_hz=float(settings.control_rate),
                    time_limit=float(settings.time_limit),
                )
            )
        except SimRobotError as err:
            raise EvaluationError(
                f"the simulated arm refused the episode's settings: {err}"
            ) from err
        try:
            # Camera frames cost a render each: only a recorded episode asks for them.
            camera = SimSessionConfig(camera_rate=IMAGE_RATE if spec.record else 0.0)
            self.arm = SimSession(sim, camera)
            try:
                self.planner_config = PlannerConfig(goal_noise=float(settings.goal_noise))
            except PolicyError as err:
                raise EvaluationError(f"the planner refused the episode's settings: {err}") from err
            self.policy = PolicySession(Planner(self.planner_config))
            self.policy.reset(seeds.planner)
            self.operator = None
            self.filter: FilterSession | None = None
            if spec.mode != "autonomy":
                self.operator = make_operator(
                    spec, settings, self.arm.observe(), seeds.operator_rng()
                )
                self.filter = make_filter_session(spec.mode, settings)
        except BaseException:
            sim.close()
            raise
        self.profile = spec.profile
        if self.operator is None:
            self.profile = "none"
        elif settings.operator_bag is not None:
            self.profile = "recorded"

    def close(self) -> None:
        """Release the simulator."""
        self.arm.sim.close()

    def run(self) -> EpisodeResult:
        """Run until the task monitor reports success or failure (the time limit included)."""
        spec, arm = self.spec, self.arm
        obs = arm.observe()
        recorder = _Recorder(obs.joint_names) if spec.record else None
        u_h_all: list[FloatArray] = []
        u_con_all: list[FloatArray] = []
        accepted_all: list[BoolArray] = []
        bursting: list[bool] = []  # per operator step: in an over-fast burst
        phases: list[str] = []  # per operator step: the operator's task phase
        clamped = 0
        steps = 0
        previous = np.zeros(7)  # the arm starts at rest
        largest = np.zeros(3)  # linear, angular, gripper change per tick
        idle_since: float | None = None
        gave_up = False
        status = arm.status
        while not status.done:
            t, now = obs.sim_time, arm.stamp_ns()
            plan = self._plan(obs, now)
            u_r = np.asarray(plan.action, dtype=np.float64)
            debug: FilterDebug | None = None
            if self.operator is None:
                u_h = np.full(7, np.nan)
                u_con, diag, frame = u_r.copy(), _NO_DIAGNOSTICS, BASE_FRAME
            else:
                u_h = self.operator.act(_operator_view(obs))
                bursting.append(_in_burst(self.operator))
                grad = None
                if spec.mode == "mig":
                    grad = task_cost_gradient(
                        plan, self.planner_config, obs.ee_position, obs.ee_orientation,
                        obs.gripper_opening,
                    )  # fmt: skip
                u_con, frame, debug = self._filter(now, u_h, u_r, grad)
                phases.append(task_phase(self.operator))
                diag = (np.asarray(debug.accepted, dtype=bool), debug.e_r, debug.e_c, debug.effort)
                u_h_all.append(u_h)
                u_con_all.append(u_con)
                accepted_all.append(diag[0])
            change = u_con - previous
            largest = np.maximum(
                largest, [vector_norm(change[:3]), vector_norm(change[3:6]), abs(change[6])]
            )
            previous = u_con
            self._command(frame, u_con, now)
            tick = self._advance(now)
            obs, status = tick.observation, tick.status
            clamped += int(tick.applied.clamped)
            steps += 1
            if recorder is not None:
                recorder.add(t, u_h, u_r, u_con, diag, obs, _status_json(status))
                if debug is not None:
                    recorder.debug.append(debug)
                if tick.image is not None:
                    recorder.images.append((obs.sim_time, tick.image))
                self._record_diagnostics(recorder, steps)
            if plan.done and getattr(self.operator, "finished", True):
                idle_since = t if idle_since is None else idle_since
                if not status.done and t - idle_since >= GIVE_UP_AFTER:
                    gave_up = True
                    break
            else:
                idle_since = None

        cos_d = cos_sum = eq8 = eq5 = None
        if u_h_all:
            h, c = np.array(u_h_all), np.array(u_con_all)
            cos_d = mean_cosine_distance(h, c)  # Eq. 7, our per-step mean
            present = int(np.sum(~np.isnan(h).all(axis=1)))
            cos_sum = cos_d * present if present else math.nan  # Eq. 7 as written: Σ_t D_t
            eq8 = action_acceptance(h, c)  # Eq. 8
            eq5 = per_dof_acceptance(np.array(accepted_all), h)  # Eq. 5 flags
        regrasps = int(getattr(self.operator, "regrasps", 0))
        stalls = int(getattr(self.operator, "stalls", 0))
        solver = None if self.filter is None else self.filter.solver_stats()
        return EpisodeResult(
            mode=spec.mode,
            index=spec.index,
            seed=spec.seed,
            profile=self.profile,
            success=bool(status.success),
            failure_reason="gave_up" if gave_up else str(status.failure_reason),
            knocked_over=bool(status.knocked_over),
            completion_time=None if not status.success else float(status.completion_time),
            duration=float(status.elapsed),
            steps=steps,
            cosine_distance_eq7=cos_d,
            action_acceptance_eq8=eq8,
            per_dof_acceptance_eq5=eq5,
            regrasps=regrasps,
            stalls=stalls,
            clamped_steps=clamped,
            max_linear_step=float(largest[0]),
            max_angular_step=float(largest[1]),
            max_gripper_step=float(largest[2]),
            burst_tempering=self._burst_tempering(u_h_all, u_con_all, bursting),
            **_solver_fields(solver),
            cosine_distance_eq7_sum=cos_sum,
            **_phase_fields(phases, u_con_all, self.operator),
            trace=None if recorder is None else recorder.trace(),
        )

    def _burst_tempering(
        self, u_h: list[FloatArray], u_con: list[FloatArray], bursting: list[bool]
    ) -> float | None:
        """:func:`~we_evaluation.tempering.burst_tempering` of the simulated operator's bursts
        against its profile's normal speed (``None`` for a recording or without an operator)."""
        if not isinstance(self.operator, SimulatedOperator) or not any(bursting):
            return None
        return burst_tempering(
            np.array(u_h), np.array(u_con), np.array(bursting), self.operator.profile.max_speed
        )

    def _plan(self, obs: Observation, now: int) -> PlannerOutput:
        """Step 2: the arm's state handed to the planner session as received at ``now``, and the
        action it publishes at ``now``."""
        policy = self.policy
        verdicts = (
            ("ee_pose", policy.on_pose(BASE_FRAME, obs.ee_position, obs.ee_orientation, now)),
            ("gripper_opening", policy.on_opening(obs.gripper_opening, now)),
        )
        for name, verdict in verdicts:
            if not verdict.accepted:
                raise EvaluationError(
                    f"planner session refused the arm's {name} at {_at(now)}: {verdict.reason}"
                )
        try:
            tick = policy.tick(now)
        except PolicyError as err:
            raise EvaluationError(f"planner step failed at {_at(now)}: {err}") from err
        if tick is None or tick.stale or tick.output is None:
            why = "no state yet" if tick is None else "its state is stale"
            raise EvaluationError(f"planner session gave no action at {_at(now)}: {why}")
        return tick.output

    def _filter(
        self, now: int, u_h: FloatArray, u_r: FloatArray, grad: FloatArray | None
    ) -> tuple[FloatArray, str, FilterDebug]:
        """Step 4: one filter step of the session, both inputs stamped ``now``: ``u_con`` (7,) as
        the node publishes it (twist, gripper), the twist's frame and the step's internals."""
        assert self.filter is not None  # not called in mode autonomy
        try:
            human = StampedAction(now, BASE_FRAME, u_h)
            robot = StampedAction(now, BASE_FRAME, u_r)
            out = self.filter.on_action(human, robot, now, grad=grad)
        except WEFilterError as err:
            raise EvaluationError(
                f"filter session refused the inputs at {_at(now)}: {err}"
            ) from err
        u_con, debug = out.action, out.debug
        # A channel that stopped or dropped its input instead of filtering leaves the debug
        # without its DOFs: the command sent would not be the filter's.
        if u_con is None or debug is None or len(debug.labels) != len(u_con):
            events = "; ".join(e.message for e in out.events) or "no event"
            raise EvaluationError(f"filter session gave no filter step at {_at(now)}: {events}")
        assert out.twist is not None  # out.action is set
        return u_con, out.twist.frame_id, debug

    def _command(self, frame: str, u_con: FloatArray, now: int) -> None:
        """Step 5, the command: ``u_con`` handed to the arm session as its node receives it."""
        verdict = self.arm.command(frame, u_con[:6], float(u_con[6]))
        for name, part in (("twist", verdict.twist), ("gripper", verdict.gripper)):
            if not part.accepted:
                raise EvaluationError(
                    f"arm session refused the {name} command at {_at(now)}: {part.reason}"
                )

    def _advance(self, now: int) -> SimTick:
        """Step 5, the tick: the arm session advances one control tick."""
        try:
            return self.arm.tick()
        except SimRobotError as err:
            raise EvaluationError(f"arm session tick failed at {_at(now)}: {err}") from err

    def _record_diagnostics(self, recorder: _Recorder, steps: int) -> None:
        """The filter's diagnostics at DIAGNOSTICS_RATE, on tick multiples (as the node's timer)."""
        rate = self.spec.settings.control_rate
        if self.filter is not None and steps % max(1, round(rate / DIAGNOSTICS_RATE)) == 0:
            recorder.diagnostics.append(self.filter.diagnostics(self.arm.stamp_ns()))


def make_filter_session(mode: str, settings: EpisodeSettings) -> FilterSession:
    """The filter session of an episode (:func:`filter_session_config`; one 7-DOF filter over the
    whole action with ``settings.whole_action``).

    Raises:
        EvaluationError: the filter session refuses the configuration.
    """
    config = filter_session_config(mode, settings)
    try:
        return FilterSession(config, whole_action=settings.whole_action)
    except WEFilterError as err:
        raise EvaluationError(f"filter session refused mode {mode!r}: {err}") from err


#: The task phases of the breakdown, each the simulated operator's phases it covers
#: (``OperatorPhase`` values): approach (above the object, then down), grasp (closing), lift,
#: transport (over the bin), release (opening), and done (the operator has finished).
TASK_PHASES: dict[str, tuple[str, ...]] = {
    "approach": ("reach", "descend"),
    "grasp": ("close",),
    "lift": ("lift",),
    "transport": ("carry",),
    "release": ("release",),
    "done": ("done",),
}
_PHASE_OF = {op: task for task, ops in TASK_PHASES.items() for op in ops}


def task_phase(operator: object) -> str:
    """The task phase (:data:`TASK_PHASES`) of a simulated operator; ``"none"`` for an operator
    without phases (a recording)."""
    phase = getattr(operator, "phase", None)
    return _PHASE_OF.get(str(getattr(phase, "value", "")), "none")


def _phase_fields(phases: list[str], u_con: list[FloatArray], operator: object) -> dict:
    """The :class:`EpisodeResult` fields ``phase_steps``, ``phase_zero_steps``, ``end_phase``."""
    steps = Counter(phases)
    zero = Counter(p for p, c in zip(phases, u_con, strict=True) if not np.any(c))
    end = None if operator is None or not phases else task_phase(operator)
    return {"phase_steps": dict(steps), "phase_zero_steps": dict(zero),
            "end_phase": None if end == "none" else end}  # fmt: skip


def _solver_fields(stats: NumericStats | None) -> dict[str, int | None]:
    """The :class:`EpisodeResult` fields ``numeric_*`` of the filter's solver counts."""
    return dict.fromkeys(NUMERIC_KEYS) if stats is None else dict(numeric_counts(stats))


def _at(now_ns: int) -> str:
    """A session time as the messages name it."""
    return f"t={now_ns * 1e-9:.3f} s"


def _status_json(status: TaskStatus) -> str:
    """``status`` as the ``task_status`` JSON; numpy scalars are written as plain numbers."""
    return json.dumps(
        status.to_dict(), sort_keys=True, separators=(",", ":"), default=lambda x: x.item()
    )


_Diagnostics = tuple[BoolArray, FloatArray, FloatArray, FloatArray]
_NO_DIAGNOSTICS: _Diagnostics = (
    np.zeros(7, dtype=bool),
    np.full(7, np.nan),
    np.full(7, np.nan),
    np.full(7, np.nan),
)


def _in_burst(operator: object) -> bool:
    """Whether the operator's last action came in an over-fast burst (a recording has none)."""
    return bool(getattr(operator, "bursting", False))


def _operator_view(obs: Observation) -> OperatorObservation:
    return OperatorObservation(
        t=obs.sim_time,
        ee_position=obs.ee_position,
        ee_quaternion=obs.ee_orientation,
        gripper_opening=obs.gripper_opening,
        object_position=obs.object_position,
        bin_position=obs.bin_position,
    )


def operator_task(first: Observation) -> OperatorTask:
    """The true task geometry for the simulated operator, from the scene at the start: the
    live node's (:func:`sim_operator.task.scene_task`, the layout of ``we_common.scene_layout``
    seen from the object's and the bin's true positions)."""
    return scene_task(first.object_position, first.bin_position)


def operator_profile(name: str, settings: EpisodeSettings) -> OperatorProfile:
    """The operator profile ``name`` with ``settings.operator_params`` in place of its fields.

    Raises:
        EvaluationError: an unknown profile, or a value the profile refuses (named).
    """
    try:
        return replace(profile_by_name(name), **dict(settings.operator_params))
    except SimOperatorError as err:
        raise EvaluationError(f"operator profile {name!r}: {err}") from err


def make_operator(
    spec: EpisodeSpec, settings: EpisodeSettings, first: Observation, rng: np.random.Generator
):
    """The episode's operator: the simulated profile, or the recording in ``operator_bag``."""
    if settings.operator_bag is not None:
        from we_evaluation.recorded_operator import RecordedOperator

        return RecordedOperator.from_bag(settings.operator_bag)
    try:
        return SimulatedOperator(
            operator_profile(spec.profile, settings),
            operator_task(first),
            rng,
            settings.control_period,
            adaptive=settings.adaptive,
        )
    except SimOperatorError as err:
        raise EvaluationError(f"the simulated operator refused the episode: {err}") from err


class _Recorder:
    """Accumulates the per-tick traces of a recorded episode."""

    def __init__(self, joint_names: tuple[str, ...]) -> None:
        self.joint_names = tuple(joint_names)
        self.rows: dict[str, list] = {name: [] for name in _TRACE_FIELDS}
        self.debug: list[FilterDebug] = []
        self.diagnostics: list[DiagnosticsReport] = []
        self.images: list[tuple[float, npt.NDArray[np.uint8]]] = []

    def add(self, t, u_h, u_r, u_con, diag, obs: Observation, status: str) -> None:
        values = (
            t, u_h, u_r, u_con, *diag,
            obs.ee_position, obs.ee_orientation, obs.gripper_opening,
            obs.object_position, obs.object_orientation,
            obs.joint_positions, obs.joint_velocities, status,
        )  # fmt: skip
        for name, value in zip(_TRACE_FIELDS, values, strict=True):
            self.rows[name].append(value)

    def trace(self) -> EpisodeTrace:
        data = {
            name: (tuple(rows) if name == "status" else np.array(rows))
            for name, rows in self.rows.items()
        }
        data["accepted"] = data["accepted"].astype(bool)
        return EpisodeTrace(
            joint_names=self.joint_names,
            debug=tuple(self.debug),
            diagnostics=tuple(self.diagnostics),
            images=tuple(self.images),
            **data,
        )


_TRACE_FIELDS = (
    "t", "u_h", "u_r", "u_con", "accepted", "e_r", "e_c", "effort",
    "ee_position", "ee_orientation", "gripper_opening", "object_position",
    "object_orientation", "joint_positions", "joint_velocities", "status",
)  # fmt: skip


def run_episode(spec: EpisodeSpec) -> EpisodeResult:
    """Run one episode in a fresh simulator and return its result (with traces if recorded).

    Raises:
        EvaluationError: a session refused its settings or, during the episode, an input or a
            command (the message names the step and the simulated time).
    """
    start = time.monotonic()
    loop = ClosedLoop(spec)
    try:
        result = loop.run()
    finally:
        loop.close()
    return replace(result, wall_time=time.monotonic() - start)
