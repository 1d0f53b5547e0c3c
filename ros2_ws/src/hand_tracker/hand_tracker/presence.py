"""When the tracker sends a command: the operator's presence as a two-state machine.

A command (``human_twist`` and ``human_gripper``) is sent only while the clutch is engaged, plus
one zero when it is released, as teleop_twist_joy does when its enable button is let go. While no
hand is tracked nothing is sent, so a downstream timeout (the filter's dead-man, twist_mux,
MoveIt Servo's ``incoming_command_timeout``) sees the silence of an absent operator instead of a
fresh zero every frame. ``hand_tracked`` itself is published for every frame by the node.

Transition table (state, tracked in this frame) -> (next state, send a command):

========  =======  ========  ==========================================
state     tracked  next      command
========  =======  ========  ==========================================
ABSENT    no       ABSENT    none
ABSENT    yes      TRACKED   the frame's twist
TRACKED   yes      TRACKED   the frame's twist
TRACKED   no       ABSENT    one zero (tracking lost, refused frame, end)
========  =======  ========  ==========================================
"""

from __future__ import annotations

from enum import Enum

__all__ = ["Presence", "PresenceGate", "TRANSITIONS"]


class Presence(Enum):
    """Whether the operator's hand was tracked at the last frame."""

    ABSENT = "absent"
    TRACKED = "tracked"


TRANSITIONS: dict[tuple[Presence, bool], tuple[Presence, bool]] = {
    (Presence.ABSENT, False): (Presence.ABSENT, False),
    (Presence.ABSENT, True): (Presence.TRACKED, True),
    (Presence.TRACKED, True): (Presence.TRACKED, True),
    (Presence.TRACKED, False): (Presence.ABSENT, True),
}
"""(state, tracked) -> (next state, send a command for this frame)."""


class PresenceGate:
    """Holds the presence state; :meth:`step` says whether this frame's command is sent."""

    def __init__(self) -> None:
        self.state = Presence.ABSENT

    def step(self, tracked: bool) -> bool:
        """Advance with this frame's `tracked`; True when its command is to be sent."""
        self.state, send = TRANSITIONS[(self.state, bool(tracked))]
        return send
