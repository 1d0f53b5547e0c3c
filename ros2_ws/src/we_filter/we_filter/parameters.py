"""The filter node's parameters: one specification shared by the node and the replay tool.

:data:`PARAMETERS` lists them in the one scheme of every node, :class:`we_common.parameters.
ParameterSpec` (name, ROS type, default, range or choices, meaning). The node declares them with
:func:`we_common.parameters.declare_parameters`; the replay tool checks its ``-p NAME:=VALUE``
arguments with :func:`check_parameter`, which applies the same type and range rules as rclpy
Jazzy (a DOUBLE refuses an int, range endpoints pass with relative tolerance 1e-6) and raises
:class:`~we_filter.errors.WEFilterError`. :class:`FilterSessionConfig` is the frozen result.
Beyond each value's own range it refuses speed, acceleration and jerk limits whose stop ramp
(``max_linear / max_linear_accel``, likewise angular; with a jerk limit the S-curve's time,
:func:`~we_filter.limiter.stop_time_part_s`) would exceed
:data:`~we_filter.limiter.MAX_STOP_RAMP_S`, and a jerk limit without an acceleration limit; the
session's constructor validates it further by building the filters
(``we_filter.factory.make_filter``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from we_common import parameters as common
from we_common.parameters import RANGE_REL_TOL, ParameterSpec

from we_filter.core import DEFAULT_E_BOUND, DEFAULT_M_H, DEFAULT_M_R, DEFAULT_TOLERANCE
from we_filter.errors import WEFilterError
from we_filter.factory import MODES
from we_filter.limiter import MAX_STOP_RAMP_S, RateLimits, stop_time_part_s

__all__ = [
    "NODE_MODES",
    "OUTPUT_STAMPS",
    "PARAMETERS",
    "SESSION_MODES",
    "FilterSessionConfig",
    "check_parameter",
]

NODE_MODES = ("we", "mda", "mda_per_dof", "mda_scaled", "ocip_robot", "passthrough", "we_numeric")
# FilterSessionConfig(...) built in code also takes "mig", which needs the task-cost gradient per
# step (FilterSession.on_human_twist(..., grad=...)); the node and the replay have no source for it.
SESSION_MODES = MODES
OUTPUT_STAMPS = ("now", "human")

PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec(
        "mode",
        "string",
        "we",
        "Filter: we (WE-Filter), mda (OCIP, zero post-rejection of the whole twist), mda_per_dof "
        "(OCIP's sign check and zero per DOF), mda_scaled (mda on the twist in fractions of the "
        "default speed limits 0.5 m/s, 1 rad/s), ocip_robot (OCIP, robot post-rejection), "
        "passthrough (human action unchanged), we_numeric (WE-Filter with Eq. 6 solved by SLSQP "
        "as the paper describes; slower, for comparison). Changing it resets the state.",
        choices=NODE_MODES,
    ),
    ParameterSpec(
        "m_r", "double", DEFAULT_M_R, "Robot mass m_R of the impact model (kg).", (1e-3, 1e3)
    ),
    ParameterSpec(
        "m_h",
        "double",
        DEFAULT_M_H,
        "Human (operator) mass m_H of the impact model (effort only).",
        (0.0, 1e3),
    ),
    ParameterSpec(
        "e_bound",
        "double",
        DEFAULT_E_BOUND,
        "Bound on the coefficient of restitution e_R for an admissible human action.",
        (0.0, 1e3),
    ),
    ParameterSpec(
        "tolerance",
        "double",
        float(DEFAULT_TOLERANCE),
        "Tolerance tol of Eq. 2 (m/s, rad/s): the disagreement that counts as noise.",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "robot_timeout_s",
        "double",
        0.2,
        "A robot twist (or gripper) input this old (s) is stale: the output is zero by then (the "
        "twist's ramp at the max_*_accel rates begins early enough to end there).",
        (0.01, 10.0),
    ),
    ParameterSpec(
        "human_timeout_s",
        "double",
        0.2,
        "Dead-man: when a human input is this old (s) the arm has stopped (a ramp at the "
        "max_*_accel rates that ends there, one zero with them off) and the node holds. At most "
        "1 s: a longer dead-man lets the arm run on a command nobody gives (MoveIt Servo halts "
        "after 0.1 s).",
        (0.01, 1.0),
    ),
    ParameterSpec(
        "max_linear",
        "double",
        0.5,
        "Limit on the norm of the output linear velocity (m/s); direction is preserved. At most "
        "3 m/s, the fastest Cartesian translation of the arms we know (libfranka: FR3 3.0 m/s, "
        "Panda 2.0 m/s; Franka's Panda datasheet 1.7 m/s). Profiles: we_bringup panda.yaml.",
        (0.0, 3.0),
    ),
    ParameterSpec(
        "max_angular",
        "double",
        1.0,
        "Limit on the norm of the output angular velocity (rad/s); direction is preserved. At "
        "most 2 pi rad/s (one turn per second), above libfranka's 2.5 rad/s for the Panda and "
        "the FR3.",
        (0.0, 6.283185307179586),
    ),
    ParameterSpec(
        "max_gripper",
        "double",
        0.1,
        "Limit on the magnitude of the output gripper opening velocity (m/s).",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "max_linear_accel",
        "double",
        5.0,
        "Limit on the rate of change of the output linear velocity (m/s^2): per step, the norm "
        "of the change is at most this times the time since the previous command (direction of "
        "the change kept); every stop ramps down at this rate. 0: off. At most 26 m/s^2, twice "
        "libfranka's Panda limit (13 m/s^2; FR3 9 m/s^2).",
        (0.0, 26.0),
    ),
    ParameterSpec(
        "max_angular_accel",
        "double",
        10.0,
        "Limit on the rate of change of the output angular velocity (rad/s^2), as "
        "max_linear_accel. 0: off. At most 50 rad/s^2, twice libfranka's Panda limit "
        "(25 rad/s^2; FR3 17 rad/s^2).",
        (0.0, 50.0),
    ),
    ParameterSpec(
        "max_linear_jerk",
        "double",
        0.0,
        "Limit on the rate of change of the output linear acceleration (m/s^3): per step, the "
        "norm of the change of acceleration is at most this times the time since the previous "
        "command; a stop then follows an S-curve and takes max_linear_accel / max_linear_jerk "
        "longer. Needs max_linear_accel > 0. 0: off. At most 13000 m/s^3, twice libfranka's "
        "Panda limit (6500 m/s^3; FR3 4500 m/s^3).",
        (0.0, 13000.0),
    ),
    ParameterSpec(
        "max_angular_jerk",
        "double",
        0.0,
        "Jerk limit of the output angular velocity (rad/s^3); 0: off. At most 25000 rad/s^3, "
        "twice libfranka's Panda limit (12500 rad/s^3; FR3 8500 rad/s^3). As max_linear_jerk; "
        "needs max_angular_accel > 0.",
        (0.0, 25000.0),
    ),
    ParameterSpec(
        "frame_id",
        "string",
        "",
        "Expected frame of both twist inputs; given to inputs with an empty frame_id. Empty: "
        "take the first frame seen.",
    ),
    ParameterSpec(
        "output_stamp",
        "string",
        "now",
        "Stamp of the filtered twist: now (node clock at publication, as MoveIt Servo needs) or "
        "human (the human input's stamp).",
        choices=OUTPUT_STAMPS,
    ),
    ParameterSpec(
        "human_input_stamped",
        "bool",
        True,
        "human_twist is geometry_msgs/TwistStamped; false: plain geometry_msgs/Twist "
        "(teleop_twist_joy, spacenav), stamped on arrival with an empty frame.",
        read_only=True,
    ),
    ParameterSpec(
        "max_output_gap_s",
        "double",
        0.05,
        "Continuous output: from the first filtered twist until the final zero of a stop, the "
        "node is never silent longer than this (s); the watchdog repeats the current command "
        "(held, ramping or limited) with a fresh stamp. Half of MoveIt Servo's default "
        "incoming_command_timeout (0.1 s). Inputs faster than this get one output each.",
        (0.01, 1.0),
    ),
    ParameterSpec(
        "start_paused",
        "bool",
        False,
        "Start paused: no command moves the arm until the ~/pause service is called with false.",
        read_only=True,
    ),
    ParameterSpec(
        "output_reliable",
        "bool",
        True,
        "QoS reliability of filtered_twist and filtered_gripper: true reliable (KEEP_LAST 10, "
        "what MoveIt Servo's system-default subscription and twist_mux expect), false best "
        "effort.",
        read_only=True,
    ),
    ParameterSpec(
        "diagnostics_window",
        "integer",
        100,
        "Number of recent twist (or whole-action) filter steps over which diagnostics report the "
        "action acceptance (Eq. 8, steps with u_H dot u_con > 0) and the per-DOF acceptance "
        "(Eq. 5 flags); the gripper's per-DOF acceptance is over as many gripper steps.",
        (1, 100_000),
    ),
)

_SPECS: dict[str, ParameterSpec] = {spec.name: spec for spec in PARAMETERS}

# Why a range ends where it does: named in the refusal (rclpy's own refusal names the range; the
# descriptor's description carries the same reason).
_BOUND_REASONS = {
    "max_linear": "no arm we drive moves its tool faster (libfranka: FR3 3.0 m/s, Panda 2.0 m/s)",
    "max_angular": "one turn per second; libfranka allows 2.5 rad/s (Panda, FR3)",
    "max_linear_accel": "twice libfranka's Panda limit of 13 m/s^2",
    "max_angular_accel": "twice libfranka's Panda limit of 25 rad/s^2",
    "max_linear_jerk": "twice libfranka's Panda limit of 6500 m/s^3",
    "max_angular_jerk": "twice libfranka's Panda limit of 12500 rad/s^3",
    "human_timeout_s": "a longer dead-man lets the arm run on a command nobody gives",
}


def check_parameter(name: str, value: Any) -> Any:
    """Return ``value`` if it is valid for parameter ``name``, else raise :class:`WEFilterError`.

    Types are exact, as in rclpy: a ``double`` refuses ``1`` (write ``1.0``), an ``integer``
    refuses ``True``.
    """
    spec = _SPECS.get(name)
    if spec is None:
        known = ", ".join(_SPECS)
        raise WEFilterError(f"unknown parameter {name!r} (known: {known})")
    try:
        return common.check_parameter(spec, value, WEFilterError)
    except WEFilterError as err:
        reason = _BOUND_REASONS.get(name)
        if reason is None or spec.bounds is None or type(value) is not float:
            raise
        raise WEFilterError(f"{err}: {reason}") from err


@dataclass(frozen=True, slots=True)
class FilterSessionConfig:
    """The node's parameter values, checked against :data:`PARAMETERS` on construction.

    Also refused (:class:`WEFilterError`): rate and jerk limits under which the stop from the
    largest allowed speed would take longer than :data:`~we_filter.limiter.MAX_STOP_RAMP_S`, and
    a jerk limit without an acceleration limit.

    Built directly, ``mode`` may be any of :data:`SESSION_MODES` (``we_filter.factory.MODES``);
    :meth:`from_parameters` and :meth:`with_changes`, which the node and the replay use, accept
    only :data:`NODE_MODES`.
    """

    mode: str = _SPECS["mode"].default
    m_r: float = _SPECS["m_r"].default
    m_h: float = _SPECS["m_h"].default
    e_bound: float = _SPECS["e_bound"].default
    tolerance: float = _SPECS["tolerance"].default
    robot_timeout_s: float = _SPECS["robot_timeout_s"].default
    human_timeout_s: float = _SPECS["human_timeout_s"].default
    max_linear: float = _SPECS["max_linear"].default
    max_angular: float = _SPECS["max_angular"].default
    max_gripper: float = _SPECS["max_gripper"].default
    max_linear_accel: float = _SPECS["max_linear_accel"].default
    max_angular_accel: float = _SPECS["max_angular_accel"].default
    max_linear_jerk: float = _SPECS["max_linear_jerk"].default
    max_angular_jerk: float = _SPECS["max_angular_jerk"].default
    frame_id: str = _SPECS["frame_id"].default
    output_stamp: str = _SPECS["output_stamp"].default
    human_input_stamped: bool = _SPECS["human_input_stamped"].default
    max_output_gap_s: float = _SPECS["max_output_gap_s"].default
    start_paused: bool = _SPECS["start_paused"].default
    output_reliable: bool = _SPECS["output_reliable"].default
    diagnostics_window: int = _SPECS["diagnostics_window"].default

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "mode" and self.mode in SESSION_MODES:
                continue  # the library may run every filter; the node's check is stricter
            check_parameter(f.name, getattr(self, f.name))
        for speed, accel, unit, accel_unit in (
            ("max_linear", "max_linear_accel", "m/s", "m/s^2"),
            ("max_angular", "max_angular_accel", "rad/s", "rad/s^2"),
        ):
            v, a = getattr(self, speed), getattr(self, accel)
            jerk = speed + "_jerk"
            j = getattr(self, jerk)
            if j > 0.0 and a == 0.0:
                raise WEFilterError(
                    f"{jerk} = {j!r} {unit}^3 needs an acceleration limit, but {accel} is 0.0 "
                    f"(off): set {accel} or set {jerk} to 0.0"
                )
            if a > 0.0 and j == 0.0 and v > a * MAX_STOP_RAMP_S * (1.0 + RANGE_REL_TOL):
                raise WEFilterError(
                    f"a stop from {speed} = {v!r} {unit} at {accel} = {a!r} {accel_unit} would "
                    f"take {v / a:.3g} s, more than {MAX_STOP_RAMP_S} s: raise {accel} to at least "
                    f"{v / MAX_STOP_RAMP_S:.4g}, lower {speed}, or set {accel} to 0.0 (no limit)"
                )
            stop_s = stop_time_part_s(v, a, j) if a > 0.0 and j > 0.0 else 0.0
            if stop_s > MAX_STOP_RAMP_S * (1.0 + RANGE_REL_TOL):
                raise WEFilterError(
                    f"a stop from {speed} = {v!r} {unit} at {accel} = {a!r} {accel_unit} and "
                    f"{jerk} = {j!r} {unit}^3 would take {stop_s:.3g} s (the S-curve: "
                    f"v/a + a/j, or 2 sqrt(v/j) below v = a^2/j), more than {MAX_STOP_RAMP_S} s: "
                    f"raise {accel} or {jerk}, lower {speed}, or set {jerk} to 0.0 (no limit)"
                )

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> FilterSessionConfig:
        """Defaults overridden by ``values`` (parameter name to value); every value is checked."""
        return cls(**common.check_parameters(PARAMETERS, values, WEFilterError))

    def with_changes(self, changes: Mapping[str, Any]) -> FilterSessionConfig:
        """A copy with ``changes`` applied, checked; ``read_only`` parameters refuse a change."""
        for name, value in changes.items():
            check_parameter(name, value)
            if _SPECS[name].read_only and value != getattr(self, name):
                raise WEFilterError(
                    f"parameter {name!r} is read-only: set it at start-up (got {value!r})"
                )
        return replace(self, **dict(changes))

    @property
    def filter_parameters(self) -> dict[str, Any]:
        """The parameters that define the filters; changing any of them resets the state."""
        return {"mode": self.mode, "m_r": self.m_r, "m_h": self.m_h, "e_bound": self.e_bound,
                "tolerance": self.tolerance}  # fmt: skip

    @property
    def rate_limits(self) -> RateLimits:
        """The output limiter's limits (``max_linear_accel``, ``max_angular_accel``,
        ``max_linear_jerk``, ``max_angular_jerk``)."""
        return RateLimits(
            self.max_linear_accel, self.max_angular_accel, self.max_linear_jerk,
            self.max_angular_jerk,
        )  # fmt: skip

    @property
    def stop_ramp_bound_s(self) -> float:
        """Longest stop ramp (s) these limits allow from rest acceleration: from ``max_linear``
        and ``max_angular`` to zero (the S-curve's time under a jerk limit), at most
        :data:`~we_filter.limiter.MAX_STOP_RAMP_S`; 0 with the limiter off. A stop begun while
        accelerating under a jerk limit takes longer (``we_filter.limiter.stop_time_part_s``);
        the early stop begins that much sooner."""
        return self.rate_limits.stop_time_s([self.max_linear, 0.0, 0.0, self.max_angular, 0.0, 0.0])

    def as_parameters(self) -> dict[str, Any]:
        """Parameter name to value, in :data:`PARAMETERS` order."""
        return {spec.name: getattr(self, spec.name) for spec in PARAMETERS}
