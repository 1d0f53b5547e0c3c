"""The filter node's behaviour without ROS: inputs as plain data in, what to publish out.

:class:`FilterSession` holds everything ``we_filter_node`` does with messages; the node and the
replay tool only convert messages and call it. Time is the caller's clock in integer nanoseconds
(``now_ns``): the node's clock in the node, the recorded time in the replay.

Timing (the paper's): one filter step per new human message, with the latest robot message. The
twist ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s, in the input's frame) and the gripper opening
velocity ``g`` (m/s) are two channels, each with its own filter and previous-step state.

Safety rules, per channel:

* **Dead-man.** When the latest human input is ``human_timeout_s`` old (by its stamp; a stamp from
  the future counts as its arrival time), :meth:`FilterSession.tick` returns one zero command and
  the channel holds (publishes nothing) until a fresh human input arrives. A human input already
  that old on arrival is dropped, counted ``stale_human``, and stops the channel the same way.
* **Robot input.** A human step with no robot input, or one ``robot_timeout_s`` old, publishes
  zero (never the unfiltered human command) and counts ``stale_robot``.
* **Bad input.** A NaN/inf component (``dropped_nonfinite``), a stamp older than the channel's
  previous one (``dropped_out_of_order``) or more than the timeout ahead of the clock
  (``dropped_future_stamp``) drops the message without touching any state.
* **Frames.** A twist with an empty ``frame_id`` takes the ``frame_id`` parameter; with both empty
  it is refused. A twist whose frame differs from the expected one (the parameter, or the first
  frame seen when the parameter is empty) is refused (``frame_refused``) with an error event
  throttled to one per second per kind.
* **Clock.** When the clock jumps back (a looping ``ros2 bag play --clock``, a simulator reset),
  every active channel sends one zero and all stored inputs and stamps are forgotten
  (``clock_jumps``); the message that revealed the jump is dropped.
* **Limits.** The output linear and angular velocities are scaled down to the norms
  ``max_linear`` and ``max_angular`` (direction kept), the gripper to ``|g| <= max_gripper``
  (``clamped``). A non-finite filter output is never published: zero is (``filter_errors``).

Whenever a channel publishes a zero it also resets that channel's filter: the command the arm
really received is zero, and the previous-step state the impact model uses must match it.
:meth:`FilterSession.reset` and a change of filter parameters reset the filters but keep the
dead-man armed: the arm may still be moving on the last command sent.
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
from we_filter.parameters import SessionConfig
from we_filter.stamped import NS_PER_S, TWIST_DOF, StampedScalar, StampedTwist

__all__ = [
    "COUNTERS",
    "DEBUG_ROWS",
    "INPUTS",
    "GRIPPER_LABELS",
    "TWIST_LABELS",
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

COUNTERS = (
    "twist_steps",
    "gripper_steps",
    "dropped_nonfinite",
    "dropped_out_of_order",
    "dropped_future_stamp",
    "stale_human",
    "stale_robot",
    "deadman_stops",
    "frame_refused",
    "clamped",
    "filter_errors",
    "clock_jumps",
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


def clamp_norm(vec: npt.NDArray[np.float64], limit: float) -> npt.NDArray[np.float64]:
    """``vec`` scaled down so that its Euclidean norm is at most ``limit`` (direction kept)."""
    norm = math.hypot(*vec.tolist())
    if norm <= limit:
        return vec
    if limit <= 0.0:
        return np.zeros_like(vec)
    return vec * (limit / norm)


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
    """One filtered stream (the twist or the gripper): its filter, latest robot input, dead-man."""

    def __init__(self, name: str, filt: Any) -> None:
        self.name = name
        self.filter = filt
        self.holding = True  # nothing commanded yet, so nothing to stop
        self.last_human_stamp: int | None = None
        self.human_time: int | None = None  # min(stamp, arrival): what the dead-man measures
        self.last_robot_stamp: int | None = None
        self.robot: npt.NDArray[np.float64] | None = None
        self.robot_time: int | None = None
        self.frame = ""  # frame of the last command sent, for the dead-man's zero

    def stop(self) -> None:
        """The arm gets a zero on this channel: hold, and restart the filter from zero."""
        self.filter.reset()
        self.holding = True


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
        self._twist = _Channel("twist", twist_filter)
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
        which resets the state (as :meth:`reset` does); the other parameters apply at once.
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
        """The dead-man watchdog: one zero per channel whose human input has timed out."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        timeout = self._human_timeout_ns
        twist = gripper = None
        events: tuple[LogEvent, ...] = ()
        for channel in (self._twist, self._gripper):
            if channel.holding or channel.human_time is None:
                continue
            if now_ns - channel.human_time < timeout:
                continue
            channel.stop()
            self._counters["deadman_stops"] += 1
            events += self._throttle.event(
                now_ns,
                "warn",
                f"deadman_{channel.name}",
                f"no human {channel.name} input for {self._config.human_timeout_s} s "
                "(human_timeout_s): stopped with a zero command, holding",
            )
            if channel is self._twist:
                twist = StampedTwist(now_ns, channel.frame, np.zeros(TWIST_DOF))
            else:
                gripper = StampedScalar(now_ns, 0.0)
        if twist is None and gripper is None:
            return _NOTHING if not events else SessionOutput(events=events)
        return SessionOutput(twist=twist, gripper=gripper, events=events)

    def deadline_ns(self) -> int | None:
        """The earliest time at which :meth:`tick` would stop a channel (None: nothing to stop)."""
        timeout = self._human_timeout_ns
        times = [
            c.human_time + timeout
            for c in (self._twist, self._gripper)
            if not c.holding and c.human_time is not None
        ]
        return min(times) if times else None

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
        twist = gripper = None
        if not self._twist.holding:
            twist = StampedTwist(now_ns, self._twist.frame, np.zeros(TWIST_DOF))
        if not self._gripper.holding:
            gripper = StampedScalar(now_ns, 0.0)
        for channel in (self._twist, self._gripper):
            channel.stop()
            channel.last_human_stamp = channel.human_time = None
            channel.last_robot_stamp = channel.robot_time = None
            channel.robot = None
        events = self._throttle.event(
            now_ns,
            "warn",
            "clock_jump",
            f"clock jumped back by {(last - now_ns) / NS_PER_S:.3f} s: stopped, inputs forgotten",
        )
        return SessionOutput(twist=twist, gripper=gripper, events=events)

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
        frame = msg.frame_id or self._config.frame_id
        if not frame:
            problem = "empty frame_id and the frame_id parameter is empty"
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

    def _zero(self, channel: _Channel, stamp_ns: int, frame: str) -> SessionOutput:
        if channel is self._twist:
            return SessionOutput(twist=StampedTwist(stamp_ns, frame, np.zeros(TWIST_DOF)))
        return SessionOutput(gripper=StampedScalar(stamp_ns, 0.0))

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
            channel.stop()
            self._counters["deadman_stops"] += 1
            zero = self._zero(channel, now_ns, frame)
            return SessionOutput(twist=zero.twist, gripper=zero.gripper, events=events)

        channel.human_time = human_time
        channel.holding = False
        channel.frame = frame
        robot_ok = channel.robot is not None and (
            now_ns - channel.robot_time < self._robot_timeout_ns
        )
        if channel is self._twist:
            self._robot_stale_now = not robot_ok
        if not robot_ok:
            self._counters["stale_robot"] += 1
            channel.filter.reset()
            state = "missing" if channel.robot is None else "stale"
            zero = self._zero(channel, out_stamp, frame)
            events = self._throttle.event(
                now_ns,
                "warn",
                f"stale_robot {channel.name}",
                f"robot {channel.name} input {state} (robot_timeout_s {cfg.robot_timeout_s}): "
                "publishing zero",
            )
            return SessionOutput(twist=zero.twist, gripper=zero.gripper, events=events)

        try:
            res = channel.filter.step(u_h, channel.robot, grad=grad)
            u_con = np.asarray(res.u_con, dtype=np.float64)
            if not np.isfinite(u_con).all():
                raise WEFilterError(f"non-finite filter output {u_con.tolist()}")
        except WEFilterError as err:
            self._counters["filter_errors"] += 1
            channel.filter.reset()
            zero = self._zero(channel, out_stamp, frame)
            events = self._throttle.event(
                now_ns, "error", f"filter_{channel.name}", f"filter step failed: {err}; zero"
            )
            return SessionOutput(twist=zero.twist, gripper=zero.gripper, events=events)

        accepted = np.asarray(res.accepted, dtype=bool)
        if channel is self._twist:
            self._counters["twist_steps"] += 1
            self._window.append(accepted)
            lin, ang = u_con[:3], u_con[3:]
            lin_c, ang_c = clamp_norm(lin, cfg.max_linear), clamp_norm(ang, cfg.max_angular)
            clamped = lin_c is not lin or ang_c is not ang
            command = np.concatenate((lin_c, ang_c)) if clamped else u_con.copy()
            labels = TWIST_LABELS
        else:
            self._counters["gripper_steps"] += 1
            self._gripper_window.append(bool(accepted[0]))
            command = clamp_norm(u_con, cfg.max_gripper)
            clamped = command is not u_con
            labels = GRIPPER_LABELS
        if clamped:
            self._counters["clamped"] += 1
        debug = FilterDebug(
            stamp_ns=out_stamp,
            channel=channel.name,
            labels=labels,
            e_r=np.asarray(res.e_r, dtype=np.float64),
            e_c=np.asarray(res.e_c, dtype=np.float64),
            effort=np.asarray(res.effort, dtype=np.float64),
            accepted=accepted,
        )
        if channel is self._twist:
            return SessionOutput(twist=StampedTwist(out_stamp, frame, command), debug=debug)
        return SessionOutput(gripper=StampedScalar(out_stamp, float(command[0])), debug=debug)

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
