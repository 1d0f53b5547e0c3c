"""The filter node's behaviour without ROS: inputs as plain data in, what to publish out.

:class:`FilterSession` holds everything ``we_filter_node`` does with messages; the node and the
replay tool only convert messages and call it. Time is the caller's clock in integer nanoseconds
(``now_ns``): the node's clock in the node, the recorded time in the replay.

Timing (the paper's): one filter step per new human message, with the latest robot message.

Arrangements. The action ``u = [vx, vy, vz, wx, wy, wz, g]`` is the twist (m/s, rad/s, in the
input's frame) and the gripper opening velocity ``g`` (m/s). By default (the node's) they are two
channels (:mod:`we_filter.channel`), ``"twist"`` (6 DOF) and ``"gripper"`` (1 DOF), each with its
own filter and previous-step state, fed by :meth:`~FilterSession.on_human_twist` and the other
``on_*`` methods; :meth:`~FilterSession.on_action` feeds both at once. With
``FilterSession(config, whole_action=True)`` one 7-DOF filter runs over the whole action vector,
as the paper's equations do, as channel ``"action"``: only :meth:`~FilterSession.on_action` feeds
it. Either way the output is a twist and a gripper command, under the same rules.

Safety rules, per channel:

* **Output states.** Each channel's output is a state machine (:mod:`we_filter.output_state`:
  IDLE, FOLLOWING, STOPPING, RESTING, HALTING, STOPPED, PAUSING, PAUSED, one transition table);
  what each event does is :mod:`we_filter.stage`'s. :meth:`FilterSession.state` names it.
* **Continuous output.** From the first command until the final zero of a stop the channel is
  never silent longer than ``max_output_gap_s``: the watchdog (:meth:`FilterSession.tick`)
  repeats the current command with a fresh stamp. Each input gets one output. The final zero of
  a stop is sent on :data:`~we_filter.output_state.FINAL_ZEROS` consecutive ticks, then the
  channel is silent.
* **Dead-man.** When the latest human input is ``human_timeout_s`` old (by its stamp; a stamp from
  the future counts as its arrival time), :meth:`FilterSession.tick` commits the stop
  (``deadman_stops``): the channel's command is zero by then (below) and the channel then holds
  (STOPPED: publishes nothing after its final zeros) until a fresh human input arrives. A human
  input already that old on arrival is dropped, counted ``stale_human``, and commits the stop
  the same way.
* **Operator presence.** :meth:`FilterSession.on_hand_tracked` false (the operator's hand is not
  tracked) is the dead-man's stop at once, in every mode (``presence_stops``); human inputs then
  move nothing until it is true again and a fresh human input arrives. A session that is never
  told keeps the dead-man alone.
* **Pause.** :meth:`FilterSession.pause` ramps every channel to zero (as a stop) and keeps it
  there, whatever the inputs do, until :meth:`FilterSession.resume`; ``start_paused`` starts so.
* **Robot input.** A human step with no robot input, or one ``robot_timeout_s`` old, stops the
  twist (never the unfiltered human command) and counts ``stale_robot``; the gripper publishes
  zero. With the limiter on the twist is already zero by then (below).
* **Bad input.** A NaN/inf component (``dropped_nonfinite``), a stamp older than the channel's
  previous one (``dropped_out_of_order``) or more than the timeout ahead of the clock
  (``dropped_future_stamp``) drops the message without touching any state.
* **Frames.** The expected frame is the ``frame_id`` parameter, or (parameter empty, the default)
  the first frame seen on either twist (or action) input. A twist with an empty ``frame_id``
  takes the expected frame; with none known yet it is refused. A twist whose frame differs from
  the expected one is refused (``frame_refused``) with an error event throttled to one per second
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
* **Stops end at the input deadline** ``D = min(human_time + human_timeout, robot_time +
  robot_timeout)``: while the watchdog ticks, no non-zero twist is sent at or after it. With the
  limiter on, a moving twist begins an *early stop* ramp in time (``anticipated_stops``); a fresh
  input resumes filtering from the ramp. The rules, and the ramps of the stops found only at a
  step (a filter error, a clock jump, a stale input after a stalled watchdog), are in
  :mod:`we_filter.stops`. With the limiter off a stop is one zero at ``D`` (the dead-man's tick,
  or the first human step after the robot's deadline), as is a gripper stop.
* **Debug values.** The filter's internals ``e_R``, ``e_c`` (Eq. 2), ``W_c`` (Eq. 3) are published
  finite: a value beyond the float range (inputs near 1e308, or a zero denominator with
  ``tolerance`` 0) saturates at ±1.7976931348623157e308 and an undetermined one (the difference or
  ratio of two such values) is 0.0; such a step counts ``debug_saturated`` with a throttled
  warning. No numpy warning is ever printed.

Whenever a channel starts a stop it also resets that channel's filter: the command the arm ends
up receiving is zero, and the previous-step state the impact model uses must match it.
:meth:`FilterSession.reset` and a change of filter parameters reset the filters but keep the
dead-man armed and the limiter's last command: the arm may still be moving on it.
Nothing here raises on bad input; problems come back as :class:`LogEvent` values and counters.

Mode ``we_numeric`` (:class:`~we_filter.numeric.NumericWEFilter`, Eq. 6 by SLSQP) reports how its
solver did: per step in :attr:`SessionOutput.solver` (:class:`SolverFlags`, beside ``debug``),
and since the session started in :meth:`FilterSession.solver_stats` and the diagnostics' keys
``numeric_*`` (:data:`~we_filter.diagnostics.NUMERIC_KEYS`), the counts of every channel's filter
summed, those of filters a parameter change replaced included.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

from we_filter import stage
from we_filter.admission import Admission
from we_filter.channel import ACTION_LABELS, GRIPPER, GRIPPER_LABELS, TWIST, TWIST_LABELS, Channel
from we_filter.diagnostics import (
    COUNTERS,
    ActionWindow,
    DiagnosticsReport,
    diagnostics_report,
    status_name,
)
from we_filter.errors import WEFilterError
from we_filter.factory import make_filter, mode_parameters
from we_filter.numeric import NumericStats, NumericWEFilter
from we_filter.output import DEBUG_ROWS, NOTHING, FilterDebug, LogEvent, SessionOutput, SolverFlags
from we_filter.output import merge as _merge
from we_filter.output_state import State
from we_filter.parameters import FilterSessionConfig
from we_filter.stamped import ACTION_DOF, NS_PER_S, StampedAction, StampedScalar, StampedTwist
from we_filter.stops import WATCHDOG_PERIOD_NS, WATCHDOG_PERIOD_S

__all__ = [
    "ACTION_LABELS",
    "COUNTERS",
    "DEBUG_ROWS",
    "GRIPPER_LABELS",
    "INPUTS",
    "TWIST_LABELS",
    "WATCHDOG_PERIOD_NS",
    "WATCHDOG_PERIOD_S",
    "DiagnosticsReport",
    "FilterDebug",
    "FilterSession",
    "LogEvent",
    "SessionOutput",
    "SolverFlags",
    "State",
    "status_name",
]

FloatArray = npt.NDArray[np.float64]
INPUTS = ("human_twist", "robot_twist", "human_gripper", "robot_gripper")

# The channels of each arrangement: (name, parts).
_SPLIT = (("twist", (TWIST,)), ("gripper", (GRIPPER,)))
_WHOLE = (("action", (TWIST, GRIPPER)),)


class FilterSession:
    """The filter node's logic (see the module docstring for the rules).

    ``FilterSession(config)`` builds the twist (6 DOF) and gripper (1 DOF) filters with
    ``we_filter.factory.make_filter``; ``FilterSession(config, whole_action=True)`` one 7-DOF
    filter over the whole action. A configuration they refuse raises :class:`WEFilterError`.
    Every ``on_*`` method and :meth:`tick` returns a :class:`SessionOutput` and never raises on
    bad input (an ``on_*`` method of the other arrangement raises :class:`WEFilterError`).
    """

    def __init__(self, config: FilterSessionConfig, *, whole_action: bool = False) -> None:
        layout = _WHOLE if whole_action else _SPLIT
        filters = _make_filters(config, layout)
        self._whole_action = bool(whole_action)
        self._channels = tuple(
            Channel(name, parts, filt, config)
            for (name, parts), filt in zip(layout, filters, strict=True)
        )
        self._named = {channel.name: channel for channel in self._channels}
        self._twist = next(c for c in self._channels if c.carries(TWIST))
        self._gripper = next(c for c in self._channels if c.carries(GRIPPER))
        self._ctx = stage.Context(config, action_window=ActionWindow(self._twist, self._gripper))
        self._admission = Admission(self._ctx)
        self._retired_solver = NumericStats()  # of numeric filters a reconfigure replaced
        self._reported = dict(self._ctx.counters)
        self._present: bool | None = None  # hand_tracked; None: never told (the dead-man alone)
        for channel in self._channels if config.start_paused else ():
            stage.pause(channel, self._ctx, 0)  # IDLE to PAUSED: no output, no time

    # ------------------------------------------------------------------ configuration

    @property
    def config(self) -> FilterSessionConfig:
        """The configuration in force."""
        return self._ctx.config

    @property
    def whole_action(self) -> bool:
        """Whether one 7-DOF filter runs over the whole action (else twist and gripper apart)."""
        return self._whole_action

    @property
    def counters(self) -> dict[str, int]:
        """Totals since start (a copy): see :data:`COUNTERS`."""
        return dict(self._ctx.counters)

    def solver_stats(self) -> NumericStats | None:
        """The numeric solver's counts since start (mode ``we_numeric``), summed over the channels'
        filters and the filters a parameter change replaced; None when no channel's filter is a
        :class:`~we_filter.numeric.NumericWEFilter`."""
        current = [c.filter.stats for c in self._channels if isinstance(c.filter, NumericWEFilter)]
        if not current:
            return None
        return _sum_stats(self._retired_solver, *current)

    @property
    def debug_wanted(self) -> bool:
        """Whether a filter step's output carries its :class:`FilterDebug` (default true; false
        changes nothing else: the node sets it while nobody reads its debug topics)."""
        return self._ctx.debug

    @debug_wanted.setter
    def debug_wanted(self, wanted: bool) -> None:
        self._ctx.debug = bool(wanted)

    @property
    def frame_id(self) -> str:
        """The expected twist frame: the parameter, else the first frame seen ('' if none yet)."""
        return self._admission.frame_id

    def state(self, channel: str) -> State:
        """The output state of ``channel`` (``"twist"``, ``"gripper"`` or ``"action"``)."""
        return self._named[channel].state.state

    @property
    def paused(self) -> bool:
        """Whether the session is paused (:meth:`pause` until :meth:`resume`)."""
        return all(c.state.state in (State.PAUSING, State.PAUSED) for c in self._channels)

    @property
    def clock_ns(self) -> int | None:
        """The clock's value at the last input or tick (None before the first)."""
        return self._admission.last_now

    def reconfigure(self, config: FilterSessionConfig) -> None:
        """Apply ``config``, or raise :class:`WEFilterError` and change nothing.

        A change of ``mode``, ``m_r``, ``m_h``, ``e_bound`` or ``tolerance`` rebuilds the filters,
        which resets the state (as :meth:`reset` does); the other parameters apply at once (a stop
        ramp in progress keeps its deadline).
        """
        old = self._ctx.config
        if config.filter_parameters != old.filter_parameters:
            layout = tuple((c.name, c.parts) for c in self._channels)
            filters = _make_filters(config, layout)
            for channel, filt in zip(self._channels, filters, strict=True):
                if isinstance(channel.filter, NumericWEFilter):
                    self._retired_solver = _sum_stats(self._retired_solver, channel.filter.stats)
                channel.filter = filt
            self._reset_state()
        if config.frame_id != old.frame_id:
            self._admission.forget_frame()
        for channel in self._channels:
            channel.configure(config)
        self._ctx.configure(config)

    def reset(self) -> None:
        """Previous-step state back to zero, the first-seen frame forgotten and the acceptance
        window emptied. Counters and the output states (a command may be out) are kept."""
        self._reset_state()

    def _reset_state(self) -> None:
        # The output state is kept: the arm may still be moving on the last command.
        for channel in self._channels:
            channel.filter.reset()
            channel.state.forget_target()
            channel.window.clear()
        self._admission.forget_frame()

    # ------------------------------------------------------------------ inputs

    def on_human_twist(
        self, msg: StampedTwist, now_ns: int, *, grad: FloatArray | None = None
    ) -> SessionOutput:
        """A human twist: one filter step with the latest robot twist.

        ``grad`` (``(6,)``) is the task-cost gradient for mode ``mig``; other modes ignore it.
        """
        channel = self._split_channel("twist", "on_human_twist")
        return self._input(channel, "human", msg.twist, msg.frame_id, msg.stamp_ns, now_ns, grad)

    def on_robot_twist(self, msg: StampedTwist, now_ns: int) -> SessionOutput:
        """A robot (planner) twist: stored as the latest, used by the next human step."""
        channel = self._split_channel("twist", "on_robot_twist")
        return self._input(channel, "robot", msg.twist, msg.frame_id, msg.stamp_ns, now_ns)

    def on_human_gripper(
        self, msg: StampedScalar, now_ns: int, *, grad: FloatArray | None = None
    ) -> SessionOutput:
        """A human gripper velocity: one gripper filter step with the latest robot gripper.

        ``grad`` (``(1,)``) is the task-cost gradient for mode ``mig``; other modes ignore it.
        """
        channel = self._split_channel("gripper", "on_human_gripper")
        value = np.array([msg.value], dtype=np.float64)
        return self._input(channel, "human", value, None, msg.stamp_ns, now_ns, grad)

    def on_robot_gripper(self, msg: StampedScalar, now_ns: int) -> SessionOutput:
        """A robot gripper velocity: stored as the latest."""
        channel = self._split_channel("gripper", "on_robot_gripper")
        value = np.array([msg.value], dtype=np.float64)
        return self._input(channel, "robot", value, None, msg.stamp_ns, now_ns)

    def on_action(
        self, human: StampedAction, robot: StampedAction, now_ns: int, *,
        grad: FloatArray | None = None,
    ) -> SessionOutput:  # fmt: skip
        """A human and a robot action ``[vx, vy, vz, wx, wy, wz, g]`` both arriving at ``now_ns``:
        the robot input, then the human step, of every channel.

        In the split arrangement this is exactly :meth:`on_robot_twist`, :meth:`on_robot_gripper`,
        :meth:`on_human_twist` and :meth:`on_human_gripper` at ``now_ns`` with the actions' parts
        (the gripper part stamped with its action's stamp), one rule per channel: a non-finite
        twist part drops the twist only. With ``whole_action`` the robot action is stored and the
        human action is one 7-DOF filter step (any non-finite component drops the action).
        ``grad`` (``(7,)``) is the task-cost gradient for mode ``mig`` (split per channel).
        Returns one output (:func:`we_filter.output.merge`): the last twist and gripper command,
        the events of every input, and a 7-DOF ``debug`` when both channels made a filter step.
        Raises :class:`WEFilterError` when ``human`` or ``robot`` is not a
        :class:`~we_filter.stamped.StampedAction`, or ``grad`` is not 7 numbers.
        """
        grad = _checked_action_inputs(human, robot, grad)
        if self._whole_action:
            channel = self._named["action"]
            return _merge(
                self._input(channel, "robot", robot.action, robot.frame_id, robot.stamp_ns, now_ns),
                self._input(
                    channel, "human", human.action, human.frame_id, human.stamp_ns, now_ns, grad
                ),
            )
        return _merge(
            self.on_robot_twist(robot.twist, now_ns),
            self.on_robot_gripper(robot.gripper, now_ns),
            self.on_human_twist(human.twist, now_ns, grad=None if grad is None else grad[:6]),
            self.on_human_gripper(human.gripper, now_ns, grad=None if grad is None else grad[6:]),
        )

    def handle(self, name: str, msg: StampedTwist | StampedScalar, now_ns: int) -> SessionOutput:
        """Dispatch by input name (one of :data:`INPUTS`), e.g. for a recorded bag."""
        method = getattr(self, f"on_{name}") if name in INPUTS else None  # on_human_twist, ...
        if method is None:
            raise WEFilterError(f"unknown session input {name!r} (known: {', '.join(INPUTS)})")
        return method(msg, now_ns)  # type: ignore[operator]

    def on_hand_tracked(self, tracked: bool, now_ns: int) -> SessionOutput:
        """The operator's presence (``hand_tracked``): false stops every channel as the dead-man
        does (``presence_stops``), whatever the mode; true lets the next fresh human input
        move the arm again."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        tracked = bool(tracked)
        lost = tracked is False and self._present is not False
        self._present = tracked
        if not lost:
            return NOTHING
        self._ctx.counters["presence_stops"] += 1
        return _merge(*(stage.presence_lost(c, self._ctx, now_ns) for c in self._channels))

    def pause(self, now_ns: int) -> SessionOutput:
        """Stop every channel with the stop ramp and keep it stopped until :meth:`resume`."""
        jump = self._clock_jump(now_ns) or NOTHING
        return _merge(jump, *(stage.pause(c, self._ctx, now_ns) for c in self._channels))

    def resume(self, now_ns: int) -> SessionOutput:
        """End a pause: the next fresh human input moves the arm again."""
        jump = self._clock_jump(now_ns) or NOTHING
        return _merge(jump, *(stage.resume(c, self._ctx, now_ns) for c in self._channels))

    def tick(self, now_ns: int) -> SessionOutput:
        """The watchdog, per channel (:func:`we_filter.stage.tick`): the dead-man, the next step
        of a stop ramp, an early stop that is due, a catch-up step, a repeat after
        ``max_output_gap_s``, a final zero; stamped now."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        return _merge(*(stage.tick(c, self._ctx, now_ns) for c in self._channels))

    def deadline_ns(self) -> int | None:
        """The earliest time at which :meth:`tick` has something to do (None: nothing, the
        channels are silent); never before the last call's time."""
        times = [t for c in self._channels for t in stage.due_times(c, self._ctx)]
        if not times:
            return None
        last = self._admission.last_now
        return min(times) if last is None else max(min(times), last)

    def diagnostics(self, now_ns: int) -> DiagnosticsReport:
        """The diagnostics report; ``new_counts`` are the counts since the previous call."""
        counters = self._ctx.counters
        new_counts = {k: v - self._reported[k] for k, v in counters.items()}
        self._reported = dict(counters)
        return diagnostics_report(
            now_ns,
            mode=self.config.mode,
            frame_id=self.frame_id,
            twist=self._twist,
            gripper=self._gripper,
            counters=counters,
            new_counts=new_counts,
            action=self._ctx.action_window,
            solver=self.solver_stats(),
            robot_timeout_ns=self._ctx.timeouts.robot_ns,
            operator_present=self._present,
        )

    # ------------------------------------------------------------------ input checks

    def _split_channel(self, name: str, method: str) -> Channel:
        """The split arrangement's channel ``name``; the whole-action arrangement refuses."""
        if self._whole_action:
            raise WEFilterError(
                f"FilterSession.{method} is not available in the whole-action arrangement "
                "(FilterSession(config, whole_action=True) filters the 7-DOF action as one "
                "channel): call on_action with both actions"
            )
        return self._named[name]

    def _input(
        self, channel: Channel, role: str, vec: FloatArray, frame_id: str | None, stamp_ns: int,
        now_ns: int, grad: FloatArray | None = None,
    ) -> SessionOutput:  # fmt: skip
        """An input of ``role`` (``"human"`` or ``"robot"``; ``frame_id`` None: a gripper value),
        once admitted: the human step, or the latest robot input."""
        if (jump := self._clock_jump(now_ns)) is not None:
            return jump
        frame, refused = self._admission.check(channel, role, vec, frame_id, stamp_ns, now_ns)
        if refused is not None:
            return refused
        if role == "robot":
            stage.robot_input(channel, vec, stamp_ns, now_ns)
            return NOTHING
        held = self._present is False
        return stage.human_step(channel, self._ctx, vec, stamp_ns, now_ns, frame, grad, held=held)

    def _clock_jump(self, now_ns: int) -> SessionOutput | None:
        """None while the clock runs forward; when it jumps back (a looping bag, a simulator
        reset), every stamp seen belongs to another timeline: stop, forget the inputs, restart."""
        last = self._admission.clock_jumped(now_ns)
        if last is None:
            return None
        self._ctx.counters["clock_jumps"] += 1
        outputs = [stage.clock_jump(c, self._ctx, now_ns) for c in self._channels]
        events = self._ctx.event(
            now_ns,
            "warn",
            "clock_jump",
            f"clock jumped back by {(last - now_ns) / NS_PER_S:.3f} s: stopping, inputs forgotten",
        )
        return _merge(*outputs, events=events)


