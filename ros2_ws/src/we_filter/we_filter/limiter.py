"""Output limits of the filter session: the norm of a velocity, and how fast a command may change.

Units and frames. A twist is a ``(6,)`` array ``[vx, vy, vz, wx, wy, wz]``: linear velocity in
m/s, then angular velocity in rad/s, in whatever frame the twist is expressed in (the session
passes the input's frame through). The linear and the angular part are limited separately, each
through the Euclidean norm of its 3-vector, so that every limit is the same in any frame rotated
from the base frame. Times are integer nanoseconds on the caller's clock (the session's ``now_ns``).

Rate limit (:class:`TwistRateLimiter`). Between two commands ``c_prev`` (sent at ``t_prev``) and
``c`` (sent at ``t``), with ``dt = t - t_prev`` and the limits ``a_lin`` (m/s²), ``a_ang``
(rad/s²)::

    ‖c_lin - c_prev_lin‖ <= a_lin · min(dt, MAX_STEP_S)
    ‖c_ang - c_prev_ang‖ <= a_ang · min(dt, MAX_STEP_S)

``c`` is the target when the target is within that bound, else the point at the bound's distance
from ``c_prev`` on the segment towards the target: the *direction of the change* is kept, so a
command that ramps stays parallel to its target and a stop ramps along a straight line to zero.
``dt`` is capped at :data:`MAX_STEP_S`, so that a long silence (a stop after the dead-man timeout,
an input pause, a forward clock jump) never licenses one large step. The first command (nothing
sent before: the arm is at rest, ``c_prev = 0``) takes ``dt = MAX_STEP_S``; a clock that went back
gives ``dt = 0`` for that step (no change) and the clock's new value becomes the reference. A limit
of 0 turns that part's rate limit off.

Jerk limit (``j_lin`` m/s³, ``j_ang`` rad/s³; 0: off; only on a part with an acceleration
limit). The limiter also keeps the acceleration of the last step, ``a_prev = (c_prev - c_prev2) /
dt`` (zero at rest, after :meth:`TwistRateLimiter.reset` and after a silence longer than
:data:`MAX_STEP_S`), and bounds its change: ``‖a - a_prev‖ <= j · dt`` with ``‖a‖ <= a_max``
(:func:`jerk_limited_change`). A stop from speed ``v`` then follows an S-curve and takes
``v / a + a / j`` when ``v >= a² / j``, else ``2 sqrt(v / j)`` (:func:`stop_time_part_s`), the time
the session's stop ramps and early stops use (:meth:`RateLimits.stop_time_s`).

Extreme values. Every function here takes any finite input, subnormal or near the largest float,
without overflow, NaN or a numpy warning: norms and norm clamps are
:func:`we_common.geometry.vector_norm` and :func:`we_common.geometry.clamp_norm` (no intermediate
overflow or underflow), a difference that overflows is taken in halves, and a result that rounding
left one unit in the last place beyond its bound is nudged back inside it. So each bound holds
exactly as computed in floating point (``math.hypot`` of the result, or of its difference with the
previous command), for every finite input; a non-finite one raises
:class:`~we_filter.errors.WEFilterError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

# clamp_norm and vector_norm stay importable from here for the session (we_filter.session).
from we_common.geometry import clamp_norm, vector_norm

from we_filter.errors import WEFilterError

__all__ = [
    "MAX_STEP_S",
    "MAX_STOP_RAMP_S",
    "LimitedCommand",
    "RateLimits",
    "TwistRateLimiter",
    "jerk_limited_change",
    "limit_change",
    "stop_time_part_s",
]

FloatArray = npt.NDArray[np.float64]

MAX_STEP_S = 1.0 / 30.0
"""Longest interval (s) over which one change of the command is spread: one period of the hand
tracker's 30 Hz camera. A 30-60 Hz source gets its full acceleration (a slower or jittery one a
little less: the limit errs on the slow side), and no single step is ever larger than
``a · MAX_STEP_S`` (0.167 m/s at 5 m/s², 0.333 rad/s at 10 rad/s²): not the first command from
rest, not the first step of a stop after a silence, not a step after a forward clock jump."""

MAX_STOP_RAMP_S = 0.15
"""Longest stop ramp (s) a configuration may imply: ``max_linear / max_linear_accel`` and
``max_angular / max_angular_accel`` must both stay within it (checked by
``we_filter.parameters.FilterSessionConfig``), so that a stop from the largest allowed speed ends
well within a human's reaction time (about 0.2 s) after it begins."""

