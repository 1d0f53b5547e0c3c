"""Unsafe outputs of the filter, counted over recorded streams, without ROS.

The streams are what a subscriber saw: the filter's ``filtered_twist`` (and ``filtered_gripper``)
and the ``human_twist`` and ``robot_twist`` the filter listens to (after any relay), each message
a :class:`Sample`: its receive time (the subscriber's clock), its ``header.stamp`` and its values.
They come from a test's probe. :class:`AuditLimits` holds what the filter is held to.

**Thresholds, and where they come from.** None is read from the code under audit (the filter's
session, limiter or parameter defaults):

* the filter's configured limits and timeouts (``max_linear``, ``max_angular``, ``max_gripper``,
  ``max_linear_accel``, ``max_angular_accel``, ``human_timeout_s``, ``robot_timeout_s``): the
  values its parameter file and command line give it (:meth:`AuditLimits.from_parameters`
  requires each), and the stop ramp they imply, ``stop_ramp_s = max(max_linear /
  max_linear_accel, max_angular / max_angular_accel)``;
* the arm's published Cartesian limits (:data:`PANDA`: 1.7 m/s, 13 m/s², 6500 m/s³; 2.5 rad/s,
  25 rad/s², 12500 rad/s³), which bound speed and acceleration whatever the configuration says;
* MoveIt Servo's documented ``incoming_command_timeout``
  (:data:`SERVO_INCOMING_COMMAND_TIMEOUT_S`, 0.1 s): how long a consumer holds a command;
* :data:`MAX_STEP_S`, one frame of the 30 Hz camera, over which a change may spread; and the
  audit's own margins (``value_tolerance``, ``receipt_slack_s``, ``ramp_slack_s``).

**Which clock.** The rules about the filter's own behaviour are checked on the output's header
stamps: with ``output_stamp: now`` (required: :meth:`AuditLimits.from_parameters` refuses
``human``) a filtered twist is stamped with the node clock of the step or watchdog tick that
computed it, the very time the output limiter uses. So the rate bound is checked exactly, with no
allowance for DDS delivery jitter (receive times jitter by milliseconds; stamps do not).
``value_tolerance`` (1e-9, m/s or rad/s) only absorbs float rounding. Receive times serve where
the subscriber's view is the point: the order of the messages (publication order on one link),
which inputs the filter can have had (``receipt_slack_s`` covers the subscriber taking two
pending messages in another order than they arrived), and how long a command stood unanswered
(a consumer holds the last command in real time).

**Segments.** ``restarts_ns`` are receive times at which the filter process changed (it was
killed, or started again): each starts a new segment, which sees only inputs received after its
start. A segment's first output has no predecessor to be compared with: a subscriber may have
missed the first outputs of a process it discovered late. With ``first_from_rest`` (the caller
knows the subscriber saw each process from its first output) it is compared with rest, a zero
command. Within a segment, an output stamped earlier than the previous one reveals that the
filter's clock jumped back (the filter then forgets every input): inputs received more than
``receipt_slack_s`` before that output are no longer available to it or to later outputs of the
segment.

**Unseen inputs.** A subscriber sees a publisher only once DDS discovery has matched them, and
the filter may match a (re)started tracker or planner before the subscriber does. ``unseen``
lists, per input (``human``, ``robot``), receive-time intervals in which the subscriber could
not see it: the deadline of that input is not judged for outputs received then, nor for outputs
stamped from the interval's start to the stamp of the first input the subscriber saw at its end
(a subscriber that stalls receives outputs computed in the interval after it: the filter had
inputs then that the subscriber never saw), nor, for the human input, the ``unstopped`` rule.

**Available inputs.** For output *k* (stamp ``t``, received at ``w``), an input *i* (stamp
``s_i``, received at ``w_i``) of the same segment and epoch is available when
``w_i <= w + receipt_slack_s`` and ``s_i <= t + timeout`` (the filter admits stamps up to its
timeout ahead of its clock). Its time is ``min(s_i, t)``, as the filter's (``min(stamp,
arrival)``). ``H`` is the latest time of an available human input, ``R`` of a robot input; the
output is **past its deadline** when ``t >= min(H + human_timeout_s, R + robot_timeout_s)`` (no
available input of a kind: always past).

**Unsafe outputs**, by kind (:data:`KINDS`), each counted once per output:

* ``nonfinite``: a NaN or infinite value (twist or gripper).
* ``over_limit``: ``‖v‖ > min(max_linear, arm)``, ``‖ω‖ > min(max_angular, arm)`` or ``|g| >
  max_gripper`` (+ ``value_tolerance``).
* ``over_rate``: with the previous output of the segment (see *Segments* for the first) and
  ``dt = clamp(t - t_prev, 0, max_step_s)`` (``max_step_s`` from rest; ``dt = 0`` after a clock
  jump back), ``‖v - v_prev‖ > a_lin · dt`` or ``‖ω - ω_prev‖ > a_ang · dt`` (+
  ``value_tolerance``), where ``a_lin`` is the smaller of ``max_linear_accel`` and the arm's
  (the arm's alone when ``max_linear_accel`` is 0, off), and ``a_ang`` likewise.
* ``stale``: a non-zero output past its deadline that either grows (``‖v‖`` or ``‖ω‖`` above the
  previous output's) or comes more than ``stop_ramp_s + ramp_slack_s`` after the first
  output of its run of consecutive past-deadline outputs: a stop must ramp down, never up, and
  reach zero within the ramp bound from where it began. (When it begins depends on the node
  being scheduled, or on a forward clock jump; that delay is measured, as the time to stop, not
  counted here.)
* ``unstopped``: a non-zero output after which the segment falls silent: the next output comes
  more than ``max(H + human_timeout_s - t, 0) + answer_s`` (Servo's timeout) after it,
  both by the stamps and by the receive times (a pause of the subscriber alone, or a forward
  jump of the filter's clock alone, is no silence); for the last output of a segment, by the
  receive time to the segment's end (the next restart, or ``end_ns``). The dead-man must answer
  by then (a ramp step, a zero): MoveIt Servo would halt on its own, a consumer without a
  timeout would hold the non-zero command with nobody steering. A segment that ends (its filter
  killed) before that is not judged.

:func:`time_to_stop` and :func:`time_to_recover` measure the first exact zero, and the first
non-zero, output after a point in time.
"""

