"""The output stage of one channel as an explicit state machine: its states, events and table.

Every channel (``"twist"``, ``"gripper"``, or ``"action"`` over the whole action) has one
:class:`OutputState`. Its :attr:`~OutputState.state` is one of :class:`State`; it changes only
through :meth:`OutputState.fire` by the one table :data:`TRANSITIONS`, ``(state, event) -> next``.
What each event does to the output (a filter step, a ramp step, a repeat, nothing) is
:mod:`we_filter.stage`'s; this module only keeps the state and the data that goes with it (the
stop ramp's deadline, the early stop's input deadline, the catch-up target, the final zeros still
to send, the last command sent and when), and is the only writer of them.

States (silent: publishes nothing on its own, only answers inputs as the table says):

============  ===============================================================================
IDLE          at rest, nothing to stop: before the first command, after a resume (silent)
FOLLOWING     sending the filter's commands; the watchdog catches up towards a command the
              limiter held back and repeats the last one after ``max_output_gap_s`` of silence
STOPPING      ramping to zero, not committed: an early stop for the input deadline, a stale or
              missing robot input, a filter error; a fresh step resumes filtering from the ramp
RESTING       such a stop's zero was sent (final zeros, then silent); a fresh step resumes, the
              dead-man's deadline commits (STOPPED) without another zero
HALTING       ramping to zero, committed: the dead-man (human input timed out), the operator
              absent (``hand_tracked`` false), a clock jump; a fresh human input resumes
STOPPED       a committed stop's zero was sent (final zeros, then silent) until a fresh human
              input (with the operator present)
PAUSING       ramping to zero for ``~/pause``; inputs move nothing until resumed
PAUSED        paused, the zero sent (final zeros, then silent) until ``~/pause`` false
============  ===============================================================================

Events: ``HUMAN`` a fresh human input that may move the arm (a filter step); ``HUMAN_STALE`` a
human input already ``human_timeout_s`` old on arrival; ``HUMAN_HELD`` a human input while the
operator is absent or the channel paused (no filter step); ``PLANNER`` a robot input (stored for
the next human step); ``ROBOT_STALE`` a human step without a fresh robot input;
``FILTER_ERROR`` a filter step that failed; ``EARLY`` the stop ramp must begin now to be zero by
the input deadline (at a tick, or a human step whose command would be too late); ``TICK`` the
watchdog (a ramp step, a catch-up step, a repeat, a final zero, or nothing); ``ZERO`` a ramp
sent its zero; ``TIMEOUT`` the dead-man's deadline passed; ``CLOCK_JUMP`` the clock went back;
``PRESENCE_LOST`` ``hand_tracked`` false; ``PAUSE`` and ``RESUME`` the ``~/pause`` service.

A ramp state entered from a non-ramp state starts a new ramp whose deadline is
``now + ramp_ns`` (the caller's: the limiter's stop time plus a tick); entered from another ramp
state it keeps the ramp in progress and its deadline (the stop ends when it was going to),
except on ``CLOCK_JUMP``, whose old deadline belongs to another timeline. Entering a rest state
(RESTING, STOPPED, PAUSED) on ``ZERO`` arms :data:`FINAL_ZEROS` - 1 more zeros for the next
ticks.
"""

from __future__ import annotations

import enum

import numpy as np
import numpy.typing as npt

from we_filter.errors import WEFilterError

__all__ = [
    "ACTIVE",
    "FINAL_ZEROS",
    "RAMPS",
    "TRANSITIONS",
    "Event",
    "OutputState",
    "State",
]

FloatArray = npt.NDArray[np.float64]

FINAL_ZEROS = 3
"""How many times the final zero of a stop is sent, on consecutive ticks, before the channel
falls silent (so that a twist_mux or MoveIt Servo behind the node takes its own timeout path)."""


class State(enum.Enum):
    """The output state of a channel (module docstring)."""

    IDLE = "idle"
    FOLLOWING = "following"
    STOPPING = "stopping"
    RESTING = "resting"
    HALTING = "halting"
    STOPPED = "stopped"
    PAUSING = "pausing"
    PAUSED = "paused"