# Nudging a result back inside its bound takes one or two steps of one unit in the last place; a
# fixed ceiling keeps every call bounded (falling back to the always-admissible answer).
_MAX_NUDGES = 64
_SMALLEST_NORMAL = float(np.finfo(np.float64).tiny)


_TARGET: list[float] = []  # _limit_change_floats' answer "the target itself"


def _limit_change_floats(
    previous: list[float], target: list[float], max_change: float
) -> list[float] | None:
    """:func:`limit_change` in Python floats for the ordinary case (a finite difference, a
    positive bound, no underflow of the scale factor): the same IEEE operations in the same order
    as its numpy path and :func:`~we_common.geometry.clamp_norm`'s (``math.hypot`` norms,
    ``math.nextafter`` nudges), so the same result; :data:`_TARGET` for the target itself, None
    where the numpy path must decide."""
    delta = [t - p for t, p in zip(target, previous, strict=True)]
    norm = math.hypot(*delta)
    if norm <= max_change:
        return _TARGET
    if not (math.isfinite(norm) and max_change > 0.0):
        return None
    factor = max_change / norm
    if factor < _SMALLEST_NORMAL:
        return None
    step = [d * factor for d in delta]
    for _ in range(_MAX_NUDGES):  # clamp_norm's nudge inside the bound
        if math.hypot(*step) <= max_change:
            break
        step = [math.nextafter(d, 0.0) for d in step]
    else:
        step = [0.0] * len(step)
    command = [p + d for p, d in zip(previous, step, strict=True)]
    for _ in range(_MAX_NUDGES):
        if math.hypot(*[c - p for c, p in zip(command, previous, strict=True)]) <= max_change:
            return command
        command = [math.nextafter(c, p) for c, p in zip(command, previous, strict=True)]
    return list(previous)


def limit_change(previous: npt.ArrayLike, target: npt.ArrayLike, max_change: float) -> FloatArray:
    """``target``, or the point ``max_change`` away from ``previous`` on the way to it.

    The result ``c`` satisfies ``vector_norm(c - previous) <= max_change`` (as computed) for every
    finite ``previous``, ``target`` and ``max_change >= 0``; it equals ``target`` when the target
    is within reach, and otherwise lies on the segment from ``previous`` towards ``target``.
    Raises :class:`WEFilterError` for a non-finite ``previous`` or ``target``.
    """
    p = np.asarray(previous, dtype=np.float64)
    t = np.asarray(target, dtype=np.float64)
    if p.shape == t.shape and p.ndim == 1:
        fast = _limit_change_floats(p.tolist(), t.tolist(), max_change)
        if fast is not None:
            return t.copy() if fast is _TARGET else np.array(fast)
    with np.errstate(over="ignore", invalid="ignore"):
        delta = t - p
    try:
        if np.isfinite(delta).all():
            step = clamp_norm(delta, max_change)
            if step is delta:
                return t.copy()
        else:
            # The difference exceeds the largest float, so it is far beyond any finite
            # max_change; its halves cannot overflow and give the same direction.
            step = 2.0 * clamp_norm(0.5 * t - 0.5 * p, 0.5 * max_change)
    except ValueError as err:  # clamp_norm refuses a non-finite vector
        raise WEFilterError(
            f"limit_change needs finite vectors, got previous {p.tolist()}, target {t.tolist()}"
        ) from err
    with np.errstate(over="ignore", invalid="ignore"):
        command = p + step
        for _ in range(_MAX_NUDGES):
            moved = command - p
            if np.isfinite(moved).all() and vector_norm(moved) <= max_change:
                return command
            command = np.nextafter(command, p)
    return p.copy()


