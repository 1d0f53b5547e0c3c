"""What each event does to a channel's output: the filter step, the stop ramp, the repeats.

The session (:mod:`we_filter.session`) checks an input (values, frame, stamp order) and hands it
here; the functions below decide the event (:class:`~we_filter.output_state.Event`), fire it on
the channel's :class:`~we_filter.output_state.OutputState` (the one table,
:data:`~we_filter.output_state.TRANSITIONS`) and build what to publish. The stop rules (the input
deadline, the early stop ahead of it) are :mod:`we_filter.stops`'.

Every command published goes through :func:`send`: it is the limiter's reference and the
channel's last command (repeated after ``max_output_gap_s`` of silence while FOLLOWING), and the
filter's previous command ``c0`` (Eq. 6: "the previous command sent to the robot").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from we_filter import stops
from we_filter.channel import Channel
from we_filter.diagnostics import COUNTERS, ActionWindow
from we_filter.errors import WEFilterError
from we_filter.numeric import NumericResult
from we_filter.output import NOTHING, FilterDebug, LogEvent, SessionOutput, SolverFlags, Throttle
from we_filter.output import merge as _merge
from we_filter.output_state import RAMPS, TRANSITIONS, Event, State
from we_filter.parameters import FilterSessionConfig
from we_filter.stamped import NS_PER_S
from we_filter.stops import WATCHDOG_PERIOD_NS, Timeouts

__all__ = [
    "Context",
    "clock_jump",
    "due_times",
    "human_step",
    "pause",
    "presence_lost",
    "resume",
    "robot_input",
    "send",
    "tick",
]

FloatArray = npt.NDArray[np.float64]
_FLOAT_MAX = float(np.finfo(np.float64).max)
# A final zero is repeated at a tick at least this long after the previous output.
_ZERO_REPEAT_NS = WATCHDOG_PERIOD_NS // 2


@dataclass
class Context:
    """What every channel's stage shares: the configuration in force and its timeouts, the
    session's counters, the log throttle and the Eq. 8 window."""

    config: FilterSessionConfig
    counters: dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNTERS, 0))
    throttle: Throttle = field(default_factory=Throttle)
    action_window: ActionWindow | None = None
    # Whether a step's FilterDebug record is built (the node: only while somebody reads it).
    debug: bool = True
    timeouts: Timeouts = field(init=False)
    gap_ns: int = field(init=False)

    def __post_init__(self) -> None:
        self.configure(self.config)

    def configure(self, config: FilterSessionConfig) -> None:
        """Take ``config`` (its timeouts and output gap)."""
        self.config = config
        self.timeouts = Timeouts.of(config)
        self.gap_ns = round(config.max_output_gap_s * NS_PER_S)

    def event(self, now_ns: int, level: str, key: str, message: str) -> tuple[LogEvent, ...]:
        """A throttled log event."""
        return self.throttle.event(now_ns, level, key, message)


# ---------------------------------------------------------------------- sending


def send(
    ch: Channel, ctx: Context, command: FloatArray, now_ns: int, stamp_ns: int, frame: str,
    **extras: Any,
) -> SessionOutput:  # fmt: skip
    """Publish ``command``: recorded as sent (the limiter's reference, the repeat's command) and
    returned as the output of its parts."""
    ch.record(command, now_ns)
    ch.state.sent(command, now_ns)
    return ch.output(stamp_ns, frame, command, **extras)


def ramp(ch: Channel, ctx: Context, now_ns: int, stamp_ns: int, frame: str) -> SessionOutput:
    """The next command of the stop ramp in progress; at zero, the ramp ends (``ZERO``)."""
    command = ch.ramp_step(now_ns, ch.state.stop_deadline)
    out = send(ch, ctx, command, now_ns, stamp_ns, frame)
    if not command.any():
        ch.state.fire(Event.ZERO, now_ns)
    return out


def stop(
    ch: Channel, ctx: Context, event: Event, now_ns: int, stamp_ns: int, frame: str,
    early_for: int | None = None,
) -> SessionOutput:  # fmt: skip
    """Fire a stopping ``event``; into a ramp, the filter is reset (the arm ends at zero, and the
    impact model's previous step must match it) and the ramp's first command is sent."""
    if TRANSITIONS[(ch.state.state, event)] not in RAMPS:
        ch.state.fire(event, now_ns)
        return NOTHING
    ch.filter.reset()
    stop_ns = ch.stop_time_ns()
    ramp_ns = 0 if stop_ns is None else stop_ns + WATCHDOG_PERIOD_NS
    ch.state.fire(event, now_ns, ramp_ns=ramp_ns, early_for=early_for)
    return ramp(ch, ctx, now_ns, stamp_ns, frame)


