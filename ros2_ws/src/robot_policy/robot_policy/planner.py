"""The autonomous pick-and-place planner: a phase machine producing the robot's action u_R.

Phases, in order: ``ABOVE_PICK`` (open the gripper, go above the believed pick pose), ``DESCEND``
(to the pick pose), ``CLOSE`` (close until the fingers stall on the object), ``LIFT``, ``CARRY``
(at lift height to above the bin), ``ABOVE_BIN`` (down to the place pose), ``OPEN`` (release), then
``DONE`` (hold still, gripper open). Each step maps the measured tool pose and gripper opening to

    u_R = [v; omega; g] = [clamp(K_p e_p); clamp(K_R e_R); clamp(K_g (w_goal - w))]

(m/s, rad/s, m/s; base frame ``panda_link0``), with e_p the position error, e_R the orientation
error through the quaternion logarithm and w the finger opening (m). The goals are the configured
ones plus a per-episode uniform error of up to ``goal_noise`` per axis: the planner knows the task
only approximately, which is the gap the operator fills. No simulator here: poses are plain arrays.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from we_common.checks import instance_of, int_at_least
from we_common.geometry import orientation_error, proportional_twist, vector_norm

from robot_policy.config import PlannerConfig, as_unit_quaternion
from robot_policy.errors import PolicyError

__all__ = ["Phase", "Planner", "PlannerOutput"]

FloatArray = npt.NDArray[np.float64]


class Phase(enum.Enum):
    """Phase of the pick-and-place sequence."""

    ABOVE_PICK = "above_pick"
    DESCEND = "descend"
    CLOSE = "close"
    LIFT = "lift"
    CARRY = "carry"
    ABOVE_BIN = "above_bin"
    OPEN = "open"
    DONE = "done"


_ORDER = tuple(Phase)


@dataclass(frozen=True)
class PlannerOutput:
    """One planner step: ``action`` (7,) = [vx, vy, vz, wx, wy, wz, g], the phase it was computed
    in, and that phase's goal: pose (position (3,) m, quaternion (4,) x, y, z, w) and finger
    opening (m)."""

    action: FloatArray
    phase: Phase
    goal_position: FloatArray
    goal_orientation: FloatArray
    goal_opening: float

    @property
    def done(self) -> bool:
        """True once the object has been released."""
        return self.phase is Phase.DONE


class Planner:
    """Stateful phase machine; ``step`` is called at the control rate with the measured state."""

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self._config = instance_of("config", config, PlannerConfig, PolicyError, PlannerConfig)
        self.reset()

    @property
    def config(self) -> PlannerConfig:
        """The planner's configuration."""
        return self._config

    @property
    def phase(self) -> Phase:
        """The current phase."""
        return self._phase

    @property
    def pick_position(self) -> FloatArray:
        """The believed pick position (m) of this episode: configured plus noise."""
        return self._pick.copy()

    @property
    def place_position(self) -> FloatArray:
        """The believed place position (m) of this episode: configured plus noise."""
        return self._place.copy()

    def reset(self, seed: int | None = None) -> None:
        """New episode: draw the goal noise from ``seed`` (default: the configured seed)."""
        config = self._config
        seed = int_at_least("seed", config.seed if seed is None else seed, 0, PolicyError)
        rng = np.random.default_rng(seed)
        noise = config.goal_noise
        self._pick = np.asarray(config.pick_position) + rng.uniform(-noise, noise, 3)
        self._place = np.asarray(config.place_position) + rng.uniform(-noise, noise, 3)
        self._phase = Phase.ABOVE_PICK
        self._phase_start: float | None = None
        self._stall_time = 0.0
        self._stall_width = 0.0

    def _goal(self, phase: Phase) -> tuple[FloatArray, FloatArray, float]:
        """Goal position, orientation and linear speed limit of ``phase``."""
        c = self._config
        pick_q = np.asarray(c.pick_orientation)
        place_q = np.asarray(c.place_orientation)
        lift_z = self._pick[2] + c.lift_height
        if phase is Phase.ABOVE_PICK:
            return self._pick + np.array([0.0, 0.0, c.approach_height]), pick_q, c.max_linear_speed
        if phase in (Phase.DESCEND, Phase.CLOSE):
            return self._pick.copy(), pick_q, c.max_approach_speed
        if phase is Phase.LIFT:
            return self._pick + np.array([0.0, 0.0, c.lift_height]), pick_q, c.max_approach_speed
        if phase is Phase.CARRY:
            return np.array([self._place[0], self._place[1], lift_z]), place_q, c.max_linear_speed
        return self._place.copy(), place_q, c.max_approach_speed

    def _gripper_goal(self, phase: Phase) -> float:
        closed = phase in (Phase.CLOSE, Phase.LIFT, Phase.CARRY, Phase.ABOVE_BIN)
        return self._config.closed_width if closed else self._config.open_width

    def step(
        self, t: float, position: npt.ArrayLike, orientation: npt.ArrayLike, opening: float
    ) -> PlannerOutput:
        """Action for the tool at ``position`` (3,) m, ``orientation`` (4,) x, y, z, w and finger
        ``opening`` (m), at time ``t`` (s, any monotonic origin)."""
        t, p, q, w = self._validated(t, position, orientation, opening)
        if self._phase_start is None:
            self._enter(self._phase, t, w)
        # At most one phase switch per step: each phase's goal is then acted upon at least once.
        if self._phase_complete(t, p, q, w):
            self._enter(_ORDER[_ORDER.index(self._phase) + 1], t, w)
        c = self._config
        goal_p, goal_q, max_linear = self._goal(self._phase)
        if self._phase is Phase.DONE:
            twist = np.zeros(6)
        else:
            gains_and_limits = (c.k_position, c.k_orientation, max_linear, c.max_angular_speed)
            try:
                twist = proportional_twist(p, q, goal_p, goal_q, *gains_and_limits)
            except ValueError as err:  # K_p e_p overflowed: the tool is absurdly far away
                raise PolicyError(
                    f"no twist from position {p.tolist()} to the {self._phase.value} goal "
                    f"{goal_p.tolist()}: {err}"
                ) from err
        goal_w = self._gripper_goal(self._phase)
        g = float(np.clip(c.k_gripper * (goal_w - w), -c.max_gripper_speed, c.max_gripper_speed))
        return PlannerOutput(np.append(twist, g), self._phase, goal_p, goal_q, goal_w)

    def _enter(self, phase: Phase, t: float, w: float) -> None:
        self._phase = phase
        self._phase_start = t
        self._stall_time = t
        self._stall_width = w

    def _phase_complete(self, t: float, p: FloatArray, q: FloatArray, w: float) -> bool:
        c = self._config
        phase = self._phase
        if phase is Phase.DONE:
            return False
        elapsed = t - (self._phase_start if self._phase_start is not None else t)
        if phase is Phase.CLOSE:
            # Stalled: no further closing by more than stall_width for stall_time. Only progress
            # restarts the wait, so finger chatter on the object does not hold the phase.
            if w < self._stall_width - c.stall_width:
                self._stall_time, self._stall_width = t, w
            stalled = t - self._stall_time >= c.stall_time
            return elapsed >= c.grasp_settle_time and (stalled or w <= c.closed_width)
        if phase is Phase.OPEN:
            return w >= c.open_threshold or elapsed >= c.release_time
        goal_p, goal_q, _ = self._goal(phase)
        tolerance = c.fine_position_tolerance if phase is Phase.DESCEND else c.position_tolerance
        reached = (
            vector_norm(goal_p - p) <= tolerance
            and vector_norm(orientation_error(q, goal_q)) <= c.orientation_tolerance
        )
        if phase is Phase.ABOVE_PICK:
            return reached and w >= c.open_threshold
        return reached

    @staticmethod
    def _validated(
        t: float, position: npt.ArrayLike, orientation: npt.ArrayLike, opening: float
    ) -> tuple[float, FloatArray, FloatArray, float]:
        try:
            t = float(t)
            w = float(opening)
            p = np.asarray(position, dtype=float)
        except (TypeError, ValueError) as err:
            raise PolicyError(
                f"planner input must be numbers, got t={t!r}, position={position!r}, "
                f"opening={opening!r}"
            ) from err
        if not np.isfinite(t):
            raise PolicyError(f"time must be finite, got {t!r}")
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise PolicyError(f"position must be a finite (3,) array in metres, got {position!r}")
        if not np.isfinite(w):
            raise PolicyError(f"gripper opening must be finite, got {opening!r}")
        return t, p, as_unit_quaternion("orientation", orientation), w