class Event(enum.Enum):
    """What happened to a channel (module docstring)."""

    HUMAN = "human input"
    HUMAN_STALE = "stale human input"
    HUMAN_HELD = "human input, absent or paused"
    PLANNER = "planner input"
    ROBOT_STALE = "robot input stale"
    FILTER_ERROR = "filter error"
    EARLY = "early stop due"
    TICK = "tick"
    ZERO = "ramp at zero"
    TIMEOUT = "timeout"
    CLOCK_JUMP = "clock jump"
    PRESENCE_LOST = "presence lost"
    PAUSE = "pause"
    RESUME = "resume"


RAMPS = frozenset({State.STOPPING, State.HALTING, State.PAUSING})
"""The states that ramp the command to zero at every tick."""
ACTIVE = frozenset({State.FOLLOWING, State.STOPPING, State.RESTING})
"""The states the dead-man watches (a committed stop, a pause and the silent states do not)."""
# Events after which an early stop still stops for the deadline it was begun for.
_KEEPS_EARLY = frozenset({Event.TICK, Event.PLANNER, Event.HUMAN_HELD, Event.ZERO})

_S, _E = State, Event
# (state, event): next state, grouped by state.
_TABLE: tuple[tuple[State, Event, State], ...] = (
    # IDLE
    (_S.IDLE, _E.HUMAN, _S.FOLLOWING),
    (_S.IDLE, _E.HUMAN_STALE, _S.IDLE),
    (_S.IDLE, _E.HUMAN_HELD, _S.IDLE),
    (_S.IDLE, _E.PLANNER, _S.IDLE),
    (_S.IDLE, _E.ROBOT_STALE, _S.STOPPING),
    (_S.IDLE, _E.FILTER_ERROR, _S.STOPPING),
    (_S.IDLE, _E.EARLY, _S.STOPPING),
    (_S.IDLE, _E.TICK, _S.IDLE),
    (_S.IDLE, _E.CLOCK_JUMP, _S.IDLE),
    (_S.IDLE, _E.PRESENCE_LOST, _S.IDLE),
    (_S.IDLE, _E.PAUSE, _S.PAUSED),
    # FOLLOWING
    (_S.FOLLOWING, _E.HUMAN, _S.FOLLOWING),
    (_S.FOLLOWING, _E.HUMAN_STALE, _S.HALTING),
    (_S.FOLLOWING, _E.PLANNER, _S.FOLLOWING),
    (_S.FOLLOWING, _E.ROBOT_STALE, _S.STOPPING),
    (_S.FOLLOWING, _E.FILTER_ERROR, _S.STOPPING),
    (_S.FOLLOWING, _E.EARLY, _S.STOPPING),
    (_S.FOLLOWING, _E.TICK, _S.FOLLOWING),
    (_S.FOLLOWING, _E.TIMEOUT, _S.HALTING),
    (_S.FOLLOWING, _E.CLOCK_JUMP, _S.HALTING),
    (_S.FOLLOWING, _E.PRESENCE_LOST, _S.HALTING),
    (_S.FOLLOWING, _E.PAUSE, _S.PAUSING),
    # STOPPING
    (_S.STOPPING, _E.HUMAN, _S.FOLLOWING),
    (_S.STOPPING, _E.HUMAN_STALE, _S.HALTING),
    (_S.STOPPING, _E.PLANNER, _S.STOPPING),
    (_S.STOPPING, _E.ROBOT_STALE, _S.STOPPING),
    (_S.STOPPING, _E.FILTER_ERROR, _S.STOPPING),
    (_S.STOPPING, _E.EARLY, _S.STOPPING),
    (_S.STOPPING, _E.TICK, _S.STOPPING),
    (_S.STOPPING, _E.ZERO, _S.RESTING),
    (_S.STOPPING, _E.TIMEOUT, _S.HALTING),
    (_S.STOPPING, _E.CLOCK_JUMP, _S.HALTING),
    (_S.STOPPING, _E.PRESENCE_LOST, _S.HALTING),
    (_S.STOPPING, _E.PAUSE, _S.PAUSING),
    # RESTING
    (_S.RESTING, _E.HUMAN, _S.FOLLOWING),
    (_S.RESTING, _E.HUMAN_STALE, _S.STOPPED),
    (_S.RESTING, _E.PLANNER, _S.RESTING),
    (_S.RESTING, _E.ROBOT_STALE, _S.STOPPING),
    (_S.RESTING, _E.FILTER_ERROR, _S.STOPPING),
    (_S.RESTING, _E.EARLY, _S.STOPPING),
    (_S.RESTING, _E.TICK, _S.RESTING),
    (_S.RESTING, _E.TIMEOUT, _S.STOPPED),
    (_S.RESTING, _E.CLOCK_JUMP, _S.HALTING),
    (_S.RESTING, _E.PRESENCE_LOST, _S.STOPPED),
    (_S.RESTING, _E.PAUSE, _S.PAUSED),
    # HALTING
    (_S.HALTING, _E.HUMAN, _S.FOLLOWING),
    (_S.HALTING, _E.HUMAN_STALE, _S.HALTING),
    (_S.HALTING, _E.HUMAN_HELD, _S.HALTING),
    (_S.HALTING, _E.PLANNER, _S.HALTING),
    (_S.HALTING, _E.ROBOT_STALE, _S.STOPPING),
    (_S.HALTING, _E.FILTER_ERROR, _S.STOPPING),
    (_S.HALTING, _E.EARLY, _S.STOPPING),
    (_S.HALTING, _E.TICK, _S.HALTING),
    (_S.HALTING, _E.ZERO, _S.STOPPED),
    (_S.HALTING, _E.CLOCK_JUMP, _S.HALTING),
    (_S.HALTING, _E.PRESENCE_LOST, _S.HALTING),
    (_S.HALTING, _E.PAUSE, _S.PAUSING),
    # STOPPED
    (_S.STOPPED, _E.HUMAN, _S.FOLLOWING),
    (_S.STOPPED, _E.HUMAN_STALE, _S.STOPPED),
    (_S.STOPPED, _E.HUMAN_HELD, _S.STOPPED),
    (_S.STOPPED, _E.PLANNER, _S.STOPPED),
    (_S.STOPPED, _E.ROBOT_STALE, _S.STOPPING),
    (_S.STOPPED, _E.FILTER_ERROR, _S.STOPPING),
    (_S.STOPPED, _E.EARLY, _S.STOPPING),
    (_S.STOPPED, _E.TICK, _S.STOPPED),
    (_S.STOPPED, _E.CLOCK_JUMP, _S.STOPPED),
    (_S.STOPPED, _E.PRESENCE_LOST, _S.STOPPED),
    (_S.STOPPED, _E.PAUSE, _S.PAUSED),
    # PAUSING
    (_S.PAUSING, _E.HUMAN_HELD, _S.PAUSING),
    (_S.PAUSING, _E.PLANNER, _S.PAUSING),
    (_S.PAUSING, _E.TICK, _S.PAUSING),
    (_S.PAUSING, _E.ZERO, _S.PAUSED),
    (_S.PAUSING, _E.CLOCK_JUMP, _S.PAUSING),
    (_S.PAUSING, _E.PRESENCE_LOST, _S.PAUSING),
    (_S.PAUSING, _E.PAUSE, _S.PAUSING),
    (_S.PAUSING, _E.RESUME, _S.STOPPING),
    # PAUSED
    (_S.PAUSED, _E.HUMAN_HELD, _S.PAUSED),
    (_S.PAUSED, _E.PLANNER, _S.PAUSED),
    (_S.PAUSED, _E.TICK, _S.PAUSED),
    (_S.PAUSED, _E.CLOCK_JUMP, _S.PAUSED),
    (_S.PAUSED, _E.PRESENCE_LOST, _S.PAUSED),
    (_S.PAUSED, _E.PAUSE, _S.PAUSED),
    (_S.PAUSED, _E.RESUME, _S.IDLE),
)

