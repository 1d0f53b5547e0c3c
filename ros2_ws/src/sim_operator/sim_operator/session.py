"""The simulated operator's node logic without ROS: what it sees in, what its hand would send out.

The operator sees the world only through what the other nodes publish, handed in as plain data:
the arm's ``ee_pose`` (:meth:`OperatorSession.on_ee_pose`), ``gripper_opening``
(:meth:`~OperatorSession.on_gripper_opening`), the object's pose (``object_pose``,
:meth:`~OperatorSession.on_object_pose`) and the task monitor's ``task_status`` document
(:meth:`~OperatorSession.on_task_status`). The scene's fixed parts (the bin, the grasp and release
points) it knows from ``we_common.scene_layout`` (:func:`sim_operator.task.scene_task`), as the
planner does. Each :meth:`~OperatorSession.tick` (at ``rate_hz``) returns what to publish, as the
hand tracker does (:class:`OperatorOutput`): ``hand_tracked`` every tick; ``human_twist`` and
``human_gripper`` while the operator steers, plus one zero when it stops.

States (:class:`OperatorState`; the transitions are :meth:`OperatorSession._next_state`'s and
nowhere else):

=============  =====================================================  ============  =============
state          left when                                              to            output
=============  =====================================================  ============  =============
``WAITING``    a running episode is seen: a ``task_status`` with      ``STEERING``  tracked false
               ``done`` false, then pose, opening and object pose
               received since that status, none stale
``STEERING``   ``task_status`` says ``done`` (the episode ended)       ``ENDED``     u_H, tracked
               ``task_status`` names another episode (sim reset)      ``WAITING``
               an input is older than :data:`STATE_TIMEOUT_S`          ``LOST``
``LOST``       every input fresh again                                ``STEERING``  tracked false
               ``task_status`` says ``done``                           ``ENDED``
               ``task_status`` names another episode                  ``WAITING``
``ENDED``      :meth:`~OperatorSession.reset` only                    ``WAITING``   tracked false
=============  =====================================================  ============  =============

Leaving ``STEERING`` sends one zero twist and gripper command (tracked false), as the hand
tracker does when it loses the hand. The operator model (:class:`~sim_operator.operator.
SimulatedOperator`) is built on entering ``STEERING`` from ``WAITING``, from the object's pose
then (the task's grasp point is relative to it); its clock is the session's, in seconds since
then; its control period is ``1 / rate_hz``. :meth:`~OperatorSession.reset` starts the next
episode's operator, episode ``index`` of the base seed (the node passes its ``seed`` and the
number of resets; the stream is ``we_common.episode_seeds``', the offline evaluation's), and
waits for a running episode again: a reset before sim_robot's does not steer in the episode that
just ended, and a reset after it starts in the new one. A sim reset without one restarts the
operator (same seed) in the new episode.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
import numpy.typing as npt
from we_common.checks import Verdict, instance_of, int_at_least
from we_common.episode_seeds import episode_seeds
from we_common.interfaces import BASE_FRAME
from we_common.scene_layout import BIN_POSITION

from sim_operator.errors import SimOperatorError
from sim_operator.operator import OperatorObservation, OperatorPhase, SimulatedOperator
from sim_operator.profiles import profile_by_name
from sim_operator.task import scene_task
from sim_operator.tracker_noise import TrackerNoise, load_tracker_noise

__all__ = [
    "STATE_TIMEOUT_S",
    "OperatorOutput",
    "OperatorState",
    "OperatorSessionConfig",
    "OperatorSession",
    "Verdict",
]

FloatArray = npt.NDArray[np.float64]

STATE_TIMEOUT_S = 0.5
"""An input older than this (s, receive time) is stale: a person whose camera view froze stops."""

_NS = 1_000_000_000
_ZERO_TWIST = (0.0,) * 6
#: The bin's base on the table, as the operator knows it (and as sim_robot's scene places it).
_BIN = np.array([BIN_POSITION[0], BIN_POSITION[1], 0.0])


@dataclass(frozen=True)
class OperatorSessionConfig:
    """The operator session's settings (the node's parameters).

    profile: an operator profile's name (:data:`sim_operator.profiles.PROFILES`). seed: the seed
    of the first episode's operator (an int >= 0). adaptive: the operator adapts to sustained
    rejection (:mod:`sim_operator.operator`). rate_hz: the rate (Hz) of :meth:`OperatorSession.
    tick`, the operator model's control rate. robot_frame: the frame of the twist and of the
    poses it accepts.
    """

    profile: str = "careful"
    seed: int = 0
    adaptive: bool = False
    rate_hz: float = 30.0
    robot_frame: str = BASE_FRAME

    def __post_init__(self) -> None:
        profile_by_name(self.profile)  # names the choices
        object.__setattr__(self, "seed", int_at_least("seed", self.seed, 0, SimOperatorError))
        if not isinstance(self.adaptive, bool):
            raise SimOperatorError(f"adaptive must be a bool, got {self.adaptive!r}")
        rate = self.rate_hz
        if isinstance(rate, bool) or not isinstance(rate, int | float) or not math.isfinite(rate):
            raise SimOperatorError(f"rate_hz must be a finite number, got {rate!r}")
        if rate <= 0.0:
            raise SimOperatorError(f"rate_hz must be > 0 Hz, got {rate!r}")
        if not self.robot_frame:
            raise SimOperatorError("robot_frame must not be empty")


class OperatorState(Enum):
    """Where the session stands (module docstring: the transition table)."""

    WAITING = "waiting"
    STEERING = "steering"
    LOST = "lost"
    ENDED = "ended"


@dataclass(frozen=True)
class OperatorOutput:
    """What to publish for one tick.

    ``twist`` (6,) [vx, vy, vz (m/s), wx, wy, wz (rad/s)] in ``frame_id`` and
    ``gripper_velocity`` (m/s, positive opens) go out as ``human_twist`` and ``human_gripper``
    only when ``send_command``; ``tracked`` goes out as ``hand_tracked`` every tick. ``stamp_ns``
    is the tick's time. ``notice`` is a state change worth a log line ("" otherwise).
    """

    twist: tuple[float, ...]
    gripper_velocity: float
    tracked: bool
    send_command: bool
    frame_id: str
    stamp_ns: int
    state: OperatorState
    notice: str = ""


@dataclass
class _Seen:
    """The latest value of one input and when it arrived (ns); None before the first."""

    value: object = None
    at_ns: int | None = None

    def fresh(self, now_ns: int, since_ns: int | None) -> bool:
        if self.at_ns is None or (since_ns is not None and self.at_ns < since_ns):
            return False
        return now_ns - self.at_ns <= STATE_TIMEOUT_S * _NS


class OperatorSession:
    """The simulated operator between the pipeline's topics (plain data) and its hand's output."""

    def __init__(
        self, config: OperatorSessionConfig, tracker_noise: TrackerNoise | None = None
    ) -> None:
        self.config = instance_of("config", config, OperatorSessionConfig, SimOperatorError)
        self.profile = profile_by_name(config.profile)
        if self.profile.tracker and tracker_noise is None:
            tracker_noise = load_tracker_noise()  # once, not per episode
        self._tracker_noise = tracker_noise
        self._pose = _Seen()
        self._opening = _Seen()
        self._object = _Seen()
        # the latest task_status: (done, its episode index or None, when it arrived in ns)
        self._status: tuple[bool, int | None, int] | None = None
        self.reset(config.seed)

    # -- state -------------------------------------------------------------------------------

    @property
    def state(self) -> OperatorState:
        """The session's state (module docstring)."""
        return self._state

    @property
    def seed(self) -> int:
        """The seed of the current episode's operator."""
        return self._seed

    @property
    def operator(self) -> SimulatedOperator | None:
        """The current episode's operator model; None before the episode was first seen."""
        return self._operator

    @property
    def phase(self) -> OperatorPhase | None:
        """The operator's task phase; None before the episode was first seen."""
        return None if self._operator is None else self._operator.phase

    def reset(self, seed: int, index: int = 0) -> str:
        """Restart for the next episode with the operator of episode ``index`` of base seed
        ``seed`` (ints >= 0): the random stream ``we_common.episode_seeds(seed, index)`` gives
        the offline evaluation's operator of that episode."""
        self._seed = int_at_least("seed", seed, 0, SimOperatorError)
        self._index = int_at_least("index", index, 0, SimOperatorError)
        self._status = None  # a status from before the reset does not start the episode
        self._restart(OperatorState.WAITING)
        return (
            f"operator {self.config.profile} restarted for episode {self._index} of seed "
            f"{self._seed}"
        )

    def _restart(self, state: OperatorState) -> None:
        self._state = state
        self._operator: SimulatedOperator | None = None
        self._episode: int | None = None  # the task_status episode index steered in
        self._running_since_ns: int | None = None  # the first running status seen while WAITING
        self._start_ns: int | None = None
        self._last_t: float | None = None
        self._last_u = np.zeros(7)

    # -- inputs ------------------------------------------------------------------------------

    def on_ee_pose(
        self, frame_id: str, position: npt.ArrayLike, quaternion: npt.ArrayLike, now_ns: int
    ) -> Verdict:
        """``ee_pose``: the tool centre point (m) and orientation (x, y, z, w) in the base frame."""
        return self._take_pose("ee_pose", self._pose, frame_id, position, quaternion, now_ns)

    def on_object_pose(
        self, frame_id: str, position: npt.ArrayLike, quaternion: npt.ArrayLike, now_ns: int
    ) -> Verdict:
        """``object_pose``: the object's position (m) and orientation in the base frame."""
        return self._take_pose("object_pose", self._object, frame_id, position, quaternion, now_ns)

    def on_gripper_opening(self, opening: float, now_ns: int) -> Verdict:
        """``gripper_opening``: the distance between the fingers (m)."""
        if isinstance(opening, bool) or not isinstance(opening, int | float):
            return Verdict(False, f"gripper_opening {opening!r} is not a number")
        if not math.isfinite(opening) or opening < 0.0:
            return Verdict(False, f"gripper_opening {opening!r} m must be finite and >= 0")
        self._see(self._opening, float(opening), now_ns)
        return Verdict(True)

    def on_task_status(self, document: str, now_ns: int) -> Verdict:
        """``task_status``: sim_robot's JSON object; its ``done`` (bool) ends the episode."""
        try:
            status = json.loads(document)
        except (TypeError, ValueError) as err:
            return Verdict(False, f"task_status is not JSON ({err}): {str(document)[:80]!r}")
        if not isinstance(status, dict) or not isinstance(status.get("done"), bool):
            return Verdict(False, f"task_status has no boolean 'done': {str(document)[:80]!r}")
        episode = status.get("episode")
        episode = episode if isinstance(episode, int) and not isinstance(episode, bool) else None
        self._status = (status["done"], episode, now_ns)
        return Verdict(True)

    def _take_pose(
        self,
        name: str,
        seen: _Seen,
        frame_id: str,
        position: npt.ArrayLike,
        quaternion: npt.ArrayLike,
        now_ns: int,
    ) -> Verdict:
        """Keep the pose in ``seen`` as arrays (the quaternion normalised), or refuse it."""
        if frame_id != self.config.robot_frame:
            return Verdict(False, f"{name} frame {frame_id!r} is not {self.config.robot_frame!r}")
        try:
            p = np.asarray(position, dtype=np.float64)
            q = np.asarray(quaternion, dtype=np.float64)
        except (TypeError, ValueError):
            p = q = np.zeros(0)
        if p.shape != (3,) or q.shape != (4,):
            return Verdict(False, f"{name} needs a position (3) and a quaternion (4)")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            return Verdict(False, f"{name} has a non-finite value: {p.tolist()} {q.tolist()}")
        norm = float(np.linalg.norm(q))
        if not abs(norm - 1.0) < 1e-3:
            return Verdict(False, f"{name} quaternion {q.tolist()} is not a unit quaternion")
        self._see(seen, (p, q / norm), now_ns)
        return Verdict(True)

    @staticmethod
    def _see(seen: _Seen, value: object, now_ns: int) -> None:
        seen.value, seen.at_ns = value, now_ns

    # -- output ------------------------------------------------------------------------------

    def tick(self, now_ns: int) -> OperatorOutput:
        """What to publish at ``now_ns`` (the node's clock, ns)."""
        before = self._state
        self._state = self._next_state(now_ns)
        if self._state is OperatorState.STEERING:
            return self._steer(now_ns, notice=self._notice(before))
        stopped = before is OperatorState.STEERING
        return OperatorOutput(
            twist=_ZERO_TWIST,
            gripper_velocity=0.0,
            tracked=False,
            send_command=stopped,  # one zero when the operator stops steering
            frame_id=self.config.robot_frame,
            stamp_ns=now_ns,
            state=self._state,
            notice=self._notice(before),
        )

    def _next_state(self, now_ns: int) -> OperatorState:
        """The transition table of the module docstring, in one place."""
        state, status = self._state, self._status
        if state is OperatorState.ENDED:
            return state
        done, episode, status_ns = status if status is not None else (None, None, None)
        if state is not OperatorState.WAITING and episode != self._episode:
            self._restart(OperatorState.WAITING)  # sim_robot started another episode
            self._running_since_ns = status_ns if done is False else None
            return OperatorState.WAITING
        if state is OperatorState.WAITING:
            if done is not False:
                self._running_since_ns = None
                return state
            if self._running_since_ns is None:
                self._running_since_ns = status_ns
            if not self._fresh(now_ns, self._running_since_ns):
                return state
            self._episode = episode
            return OperatorState.STEERING
        if done:
            return OperatorState.ENDED
        return OperatorState.STEERING if self._fresh(now_ns) else OperatorState.LOST

    def _fresh(self, now_ns: int, since_ns: int | None = None) -> bool:
        inputs = (self._pose, self._opening, self._object)
        return all(seen.fresh(now_ns, since_ns) for seen in inputs)

    def _notice(self, before: OperatorState) -> str:
        after = self._state
        if after is before:
            return ""
        if after is OperatorState.STEERING and before is not OperatorState.LOST:
            episode = "" if self._episode is None else f" {self._episode}"
            return (
                f"episode{episode} running: operator {self.config.profile} (seed {self._seed}) "
                "steering"
            )
        if after is OperatorState.WAITING:
            return "sim_robot started another episode: the operator starts again in it"
        if after is OperatorState.STEERING:
            return "inputs fresh again: steering"
        if after is OperatorState.LOST:
            return (
                f"ee_pose, gripper_opening or object_pose older than {STATE_TIMEOUT_S} s: the "
                "operator lets go (one zero command) until they are fresh again"
            )
        return "the episode ended (task_status done): the operator lets go until ~/reset"

    def _steer(self, now_ns: int, notice: str) -> OperatorOutput:
        ee_position, ee_quaternion = self._pose.value  # type: ignore[misc]
        object_position, _ = self._object.value  # type: ignore[misc]
        if self._operator is None:
            self._start_ns = now_ns
            self._operator = SimulatedOperator(
                self.profile,
                scene_task(object_position, _BIN),
                episode_seeds(self._seed, self._index).operator_rng(),
                1.0 / self.config.rate_hz,
                adaptive=self.config.adaptive,
                tracker_noise=self._tracker_noise,
            )
        assert self._start_ns is not None
        t = (now_ns - self._start_ns) / _NS
        if self._last_t is None or t > self._last_t:  # the model needs increasing times
            self._last_u = self._operator.act(
                OperatorObservation(
                    t=t,
                    ee_position=ee_position,
                    ee_quaternion=ee_quaternion,
                    gripper_opening=float(self._opening.value),  # type: ignore[arg-type]
                    object_position=object_position,
                    bin_position=_BIN,
                )
            )
            self._last_t = t
        u = self._last_u
        return OperatorOutput(
            twist=tuple(float(v) for v in u[:6]),
            gripper_velocity=float(u[6]),
            tracked=True,
            send_command=True,
            frame_id=self.config.robot_frame,
            stamp_ns=now_ns,
            state=self._state,
            notice=notice,
        )
