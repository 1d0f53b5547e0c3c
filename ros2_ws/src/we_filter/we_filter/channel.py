"""A filtered stream of the session: one core filter over a vector made of parts.

A *part* is a piece of the paper's action ``u = [vx, vy, vz, wx, wy, wz, g]`` with its own
limits and output message:

* :data:`TWIST`, ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s, in the input's frame): its linear and
  angular velocities are clamped in norm to ``max_linear`` and ``max_angular`` (direction kept);
  it is rate limited by the output limiter (:mod:`we_filter.limiter`); published as a
  :class:`~we_filter.stamped.StampedTwist`.
* :data:`GRIPPER`, ``[g]`` (m/s, positive opens; no frame): clamped to ``|g| <= max_gripper``;
  no rate limit; published as a :class:`~we_filter.stamped.StampedScalar`.

A :class:`Channel` runs one filter (its previous-step state, its inputs, its output state) over
the concatenation of its parts: ``"twist"`` (6 DOF) and ``"gripper"`` (1 DOF) in the node's split
arrangement, ``"action"`` (7 DOF, twist then gripper) over the whole action vector. Its limiter,
when it has a twist part, acts on that part only. The stop rules that use a channel's state live
in :mod:`we_filter.stops`; its output state machine is :mod:`we_filter.output_state`, driven by
:mod:`we_filter.stage`.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
import numpy.typing as npt
from we_common.geometry import clamp_norm

from we_filter.limiter import LimitedCommand, TwistRateLimiter
from we_filter.output import FilterDebug, LogEvent, SessionOutput, SolverFlags
from we_filter.output_state import OutputState
from we_filter.parameters import FilterSessionConfig
from we_filter.previous_command import set_previous_command
from we_filter.stamped import TWIST_DOF, StampedScalar, StampedTwist

__all__ = [
    "ACTION_LABELS",
    "GRIPPER",
    "GRIPPER_LABELS",
    "TWIST",
    "TWIST_LABELS",
    "Channel",
    "Part",
]

FloatArray = npt.NDArray[np.float64]
TWIST_LABELS = ("vx", "vy", "vz", "wx", "wy", "wz")
GRIPPER_LABELS = ("g",)
ACTION_LABELS = TWIST_LABELS + GRIPPER_LABELS


class Part:
    """A piece of the action vector: ``name`` (its output topic and its ``<name>_steps``
    counter), its DOF ``labels``, its velocity clamp, its message, and whether the output
    limiter bounds its rate of change (``rate_limited``)."""

    name: str
    labels: tuple[str, ...]
    rate_limited: bool

    @property
    def dof(self) -> int:
        """Number of degrees of freedom."""
        return len(self.labels)

    def __repr__(self) -> str:
        return f"<part {self.name}: {','.join(self.labels)}>"

    def clamp(self, vec: FloatArray, config: FilterSessionConfig) -> tuple[FloatArray, bool]:
        """``vec`` within the part's velocity limits (``config``), and whether that changed it."""
        raise NotImplementedError

    def message(self, stamp_ns: int, frame: str, vec: FloatArray) -> dict[str, Any]:
        """The :class:`~we_filter.output.SessionOutput` field publishing ``vec``."""
        raise NotImplementedError


class _Twist(Part):
    name = "twist"
    labels = TWIST_LABELS
    rate_limited = True

    def clamp(self, vec: FloatArray, config: FilterSessionConfig) -> tuple[FloatArray, bool]:
        """``‖v‖ <= max_linear`` (m/s) and ``‖ω‖ <= max_angular`` (rad/s), each scaled down
        with its direction kept."""
        values = vec.tolist()
        # Within both limits (the common case; NaN or inf fail the test): clamp_norm would
        # return both parts unchanged, its norm is this math.hypot.
        if (
            math.hypot(*values[:3]) <= config.max_linear
            and math.hypot(*values[3:]) <= config.max_angular
        ):
            return np.array(values), False
        lin, ang = vec[:3], vec[3:]
        lin_c, ang_c = clamp_norm(lin, config.max_linear), clamp_norm(ang, config.max_angular)
        return np.concatenate((lin_c, ang_c)), lin_c is not lin or ang_c is not ang

    def message(self, stamp_ns: int, frame: str, vec: FloatArray) -> dict[str, Any]:
        return {"twist": StampedTwist(stamp_ns, frame, vec)}