def _stop_early(ch: Channel, ctx: Context, now_ns: int, stamp_ns: int, frame: str) -> SessionOutput:
    """Begin, or go on with, the early stop for the channel's input deadline
    (``anticipated_stops`` counts each one begun)."""
    if ch.state.state not in RAMPS and ch.state.state is not State.RESTING:
        ctx.counters["anticipated_stops"] += 1
    early_for = stops.input_deadline(ch, ctx.timeouts)
    return stop(ch, ctx, Event.EARLY, now_ns, stamp_ns, frame, early_for)


def _deadman(ch: Channel, ctx: Context, event: Event, now_ns: int) -> SessionOutput:
    """The dead-man commits (``deadman_stops``): a ramp to zero, then STOPPED; after an early
    stop's zero, just STOPPED."""
    ctx.counters["deadman_stops"] += 1
    return stop(ch, ctx, event, now_ns, now_ns, ch.frame)


# ---------------------------------------------------------------------- inputs


def robot_input(ch: Channel, vec: FloatArray, stamp_ns: int, now_ns: int) -> None:
    """A robot input, admitted: stored for the next human step (``PLANNER``)."""
    ch.last_robot_stamp = stamp_ns
    ch.robot = vec
    ch.robot_time = min(stamp_ns, now_ns)
    ch.state.fire(Event.PLANNER, now_ns)


def human_step(
    ch: Channel, ctx: Context, u_h: FloatArray, stamp_ns: int, now_ns: int, frame: str,
    grad: FloatArray | None, *, held: bool,
) -> SessionOutput:  # fmt: skip
    """A human input, admitted (values, frame, stamp order): one filter step of ``ch`` with its
    latest robot input, or the stop its state and the inputs call for. ``held``: the operator
    is absent (``hand_tracked`` false); a paused channel is held too. The command published is
    the filter's output clamped to the velocity limits, then rate limited."""
    cfg, timeouts, st = ctx.config, ctx.timeouts, ch.state
    ch.last_human_stamp = stamp_ns
    human_time = min(stamp_ns, now_ns)
    out_stamp = stamp_ns if cfg.output_stamp == "human" else now_ns
    if held or st.state in (State.PAUSING, State.PAUSED):
        st.fire(Event.HUMAN_HELD, now_ns)
        return ramp(ch, ctx, now_ns, out_stamp, frame) if st.ramping else NOTHING
    who = f"human {ch.name}"
    if now_ns - human_time >= timeouts.human_ns:
        ctx.counters["stale_human"] += 1
        events = ctx.event(
            now_ns, "warn", f"stale_{who}",
            f"dropped {who} input: {(now_ns - human_time) / NS_PER_S:.3f} s old "
            f"(human_timeout_s {cfg.human_timeout_s})",
        )  # fmt: skip
        if st.state is State.HALTING:  # a committed stop is already on its way
            st.fire(Event.HUMAN_STALE, now_ns)
            return _merge(ramp(ch, ctx, now_ns, now_ns, frame), events=events)
        if st.active:
            return _merge(_deadman(ch, ctx, Event.HUMAN_STALE, now_ns), events=events)
        st.fire(Event.HUMAN_STALE, now_ns)
        return SessionOutput(events=events)

    ch.human_time = human_time
    ch.frame = frame
    if _robot_stale(ch, ctx, now_ns):
        return _stale_robot_stop(ch, ctx, now_ns, out_stamp, frame)
    deadline = stops.input_deadline(ch, timeouts)
    if st.early_for is not None and deadline is not None and deadline <= st.early_for:
        # The input the early stop was begun for is still the one due first: it goes on.
        return _stop_early(ch, ctx, now_ns, out_stamp, frame)

    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            res = ch.filter.step(u_h, ch.robot, grad=grad)
        u_con = np.asarray(res.u_con, dtype=np.float64)
        if not np.isfinite(u_con).all():
            raise WEFilterError(f"non-finite filter output {u_con.tolist()}")
    except WEFilterError as err:
        ctx.counters["filter_errors"] += 1
        events = ctx.event(
            now_ns, "error", f"filter_{ch.name}", f"filter step failed: {err}; stopping"
        )
        out = stop(ch, ctx, Event.FILTER_ERROR, now_ns, out_stamp, frame)
        return _merge(out, events=events)

    target, clamped = ch.clamp(u_con, cfg)
    if clamped:
        ctx.counters["clamped"] += 1
    limited = ch.limit(target, now_ns, cfg)
    if stops.early_stop_due(ch, timeouts, now_ns, limited.command, limited.accel):
        # Sent, this command could not ramp to zero by the input deadline: stop instead.
        return _stop_early(ch, ctx, now_ns, out_stamp, frame)
    if limited.limited:
        ctx.counters["rate_limited"] += 1
    for part in ch.parts:
        ctx.counters[f"{part.name}_steps"] += 1
    accepted = np.asarray(res.accepted, dtype=bool)
    ch.window.append(accepted)
    if ctx.action_window is not None:
        ctx.action_window.record(ch, u_h, u_con, now_ns)
    st.fire(Event.HUMAN, now_ns)
    # The limiter held the command short of this step's output: the watchdog goes on towards
    # it (an operator's single zero, a teleop_twist_joy release, must not leave the arm at
    # the last speed until the dead-man).
    st.follow(target if limited.limited else None)
    debug, events = _debug(ch, ctx, res, u_h, out_stamp, accepted, now_ns)
    solver = _solver_flags(ch, res, out_stamp)
    return send(
        ch, ctx, limited.command, now_ns, out_stamp, frame, debug=debug, events=events,
        solver=solver,
    )  # fmt: skip


