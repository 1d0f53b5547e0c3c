"""The output state machine: every row of its table, taken by a real session on real inputs.

Each case drives a :class:`FilterSession` (twist channel, passthrough, the default limiter) into
the row's state with inputs and ticks, makes the row's event happen the way the node would meet
it, and checks that the channel took exactly the row's transition (recorded from
``OutputState.fire``).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from we_filter.errors import WEFilterError
from we_filter.factory import make_filter
from we_filter.output_state import FINAL_ZEROS, RAMPS, TRANSITIONS, Event, OutputState, State
from we_filter.parameters import FilterSessionConfig
from we_filter.session import WATCHDOG_PERIOD_S, FilterSession
from we_filter.stamped import StampedTwist

S = 1_000_000_000
MS = 1_000_000
T0 = 100 * S
TICK = round(WATCHDOG_PERIOD_S * S)
FRAME = "panda_link0"
FAST = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 1.0])
R = np.array([0.08, 0.04, 0.02, 0.1, 0.1, -0.05])
ROBOT_TIMEOUT = 5 * S


def tw(t: int, vec=FAST) -> StampedTwist:
    return StampedTwist(t, FRAME, np.asarray(vec, dtype=float))


class Flaky:
    """passthrough, failing while ``fail`` is set (a filter error on demand)."""

    fail = False

    def __init__(self, dof: int) -> None:
        self._inner = make_filter("passthrough", dof=dof)

    def step(self, u_h, u_r, grad=None):
        if Flaky.fail:
            raise WEFilterError("u_h rejected")
        return self._inner.step(u_h, u_r)

    def reset(self) -> None:
        self._inner.reset()


class Scenario:
    """A session, its clock ``t`` and the last human stamp it was sent."""

    def __init__(self) -> None:
        params = {"mode": "passthrough", "robot_timeout_s": 5.0, "max_output_gap_s": 1.0}
        self.s = FilterSession(FilterSessionConfig.from_parameters(params))
        self.s.on_robot_twist(tw(T0, R), T0)
        self.t = T0
        self.last_h: int | None = None

    @property
    def state(self) -> State:
        return self.s.state("twist")

    def human(self, now: int, stamp: int | None = None, vec=FAST) -> None:
        self.last_h = now if stamp is None else stamp
        self.s.on_human_twist(tw(self.last_h, vec), now)
        self.t = now

    def tick(self, now: int) -> None:
        self.s.tick(now)
        self.t = now

    def tick_until(self, state: State) -> None:
        for _ in range(100):
            if self.state is state:
                return
            self.tick(self.t + TICK)
        raise AssertionError(f"never reached {state.name}; in {self.state.name}")

    def deadline(self) -> int:
        assert self.last_h is not None
        return self.last_h + 200 * MS  # human_timeout_s 0.2


def reach(state: State) -> Scenario:
    """A scenario whose twist channel is in ``state``."""
    sc = Scenario()
    if state is State.IDLE:
        pass
    elif state is State.PAUSED:
        sc.s.pause(T0 + MS)
        sc.t = T0 + MS
    else:
        for k in range(4):  # up to FAST: 0.167, 0.333, 0.5 m/s
            sc.human(T0 + MS + k * 50 * MS)
        if state is State.STOPPING:
            sc.tick(sc.deadline() - 110 * MS)  # the early stop's latest start
        elif state is State.RESTING:
            sc.tick(sc.deadline() - 110 * MS)
            sc.tick_until(State.RESTING)
        elif state in (State.HALTING, State.STOPPED):
            sc.human(sc.t + 300 * MS, stamp=sc.last_h)  # stale on arrival after a stall
            if state is State.STOPPED:
                sc.tick_until(State.STOPPED)
        elif state is State.PAUSING:
            sc.s.pause(sc.t + MS)
            sc.t += MS
    assert sc.state is state, sc.state
    return sc


def cause(sc: Scenario, event: Event) -> None:
    """Make ``event`` happen to the twist channel as the node would meet it."""
    t = sc.t
    late = T0 + ROBOT_TIMEOUT - 30 * MS  # the robot input's deadline is 30 ms away
    if event is Event.HUMAN:
        sc.s.on_robot_twist(tw(t + MS, R), t + MS)
        sc.human(t + 2 * MS)
    elif event is Event.HUMAN_STALE:
        stamp = sc.last_h if sc.last_h is not None else t - 300 * MS
        sc.human(t + 300 * MS, stamp=stamp)
    elif event is Event.HUMAN_HELD:
        if sc.state not in (State.PAUSING, State.PAUSED):
            sc.s.on_hand_tracked(False, t + MS)
        sc.human(t + 2 * MS)
    elif event is Event.PLANNER:
        sc.s.on_robot_twist(tw(t + MS, R), t + MS)
    elif event is Event.ROBOT_STALE:
        sc.human(T0 + ROBOT_TIMEOUT + 100 * MS)
    elif event is Event.FILTER_ERROR:
        Flaky.fail = True
        sc.s.on_robot_twist(tw(t + MS, R), t + MS)
        sc.human(t + 2 * MS)
    elif event is Event.EARLY:
        if sc.state is State.FOLLOWING:
            sc.tick(sc.deadline() - 110 * MS)
        elif sc.state in (State.STOPPING, State.RESTING):
            sc.human(t + MS, stamp=sc.last_h)  # its deadline is the one the stop is for
        else:
            sc.human(late)
    elif event is Event.TICK:
        sc.tick(t + TICK)
    elif event is Event.ZERO:
        for _ in range(100):
            sc.tick(sc.t + TICK)
            if sc.state not in RAMPS:
                break
    elif event is Event.TIMEOUT:
        sc.tick(sc.deadline())
    elif event is Event.CLOCK_JUMP:
        sc.tick(t - S)
    elif event is Event.PRESENCE_LOST:
        sc.s.on_hand_tracked(False, t + MS)
    elif event is Event.PAUSE:
        sc.s.pause(t + MS)
    elif event is Event.RESUME:
        sc.s.resume(t + MS)


@pytest.fixture
def fired(monkeypatch):
    """The transitions taken, ``(before, event, after)``, from the moment a case begins."""
    taken: list[tuple[State, Event, State]] = []
    original = OutputState.fire

    def record(self, event, now_ns, **kwargs):
        before = self.state
        after = original(self, event, now_ns, **kwargs)
        taken.append((before, event, after))
        return after

    monkeypatch.setattr(OutputState, "fire", record)
    monkeypatch.setattr("we_filter.session.make_filter", lambda mode, dof, **kw: Flaky(dof))
    Flaky.fail = False
    yield taken
    Flaky.fail = False


@pytest.mark.parametrize(
    ("state", "event", "after"),
    [(s, e, a) for (s, e), a in TRANSITIONS.items()],
    ids=[f"{s.name}-{e.name}-{a.name}" for (s, e), a in TRANSITIONS.items()],
)
def test_each_transition_of_the_table_is_taken_on_its_event(fired, state, event, after):
    sc = reach(state)
    fired.clear()
    cause(sc, event)
    taken = [(b, e, a) for b, e, a in fired if (b, e) == (state, event)]
    assert taken, f"no {event.name} in {state.name}; fired {fired}"
    assert taken[0][2] is after


def test_a_pair_outside_the_table_is_refused_naming_the_state_and_event():
    machine = OutputState(6)
    with pytest.raises(WEFilterError, match="IDLE: no transition on event ZERO"):
        machine.fire(Event.ZERO, T0)


def test_every_state_is_left_or_kept_on_a_tick_and_a_clock_jump():
    # The watchdog and a clock jump reach every channel in every state.
    for state in State:
        assert (state, Event.TICK) in TRANSITIONS
        assert (state, Event.CLOCK_JUMP) in TRANSITIONS
        assert (state, Event.PRESENCE_LOST) in TRANSITIONS


def test_a_ramps_zero_arms_the_final_zeros():
    machine = OutputState(6)
    machine.fire(Event.ROBOT_STALE, T0, ramp_ns=50 * MS)
    assert machine.stop_deadline == T0 + 50 * MS
    machine.fire(Event.ZERO, T0 + 10 * MS)
    assert (machine.state, machine.zeros_left) == (State.RESTING, FINAL_ZEROS - 1)
    assert machine.stop_deadline is None


def test_the_diagram_in_docs_shows_every_transition_that_changes_the_state():
    doc = Path(__file__).resolve().parents[4] / "docs" / "we_filter_states.md"
    if not doc.exists():
        pytest.skip("docs/ is not in this workspace (a package-only checkout)")
    drawn = set()
    for a, b, events in re.findall(r"^    (\w+) --> (\w+): (.+)$", doc.read_text(), re.M):
        drawn |= {(a, e.strip(), b) for e in events.split(" / ")}
    table = {(s.name, e.name, t.name) for (s, e), t in TRANSITIONS.items() if s is not t}
    assert drawn == table