class _Gripper(Part):
    name = "gripper"
    labels = GRIPPER_LABELS
    rate_limited = False

    def clamp(self, vec: FloatArray, config: FilterSessionConfig) -> tuple[FloatArray, bool]:
        """``|g| <= max_gripper`` (m/s)."""
        clamped = clamp_norm(vec, config.max_gripper)
        return clamped, clamped is not vec

    def message(self, stamp_ns: int, frame: str, vec: FloatArray) -> dict[str, Any]:
        return {"gripper": StampedScalar(stamp_ns, float(vec[0]))}


TWIST: Part = _Twist()
GRIPPER: Part = _Gripper()


class Channel:
    """One filtered stream: its parts, filter, latest robot input, dead-man state, acceptance
    window and (with a twist part) the output limiter with the stop ramp in progress.

    The vectors it takes and gives (``u_h``, ``u_r``, commands) are the concatenation of its
    parts, shape ``(dof,)``.
    """

    def __init__(
        self, name: str, parts: tuple[Part, ...], filt: Any, config: FilterSessionConfig
    ) -> None:
        self.name = name
        self.parts = parts
        self.labels = tuple(label for part in parts for label in part.labels)
        self.dof = len(self.labels)
        ends = np.cumsum([part.dof for part in parts]).tolist()
        self._spans = tuple(
            (part, slice(end - part.dof, end)) for part, end in zip(parts, ends, strict=True)
        )
        limited = [span for part, span in self._spans if part.rate_limited]
        self._limited = limited[0] if limited else None
        self.limiter = TwistRateLimiter(config.rate_limits) if limited else None
        self.filter = filt
        # The accepted flags of the last diagnostics_window filter steps, each (dof,).
        self.window: deque[npt.NDArray[np.bool_]] = deque(maxlen=config.diagnostics_window)
        # The output stage's state machine (IDLE, FOLLOWING, stops, pause): we_filter.output_state.
        self.state = OutputState(self.dof)
        self.last_human_stamp: int | None = None
        self.human_time: int | None = None  # min(stamp, arrival): what the dead-man measures
        self.last_robot_stamp: int | None = None
        self.robot: FloatArray | None = None
        self.robot_time: int | None = None
        self.frame = ""  # frame of the last command sent, for the dead-man's zero

    def __repr__(self) -> str:
        return f"Channel({self.name!r}, labels={self.labels})"

    # ------------------------------------------------------------------ state

    def carries(self, part: Part) -> bool:
        """Whether ``part`` is one of the channel's parts."""
        return part in self.parts

    def configure(self, config: FilterSessionConfig) -> None:
        """Apply the limits and window length of ``config`` (the state is kept)."""
        if config.diagnostics_window != self.window.maxlen:
            self.window = deque(self.window, maxlen=config.diagnostics_window)
        if self.limiter is not None:
            self.limiter.limits = config.rate_limits

    def forget_inputs(self) -> None:
        """Forget every stored input and stamp (they belong to another timeline)."""
        self.last_human_stamp = self.human_time = None
        self.last_robot_stamp = self.robot_time = None
        self.robot = None

    def acceptance(self, part: Part) -> npt.NDArray[np.float64]:
        """The window's accepted flags of ``part``'s DOFs, 0.0 or 1.0: ``(steps, part.dof)``."""
        span = dict(self._spans)[part]
        return np.array(self.window, dtype=np.float64).reshape(-1, self.dof)[:, span]

    # ------------------------------------------------------------------ commands

    def zeros(self) -> FloatArray:
        """The zero command, shape ``(dof,)``."""
        return np.zeros(self.dof)

    def clamp(self, u_con: FloatArray, config: FilterSessionConfig) -> tuple[FloatArray, bool]:
        """The filter's output within every part's velocity limits, and whether that changed it."""
        pieces = [part.clamp(u_con[span], config) for part, span in self._spans]
        return np.concatenate([vec for vec, _ in pieces]), any(c for _, c in pieces)

    def output(
        self,
        stamp_ns: int,
        frame: str,
        command: FloatArray,
        *,
        debug: FilterDebug | None = None,
        events: tuple[LogEvent, ...] = (),
        solver: SolverFlags | None = None,
    ) -> SessionOutput:
        """``command`` published: each part on its own topic."""
        fields: dict[str, Any] = {}
        for part, span in self._spans:
            fields.update(part.message(stamp_ns, frame, command[span]))
        return SessionOutput(**fields, debug=debug, events=events, solver=solver)

    # ------------------------------------------------------------------ the output limiter

    @property
    def rate_limited(self) -> bool:
        """Whether the output limiter bounds a part of this channel (a limit is non-zero)."""
        return self.limiter is not None and self.limiter.limits.enabled

    def limited_part(self, command: FloatArray | None = None) -> FloatArray:
        """The rate-limited part (the twist) of ``command``, default the last command sent."""
        assert self.limiter is not None
        assert self._limited is not None
        return self.limiter.command if command is None else command[self._limited]

    def limit(self, target: FloatArray, now_ns: int, config: FilterSessionConfig) -> LimitedCommand:
        """``target`` (already clamped) rate limited from the last command sent; the velocity
        limits win (the last command may exceed lowered limits). Nothing is recorded: the caller
        records the command if it sends it. Without a limiter the target itself."""
        if self.limiter is None or self._limited is None:
            return LimitedCommand(target, False)
        step = self.limiter.propose(target[self._limited], now_ns)
        command = target.copy()
        # Not limited, the step is the target (clamped already): the clamp would keep it.
        command[self._limited] = (
            TWIST.clamp(step.command, config)[0] if step.limited else step.command
        )
        return LimitedCommand(command, step.limited, step.accel)

    def record(self, command: FloatArray, now_ns: int) -> None:
        """Remember ``command`` as sent at ``now_ns``: the limiter's reference, and the filter's
        previous command ``c0`` (Eq. 6: the command sent; :mod:`we_filter.previous_command`)."""
        if self.limiter is not None and self._limited is not None:
            self.limiter.record(command[self._limited], now_ns)
        set_previous_command(self.filter, command)

    @property
    def sent_ns(self) -> int | None:
        """When the limiter recorded the last command sent (None: no limiter, or nothing yet)."""
        return None if self.limiter is None else self.limiter.time_ns

    def stop_time_ns(
        self, command: FloatArray | None = None, accel: FloatArray | None = None
    ) -> int | None:
        """Time (ns, rounded up) a stop ramp from ``command`` reached with ``accel`` (the
        limited part's; default: the last command sent and its acceleration) takes at the
        current limits; None without a limiter (a stop is then one zero)."""
        if self.limiter is None:
            return None
        if command is None:
            return self.limiter.stop_time_ns()
        return self.limiter.stop_time_ns(self.limited_part(command), accel)

    def ramp_step(self, now_ns: int, deadline_ns: int | None) -> FloatArray:
        """The next command of a stop ramp whose deadline is ``deadline_ns``: the limited part one
        rate-limited step towards zero while ``now_ns`` is before the deadline, zero from then
        on; the other parts zero at once. Nothing is recorded (the caller records what it
        sends)."""
        command = self.zeros()
        if self.limiter is None or self._limited is None:
            return command
        if deadline_ns is not None and now_ns < deadline_ns:
            command[self._limited] = self.limiter.propose(np.zeros(TWIST_DOF), now_ns).command
        return command
