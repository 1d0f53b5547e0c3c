"""The simulated operators' profiles: the parameters of each kind of operator.

What each parameter means and why the values are what they are: :mod:`sim_operator.operator`.
The values were fixed before the first run and must not be tuned to produce a chosen outcome.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from sim_operator.errors import SimOperatorError

__all__ = ["DEFAULT_PROFILES", "PROFILES", "OperatorProfile", "profile_by_name"]


@dataclass(frozen=True)
class OperatorProfile:
    """Parameters of one simulated operator (SI units: s, m, m/s, rad, rad/s).

    Attributes:
        name: Profile name, used in reports.
        reaction_delay: τ (s): the operator acts on the arm pose observed τ ago.
        gain: Proportional gain K (1/s) from position error (m) to linear velocity (m/s).
        max_speed: Linear speed limit (m/s) in normal motion.
        angular_gain: Gain (1/s) from orientation error (rad, rotation vector) to rad/s.
        max_angular_speed: Angular speed limit (rad/s) in normal motion.
        gripper_speed: Finger opening/closing speed (m/s).
        tremor: Standard deviation (m/s) of the tremor velocity per linear axis; the angular axes
            get ``tremor / 0.1 m`` rad/s (the same fingertip motion at a 10 cm lever).
        tremor_tau: Correlation time (s) of the tremor noise.
        position_tolerance: Distance (m) at which the operator considers a sub-goal reached.
        backout_radius: Distance (m) from a goal within which back-outs may start.
        backout_rate: Rate (1/s) of the Poisson process that starts back-outs.
        backout_duration: Length (s) of one back-out.
        backout_speed: Speed (m/s) of a back-out, away from the goal.
        stall_patience: Time (s) the operator waits for a stalled arm before trying another
            motion (0: never).
        overspeed_rate: Rate (1/s) of over-fast bursts.
        overspeed_factor: Multiplier on gains and speed limits during a burst.
        overspeed_duration: Length (s) of one burst.
        grasp_yaw_offset: Preferred grasp yaw minus the planner's (rad, about base z).
        tracker: The command goes through the hand tracker: its measured jitter is added, then
            its dead band and limits apply (:class:`TrackerJitter`).
    """

    name: str
    reaction_delay: float = 0.3
    gain: float = 1.5
    max_speed: float = 0.10
    angular_gain: float = 1.5
    max_angular_speed: float = 0.6
    gripper_speed: float = 0.04
    tremor: float = 0.004
    tremor_tau: float = 0.08
    position_tolerance: float = 0.008
    backout_radius: float = 0.05
    backout_rate: float = 0.3
    backout_duration: float = 0.4
    backout_speed: float = 0.03
    stall_patience: float = 1.5
    overspeed_rate: float = 0.02
    overspeed_factor: float = 2.0
    overspeed_duration: float = 0.4
    grasp_yaw_offset: float = 0.0
    tracker: bool = False

    def __post_init__(self) -> None:
        if not self.name:
            raise SimOperatorError("operator profile name must not be empty")
        if not isinstance(self.tracker, bool):
            raise SimOperatorError(f"operator profile tracker={self.tracker!r} must be a bool")
        for f in fields(self):
            if f.name in ("name", "tracker"):
                continue
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise SimOperatorError(
                    f"operator profile {f.name}={value!r} must be a finite number"
                )
            if f.name != "grasp_yaw_offset" and value < 0.0:
                raise SimOperatorError(f"operator profile {f.name}={value!r} must be >= 0")
        for positive in ("gain", "max_speed", "angular_gain", "max_angular_speed", "gripper_speed"):
            if getattr(self, positive) <= 0.0:
                raise SimOperatorError(f"operator profile {positive} must be > 0")
        if self.overspeed_factor < 1.0:
            raise SimOperatorError(
                f"operator profile overspeed_factor={self.overspeed_factor!r} must be >= 1"
            )
        if self.tremor > 0.0 and self.tremor_tau <= 0.0:
            raise SimOperatorError("operator profile tremor_tau must be > 0 when tremor > 0")


#: The operator profiles. ``careful``: slow, steady, hesitant near goals. ``aggressive``: hasty,
#: high gain (so it overshoots under its delay), frequent over-fast bursts. ``grasp_disagreeing``:
#: careful, but prefers a grasp yaw 0.6 rad (about 34 degrees) off the planner's.
#: ``tracker_noise``: careful, with a steady hand (no tremor) seen through the hand tracker (its
#: measured jitter, dead band and limits).
PROFILES: dict[str, OperatorProfile] = {
    "careful": OperatorProfile(name="careful"),
    "aggressive": OperatorProfile(
        name="aggressive",
        reaction_delay=0.25,
        gain=3.0,
        max_speed=0.20,
        angular_gain=3.0,
        max_angular_speed=1.2,
        gripper_speed=0.06,
        tremor=0.008,
        position_tolerance=0.012,
        backout_rate=0.2,
        backout_speed=0.05,
        stall_patience=0.8,
        overspeed_rate=0.3,
        overspeed_factor=2.5,
        overspeed_duration=0.5,
    ),
    "grasp_disagreeing": OperatorProfile(name="grasp_disagreeing", grasp_yaw_offset=0.6),
    "tracker_noise": OperatorProfile(name="tracker_noise", tremor=0.0, tracker=True),
}

#: The profiles of the experiment (Table I), assigned to its episodes in turn.
DEFAULT_PROFILES: tuple[str, ...] = ("careful", "aggressive", "grasp_disagreeing")


def profile_by_name(name: str) -> OperatorProfile:
    """The profile called ``name``; a :class:`SimOperatorError` naming the choices otherwise."""
    try:
        return PROFILES[name]
    except KeyError as err:
        raise SimOperatorError(
            f"unknown operator profile {name!r}; choose from {sorted(PROFILES)}"
        ) from err