@dataclass(frozen=True, slots=True)
class RateLimits:
    """Acceleration limits of a twist: ``linear`` (m/s²) and ``angular`` (rad/s²), and jerk
    limits ``linear_jerk`` (m/s³) and ``angular_jerk`` (rad/s³); 0 turns a limit off. A jerk limit
    acts only on a part whose acceleration is limited.

    Raises :class:`WEFilterError` for a negative or non-finite limit, or a jerk limit on a part
    without an acceleration limit.
    """

    linear: float = 0.0
    angular: float = 0.0
    linear_jerk: float = 0.0
    angular_jerk: float = 0.0

    def __post_init__(self) -> None:
        for name in ("linear", "angular", "linear_jerk", "angular_jerk"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise WEFilterError(f"rate limit {name}={value!r} must be a finite number >= 0")
        for name in ("linear", "angular"):
            if getattr(self, f"{name}_jerk") > 0.0 and getattr(self, name) == 0.0:
                raise WEFilterError(
                    f"rate limit {name}_jerk={getattr(self, f'{name}_jerk')!r} needs an "
                    f"acceleration limit: {name} is 0 (off)"
                )

    @property
    def enabled(self) -> bool:
        """True when at least one part is rate limited."""
        return self.linear > 0.0 or self.angular > 0.0

    def parts(self) -> tuple[tuple[slice, float, float], ...]:
        """``(slice, acceleration limit, jerk limit)`` of the linear and the angular part."""
        return (
            (slice(0, 3), self.linear, self.linear_jerk),
            (slice(3, 6), self.angular, self.angular_jerk),
        )

    def stop_time_s(self, twist: npt.ArrayLike, accel: npt.ArrayLike | None = None) -> float:
        """Time (s) a stop ramp from ``twist`` to zero takes at these limits: the largest over the
        parts of :func:`stop_time_part_s` (``‖v‖ / a`` without a jerk limit); a part without a
        limit stops at once (0 s). ``accel`` (default zero) is the acceleration (m/s², rad/s²)
        the twist was reached with: under a jerk limit it must first be taken back."""
        # In Python floats: math.hypot of each part is vector_norm's norm.
        vec = np.asarray(twist, dtype=np.float64).reshape(6).tolist()
        acc = None if accel is None else np.asarray(accel, dtype=np.float64).reshape(6).tolist()
        times = [0.0]
        for lo, limit, jerk in (
            (0, self.linear, self.linear_jerk),
            (3, self.angular, self.angular_jerk),
        ):
            if limit > 0.0:
                alpha = 0.0 if acc is None else math.hypot(*acc[lo : lo + 3])
                times.append(stop_time_part_s(math.hypot(*vec[lo : lo + 3]), limit, jerk, alpha))
        return max(times)

    def stop_time_ns(self, twist: npt.ArrayLike, accel: npt.ArrayLike | None = None) -> int:
        """:meth:`stop_time_s` in integer nanoseconds, rounded up (never shorter than the ramp)."""
        return math.ceil(self.stop_time_s(twist, accel) * 1e9)


def stop_time_part_s(
    speed: float, accel_limit: float, jerk_limit: float, accel: float = 0.0
) -> float:
    """Time (s) to stop from ``speed`` with acceleration limit ``a`` > 0 and jerk limit ``j``
    (0: none), starting at acceleration magnitude ``accel`` (taken, to be safe, as pointing
    along the motion).

    Without a jerk limit ``speed / a``. With one, from zero acceleration, the S-curve:
    ``v / a + a / j`` when ``v >= a² / j`` (the deceleration reaches ``a``), else
    ``2 sqrt(v / j)``. From an acceleration ``α`` along the motion, it first takes ``α / j`` to
    bring it to zero, during which the speed grows by ``α² / (2 j)``.
    """
    if jerk_limit <= 0.0:
        return speed / accel_limit
    alpha = min(accel, accel_limit)
    v = speed + alpha * alpha / (2.0 * jerk_limit)
    if v >= accel_limit * accel_limit / jerk_limit:
        scurve = v / accel_limit + accel_limit / jerk_limit
    else:
        scurve = 2.0 * math.sqrt(v / jerk_limit)
    return alpha / jerk_limit + scurve


def jerk_limited_change(
    previous: FloatArray, accel: FloatArray, target: FloatArray, accel_limit: float,
    jerk_limit: float, dt: float,
) -> FloatArray:  # fmt: skip
    """The next velocity from ``previous`` towards ``target`` over ``dt`` (s), when the previous
    step's acceleration was ``accel``: the new acceleration ``a_k`` keeps
    ``‖a_k‖ <= accel_limit`` and ``‖a_k - accel‖ <= jerk_limit · dt``.

    It points at the target when the jerk bound allows it (a stop then stays on its straight
    line), with the largest magnitude ``s`` from which the rest of the change can still be braked
    at the jerk limit without overshoot: ``s² / (2 j) + s · dt <= ‖target - previous‖``. A step
    that reaches the target ends on it exactly. Where the jerk bound cannot point it at the
    target (an acceleration across the direction of the change), the acceleration turns
    towards it by ``jerk_limit · dt``.
    """
    if dt <= 0.0:
        return previous.copy()
    if (previous == target).all():
        return target.copy()  # at the target it stays: the acceleration ends
    error = target - previous
    distance = vector_norm(error)
    step_jerk = jerk_limit * dt
    # Largest braking-safe magnitude towards the target (positive root of the condition above).
    wanted = min(
        accel_limit, -step_jerk + math.sqrt(step_jerk * step_jerk + 2.0 * jerk_limit * distance)
    )
    if distance > 0.0:
        direction = error / distance
        along = float(accel @ direction)
        across = vector_norm(accel - along * direction)
        if across <= step_jerk:
            reach = math.sqrt(max(step_jerk * step_jerk - across * across, 0.0))
            low, high = along - reach, min(along + reach, accel_limit)
            size = min(max(wanted, low), high)
            # The last step: it lands on the target with an acceleration the next step can end.
            if low <= distance / dt <= min(high, step_jerk):
                return target.copy()
            return previous + (size * dt) * direction
        desired = direction * wanted
    else:
        desired = np.zeros_like(accel)  # pragma: no cover (the target was returned above)
    new_accel = clamp_norm(limit_change(accel, desired, step_jerk), accel_limit)
    return previous + new_accel * dt


@dataclass(frozen=True, slots=True)
class LimitedCommand:
    """One step of :class:`TwistRateLimiter`: the command to send, whether the limit changed it
    (``limited``: the command is not the target), and the acceleration sending it means
    (``accel``, the limiter's part; None where no limiter proposed it)."""

    command: FloatArray
    limited: bool
    accel: FloatArray | None = None


class TwistRateLimiter:
    """Bounds the change of a twist command per step (module docstring); remembers the last one.

    ``limits`` may be replaced at any time (a parameter change); the remembered command and time
    are kept, so that turning the limit on while the arm moves starts from what it was sent.
    """

    def __init__(self, limits: RateLimits, max_step_s: float = MAX_STEP_S) -> None:
        if not (math.isfinite(max_step_s) and max_step_s > 0.0):
            raise WEFilterError(f"max_step_s={max_step_s!r} must be a finite number > 0")
        self.limits = limits
        self._max_step_ns = round(max_step_s * 1e9)
        self.reset()

    def reset(self) -> None:
        """Back to rest: the last command is zero and there is no previous time."""
        self._command: FloatArray = np.zeros(6)
        self._accel: FloatArray = np.zeros(6)
        self._time_ns: int | None = None
        self._accel_memo: tuple[Any, ...] | None = None
        self._stop_memo: tuple[Any, ...] | None = None

    @property
    def command(self) -> FloatArray:
        """The last command sent (a copy; zeros before the first)."""
        return self._command.copy()

    @property
    def accel(self) -> FloatArray:
        """The acceleration of the last step (m/s², rad/s²; a copy; zeros at rest): the change of
        the command over the step's interval :meth:`step_s`, each part within its limit; the
        jerk limit bounds its change."""
        return self._accel.copy()

    @property
    def time_ns(self) -> int | None:
        """When the last command was sent (None before the first)."""
        return self._time_ns

    def step_s(self, now_ns: int) -> float:
        """The interval ``min(dt, MAX_STEP_S)`` (s) the next step at ``now_ns`` may use."""
        if self._time_ns is None:
            return self._max_step_ns / 1e9
        return min(max(now_ns - self._time_ns, 0), self._max_step_ns) / 1e9

    def propose(self, target: npt.ArrayLike, now_ns: int) -> LimitedCommand:
        """The command :meth:`step` would send at ``now_ns`` for ``target``, remembering nothing
        (the caller decides whether to send it, then records what it sent)."""
        goal = np.asarray(target, dtype=np.float64).reshape(6)
        dt = self.step_s(now_ns)
        accel = self._accel_before(now_ns)
        parts = []
        for part, limit, jerk in self.limits.parts():
            if limit > 0.0 and jerk > 0.0:
                parts.append(
                    jerk_limited_change(
                        self._command[part], accel[part], goal[part], limit, jerk, dt
                    )
                )
            elif limit > 0.0:
                parts.append(limit_change(self._command[part], goal[part], limit * dt))
            else:
                parts.append(goal[part].copy())
        command = np.concatenate(parts)
        return LimitedCommand(
            command, bool((command != goal).any()), self._accel_of(command, now_ns)
        )

    def _accel_before(self, now_ns: int) -> FloatArray:
        """The acceleration the step at ``now_ns`` starts from: the last step's, or zero after a
        silence longer than :data:`MAX_STEP_S` (the command was held: the arm is not
        accelerating)."""
        if self._time_ns is None or now_ns - self._time_ns > self._max_step_ns:
            return np.zeros(6)
        return self._accel

    def _accel_of(self, command: FloatArray, now_ns: int) -> FloatArray:
        """The acceleration of sending ``command`` at ``now_ns``: its change over
        :meth:`step_s`, each part clamped to its acceleration limit (a velocity clamp or a
        deadline's zero may step further); unchanged for a step of no time (a clock that went
        back)."""
        sent = tuple(np.asarray(command, dtype=np.float64).reshape(6).tolist())
        # propose() and then record() of the command proposed ask twice: one answer, kept until
        # the reference (the last command, replaced by every record) or the limits change.
        memo = self._accel_memo
        if (
            memo is not None
            and memo[0] is self._command
            and memo[1] is self.limits
            and memo[2] == now_ns
            and memo[3] == sent
        ):
            return memo[4].copy()
        dt = self.step_s(now_ns)
        if dt <= 0.0:
            return self._accel.copy()
        # In Python floats (the same IEEE operations as numpy's, no warning to silence): a
        # non-finite component (an overflow) counts 0, a part within its limit is kept.
        values = [(c - p) / dt for c, p in zip(sent, self._command.tolist(), strict=True)]
        values = [a if math.isfinite(a) else 0.0 for a in values]
        accel = np.array(values)
        for part, limit, _ in self.limits.parts():
            if limit > 0.0 and not math.hypot(*values[part]) <= limit:
                accel[part] = clamp_norm(accel[part], limit)
        self._accel_memo = (self._command, self.limits, now_ns, sent, accel)
        return accel.copy()

    def step(self, target: npt.ArrayLike, now_ns: int) -> LimitedCommand:
        """The command to send at ``now_ns`` for ``target`` (a finite ``(6,)`` twist), remembered
        as sent."""
        proposed = self.propose(target, now_ns)
        self.record(proposed.command, now_ns)
        return proposed

    def record(self, command: npt.ArrayLike, now_ns: int) -> None:
        """Remember ``command`` as sent at ``now_ns`` (when the caller sent something else than
        :meth:`step` gave: a velocity clamp, a stop deadline)."""
        sent = np.array(command, dtype=np.float64).reshape(6)
        self._accel = self._accel_of(sent, now_ns)
        self._command = sent
        self._time_ns = int(now_ns)

    def stop_time_ns(
        self, command: npt.ArrayLike | None = None, accel: npt.ArrayLike | None = None
    ) -> int:
        """Time (ns, rounded up) a stop ramp takes at the current limits from ``command``
        reached with ``accel`` (default: the last command sent and its acceleration; a
        ``command`` without ``accel``: from zero acceleration)."""
        if command is None:
            command, accel = self._command, self._accel
        # The step's early-stop test and the next deadline ask for the same stop: one answer.
        key = (
            self.limits,
            tuple(np.asarray(command, dtype=np.float64).reshape(6).tolist()),
            None
            if accel is None
            else tuple(np.asarray(accel, dtype=np.float64).reshape(6).tolist()),
        )
        memo = self._stop_memo
        if memo is not None and memo[0] is key[0] and memo[1:3] == key[1:]:
            return memo[3]
        stop_ns = self.limits.stop_time_ns(command, accel)
        self._stop_memo = (*key, stop_ns)
        return stop_ns