def _robot_stale(ch: Channel, ctx: Context, now_ns: int) -> bool:
    return ch.robot is None or now_ns - ch.robot_time >= ctx.timeouts.robot_ns  # type: ignore[operator]


def _stale_robot_stop(
    ch: Channel, ctx: Context, now_ns: int, stamp_ns: int, frame: str
) -> SessionOutput:
    """The robot input is missing or ``robot_timeout_s`` old: stop (``stale_robot``), never
    the unfiltered human command."""
    ctx.counters["stale_robot"] += 1
    state = "missing" if ch.robot is None else "stale"
    events = ctx.event(
        now_ns, "warn", f"stale_robot {ch.name}",
        f"robot {ch.name} input {state} (robot_timeout_s {ctx.config.robot_timeout_s}): stopping",
    )  # fmt: skip
    return _merge(stop(ch, ctx, Event.ROBOT_STALE, now_ns, stamp_ns, frame), events=events)


# ---------------------------------------------------------------------- the watchdog


def tick(ch: Channel, ctx: Context, now_ns: int) -> SessionOutput:
    """The watchdog on ``ch``: the dead-man when its human input has timed out; else the next
    step of a ramp in progress; else, FOLLOWING, the start of an early stop that is due, the
    next step towards a command the limiter held back, or the last command again after
    ``max_output_gap_s`` without an output; else a final zero still to send."""
    st = ch.state
    if stops.timed_out(ch, ctx.timeouts, now_ns):
        events = ctx.event(
            now_ns, "warn", f"deadman_{ch.name}",
            f"no human {ch.name} input for {ctx.config.human_timeout_s} s (human_timeout_s): "
            "stopped",
        )  # fmt: skip
        out = _deadman(ch, ctx, Event.TIMEOUT, now_ns)
        if not st.ramping:  # after an early stop's zero: its final zeros go on
            out = _merge(out, _final_zero(ch, ctx, now_ns))
        return _merge(out, events=events)
    if st.state is State.FOLLOWING and stops.early_stop_due(ch, ctx.timeouts, now_ns):
        return _stop_early(ch, ctx, now_ns, now_ns, ch.frame)
    st.fire(Event.TICK, now_ns)
    if st.ramping:
        return ramp(ch, ctx, now_ns, now_ns, ch.frame)
    if st.state is State.FOLLOWING:
        if _robot_stale(ch, ctx, now_ns):
            # Without the limiter nothing anticipates the robot's deadline: a repeat past it
            # would keep a driver moving on a planner input nobody gives any more.
            return _stale_robot_stop(ch, ctx, now_ns, now_ns, ch.frame)
        target = st.target
        if target is None and _repeat_due(ch, ctx, now_ns):
            target = st.command
        if target is None:
            return NOTHING
        limited = ch.limit(ch.clamp(target, ctx.config)[0], now_ns, ctx.config)
        if stops.early_stop_due(ch, ctx.timeouts, now_ns, limited.command, limited.accel):
            return _stop_early(ch, ctx, now_ns, now_ns, ch.frame)
        if st.target is not None and not limited.limited:
            st.follow(None)
        return send(ch, ctx, limited.command, now_ns, now_ns, ch.frame)
    return _final_zero(ch, ctx, now_ns)


def _final_zero(ch: Channel, ctx: Context, now_ns: int) -> SessionOutput:
    """A final zero still to send, at least half a tick after the previous output."""
    st = ch.state
    if not st.zeros_left or st.sent_ns is None or now_ns - st.sent_ns < _ZERO_REPEAT_NS:
        return NOTHING
    st.zero_repeated()
    return send(ch, ctx, ch.zeros(), now_ns, now_ns, ch.frame)


def _repeat_due(ch: Channel, ctx: Context, now_ns: int) -> bool:
    sent = ch.state.sent_ns
    return sent is not None and now_ns - sent >= ctx.gap_ns


