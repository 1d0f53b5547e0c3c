"""ROS-free logic of the ``sim_robot`` node: command checks, timeouts, clock, camera rate, reset.

Messages arrive as plain data (frame id, vectors, floats); every check happens here, so the node
only converts messages (:mod:`sim_robot.messages`). A twist is refused (the arm is then commanded
zero) when a component is not finite, its frame is not an accepted one, or it exceeds
``refuse_factor`` times a speed limit (a unit or scaling bug upstream, not a wish to move fast);
below that, beyond the limit, it is clamped by the simulator. Each input (twist, gripper) has its
own timeout in simulated time: a source that falls silent is zeroed even while the other keeps
talking. The clock is monotonic over episodes, so ``/clock`` never runs backwards across a reset.

The node calls :meth:`SimSession.on_twist` / :meth:`SimSession.on_gripper` as messages arrive
and :meth:`SimSession.tick` from its timer. A caller without ROS (the closed-loop evaluation)
runs the same rules in simulated time, one command per tick::

    sim = PandaSim(SimConfig(seed=s, control_hz=30.0, time_limit=90.0))
    session = SimSession(sim, SimSessionConfig(camera_rate=0.0))  # frames only when asked
    obs, status = session.observe(), session.status           # before the first tick
    while not status.done:
        u = ...                                                # (7,) from obs
        verdict = session.command(BASE_FRAME, u[:6], u[6])     # TickVerdict: refused? clamped?
        tick = session.tick()                                  # one control period, 1 / control_hz
        obs, status = tick.observation, tick.status
        tick.applied                                           # what the arm held (zero if refused)
        if frame_due:
            image = session.render_camera()                    # (h, w, 3) uint8, 25-50 ms
    sim.close()

``command`` stamps both inputs at the current simulated time, so neither times out while the
caller gives one per tick. While a session drives a simulator, call ``PandaSim.command`` or
``step`` only through it (the session would not see those commands); :meth:`SimSession.reset`
starts the next episode with the next seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from we_common.checks import instance_of
from we_common.interfaces import BASE_FRAME

from sim_robot.errors import SimRobotError
from sim_robot.monitor import TaskStatus
from sim_robot.observation import Observation
from sim_robot.sim import AppliedCommand, PandaSim

__all__ = [
    "MIN_REFUSE_FACTOR",
    "CommandVerdict",
    "SimSessionConfig",
    "SimSession",
    "SimTick",
    "TickVerdict",
]

MIN_REFUSE_FACTOR = 1.0
"""The smallest ``refuse_factor``: below 1 a command within the limits would be refused."""


@dataclass(frozen=True)
class SimSessionConfig:
    """Node-level settings: accepted twist frames, refusal factor, camera rate (Hz, 0 = off)."""

    accepted_frames: tuple[str, ...] = (BASE_FRAME,)
    refuse_factor: float = 5.0
    camera_rate: float = 5.0

    def __post_init__(self) -> None:
        frames = tuple(self.accepted_frames)
        if not frames or not all(isinstance(f, str) and f for f in frames):
            raise SimRobotError(f"accepted_frames must be non-empty frame ids, got {frames!r}")
        object.__setattr__(self, "accepted_frames", frames)
        if not (math.isfinite(self.refuse_factor) and self.refuse_factor >= MIN_REFUSE_FACTOR):
            raise SimRobotError(
                f"refuse_factor must be finite and >= {MIN_REFUSE_FACTOR:g}, "
                f"got {self.refuse_factor!r}"
            )
        if not (math.isfinite(self.camera_rate) and self.camera_rate >= 0.0):
            raise SimRobotError(f"camera_rate must be finite and >= 0 Hz, got {self.camera_rate!r}")


@dataclass(frozen=True)
class CommandVerdict:
    """What became of an incoming command: ``accepted`` (possibly ``clamped``) or refused with a
    ``reason`` naming the offending value (for the node's log)."""

    accepted: bool
    clamped: bool = False
    reason: str = ""


@dataclass(frozen=True)
class TickVerdict:
    """The verdicts of one tick's command (:meth:`SimSession.command`), twist and gripper."""

    twist: CommandVerdict
    gripper: CommandVerdict

    @property
    def refused(self) -> bool:
        """True when the twist or the gripper velocity was refused (that input is then zero)."""
        return not (self.twist.accepted and self.gripper.accepted)

    @property
    def clamped(self) -> bool:
        """True when an accepted input lay beyond its limit and is clamped to it."""
        return self.twist.clamped or self.gripper.clamped


@dataclass(frozen=True)
class SimTick:
    """One control tick's results: the observation, the task status, the monotonic session clock
    (ns) to stamp messages and publish on ``/clock``, a camera image when one was due, and the
    command the arm held during the tick (zero for a refused or silent input, clamped to the
    limits)."""

    observation: Observation
    status: TaskStatus
    stamp_ns: int
    image: npt.NDArray[np.uint8] | None
    applied: AppliedCommand


class SimSession:
    """Holds the latest commands and drives a ``PandaSim`` one control tick at a time."""

    def __init__(self, sim: PandaSim, config: SimSessionConfig | None = None) -> None:
        self._sim = sim
        self._config = instance_of(
            "config", config, SimSessionConfig, SimRobotError, SimSessionConfig
        )
        self._episode = 0
        self._offset_ns = 0
        self._start_episode()

    @property
    def sim(self) -> PandaSim:
        """The simulator driven by this session."""
        return self._sim

    @property
    def episode(self) -> int:
        """Index of the current episode (0 for the first)."""
        return self._episode

    @property
    def status(self) -> TaskStatus:
        """The task monitor's verdict after the latest tick (or the reset)."""
        return self._sim.status

    def observe(self) -> Observation:
        """The arm and scene now (no time passes)."""
        return self._sim.observe()

    def render_camera(self) -> npt.NDArray[np.uint8]:
        """The camera image (height, width, 3) uint8 RGB now, whatever ``camera_rate`` says."""
        return self._sim.render_camera()

    def _start_episode(self) -> None:
        self._twist = np.zeros(6)
        self._gripper = 0.0
        self._twist_time = -math.inf
        self._gripper_time = -math.inf
        self._next_image_time = 0.0

    def _now_ns(self) -> int:
        return self._offset_ns + round(self._sim.sim_time * 1e9)

    # -- incoming messages -------------------------------------------------------------------------

    def on_twist(
        self, frame_id: str, linear: npt.ArrayLike, angular: npt.ArrayLike
    ) -> CommandVerdict:
        """A ``filtered_twist``: linear (m/s) and angular (rad/s) velocity in ``frame_id``."""
        self._twist = np.zeros(6)  # a refused command stops the arm rather than keeping the last
        self._twist_time = self._sim.sim_time
        if frame_id not in self._config.accepted_frames:
            return CommandVerdict(
                False,
                reason=f"twist frame_id {frame_id!r} is not one of "
                f"{list(self._config.accepted_frames)}",
            )
        try:
            twist = np.concatenate(
                [
                    np.asarray(linear, dtype=float).reshape(3),
                    np.asarray(angular, dtype=float).reshape(3),
                ]
            )
        except (TypeError, ValueError) as err:
            return CommandVerdict(False, reason=f"twist is not two 3-vectors: {err}")
        if not np.all(np.isfinite(twist)):
            return CommandVerdict(
                False, reason=f"twist has a non-finite component: {twist.tolist()}"
            )
        config = self._sim.config
        factor = self._config.refuse_factor
        linear_norm = float(np.linalg.norm(twist[:3]))
        angular_norm = float(np.linalg.norm(twist[3:]))
        if linear_norm > factor * config.max_linear_speed:
            return CommandVerdict(
                False,
                reason=f"linear speed {linear_norm:.3g} m/s is more than {factor:g} x the limit "
                f"{config.max_linear_speed:g} m/s",
            )
        if angular_norm > factor * config.max_angular_speed:
            return CommandVerdict(
                False,
                reason=f"angular speed {angular_norm:.3g} rad/s is more than {factor:g} x the "
                f"limit {config.max_angular_speed:g} rad/s",
            )
        self._twist = twist
        clamped = linear_norm > config.max_linear_speed or angular_norm > config.max_angular_speed
        return CommandVerdict(True, clamped=clamped)

    def on_gripper(self, velocity: float) -> CommandVerdict:
        """A ``filtered_gripper``: opening velocity (m/s, positive opens)."""
        self._gripper = 0.0
        self._gripper_time = self._sim.sim_time
        try:
            g = float(velocity)
        except (TypeError, ValueError):
            return CommandVerdict(False, reason=f"gripper velocity {velocity!r} is not a number")
        limit = self._sim.config.max_gripper_speed
        if not math.isfinite(g):
            return CommandVerdict(False, reason=f"gripper velocity {g!r} is not finite")
        if abs(g) > self._config.refuse_factor * limit:
            return CommandVerdict(
                False,
                reason=f"gripper velocity {g:.3g} m/s is more than "
                f"{self._config.refuse_factor:g} x the limit {limit:g} m/s",
            )
        self._gripper = g
        return CommandVerdict(True, clamped=abs(g) > limit)

    def command(self, frame_id: str, twist: npt.ArrayLike, gripper_velocity: float) -> TickVerdict:
        """Both inputs at once, as :meth:`on_twist` and :meth:`on_gripper` would take them:
        ``twist`` (6,) linear (m/s) then angular (rad/s) velocity in ``frame_id``, the gripper's
        opening velocity (m/s)."""
        flat = np.ravel(twist)
        return TickVerdict(
            self.on_twist(frame_id, flat[:3], flat[3:]), self.on_gripper(gripper_velocity)
        )

    # -- ticking ---------------------------------------------------------------------------------

    def tick(self) -> SimTick:
        """Command the arm with the fresh inputs (zero for a silent one) and advance one tick."""
        sim = self._sim
        now = sim.sim_time
        timeout = sim.config.command_timeout
        twist = self._twist if now - self._twist_time < timeout else np.zeros(6)
        gripper = self._gripper if now - self._gripper_time < timeout else 0.0
        applied = sim.command(twist, gripper)
        observation = sim.step()
        image = None
        rate = self._config.camera_rate
        if rate > 0.0 and observation.sim_time >= self._next_image_time - 1e-9:
            image = sim.render_camera()
            self._next_image_time = observation.sim_time + 1.0 / rate
        return SimTick(observation, sim.status, self._now_ns(), image, applied)

    def reset(self, seed: int | None = None) -> str:
        """Start the next episode with the scene ``seed`` (default: configured seed + episode
        index); a summary message."""
        self._offset_ns = self._now_ns() + round(self._sim.config.control_period * 1e9)
        self._episode += 1
        seed = self._sim.config.seed + self._episode if seed is None else seed
        self._sim.reset(seed)
        self._start_episode()
        return f"episode {self._episode} started with seed {seed}"

    def stamp_ns(self) -> int:
        """The session clock now (ns): monotonic over episodes."""
        return self._now_ns()