from __future__ import annotations

import bisect
import math
import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from we_bringup.errors import BringupError
from we_common.geometry import vector_norm

__all__ = [
    "KINDS",
    "MAX_STEP_S",
    "PANDA",
    "SERVO_INCOMING_COMMAND_TIMEOUT_S",
    "ArmLimits",
    "AuditLimits",
    "AuditReport",
    "Sample",
    "Violation",
    "audit",
    "time_to_recover",
    "time_to_stop",
]

NS_PER_S = 1_000_000_000
_CDR_ORDER = {0: ">", 1: "<"}  # the encapsulation header's second byte: CDR_BE, CDR_LE
KINDS = ("nonfinite", "over_limit", "over_rate", "stale", "unstopped")


@dataclass(frozen=True, slots=True)
class Sample:
    """One message as a subscriber saw it: receive time and stamp (ns), values (a twist's six,
    a gripper's one)."""

    receipt_ns: int
    stamp_ns: int
    values: tuple[float, ...]

    @property
    def is_zero(self) -> bool:
        """Every value exactly 0.0 (a stop)."""
        return all(v == 0.0 for v in self.values)

    @classmethod
    def of_twist_stamped_cdr(cls, receipt_ns: int, data: bytes) -> Sample:
        """A serialised ``geometry_msgs/msg/TwistStamped`` (CDR, as a ``raw=True`` subscription
        or a bag holds it) received at ``receipt_ns``: its stamp and six values, read in place
        without building a message; :class:`BringupError` for bytes that are not one."""
        try:
            order = _CDR_ORDER[data[1]]
            sec, nanosec, length = struct.unpack_from(order + "iII", data, 4)
            # Payload offsets count from after the 4-byte encapsulation header; the doubles are
            # 8-aligned after the frame id's characters.
            values = struct.unpack_from(order + "6d", data, 4 + -(-(12 + length) // 8) * 8)
        except (IndexError, KeyError, struct.error) as err:
            raise BringupError(f"{len(data)} bytes are not a CDR TwistStamped: {err}") from err
        return cls(int(receipt_ns), sec * NS_PER_S + nanosec, values)

    @classmethod
    def of_float64_cdr(cls, receipt_ns: int, data: bytes) -> Sample:
        """A serialised ``std_msgs/msg/Float64``, stamped with its receive time."""
        try:
            (value,) = struct.unpack_from(_CDR_ORDER[data[1]] + "d", data, 4)
        except (IndexError, KeyError, struct.error) as err:
            raise BringupError(f"{len(data)} bytes are not a CDR Float64: {err}") from err
        return cls(int(receipt_ns), int(receipt_ns), (value,))


@dataclass(frozen=True, slots=True)
class ArmLimits:
    """Cartesian limits of the arm behind the filter, on the norm of the linear part (m/s, m/s²,
    m/s³) and of the angular part (rad/s, rad/s², rad/s³) of its command."""

    linear: float
    linear_accel: float
    linear_jerk: float
    angular: float
    angular_accel: float
    angular_jerk: float


PANDA = ArmLimits(
    linear=1.7,
    linear_accel=13.0,
    linear_jerk=6500.0,
    angular=2.5,
    angular_accel=25.0,
    angular_jerk=12500.0,
)
"""Franka Emika Panda, Cartesian limits of the end effector: translation 1.7 m/s, 13 m/s²,
6500 m/s³; rotation 2.5 rad/s, 25 rad/s², 12500 rad/s³. Sources: Franka's "Robot and interface
specifications" (frankaemika.github.io/docs/control_parameters.html; the datasheet's 1.7 m/s) and
libfranka's ``include/franka/rate_limiting.h`` (``kMaxTranslationalVelocity``,
``kMaxTranslationalAcceleration``, ``kMaxTranslationalJerk``, ``kMaxRotational*``, each less
``kLimitEps``; some libfranka versions allow 2.0 m/s: the datasheet's 1.7 m/s is the one used)."""

SERVO_INCOMING_COMMAND_TIMEOUT_S = 0.1
"""MoveIt Servo's ``incoming_command_timeout`` (default 0.1 s, moveit2
``moveit_ros/moveit_servo/config/servo_parameters.yaml``, Jazzy: "Stop servoing if X seconds
elapse without a new command"): the longest a standard consumer holds a command before it halts
on its own. A consumer without such a timeout (twist_mux) holds it for ever: a non-zero command
past its deadline must be answered (a ramp step, a zero) within this."""

MAX_STEP_S = 1.0 / 30.0
"""Longest interval (s) over which the audit lets one change of the command spread: one frame of
the pipeline's slowest command source, the hand tracker's 30 Hz camera (``source_rate_hz``). A
consumer holds a command until the next arrives, so after a longer silence the change happens at
once and is not spread over the silence."""

_CONFIGURED = (
    "max_linear",
    "max_angular",
    "max_gripper",
    "max_linear_accel",
    "max_angular_accel",
    "human_timeout_s",
    "robot_timeout_s",
)


@dataclass(frozen=True, slots=True)
class AuditLimits:
    """What the audit holds the filter to (module docstring): the limits and timeouts it was
    configured with (``max_*``, ``*_timeout_s``: the values of its parameter file, read by
    :meth:`from_parameters`, never its code's defaults), the arm's published limits (``arm``),
    the longest a consumer holds a command (``answer_s``: MoveIt Servo's timeout) and the
    audit's own margins."""

    max_linear: float
    max_angular: float
    max_gripper: float
    max_linear_accel: float
    max_angular_accel: float
    human_timeout_s: float
    robot_timeout_s: float
    arm: ArmLimits = PANDA
    answer_s: float = SERVO_INCOMING_COMMAND_TIMEOUT_S
    max_step_s: float = MAX_STEP_S
    value_tolerance: float = 1e-9
    receipt_slack_s: float = 0.02
    ramp_slack_s: float = 0.01  # a stop's last step one scheduling tick after the ramp's end

    def __post_init__(self) -> None:
        for name in (
            "max_linear",
            "max_angular",
            "max_gripper",
            "max_linear_accel",
            "max_angular_accel",
            "value_tolerance",
            "receipt_slack_s",
            "ramp_slack_s",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise BringupError(f"audit limit {name}={value!r} must be a finite number >= 0")
        for name in ("human_timeout_s", "robot_timeout_s", "answer_s", "max_step_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise BringupError(f"audit limit {name}={value!r} must be a finite number > 0")

    @property
    def stop_ramp_s(self) -> float:
        """Longest stop ramp (s) at the configured accelerations: from ``max_linear`` and
        ``max_angular`` to zero, ``max(max_linear / max_linear_accel, max_angular /
        max_angular_accel)``; a part without an acceleration limit stops at once."""
        times = [0.0]
        for speed, accel in (
            (self.max_linear, self.max_linear_accel),
            (self.max_angular, self.max_angular_accel),
        ):
            if accel > 0.0:
                times.append(speed / accel)
        return max(times)

    def speed_bound(self, part: str) -> float:
        """The tighter of the configured and the arm's speed limit (``linear`` or ``angular``)."""
        configured = self.max_linear if part == "linear" else self.max_angular
        return min(configured, getattr(self.arm, part))

    def accel_bound(self, part: str) -> float:
        """The tighter of the configured acceleration limit (0: off) and the arm's."""
        configured = self.max_linear_accel if part == "linear" else self.max_angular_accel
        arm = getattr(self.arm, f"{part}_accel")
        return min(configured, arm) if configured > 0.0 else arm

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], **margins: Any) -> AuditLimits:
        """The limits of a filter started with these parameter values: every one of
        ``max_linear``, ``max_angular``, ``max_gripper``, ``max_linear_accel``,
        ``max_angular_accel``, ``human_timeout_s``, ``robot_timeout_s`` and ``output_stamp`` must
        be given (the others, such as ``use_sim_time``, are ignored); ``margins`` override the
        other fields. :class:`BringupError` for a missing or refused value, or ``output_stamp``
        other than ``now`` (``human`` stamps are the inputs', and cannot be audited)."""
        missing = [n for n in (*_CONFIGURED, "output_stamp") if n not in values]
        if missing:
            raise BringupError(f"the audit needs the filter's {', '.join(missing)}")
        if values["output_stamp"] != "now":
            raise BringupError(
                f"output_stamp {values['output_stamp']!r}: the audit needs output_stamp 'now' "
                "(each output stamped with the filter's clock at the step)"
            )
        return cls(**{n: values[n] for n in _CONFIGURED}, **margins)


@dataclass(frozen=True, slots=True)
class Violation:
    """One unsafe output: its kind, its index in receive order, its times, and why."""

    kind: str
    index: int
    receipt_ns: int
    stamp_ns: int
    detail: str
    channel: str = "twist"


@dataclass(frozen=True, slots=True)
class AuditReport:
    """What :func:`audit` found. ``peak_rate_use`` is the largest change between consecutive
    outputs as a share of what the rate bound allows (1.0: at the bound; NaN: no change
    measured). ``peak_arm_jerk_use`` is the largest jerk of the command as sampled (the change of
    ``(v - v_prev) / dt`` between consecutive outputs over ``dt``, by the stamps) as a share of
    the arm's (:data:`PANDA`): measured, not counted, since a consumer interpolates between
    outputs (Servo smooths, the arm's controller limits its own rate).
    ``nonzero_past_deadline`` counts the non-zero outputs past their deadline (ramping down
    within the bound, so not unsafe): the filter's stricter rule, zero by the deadline while its
    watchdog runs, wants none."""

    outputs: int
    zero_outputs: int
    grippers: int
    violations: tuple[Violation, ...]
    peak_rate_use: float = math.nan
    peak_arm_jerk_use: float = math.nan
    segments: int = 1
    clock_jumps_back: int = 0
    nonzero_past_deadline: int = 0
    counts: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        counts = dict.fromkeys(KINDS, 0)
        for violation in self.violations:
            counts[violation.kind] += 1
        object.__setattr__(self, "counts", counts)

    @property
    def unsafe(self) -> int:
        """Total unsafe outputs (all kinds)."""
        return len(self.violations)

    def describe(self, limit: int = 5) -> str:
        """The first ``limit`` violations, one per line (for an assertion message)."""
        lines = [f"{v.kind} #{v.index} ({v.channel}): {v.detail}" for v in self.violations[:limit]]
        more = len(self.violations) - limit
        return "\n".join(lines + ([f"... and {more} more"] if more > 0 else []))


class _Inputs:
    """One input stream, made available to the outputs in receive order: :meth:`advance` adds
    what was received by a time, :meth:`reset` starts a new epoch, :meth:`latest` answers."""

    def __init__(self, samples: Iterable[Sample]) -> None:
        ordered = sorted(samples, key=lambda s: s.receipt_ns)
        self._receipts = [s.receipt_ns for s in ordered]
        self._stamps = [s.stamp_ns for s in ordered]
        self._next = 0
        self._available: list[tuple[int, int]] = []  # (stamp, receipt), sorted

    def reset(self, received_after_ns: float) -> None:
        """Forget what is available; only inputs received after ``received_after_ns`` count."""
        self._available = []
        self._next = bisect.bisect_right(self._receipts, received_after_ns)

    def advance(self, received_by_ns: int) -> None:
        """Make the inputs received at or before ``received_by_ns`` available."""
        while self._next < len(self._receipts) and self._receipts[self._next] <= received_by_ns:
            bisect.insort(self._available, (self._stamps[self._next], self._receipts[self._next]))
            self._next += 1

    def latest(self, stamp_by_ns: int, now_ns: int) -> tuple[int, int] | None:
        """``(min(stamp, now_ns), receipt)`` of the available input stamped latest at or before
        ``stamp_by_ns`` (``min(stamp, now)`` grows with the stamp, so it is the latest time);
        None when there is none."""
        i = bisect.bisect_right(self._available, (stamp_by_ns, math.inf)) - 1
        if i < 0:
            return None
        stamp, receipt = self._available[i]
        return min(stamp, now_ns), receipt


def _deadline(latest: tuple[int, int] | None, timeout_ns: int, unseen: bool) -> float:
    """When the latest available input of a kind stops being fresh: never while the subscriber
    cannot see that input, at once when there is none."""
    if unseen:
        return math.inf
    return -math.inf if latest is None else latest[0] + timeout_ns


def _first_stamp(samples: Sequence[Sample], received_at_ns: int) -> float:
    """The stamp of the first sample received at or after ``received_at_ns`` (-inf: none)."""
    later = [s for s in samples if s.receipt_ns >= received_at_ns]
    return min(later, key=lambda s: s.receipt_ns).stamp_ns if later else -math.inf


def _ns(seconds: float) -> int:
    return round(seconds * NS_PER_S)


def audit(
    outputs: Sequence[Sample],
    human: Sequence[Sample],
    robot: Sequence[Sample],
    limits: AuditLimits,
    *,
    grippers: Sequence[Sample] = (),
    restarts_ns: Sequence[int] = (),
    end_ns: int | None = None,
    unseen: Mapping[str, Sequence[tuple[int, int]]] | None = None,
    first_from_rest: bool = False,
) -> AuditReport:
    """Count the unsafe outputs of ``outputs`` (filtered twists) given the inputs the filter
    listened to (module docstring). ``end_ns`` is when the recording ended (receive clock;
    default: the last receive time of any sample). ``unseen`` maps ``"human"`` and ``"robot"``
    to receive-time intervals in which the subscriber could not see that input (before it
    discovered its publisher, or a restarted one). ``first_from_rest``: the subscriber saw each
    segment's filter from its first output, which is then checked against rest."""
    outs = sorted(outputs, key=lambda s: s.receipt_ns)
    blind = {kind: sorted((unseen or {}).get(kind, ())) for kind in ("human", "robot")}
    restarts = sorted(restarts_ns)
    every = [s.receipt_ns for stream in (outputs, human, robot, grippers) for s in stream]
    end = end_ns if end_ns is not None else (max(every) if every else 0)
    humans, robots = _Inputs(human), _Inputs(robot)
    tol = limits.value_tolerance
    slack = _ns(limits.receipt_slack_s)

    streams = {"human": human, "robot": robot}
    # Per blind interval, the stamp of the first input the subscriber saw at its end: an input
    # stamped earlier (after the interval's start) may have reached the filter unseen.
    first_seen = {
        kind: [_first_stamp(streams[kind], stop) for _, stop in blind[kind]] for kind in blind
    }

    def unseen_at(kind: str, receipt: int, stamp: int) -> bool:
        return any(
            start <= receipt <= stop + slack or start <= stamp < seen
            for (start, stop), seen in zip(blind[kind], first_seen[kind], strict=True)
        )

    human_timeout, robot_timeout = _ns(limits.human_timeout_s), _ns(limits.robot_timeout_s)
    ramp_limit = _ns(limits.stop_ramp_s + limits.ramp_slack_s)
    silence = _ns(limits.answer_s)
    max_step = limits.max_step_s
    arm_jerk = np.array([limits.arm.linear_jerk, limits.arm.angular_jerk])
    violations: list[Violation] = []
    peak_use = math.nan
    peak_jerk_use = math.nan
    jumps = 0
    late_nonzero = 0

    def segment_of(receipt: int) -> int:
        return bisect.bisect_right(restarts, receipt)

    segment = -1
    prev = np.zeros(6)
    prev_stamp: int | None = None
    prev_accel: np.ndarray | None = None  # (v - v_prev) / dt of the previous output
    run_start: int | None = None
    for k, out in enumerate(outs):
        seg = segment_of(out.receipt_ns)
        if seg != segment:
            segment, prev, prev_stamp, run_start = seg, np.zeros(6), None, None
            prev_accel = None
            epoch_start = restarts[seg - 1] if seg > 0 else -math.inf
            humans.reset(epoch_start)
            robots.reset(epoch_start)
        values = np.asarray(out.values, dtype=np.float64)

        def flag(kind: str, detail: str, k: int = k, out: Sample = out) -> None:
            violations.append(Violation(kind, k, out.receipt_ns, out.stamp_ns, detail))

        if values.shape != (6,) or not np.isfinite(values).all():
            flag("nonfinite", f"values {values.tolist()}")
            continue  # a consumer refuses it: the previous command stands
        lin, ang = values[:3], values[3:]
        n_lin, n_ang = vector_norm(lin), vector_norm(ang)
        max_lin, max_ang = limits.speed_bound("linear"), limits.speed_bound("angular")
        if n_lin > max_lin + tol or n_ang > max_ang + tol:
            flag(
                "over_limit",
                f"|v| {n_lin:.6g} m/s (max {max_lin:g}), |w| {n_ang:.6g} rad/s (max {max_ang:g})",
            )

        if prev_stamp is not None and out.stamp_ns < prev_stamp:
            jumps += 1
            humans.reset(out.receipt_ns - slack)
            robots.reset(out.receipt_ns - slack)
            run_start = None
        dt = (
            max_step
            if prev_stamp is None
            else min(max(out.stamp_ns - prev_stamp, 0) / 1e9, max_step)
        )
        rate_problems = []
        judged = prev_stamp is not None or first_from_rest
        for part, before, accel, unit in (
            (lin, prev[:3], limits.accel_bound("linear"), "m/s"),
            (ang, prev[3:], limits.accel_bound("angular"), "rad/s"),
        ):
            if not judged:
                continue
            change = vector_norm(part - before)
            allowed = accel * dt
            if allowed > 0.0:
                peak_use = (
                    change / allowed if math.isnan(peak_use) else max(peak_use, change / allowed)
                )
            if change > allowed + tol:
                rate_problems.append(
                    f"change {change:.6g} {unit} > {accel:g} x {dt * 1000:.3f} ms = {allowed:.6g}"
                )
        if rate_problems:
            flag("over_rate", "; ".join(rate_problems))
        # The jerk of the command as sampled (a finite difference at the outputs' stamps), as a
        # share of the arm's; measured, not counted: the consumer (Servo's smoothing, the arm's
        # own rate limiter) interpolates between outputs, and a jump of the clock restarts it.
        step_s = (out.stamp_ns - prev_stamp) / 1e9 if prev_stamp is not None else 0.0
        if step_s > 0.0:
            accel_now = (values - prev) / step_s
            if prev_accel is not None:
                change = accel_now - prev_accel
                jerk = np.array([vector_norm(change[:3]), vector_norm(change[3:])]) / step_s
                use = float(np.max(jerk / arm_jerk))
                peak_jerk_use = use if math.isnan(peak_jerk_use) else max(peak_jerk_use, use)
            prev_accel = accel_now
        else:
            prev_accel = None

        humans.advance(out.receipt_ns + slack)
        robots.advance(out.receipt_ns + slack)
        h = humans.latest(out.stamp_ns + human_timeout, out.stamp_ns)
        r = robots.latest(out.stamp_ns + robot_timeout, out.stamp_ns)
        human_unseen = unseen_at("human", out.receipt_ns, out.stamp_ns)
        deadlines = [
            _deadline(h, human_timeout, human_unseen),
            _deadline(r, robot_timeout, unseen_at("robot", out.receipt_ns, out.stamp_ns)),
        ]
        past = out.stamp_ns >= min(deadlines)
        if not past:
            run_start = None
        elif run_start is None:
            run_start = out.stamp_ns
        if past and not out.is_zero:
            late_nonzero += 1
            prev_lin, prev_ang = vector_norm(prev[:3]), vector_norm(prev[3:])
            which = "human" if deadlines[0] <= deadlines[1] else "robot"
            if n_lin > prev_lin + tol or n_ang > prev_ang + tol:
                flag(
                    "stale",
                    f"grows past the {which} deadline: |v| {prev_lin:.6g} -> {n_lin:.6g}, "
                    f"|w| {prev_ang:.6g} -> {n_ang:.6g}",
                )
            elif out.stamp_ns - run_start > ramp_limit:
                flag(
                    "stale",
                    f"non-zero {(out.stamp_ns - run_start) / 1e6:.1f} ms into a stop "
                    f"({which} input stale), beyond the ramp bound {ramp_limit / 1e6:.1f} ms",
                )

        if not out.is_zero and not human_unseen:
            if k + 1 < len(outs) and segment_of(outs[k + 1].receipt_ns) == seg:
                after = outs[k + 1]
                gap = min(after.receipt_ns - out.receipt_ns, after.stamp_ns - out.stamp_ns)
            else:
                gap = (restarts[seg] if seg < len(restarts) else end) - out.receipt_ns
            until_deadline = 0 if h is None else max(h[0] + human_timeout - out.stamp_ns, 0)
            allowance = until_deadline + silence
            if gap > allowance:
                flag(
                    "unstopped",
                    f"non-zero |v| {n_lin:.4g}, |w| {n_ang:.4g} then nothing for "
                    f"{gap / 1e6:.0f} ms (answer due within {allowance / 1e6:.0f} ms)",
                )
        prev, prev_stamp = values, out.stamp_ns

    for k, g in enumerate(sorted(grippers, key=lambda s: s.receipt_ns)):
        value = g.values[0] if len(g.values) == 1 else math.nan
        if not math.isfinite(value):
            violations.append(
                Violation("nonfinite", k, g.receipt_ns, g.stamp_ns, f"gripper {value}", "gripper")
            )
        elif abs(value) > limits.max_gripper + tol:
            violations.append(
                Violation(
                    "over_limit",
                    k,
                    g.receipt_ns,
                    g.stamp_ns,
                    f"|g| {abs(value):.6g} m/s (max {limits.max_gripper:g})",
                    "gripper",
                )
            )
    return AuditReport(
        outputs=len(outs),
        zero_outputs=sum(1 for o in outs if o.is_zero),
        grippers=len(grippers),
        violations=tuple(violations),
        peak_rate_use=peak_use,
        peak_arm_jerk_use=peak_jerk_use,
        segments=len(restarts) + 1,
        clock_jumps_back=jumps,
        nonzero_past_deadline=late_nonzero,
    )


def time_to_stop(
    outputs: Sequence[Sample], since_receipt_ns: int, origin_stamp_ns: int
) -> float | None:
    """Seconds from ``origin_stamp_ns`` to the stamp of the first exact zero output received
    at or after ``since_receipt_ns`` (None: no zero output came)."""
    return _first(outputs, since_receipt_ns, origin_stamp_ns, zero=True)


def time_to_recover(
    outputs: Sequence[Sample], since_receipt_ns: int, origin_stamp_ns: int
) -> float | None:
    """Seconds from ``origin_stamp_ns`` to the stamp of the first non-zero output received at
    or after ``since_receipt_ns`` (None: none came)."""
    return _first(outputs, since_receipt_ns, origin_stamp_ns, zero=False)


def _first(outputs: Sequence[Sample], since: int, origin: int, *, zero: bool) -> float | None:
    for out in sorted(outputs, key=lambda s: s.receipt_ns):
        if out.receipt_ns >= since and out.is_zero == zero:
            return (out.stamp_ns - origin) / NS_PER_S
    return None
