"""The filter node's behaviour without ROS: inputs as plain data in, what to publish out.

:class:`FilterSession` holds everything ``we_filter_node`` does with messages; the node and the
replay tool only convert messages and call it. Time is the caller's clock in integer nanoseconds
(``now_ns``): the node's clock in the node, the recorded time in the replay.

Timing (the paper's): one filter step per new human message, with the latest robot message. The
twist ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s, in the input's frame) and the gripper opening
velocity ``g`` (m/s) are two channels, each with its own filter and previous-step state.

Safety rules, per channel:

* **Dead-man.** When the latest human input is ``human_timeout_s`` old (by its stamp; a stamp from
  the future counts as its arrival time), :meth:`FilterSession.tick` commits the stop
  (``deadman_stops``): the channel's command is zero by then (below) and the channel then holds
  (publishes nothing) until a fresh human input arrives. A human input already that old on
  arrival is dropped, counted ``stale_human``, and commits the stop the same way.
* **Robot input.** A human step with no robot input, or one ``robot_timeout_s`` old, stops the
  twist (never the unfiltered human command) and counts ``stale_robot``; the gripper publishes
  zero. With the limiter on the twist is already zero by then (below).
* **Bad input.** A NaN/inf component (``dropped_nonfinite``), a stamp older than the channel's
  previous one (``dropped_out_of_order``) or more than the timeout ahead of the clock
  (``dropped_future_stamp``) drops the message without touching any state.
* **Frames.** The expected frame is the ``frame_id`` parameter, or (parameter empty, the default)
  the first frame seen on either twist input. A twist with an empty ``frame_id`` takes the
  expected frame; with none known yet it is refused. A twist whose frame differs from the
  expected one is refused (``frame_refused``) with an error event throttled to one per second
  per kind.
* **Clock.** When the clock jumps back (a looping ``ros2 bag play --clock``, a simulator reset),
  every active channel is stopped and all stored inputs and stamps are forgotten
  (``clock_jumps``); the message that revealed the jump is dropped.
* **Limits.** The filter's linear and angular velocities are scaled down to the norms
  ``max_linear`` and ``max_angular`` (direction kept), the gripper to ``|g| <= max_gripper``
  (``clamped``). A non-finite filter output is never published: the channel stops
  (``filter_errors``). Then the output limiter (:mod:`we_filter.limiter`) bounds the change of
  the twist from the previous command sent: ``max_linear_accel`` (m/s²) and
  ``max_angular_accel`` (rad/s²) times the time since it, capped at
  :data:`~we_filter.limiter.MAX_STEP_S` (``rate_limited``); 0 turns it off. The velocity limits
  win over it (after a parameter change lowers them). The gripper has no rate limit.
* **Stops end at the input deadline.** While the watchdog ticks every period, no non-zero twist
  is sent at or after the channel's *input deadline* ``D = min(human_time + human_timeout,
  robot_time + robot_timeout)``. With the limiter on, a moving twist must begin its stop ramp by
  ``D - stop_time(c) - WATCHDOG_PERIOD_S`` (``c`` the command last sent, ``stop_time`` from
  :meth:`~we_filter.limiter.RateLimits.stop_time_ns`): :meth:`FilterSession.tick` begins an
  *early stop* there (``anticipated_stops``), and a human step whose new command would already be
  past that latest start begins one instead of sending it. An early stop ramps at every tick and
  human step until the command is exactly zero, before ``D``. It is not committed: an input that
  moves ``D`` past the deadline it was begun for (a fresh human input for the dead-man's, a fresh
  robot input for the robot's) resumes filtering from the ramp's command; when ``D`` passes, the
  rule due then commits (the dead-man holds, without a second zero). The rules found at a step
  cannot be anticipated and start their ramp at that step: a filter error (its output is known
  only then), a clock jump (it forgets the inputs, so there is no ``D``), and, after a stalled
  watchdog, a human input already stale on arrival or a stale robot input (with the watchdog
  running, the ramp has already ended by the deadline they reveal). Every ramp is a straight line
  in each part and has a deadline, its start plus ``max(‖v‖ / max_linear_accel, ‖ω‖ /
  max_angular_accel) + WATCHDOG_PERIOD_S`` (for an early stop, within a period of ``D``): a call
  at or after it returns zero whatever the limiter says (a stalled watchdog). With the limiter
  off a stop is one zero at ``D`` (the dead-man's tick, or the first human step after the
  robot's deadline), as is a gripper stop.
* **Debug values.** The filter's internals ``e_R``, ``e_c``, ``W_c`` are published finite: a value
  beyond the float range (inputs near 1e308, or a zero denominator with ``tolerance`` 0)
  saturates at ±1.7976931348623157e308 and an undetermined one (the difference or ratio of two
  such values) is 0.0; such a step counts ``debug_saturated`` with a throttled warning. No numpy
  warning is ever printed.

Whenever a channel starts a stop it also resets that channel's filter: the command the arm ends
up receiving is zero, and the previous-step state the impact model uses must match it.
:meth:`FilterSession.reset` and a change of filter parameters reset the filters but keep the
dead-man armed and the limiter's last command: the arm may still be moving on it.
Nothing here raises on bad input; problems come back as :class:`LogEvent` values and counters.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from we_filter.errors import WEFilterError
from we_filter.factory import make_filter, mode_parameters
from we_filter.limiter import LimitedCommand, TwistRateLimiter, clamp_norm
from we_filter.parameters import SessionConfig
from we_filter.stamped import NS_PER_S, TWIST_DOF, StampedScalar, StampedTwist

__all__ = [
    "COUNTERS",
    "DEBUG_ROWS",
    "INPUTS",
    "GRIPPER_LABELS",
    "TWIST_LABELS",
    "WATCHDOG_PERIOD_S",
    "DiagnosticsReport",
    "FilterDebug",
    "FilterSession",
    "LogEvent",
    "SessionOutput",
    "clamp_norm",
    "status_name",
]

FloatArray = npt.NDArray[np.float64]
INPUTS = ("human_twist", "robot_twist", "human_gripper", "robot_gripper")
TWIST_LABELS = ("vx", "vy", "vz", "wx", "wy", "wz")
GRIPPER_LABELS = ("g",)
DEBUG_ROWS = ("e_R", "e_c", "W_c", "accepted")
THROTTLE_NS = NS_PER_S  # one log event per kind per second
WATCHDOG_PERIOD_S = 0.01
"""Period (s) at which the node calls :meth:`FilterSession.tick`: the dead-man's resolution and the
step of a stop ramp (:meth:`FilterSession.deadline_ns` asks for the next ramp step this soon)."""
WATCHDOG_PERIOD_NS = round(WATCHDOG_PERIOD_S * NS_PER_S)
_FLOAT_MAX = float(np.finfo(np.float64).max)

COUNTERS = (
    "twist_steps",
    "gripper_steps",
    "dropped_nonfinite",
    "dropped_out_of_order",
    "dropped_future_stamp",
    "stale_human",
    "stale_robot",
    "deadman_stops",
    "anticipated_stops",
    "frame_refused",
    "clamped",
    "rate_limited",
    "filter_errors",
    "clock_jumps",
    "debug_saturated",
)


@dataclass(frozen=True, slots=True)
class LogEvent:
    """Something for the node to log: ``level`` is ``"warn"`` or ``"error"``; already throttled."""

    level: str
    key: str
    message: str


@dataclass(frozen=True, slots=True)
class FilterDebug:
    """One filter step's internals, per DOF of its channel (``labels``).

    ``e_r`` (coefficient of restitution e_R), ``e_c``, ``effort`` (the work-energy W_c, J) and
    ``accepted`` (the human action admitted unchanged) are each shaped ``(len(labels),)``.
    """

    stamp_ns: int
    channel: str
    labels: tuple[str, ...]
    e_r: npt.NDArray[np.float64]
    e_c: npt.NDArray[np.float64]
    effort: npt.NDArray[np.float64]
    accepted: npt.NDArray[np.bool_]

    def layout(self) -> tuple[tuple[str, int, int], ...]:
        """std_msgs/MultiArrayLayout dimensions ``(label, size, stride)``, row-major.

        Dimension 0 is the quantity, labelled ``"e_R,e_c,W_c,accepted"`` (4 rows); dimension 1
        the DOF, labelled with the channel's DOF names (``"vx,vy,vz,wx,wy,wz"`` or ``"g"``).
        Element ``[i, j]`` is ``data[i * n + j]`` with ``n = len(labels)``; ``accepted`` is 1.0
        or 0.0.
        """
        n, rows = len(self.labels), len(DEBUG_ROWS)
        return ((",".join(DEBUG_ROWS), rows, rows * n), (",".join(self.labels), n, n))

    def data(self) -> list[float]:
        """The flat row-major data of :meth:`layout`."""
        rows = (self.e_r, self.e_c, self.effort, self.accepted.astype(np.float64))
        return np.concatenate(rows).tolist()


@dataclass(frozen=True, slots=True)
class SessionOutput:
    """What to publish after one input or tick; ``None`` means publish nothing on that topic."""

    twist: StampedTwist | None = None
    gripper: StampedScalar | None = None
    debug: FilterDebug | None = None
    events: tuple[LogEvent, ...] = ()


_NOTHING = SessionOutput()


def _merge(*outputs: SessionOutput, events: tuple[LogEvent, ...] = ()) -> SessionOutput:
    """One output from several (each channel's twist or gripper, at most one of each)."""
    twist = next((o.twist for o in outputs if o.twist is not None), None)
    gripper = next((o.gripper for o in outputs if o.gripper is not None), None)
    debug = next((o.debug for o in outputs if o.debug is not None), None)
    events = events + tuple(e for o in outputs for e in o.events)
    return SessionOutput(twist=twist, gripper=gripper, debug=debug, events=events)


@dataclass(frozen=True, slots=True)
class DiagnosticsReport:
    """The 1 Hz diagnostics: ``level`` 0 OK, 1 WARN, 2 ERROR (diagnostic_msgs/DiagnosticStatus).

    ``acceptance_ratio`` is the share of accepted DOFs over the last ``diagnostics_window`` twist
    steps (NaN before the first step); ``counters`` are totals since start, ``new_counts`` since
    the previous report.
    """

    stamp_ns: int
    level: int
    message: str
    mode: str
    frame_id: str
    acceptance_ratio: float
    acceptance_per_dof: tuple[float, ...]
    gripper_acceptance_ratio: float
    window_steps: int
    holding_twist: bool
    holding_gripper: bool
    counters: dict[str, int]
    new_counts: dict[str, int]

    def key_values(self) -> list[tuple[str, str]]:
        """Flat ``(key, value)`` strings for diagnostic_msgs/KeyValue."""
        pairs = [
            ("mode", self.mode),
            ("frame_id", self.frame_id),
            ("acceptance_ratio", f"{self.acceptance_ratio:.6g}"),
            ("gripper_acceptance_ratio", f"{self.gripper_acceptance_ratio:.6g}"),
            ("window_steps", str(self.window_steps)),
            ("holding_twist", str(self.holding_twist).lower()),
            ("holding_gripper", str(self.holding_gripper).lower()),
        ]
        pairs += [
            (f"acceptance_ratio_{label}", f"{ratio:.6g}")
            for label, ratio in zip(TWIST_LABELS, self.acceptance_per_dof, strict=True)
        ]
        pairs += [(name, str(count)) for name, count in self.counters.items()]
        return pairs


def status_name(node_name: str) -> str:
    """The DiagnosticStatus name of the node's filter: ``"<node name>: filter"``."""
    return f"{node_name}: filter"


class _Throttle:
    """At most one event per key per :data:`THROTTLE_NS` of session time."""

    def __init__(self) -> None:
        self._last: dict[str, int] = {}

    def event(self, now_ns: int, level: str, key: str, message: str) -> tuple[LogEvent, ...]:
        last = self._last.get(key)
        if last is not None and 0 <= now_ns - last < THROTTLE_NS:
            return ()
        self._last[key] = now_ns
        return (LogEvent(level, key, message),)


class _Channel:
    """One filtered stream (the twist or the gripper): its filter, latest robot input, dead-man,
    and (twist only) the output limiter with the stop ramp in progress."""

    def __init__(self, name: str, filt: Any, limiter: TwistRateLimiter | None = None) -> None:
        self.name = name
        self.filter = filt
        self.limiter = limiter
        self.stop_deadline: int | None = None  # set while a stop ramps down: zero by then
        self.hold_after_stop = False  # a dead-man stop: hold once the ramp reaches zero
        # Set while an early stop (begun ahead of an input deadline, not committed) ramps down or
        # rests at its zero: the deadline it was begun for. It ends when an input moves the
        # deadline past it (filtering resumes) or when the deadline passes (the rule commits).
        self.early_for: int | None = None
        # The velocity-clamped output of the last filter step while the limiter keeps the command
        # short of it; the watchdog steps towards it until reached (see FilterSession.tick).
        self.catch_up: npt.NDArray[np.float64] | None = None
        self.holding = True  # nothing commanded yet, so nothing to stop
        self.last_human_stamp: int | None = None
        self.human_time: int | None = None  # min(stamp, arrival): what the dead-man measures
        self.last_robot_stamp: int | None = None
        self.robot: npt.NDArray[np.float64] | None = None
        self.robot_time: int | None = None
        self.frame = ""  # frame of the last command sent, for the dead-man's zero

    @property
    def stopping(self) -> bool:
        """A stop ramp is in progress."""
        return self.stop_deadline is not None

    @property
    def resting(self) -> bool:
        """An early stop has sent its final zero; its deadline has not passed yet."""
        return self.early_for is not None and not self.stopping


class FilterSession:
    """The filter node's logic (see the module docstring for the rules).

    ``FilterSession(config)`` builds the twist (6 DOF) and gripper (1 DOF) filters with
    ``we_filter.factory.make_filter``; a configuration they refuse raises :class:`WEFilterError`.
    Every ``on_*`` method and :meth:`tick` returns a :class:`SessionOutput` and never raises on
    bad input.
    """

    def __init__(self, config: SessionConfig) -> None:
        twist_filter, gripper_filter = self._make_filters(config)
        self._config = config
        self._twist = _Channel("twist", twist_filter, TwistRateLimiter(config.rate_limits))
        self._gripper = _Channel("gripper", gripper_filter)
        self._latched_frame = ""
        self._throttle = _Throttle()
        self._counters = dict.fromkeys(COUNTERS, 0)
        self._reported = dict(self._counters)
        self._window: deque[npt.NDArray[np.bool_]] = deque(maxlen=config.diagnostics_window)
        self._gripper_window: deque[bool] = deque(maxlen=config.diagnostics_window)
        self._robot_stale_now = False
        self._last_now: int | None = None
        self._set_timeouts(config)

    def _set_timeouts(self, config: SessionConfig) -> None:
        self._human_timeout_ns = round(config.human_timeout_s * NS_PER_S)
        self._robot_timeout_ns = round(config.robot_timeout_s * NS_PER_S)

    # ------------------------------------------------------------------ configuration

    @staticmethod
    def _make_filters(config: SessionConfig) -> tuple[Any, Any]:
        """The twist and gripper filters; only the parameters the mode takes are passed."""
        candidates = {
            "m_r": config.m_r,
            "m_h": config.m_h,
            "e_bound": config.e_bound,
            "tolerance": config.tolerance,
        }
        accepted = mode_parameters(config.mode)
        params = {k: v for k, v in candidates.items() if k in accepted}
        return (
            make_filter(config.mode, dof=TWIST_DOF, **params),
            make_filter(config.mode, dof=1, **params),
        )

    @property
    def config(self) -> SessionConfig:
        """The configuration in force."""
        return self._config

    @property
    def counters(self) -> dict[str, int]:
        """Totals since start (a copy): see :data:`COUNTERS`."""
        return dict(self._counters)

    @property
    def frame_id(self) -> str:
        """The expected twist frame: the parameter, else the first frame seen ('' if none yet)."""
        return self._config.frame_id or self._latched_frame

    def reconfigure(self, config: SessionConfig) -> None:
        """Apply ``config``, or raise :class:`WEFilterError` and change nothing.

        A change of ``mode``, ``m_r``, ``m_h``, ``e_bound`` or ``tolerance`` rebuilds the filters,
        which resets the state (as :meth:`reset` does); the other parameters apply at once (a stop
        ramp in progress keeps its deadline).
        """
        if config.filter_parameters != self._config.filter_parameters:
            twist_filter, gripper_filter = self._make_filters(config)
            self._twist.filter, self._gripper.filter = twist_filter, gripper_filter
            self._reset_state()
        if config.diagnostics_window != self._config.diagnostics_window:
            self._window = deque(self._window, maxlen=config.diagnostics_window)
            self._gripper_window = deque(self._gripper_window, maxlen=config.diagnostics_window)
        if config.frame_id != self._config.frame_id:
            self._latched_frame = ""
        self._twist.limiter.limits = config.rate_limits
        self._set_timeouts(config)
        self._config = config

    def reset(self) -> None:
        """Previous-step state back to zero, the first-seen frame forgotten and the acceptance
        window emptied. Counters and the dead-man (armed while a command is out) are kept."""
        self._reset_state()

    def _reset_state(self) -> None:
        # The dead-man stays armed: the arm may still be moving on the last command.
        self._twist.filter.reset()
        self._gripper.filter.reset()
        self._twist.catch_up = None
        self._latched_frame = ""
        self._window.clear()
        self._gripper_window.clear()
        self._robot_stale_now = False

    # ------------------------------------------------------------------ inputs

    def on_human_twist(
        self, msg: StampedTwist, now_ns: int, *, grad: FloatArray | None = None
    ) -> SessionOutput:
        """A human twist: one filter step with the latest robot twist.

        ``grad`` (``(6,)``) is the task-cost gradient for mode ``mig``; other modes ignore it.
        """
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        frame, events = self._check_twist(msg, now_ns, "human")
        if frame is None:
            return SessionOutput(events=events)
        return self._human_step(self._twist, msg.twist, msg.stamp_ns, now_ns, frame, grad)

    def on_robot_twist(self, msg: StampedTwist, now_ns: int) -> SessionOutput:
        """A robot (planner) twist: stored as the latest, used by the next human step."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        frame, events = self._check_twist(msg, now_ns, "robot")
        if frame is None:
            return SessionOutput(events=events)
        return self._robot_input(self._twist, msg.twist, msg.stamp_ns, now_ns, frame)

    def on_human_gripper(
        self, msg: StampedScalar, now_ns: int, *, grad: FloatArray | None = None
    ) -> SessionOutput:
        """A human gripper velocity: one gripper filter step with the latest robot gripper.

        ``grad`` (``(1,)``) is the task-cost gradient for mode ``mig``; other modes ignore it.
        """
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        value = np.array([msg.value], dtype=np.float64)
        if not np.isfinite(value).all():
            return self._dropped("dropped_nonfinite", now_ns, "human gripper", msg.value)
        return self._human_step(self._gripper, value, msg.stamp_ns, now_ns, "", grad)

    def on_robot_gripper(self, msg: StampedScalar, now_ns: int) -> SessionOutput:
        """A robot gripper velocity: stored as the latest."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        value = np.array([msg.value], dtype=np.float64)
        if not np.isfinite(value).all():
            return self._dropped("dropped_nonfinite", now_ns, "robot gripper", msg.value)
        return self._robot_input(self._gripper, value, msg.stamp_ns, now_ns, "")

    def tick(self, now_ns: int) -> SessionOutput:
        """The watchdog, per channel: the dead-man when the human input has timed out (a stop,
        then a hold); else the next command of a stop ramp in progress; else, on a moving twist
        whose ramp must begin now to end by its input deadline, the start of an early stop; else,
        while the limiter keeps the twist short of the last filter step's output, the next
        rate-limited command towards it (stamped now)."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        outputs: list[SessionOutput] = []
        events: tuple[LogEvent, ...] = ()
        for channel in (self._twist, self._gripper):
            if self._timed_out(channel, now_ns) and not channel.hold_after_stop:
                events += self._throttle.event(
                    now_ns,
                    "warn",
                    f"deadman_{channel.name}",
                    f"no human {channel.name} input for {self._config.human_timeout_s} s "
                    "(human_timeout_s): stopped, holding",
                )
                outputs.append(self._deadman(channel, now_ns))
            elif channel.stopping:
                outputs.append(self._ramp(channel, now_ns, now_ns, channel.frame))
            elif not channel.holding and self._early_stop_due(channel, now_ns):
                outputs.append(self._stop_early(channel, now_ns, now_ns, channel.frame))
            elif not channel.holding and channel.catch_up is not None:
                outputs.append(self._catch_up(channel, now_ns))
        if not outputs:
            return _NOTHING if not events else SessionOutput(events=events)
        return _merge(*outputs, events=events)

    def deadline_ns(self) -> int | None:
        """The earliest time at which :meth:`tick` has something to do (None: nothing to stop):
        the next step of a stop ramp or of a catch-up, the latest start of an early stop of a
        moving twist, or the dead-man deadline of an active channel; never before the last call's
        time."""
        times = []
        for c in (self._twist, self._gripper):
            if c.stopping:
                last = c.limiter.time_ns if c.limiter is not None else None
                step = c.stop_deadline if last is None else last + WATCHDOG_PERIOD_NS
                times.append(min(step, c.stop_deadline))
            elif not c.holding and c.human_time is not None:
                times.append(c.human_time + self._human_timeout_ns)
                last = c.limiter.time_ns if c.limiter is not None else None
                if c.catch_up is not None and last is not None:
                    times.append(last + WATCHDOG_PERIOD_NS)
                if (begin := self._early_stop_ns(c)) is not None:
                    times.append(begin)
        if not times:
            return None
        return min(times) if self._last_now is None else max(min(times), self._last_now)

    # ------------------------------------------------------------------ diagnostics

    def diagnostics(self, now_ns: int) -> DiagnosticsReport:
        """The diagnostics report; ``new_counts`` are the counts since the previous call."""
        new_counts = {k: v - self._reported[k] for k, v in self._counters.items()}
        self._reported = dict(self._counters)
        if self._window:
            accepted = np.array(self._window, dtype=np.float64)
            per_dof = tuple(float(x) for x in accepted.mean(axis=0))
            ratio = float(accepted.mean())
        else:
            per_dof, ratio = (math.nan,) * TWIST_DOF, math.nan
        gripper_ratio = float(np.mean(self._gripper_window)) if self._gripper_window else math.nan
        level, message = 0, "filtering"
        if new_counts["frame_refused"]:
            level, message = 2, "twist inputs refused: frame_id mismatch or empty"
        elif self._robot_stale_now and not self._twist.holding:
            level, message = 1, "robot input stale or missing: publishing zero"
        elif self._twist.holding and self._twist.human_time is not None:
            level, message = 1, "dead-man: human input timed out, holding zero"
        elif self._twist.human_time is None:
            message = "waiting for human input"
        if level < 1 and any(
            new_counts[k] for k in ("dropped_nonfinite", "dropped_out_of_order", "filter_errors")
        ):
            level, message = 1, "inputs dropped (non-finite, out of order) or filter errors"
        return DiagnosticsReport(
            stamp_ns=now_ns,
            level=level,
            message=message,
            mode=self._config.mode,
            frame_id=self.frame_id,
            acceptance_ratio=ratio,
            acceptance_per_dof=per_dof,
            gripper_acceptance_ratio=gripper_ratio,
            window_steps=len(self._window),
            holding_twist=self._twist.holding,
            holding_gripper=self._gripper.holding,
            counters=dict(self._counters),
            new_counts=new_counts,
        )

    # ------------------------------------------------------------------ internals

    def _clock_jump(self, now_ns: int) -> SessionOutput | None:
        """None while the clock runs forward; when it jumps back (a looping bag, a simulator
        reset), every stamp seen belongs to another timeline: stop, forget the inputs, restart."""
        last, self._last_now = self._last_now, now_ns
        if last is None or now_ns >= last:
            return None
        self._counters["clock_jumps"] += 1
        outputs = []
        for channel in (self._twist, self._gripper):
            active = not channel.holding or channel.stopping
            channel.last_human_stamp = channel.human_time = None
            channel.last_robot_stamp = channel.robot_time = None
            channel.robot = None
            if active:
                # The old timeline's deadline means nothing on the new one: the ramp restarts.
                channel.stop_deadline = None
                self._begin_stop(channel, now_ns, hold=True)
                outputs.append(self._ramp(channel, now_ns, now_ns, channel.frame))
            else:
                channel.filter.reset()
        events = self._throttle.event(
            now_ns,
            "warn",
            "clock_jump",
            f"clock jumped back by {(last - now_ns) / NS_PER_S:.3f} s: stopping, inputs forgotten",
        )
        return _merge(*outputs, events=events)

    def _dropped(self, counter: str, now_ns: int, who: str, value: object) -> SessionOutput:
        self._counters[counter] += 1
        reason = {
            "dropped_nonfinite": "non-finite value",
            "dropped_out_of_order": "stamp older than the previous one",
            "dropped_future_stamp": "stamp ahead of the clock by more than the timeout",
        }[counter]
        events = self._throttle.event(
            now_ns, "warn", f"{counter}_{who}", f"dropped {who} input: {reason} ({value})"
        )
        return SessionOutput(events=events)

    def _check_twist(
        self, msg: StampedTwist, now_ns: int, who: str
    ) -> tuple[str | None, tuple[LogEvent, ...]]:
        """The twist's frame if it is finite, 6-D and in the expected frame, else None + events."""
        if msg.twist.shape != (TWIST_DOF,) or not np.isfinite(msg.twist).all():
            out = self._dropped("dropped_nonfinite", now_ns, f"{who} twist", msg.twist.tolist())
            return None, out.events
        frame = msg.frame_id or self.frame_id
        if not frame:
            problem = "empty frame_id, and no frame_id parameter or frame seen yet"
        elif self.frame_id and frame != self.frame_id:
            problem = f"frame_id {frame!r} differs from the expected {self.frame_id!r}"
        else:
            return frame, ()
        self._counters["frame_refused"] += 1
        return None, self._throttle.event(
            now_ns, "error", f"frame_{who}", f"refused {who} twist: {problem}"
        )

    def _admit(
        self, last_stamp: int | None, stamp_ns: int, now_ns: int, timeout_ns: int, who: str
    ) -> SessionOutput | None:
        """None if the stamp is in order and not from the future, else the drop's output."""
        if last_stamp is not None and stamp_ns < last_stamp:
            return self._dropped("dropped_out_of_order", now_ns, who, stamp_ns)
        if stamp_ns - now_ns > timeout_ns:
            return self._dropped("dropped_future_stamp", now_ns, who, stamp_ns)
        return None

    def _robot_input(
        self, channel: _Channel, vec: FloatArray, stamp_ns: int, now_ns: int, frame: str
    ) -> SessionOutput:
        who = f"robot {channel.name}"
        refused = self._admit(
            channel.last_robot_stamp, stamp_ns, now_ns, self._robot_timeout_ns, who
        )
        if refused is not None:
            return refused
        self._latch(frame)
        channel.last_robot_stamp = stamp_ns
        channel.robot = vec
        channel.robot_time = min(stamp_ns, now_ns)
        return _NOTHING

    def _latch(self, frame: str) -> None:
        if frame and not self.frame_id:
            self._latched_frame = frame

    def _input_deadline(self, channel: _Channel) -> int | None:
        """When the channel's inputs stop being fresh: the earlier of ``human_time +
        human_timeout`` and ``robot_time + robot_timeout`` (None before any input)."""
        times = []
        if channel.human_time is not None:
            times.append(channel.human_time + self._human_timeout_ns)
        if channel.robot_time is not None:
            times.append(channel.robot_time + self._robot_timeout_ns)
        return min(times) if times else None

    def _early_stop_ns(self, channel: _Channel, command: FloatArray | None = None) -> int | None:
        """The latest time at which a stop ramp from ``command`` (default: the last command
        sent) must begin for the command to be exactly zero by the input deadline ``D``:
        ``D - stop_time_ns(command) - WATCHDOG_PERIOD_NS`` (one watchdog tick of margin). None
        when there is nothing to anticipate: no rate limit (a stop is then one zero), a zero
        command, or no input yet."""
        limiter = channel.limiter
        if limiter is None or not limiter.limits.enabled:
            return None
        vec = limiter.command if command is None else command
        deadline = self._input_deadline(channel)
        if deadline is None or not vec.any():
            return None
        return deadline - limiter.stop_time_ns(vec) - WATCHDOG_PERIOD_NS

    def _early_stop_due(
        self, channel: _Channel, now_ns: int, command: FloatArray | None = None
    ) -> bool:
        """Whether a stop from ``command`` (default: the last one sent) must have begun by now."""
        begin = self._early_stop_ns(channel, command)
        return begin is not None and now_ns >= begin

    def _timed_out(self, channel: _Channel, now_ns: int) -> bool:
        """The dead-man's condition: an active channel's human input is ``human_timeout_s`` old."""
        return (
            not channel.holding
            and channel.human_time is not None
            and now_ns - channel.human_time >= self._human_timeout_ns
        )

    def _begin_stop(
        self, channel: _Channel, now_ns: int, *, hold: bool, early: bool = False
    ) -> None:
        """Start (or continue) ramping ``channel`` to zero; ``hold``: hold once at zero;
        ``early``: an early stop (for the input deadline, not committed) unless a committed one
        is in progress. The ramp's deadline is its start + its length + one tick."""
        channel.filter.reset()
        channel.catch_up = None
        channel.hold_after_stop = channel.hold_after_stop or hold
        if not early:
            channel.early_for = None
        if channel.stopping:
            return
        ramp_ns = 0
        if channel.limiter is not None:
            ramp_ns = channel.limiter.stop_time_ns() + WATCHDOG_PERIOD_NS
        channel.stop_deadline = now_ns + ramp_ns
        if early:
            channel.early_for = self._input_deadline(channel)

    def _stop_early(
        self, channel: _Channel, now_ns: int, stamp_ns: int, frame: str
    ) -> SessionOutput:
        """Begin, or go on with, the early stop for the channel's input deadline: its next
        command (``anticipated_stops`` counts each one begun)."""
        if not (channel.stopping or channel.resting):
            self._counters["anticipated_stops"] += 1
        self._begin_stop(channel, now_ns, hold=False, early=True)
        return self._ramp(channel, now_ns, stamp_ns, frame)

    def _deadman(self, channel: _Channel, now_ns: int) -> SessionOutput:
        """The dead-man commits (``deadman_stops``): stop, then hold. After an early stop's final
        zero there is nothing more to send: the channel just holds."""
        self._counters["deadman_stops"] += 1
        if channel.resting:
            self._cancel_stop(channel)
            channel.holding = True
            return _NOTHING
        self._begin_stop(channel, now_ns, hold=True)
        return self._ramp(channel, now_ns, now_ns, channel.frame)

    def _ramp(self, channel: _Channel, now_ns: int, stamp_ns: int, frame: str) -> SessionOutput:
        """The next command of ``channel``'s stop ramp; at zero the stop ends (and may hold)."""
        limiter, deadline = channel.limiter, channel.stop_deadline
        command = np.zeros(TWIST_DOF if channel is self._twist else 1)
        if limiter is not None:
            if deadline is not None and now_ns < deadline:
                command = limiter.step(command, now_ns).command
            else:
                limiter.record(command, now_ns)
        if not command.any():
            channel.stop_deadline = None
            if channel.hold_after_stop:
                channel.holding = True
                channel.hold_after_stop = False
        if channel is self._twist:
            return SessionOutput(twist=StampedTwist(stamp_ns, frame, command))
        return SessionOutput(gripper=StampedScalar(stamp_ns, 0.0))

    def _catch_up(self, channel: _Channel, now_ns: int) -> SessionOutput:
        """The next rate-limited command towards the last filter step's output (``catch_up``),
        on a watchdog tick; an early stop instead when that command could not stop in time."""
        target = channel.catch_up
        assert target is not None
        assert channel.limiter is not None
        limited = self._limit_twist(target, now_ns)
        if self._early_stop_due(channel, now_ns, limited.command):
            return self._stop_early(channel, now_ns, now_ns, channel.frame)
        channel.limiter.record(limited.command, now_ns)
        if not limited.limited:
            channel.catch_up = None
        return SessionOutput(twist=StampedTwist(now_ns, channel.frame, limited.command))

    def _cancel_stop(self, channel: _Channel) -> None:
        channel.stop_deadline = None
        channel.hold_after_stop = False
        channel.early_for = None

    def _human_step(
        self,
        channel: _Channel,
        u_h: FloatArray,
        stamp_ns: int,
        now_ns: int,
        frame: str,
        grad: FloatArray | None,
    ) -> SessionOutput:
        cfg = self._config
        who = f"human {channel.name}"
        refused = self._admit(
            channel.last_human_stamp, stamp_ns, now_ns, self._human_timeout_ns, who
        )
        if refused is not None:
            return refused
        self._latch(frame)
        channel.last_human_stamp = stamp_ns
        human_time = min(stamp_ns, now_ns)
        out_stamp = stamp_ns if cfg.output_stamp == "human" else now_ns

        if now_ns - human_time >= self._human_timeout_ns:
            self._counters["stale_human"] += 1
            events = self._throttle.event(
                now_ns,
                "warn",
                f"stale_{who}",
                f"dropped {who} input: {(now_ns - human_time) / NS_PER_S:.3f} s old "
                f"(human_timeout_s {cfg.human_timeout_s})",
            )
            if channel.holding:
                return SessionOutput(events=events)
            if channel.hold_after_stop:  # a committed stop is already on its way to the hold
                return _merge(self._ramp(channel, now_ns, now_ns, frame), events=events)
            return _merge(self._deadman(channel, now_ns), events=events)

        channel.human_time = human_time
        channel.holding = False
        channel.hold_after_stop = False  # the operator is back: a stop in progress no longer holds
        channel.frame = frame
        robot_ok = channel.robot is not None and (
            now_ns - channel.robot_time < self._robot_timeout_ns
        )
        if channel is self._twist:
            self._robot_stale_now = not robot_ok
        if not robot_ok:
            self._counters["stale_robot"] += 1
            self._begin_stop(channel, now_ns, hold=False)
            state = "missing" if channel.robot is None else "stale"
            events = self._throttle.event(
                now_ns,
                "warn",
                f"stale_robot {channel.name}",
                f"robot {channel.name} input {state} (robot_timeout_s {cfg.robot_timeout_s}): "
                "stopping",
            )
            return _merge(self._ramp(channel, now_ns, out_stamp, frame), events=events)
        if channel.early_for is not None and self._input_deadline(channel) <= channel.early_for:
            # The input the early stop was begun for is still the one due first: it goes on.
            return self._stop_early(channel, now_ns, out_stamp, frame)

        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                res = channel.filter.step(u_h, channel.robot, grad=grad)
            u_con = np.asarray(res.u_con, dtype=np.float64)
            if not np.isfinite(u_con).all():
                raise WEFilterError(f"non-finite filter output {u_con.tolist()}")
        except WEFilterError as err:
            self._counters["filter_errors"] += 1
            self._begin_stop(channel, now_ns, hold=False)
            events = self._throttle.event(
                now_ns, "error", f"filter_{channel.name}", f"filter step failed: {err}; stopping"
            )
            return _merge(self._ramp(channel, now_ns, out_stamp, frame), events=events)

        accepted = np.asarray(res.accepted, dtype=bool)
        if channel is self._twist:
            target = self._clamp_twist(u_con)
            limited = self._limit_twist(target, now_ns)
            command = limited.command
            if self._early_stop_due(channel, now_ns, command):
                # Sent, this command could not ramp to zero by the input deadline: stop instead.
                return self._stop_early(channel, now_ns, out_stamp, frame)
            channel.limiter.record(command, now_ns)
            # The limiter held the command short of this step's output: the watchdog goes on
            # towards it (an operator's single zero, a teleop_twist_joy release, must not leave
            # the arm at the last speed until the dead-man).
            pending = target if limited.limited else None
            if limited.limited:
                self._counters["rate_limited"] += 1
            self._counters["twist_steps"] += 1
            self._window.append(accepted)
            labels = TWIST_LABELS
        else:
            self._counters["gripper_steps"] += 1
            self._gripper_window.append(bool(accepted[0]))
            command = clamp_norm(u_con, cfg.max_gripper)
            if command is not u_con:
                self._counters["clamped"] += 1
            labels = GRIPPER_LABELS
            pending = None
        self._cancel_stop(channel)
        channel.catch_up = pending
        internals = [np.asarray(x, dtype=np.float64) for x in (res.e_r, res.e_c, res.effort)]
        events: tuple[LogEvent, ...] = ()
        if not all(np.isfinite(x).all() for x in internals):
            self._counters["debug_saturated"] += 1
            internals = [
                np.nan_to_num(x, nan=0.0, posinf=_FLOAT_MAX, neginf=-_FLOAT_MAX) for x in internals
            ]
            events = self._throttle.event(
                now_ns,
                "warn",
                f"debug_{channel.name}",
                f"filter_debug of a {channel.name} step saturated: e_R, e_c or W_c beyond the "
                f"float range (inputs up to {float(np.max(np.abs(u_h))):.3g}, tolerance "
                f"{cfg.tolerance}); published as +-{_FLOAT_MAX:.6g}, undetermined ones as 0",
            )
        debug = FilterDebug(out_stamp, channel.name, labels, *internals, accepted=accepted)
        if channel is self._twist:
            twist = StampedTwist(out_stamp, frame, command)
            return SessionOutput(twist=twist, debug=debug, events=events)
        return SessionOutput(
            gripper=StampedScalar(out_stamp, float(command[0])), debug=debug, events=events
        )

    def _clamp_twist(self, u_con: FloatArray) -> FloatArray:
        """The filter's twist clamped to the velocity limits (``clamped`` counts it)."""
        cfg = self._config
        lin, ang = u_con[:3], u_con[3:]
        lin_c, ang_c = clamp_norm(lin, cfg.max_linear), clamp_norm(ang, cfg.max_angular)
        if lin_c is not lin or ang_c is not ang:
            self._counters["clamped"] += 1
        return np.concatenate((lin_c, ang_c))

    def _limit_twist(self, target: FloatArray, now_ns: int) -> LimitedCommand:
        """``target`` (already clamped) rate limited from the last command sent; the velocity
        limits win (the last command may exceed lowered limits). Nothing is recorded: the caller
        records the command if it sends it."""
        cfg = self._config
        step = self._twist.limiter.propose(target, now_ns)
        command = step.command
        lin_l, ang_l = command[:3], command[3:]
        lin_v, ang_v = clamp_norm(lin_l, cfg.max_linear), clamp_norm(ang_l, cfg.max_angular)
        if lin_v is not lin_l or ang_v is not ang_l:
            command = np.concatenate((lin_v, ang_v))
        return LimitedCommand(command, step.limited)

    def handle(self, name: str, msg: StampedTwist | StampedScalar, now_ns: int) -> SessionOutput:
        """Dispatch by input name (one of :data:`INPUTS`), e.g. for a recorded bag."""
        if name == "human_twist":
            return self.on_human_twist(msg, now_ns)  # type: ignore[arg-type]
        if name == "robot_twist":
            return self.on_robot_twist(msg, now_ns)  # type: ignore[arg-type]
        if name == "human_gripper":
            return self.on_human_gripper(msg, now_ns)  # type: ignore[arg-type]
        if name == "robot_gripper":
            return self.on_robot_gripper(msg, now_ns)  # type: ignore[arg-type]
        raise WEFilterError(f"unknown session input {name!r} (known: {', '.join(INPUTS)})")