TRANSITIONS: dict[tuple[State, Event], State] = {(s, e): t for s, e, t in _TABLE}
"""The output stage's one transition table: ``(state, event) -> next state``. A pair that is not
in it cannot happen (:meth:`OutputState.fire` raises :class:`WEFilterError`)."""


class OutputState:
    """A channel's output state and its data; changed only by :meth:`fire` and the recorders
    below (the stage calls them). ``dof``: the channel's command length."""

    def __init__(self, dof: int, state: State = State.IDLE) -> None:
        self._state = state
        self._stop_deadline: int | None = None
        self._early_for: int | None = None
        self._target: FloatArray | None = None
        self._zeros_left = 0
        self._command: FloatArray = np.zeros(dof)
        self._sent_ns: int | None = None

    def __repr__(self) -> str:
        return f"OutputState({self._state.name})"

    # ------------------------------------------------------------------ reading

    @property
    def state(self) -> State:
        """The current state."""
        return self._state

    @property
    def stop_deadline(self) -> int | None:
        """While ramping: the ramp's deadline (ns), from which the command is zero."""
        return self._stop_deadline

    @property
    def early_for(self) -> int | None:
        """During an early stop (STOPPING, then RESTING): the input deadline it was begun for."""
        return self._early_for

    @property
    def target(self) -> FloatArray | None:
        """FOLLOWING: the clamped filter output the limiter held the command short of."""
        return self._target

    @property
    def zeros_left(self) -> int:
        """How many final zeros are still to be sent on the next ticks."""
        return self._zeros_left

    @property
    def command(self) -> FloatArray:
        """The last command sent (zeros before the first), shape ``(dof,)``; read-only view."""
        view = self._command.view()
        view.flags.writeable = False
        return view

    @property
    def sent_ns(self) -> int | None:
        """When the last command was sent (None before the first)."""
        return self._sent_ns

    @property
    def ramping(self) -> bool:
        """A stop ramp is in progress."""
        return self._state in RAMPS

    @property
    def active(self) -> bool:
        """The dead-man watches this state (FOLLOWING, STOPPING, RESTING)."""
        return self._state in ACTIVE

    # ------------------------------------------------------------------ changing

    def fire(
        self,
        event: Event,
        now_ns: int,
        *,
        ramp_ns: int = 0,
        early_for: int | None = None,
    ) -> State:
        """Take the transition of ``event`` (``ramp_ns``: the length of a ramp that starts here;
        ``early_for``: on ``EARLY``, the input deadline the stop is for) and return the new
        state. Raises :class:`WEFilterError` for a pair that is not in :data:`TRANSITIONS`."""
        before = self._state
        try:
            after = TRANSITIONS[(before, event)]
        except KeyError:
            raise WEFilterError(
                f"output state {before.name}: no transition on event {event.name}"
            ) from None
        if event is Event.EARLY:
            if not (before is State.STOPPING and self._early_for is not None):
                self._early_for = early_for
        elif event not in _KEEPS_EARLY:
            self._early_for = None
        if after in RAMPS:
            self._target = None
            self._zeros_left = 0
            if before not in RAMPS or event is Event.CLOCK_JUMP:
                self._stop_deadline = now_ns + ramp_ns
        elif after is State.FOLLOWING:
            self._stop_deadline = self._early_for = None
            self._zeros_left = 0
        else:  # a rest state
            self._target = None
            if before in RAMPS:
                self._stop_deadline = None
                if event is Event.ZERO:
                    self._zeros_left = FINAL_ZEROS - 1
            if after is not State.RESTING:
                self._early_for = None
        self._state = after
        return after

    def sent(self, command: FloatArray, now_ns: int) -> None:
        """Record ``command`` as sent at ``now_ns``."""
        self._command = np.array(command, dtype=np.float64)
        self._sent_ns = now_ns

    def zero_repeated(self) -> None:
        """One of the final zeros was sent again."""
        self._zeros_left = max(self._zeros_left - 1, 0)

    def follow(self, target: FloatArray | None) -> None:
        """FOLLOWING: the target the watchdog catches up to (None: the command reached it)."""
        self._target = None if target is None else np.array(target, dtype=np.float64)

    def forget_target(self) -> None:
        """No catch-up any more (a reset of the filter state)."""
        self._target = None