def _checked_action_inputs(
    human: StampedAction, robot: StampedAction, grad: FloatArray | None
) -> FloatArray | None:
    """``grad`` as an array once :meth:`FilterSession.on_action`'s inputs are found valid."""
    for role, msg in (("human", human), ("robot", robot)):
        if not isinstance(msg, StampedAction):
            raise WEFilterError(
                f"on_action takes StampedAction inputs; got {type(msg).__name__} for {role}"
            )
    if grad is None:
        return None
    grad = np.asarray(grad, dtype=np.float64)
    if grad.shape != (ACTION_DOF,):
        raise WEFilterError(
            f"on_action grad must have shape ({ACTION_DOF},); got shape {grad.shape}"
        )
    return grad


def _make_filters(config: FilterSessionConfig, layout: tuple[tuple[str, Any], ...]) -> list[Any]:
    """One filter per channel of ``layout`` (its DOF: the sum of its parts'); only the parameters
    the mode takes are passed."""
    candidates = {
        "m_r": config.m_r,
        "m_h": config.m_h,
        "e_bound": config.e_bound,
        "tolerance": config.tolerance,
    }
    accepted = mode_parameters(config.mode)
    params = {k: v for k, v in candidates.items() if k in accepted}
    return [
        make_filter(config.mode, dof=sum(part.dof for part in parts), **params)
        for _, parts in layout
    ]


def _sum_stats(*stats: NumericStats) -> NumericStats:
    """The counts of several numeric filters added field by field."""
    names = [f.name for f in dataclasses.fields(NumericStats)]
    return NumericStats(**{name: sum(getattr(s, name) for s in stats) for name in names})
