"""The presence gate: when a frame's command is sent (one case per transition)."""

import pytest
from hand_tracker.presence import TRANSITIONS, Presence, PresenceGate

ABSENT, TRACKED = Presence.ABSENT, Presence.TRACKED


def test_gate_starts_absent():
    assert PresenceGate().state is ABSENT


@pytest.mark.parametrize(
    ("state", "tracked", "next_state", "sent"),
    [
        pytest.param(ABSENT, False, ABSENT, False, id="absent-stays-absent-silent"),
        pytest.param(ABSENT, True, TRACKED, True, id="hand-found-sends"),
        pytest.param(TRACKED, True, TRACKED, True, id="tracked-keeps-sending"),
        pytest.param(TRACKED, False, ABSENT, True, id="hand-lost-sends-the-one-zero"),
    ],
)
def test_transition(state, tracked, next_state, sent):
    gate = PresenceGate()
    gate.state = state
    assert gate.step(tracked) is sent
    assert gate.state is next_state


def test_the_table_has_exactly_one_transition_per_state_and_input():
    assert set(TRANSITIONS) == {(s, t) for s in Presence for t in (False, True)}


def test_a_lost_hand_gives_exactly_one_command_then_silence():
    gate = PresenceGate()
    sent = [gate.step(t) for t in [False, True, True, False, False, False, True, False, False]]
    assert sent == [False, True, True, True, False, False, True, True, False]