def due_times(ch: Channel, ctx: Context) -> list[int]:
    """When :func:`tick` has something to do on ``ch``: the next ramp step, a catch-up step, the
    latest start of an early stop, a repeat, a final zero, the dead-man's deadline."""
    st, timeouts = ch.state, ctx.timeouts
    sent = st.sent_ns
    times = []
    if st.ramping:
        assert st.stop_deadline is not None
        step = st.stop_deadline if sent is None else sent + WATCHDOG_PERIOD_NS
        return [min(step, st.stop_deadline)]
    if st.active and ch.human_time is not None:
        times.append(ch.human_time + timeouts.human_ns)
    if st.state is State.FOLLOWING and ch.robot_time is not None:
        times.append(ch.robot_time + timeouts.robot_ns)
    if st.state is State.FOLLOWING and sent is not None:
        times.append(sent + (WATCHDOG_PERIOD_NS if st.target is not None else ctx.gap_ns))
        if (begin := stops.early_stop_ns(ch, timeouts)) is not None:
            times.append(begin)
    elif st.zeros_left and sent is not None:
        times.append(sent + WATCHDOG_PERIOD_NS)
    return times


# ---------------------------------------------------------------------- session-wide events


def clock_jump(ch: Channel, ctx: Context, now_ns: int) -> SessionOutput:
    """The clock went back: the inputs are forgotten; a moving channel ramps down again on the
    new timeline."""
    ch.forget_inputs()
    if ch.state.state in (State.IDLE, State.STOPPED, State.PAUSED):
        ch.filter.reset()
        ch.state.fire(Event.CLOCK_JUMP, now_ns)
        return NOTHING
    return stop(ch, ctx, Event.CLOCK_JUMP, now_ns, now_ns, ch.frame)


def presence_lost(ch: Channel, ctx: Context, now_ns: int) -> SessionOutput:
    """The operator is absent: the dead-man's stop, at once."""
    return stop(ch, ctx, Event.PRESENCE_LOST, now_ns, now_ns, ch.frame)


def pause(ch: Channel, ctx: Context, now_ns: int) -> SessionOutput:
    """``~/pause`` true: ramp to zero and stay there until resumed."""
    return stop(ch, ctx, Event.PAUSE, now_ns, now_ns, ch.frame)


def resume(ch: Channel, ctx: Context, now_ns: int) -> SessionOutput:
    """``~/pause`` false: a pause ramp goes on as an uncommitted stop; a fresh human step
    resumes filtering."""
    if ch.state.state in (State.PAUSING, State.PAUSED):
        ch.state.fire(Event.RESUME, now_ns)
    return NOTHING


# ---------------------------------------------------------------------- debug


def _debug(
    ch: Channel, ctx: Context, res: Any, u_h: FloatArray, out_stamp: int,
    accepted: npt.NDArray[np.bool_], now_ns: int,
) -> tuple[FilterDebug | None, tuple[LogEvent, ...]]:  # fmt: skip
    """The step's internals e_R, e_c (Eq. 2) and W_c (Eq. 3), saturated to finite values
    (``debug_saturated``, with a throttled warning, counted whether or not the record is built:
    None while ``ctx.debug`` is false)."""
    internals = [np.asarray(x, dtype=np.float64) for x in (res.e_r, res.e_c, res.effort)]
    events: tuple[LogEvent, ...] = ()
    if not all(np.isfinite(x).all() for x in internals):
        ctx.counters["debug_saturated"] += 1
        internals = [
            np.nan_to_num(x, nan=0.0, posinf=_FLOAT_MAX, neginf=-_FLOAT_MAX) for x in internals
        ]
        events = ctx.event(
            now_ns, "warn", f"debug_{ch.name}",
            f"filter_debug of a {ch.name} step saturated: e_R, e_c or W_c beyond the float "
            f"range (inputs up to {float(np.max(np.abs(u_h))):.3g}, tolerance "
            f"{ctx.config.tolerance}); published as +-{_FLOAT_MAX:.6g}, undetermined ones as 0",
        )  # fmt: skip
    if not ctx.debug:
        return None, events
    debug = FilterDebug(
        out_stamp, ch.name, ch.labels, *internals, accepted=accepted, u_h=u_h, u_r=ch.robot,
        u_con=np.asarray(res.u_con, dtype=np.float64),
    )  # fmt: skip
    return debug, events


def _solver_flags(ch: Channel, res: Any, stamp_ns: int) -> SolverFlags | None:
    """The numeric solver's per-DOF outcome of a filter step; None for the other modes."""
    if not isinstance(res, NumericResult):
        return None
    return SolverFlags(
        stamp_ns, ch.name, ch.labels,
        np.asarray(res.solved, dtype=bool), np.asarray(res.converged, dtype=bool),
        np.asarray(res.returned_x0, dtype=bool), np.asarray(res.violated, dtype=bool),
        np.asarray(res.status, dtype=np.int64),
    )  # fmt: skip
