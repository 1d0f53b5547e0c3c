"""The WE-Filter (work-energy filter) of Bowman & Zhang, solved in closed form.

Symbols follow the paper. Per degree of freedom (DOF) and per time step:

* ``h``, ``r``: this step's human (operator) and robot (planner) actions, ``u_H`` and ``u_R``;
* ``h0``, ``r0``, ``c0``: the previous step's human action, robot action and applied command
  (all zero at start and after :meth:`WEFilter.reset`);
* ``c``: the applied command ``u_con``;
* ``m_R``, ``m_H``: the robot's and the human's virtual masses (kg, only scale the effort);
* ``e_b``: the bound on the coefficient of restitution (dimensionless, paper default 1);
* ``tol``: the tolerance added to the magnitude of the Eq. 2 denominator, in the unit of the DOF
  (m/s for linear velocity, rad/s for angular velocity, m/s for the gripper).

Units and frame: the action vector is ``[vx, vy, vz, wx, wy, wz, g]`` in the robot base frame
``panda_link0`` (see docs/conventions.md); nothing here depends on the frame, every DOF is filtered
independently.

Equations
---------
Relative disagreement (coefficient of restitution), Eq. 2, with the tolerance added to the
magnitude of the denominator (``s`` is the sign of ``r0 - h0``, taken as +1 at 0)::

    e_R = (h - r) / ((r0 - h0) + s*tol)                                      (Eq. 2)
    e_c = (h - c) / ((c0 - h0) + s'*tol),   s' = sign(c0 - h0), +1 at 0     (Eq. 2, for c)

Effort (work-energy of the two-mass impact), Eq. 3::

    W_c = m_R/2 (c0^2 - c^2) + m_H/2 (h0^2 - h^2)                            (Eq. 3)

Acceptance, Eq. 5: a component is accepted outright when ``|e_R| < e_b`` (and, when bounds ``U``
are given, ``h`` lies within ``U``); then ``c = h``.

Replacement, Eq. 6: otherwise ``c = argmax W_c`` over ``c`` between ``h`` and ``r`` subject to
``|e_c| <= e_b`` and ``c`` in ``U``.

Closed form of Eq. 6 (proof)
----------------------------
1. *Objective.* With the previous-step state fixed, ``W_c(c) = K - m_R/2 c^2`` where
   ``K = m_R/2 c0^2 + m_H/2 (h0^2 - h^2)`` does not depend on ``c``. Since ``m_R > 0``, ``W_c`` is
   strictly decreasing in ``|c|``: maximising ``W_c`` is minimising ``|c|`` over the feasible set,
   and the argmax is the feasible point closest to zero (unique, because the feasible set is an
   interval and ``|c|`` is strictly convex around its minimum on an interval).
2. *The restitution constraint is an interval around h.* The denominator of ``e_c`` is
   ``(c0 - h0) + s'*tol`` with ``s'`` the sign of ``c0 - h0``, so both terms have the same sign and
   its magnitude is ``|c0 - h0| + tol``. Hence ``|e_c| <= e_b`` iff
   ``|h - c| <= rho``, ``rho = e_b (|c0 - h0| + tol)`` (no division, also valid when ``rho = 0``).
3. *Feasible set without U.* ``F = [min(h, r), max(h, r)] ∩ [h - rho, h + rho]``. Both intervals
   contain ``h``, so ``F`` is the segment from ``h`` to ``p = h + clip(r - h, -rho, rho)``: it is
   never empty. The point of a closed interval ``[a, b]`` closest to zero is ``clip(0, a, b)``.
4. *Bounds U = [l, u] with l <= 0 <= u* (the constructor enforces that zero is admissible, so that
   the robot can always stop). If ``F ∩ U`` is not empty, its point closest to zero is
   ``clip(clip(0, a, b), l, u)``: if ``0 ∈ F`` both sides are 0; if ``F`` lies above zero the
   inner clip is ``a`` and the outer clip keeps it (``l <= 0 < a <= u`` since the intersection is
   not empty); symmetrically below zero.
   *When U excludes the whole of F* (``F`` lies entirely beyond ``u`` or below ``l``), no point
   satisfies every constraint. ``U`` is taken as the hard actuator limit and wins: the same formula
   returns the bound on the human's side (``u`` or ``l``), the admissible point nearest to ``F``;
   its ``|e_c|`` then exceeds ``e_b`` and the reported ``e_c`` shows by how much.
   The component is never reported as accepted when ``h`` lies outside ``U``.

Consequences (tested in test_core.py)
-------------------------------------
* ``h ∈ F``, so the minimiser ``c`` of ``|c|`` lies between 0 and ``h``: the output **never
  reverses the human's sign** (``c*h >= 0``) and **never exceeds the human's magnitude**
  (``|c| <= |h|``). Opposite human and robot actions (``h*r < 0``) with enough slack give ``c = 0``.
* ``m_H`` only enters ``K``: it changes the reported effort, **never the command**. ``m_R`` only
  needs to be positive; its value scales the effort and never changes the command either.
* **Drift.** The deviation ``d = |h - c|`` obeys ``d <= e_b (d0 + tol)`` with ``d0 = |h0 - c0|``,
  and ``d = 0`` when accepted. With ``tol = 0``, once a component is accepted (``d0 = 0``) its
  deviation from ``h`` stays 0 forever (and at start, since everything starts at zero). For
  ``e_b <= 1`` the deviation grows by at most ``e_b*tol`` per step, so ``tol`` sets how fast the
  command may drift away from the operator.

Default tolerance
-----------------
``DEFAULT_TOLERANCE = 0.01`` (m/s for linear DOF, rad/s for angular DOF, m/s for the gripper).
Two roles fix its scale. (a) When operator and planner agreed on the previous step
(``r0 ≈ h0``), Eq. 5 accepts the operator only if ``|h - r| < e_b*tol``: ``tol`` is the
disagreement that counts as noise, and 1 cm/s (0.01 rad/s) is the order of the velocity noise of a
smoothed camera hand track at 30 Hz and of a servo deadband. (b) With ``e_b = 1`` the command may
drift from the operator by at most ``tol`` per step: 0.01 per step is 0.3 m/s per second at 30 Hz,
so the filter reaches a typical 0.1 m/s disagreement in about a third of a second, fast enough to
correct an aggressive motion yet slow enough that a single noisy frame moves the command by at most
1 cm/s away from the operator. ``tol = 0`` turns the filter into a pass-through once a
component has been accepted; ``tol`` much above the action scale accepts nearly everything.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from we_filter.errors import WEFilterError

try:  # the clip ufunc itself: np.clip's Python wrapper costs more than Eq. 6 on 7 DOF
    from numpy._core.umath import clip as _clip  # numpy >= 2
except ImportError:
    from numpy.core.umath import clip as _clip

__all__ = [
    "DEFAULT_DOF",
    "DEFAULT_E_BOUND",
    "DEFAULT_M_H",
    "DEFAULT_M_R",
    "DEFAULT_TOLERANCE",
    "FilterResult",
    "WEFilter",
    "relative_disagreement",
    "work_energy",
]

DEFAULT_TOLERANCE: float = 0.01
"""Default tolerance (m/s, rad/s); see the module docstring for the justification."""

DEFAULT_DOF: int = 7
"""Components of the default action: a twist (6) and the gripper opening velocity."""

DEFAULT_M_R: float = 0.5
"""Default robot mass m_R of the impact model (kg), of every filter, the node and the figures."""

DEFAULT_M_H: float = 0.5
"""Default human (operator) mass m_H of the impact model (effort only)."""

DEFAULT_E_BOUND: float = 1.0
"""Default bound e_b on the coefficient of restitution e_R of an admissible human action."""

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
_FLOAT64 = np.dtype(np.float64)
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class FilterResult:
    """One step of a filter; every array is shaped like ``u_h``: ``(dof,)`` or ``(B, dof)``.

    Attributes:
        u_con: applied command ``c`` (m/s, rad/s), the filter's output.
        accepted: per-DOF bool; True where the human's component was accepted as is.
        e_r: relative disagreement of human and robot ``e_R`` (Eq. 2), dimensionless.
        e_c: relative disagreement of human and command ``e_c`` (Eq. 2 with c), dimensionless.
        effort: work-energy ``W_c`` (Eq. 3) per DOF, in kg·(unit)^2, e.g. J for m/s.
    """

    u_con: FloatArray
    accepted: BoolArray
    e_r: FloatArray
    e_c: FloatArray
    effort: FloatArray

    @classmethod
    def _of(
        cls,
        u_con: FloatArray,
        accepted: BoolArray,
        e_r: FloatArray,
        e_c: FloatArray,
        effort: FloatArray,
    ) -> FilterResult:
        # The frozen __init__ makes five object.__setattr__ calls, 5% of a 7-DOF step; filters
        # build their results through this equivalent shortcut.
        res = object.__new__(cls)
        res.__dict__.update(u_con=u_con, accepted=accepted, e_r=e_r, e_c=e_c, effort=effort)
        return res


def _signed_denominator(diff: FloatArray, tol: FloatArray) -> FloatArray:
    # Eq. 2 denominator: tol is added to the magnitude, with the sign of diff (+1 at 0, also -0.0).
    return np.where(diff < 0.0, diff - tol, diff + tol)


def relative_disagreement(
    h: FloatArray, x: FloatArray, h0: FloatArray, x0: FloatArray, tol: FloatArray
) -> FloatArray:
    """Eq. 2: ``e = (h - x) / ((x0 - h0) + s*tol)``, ``s = sign(x0 - h0)`` (+1 at 0).

    With ``x = r`` this is ``e_R``, with ``x = c`` it is ``e_c``. A zero denominator (only possible
    with ``tol = 0``) gives 0 when ``h == x`` and ``±inf`` otherwise, so that ``|e| < e_b`` keeps
    its meaning.
    """
    num = h - x
    den = _signed_denominator(x0 - h0, tol)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = num / den
    # 0/0 is the only NaN source for finite inputs: no disagreement at all.
    return np.where(np.isnan(e), 0.0, e)


def work_energy(
    c: FloatArray, h: FloatArray, c0: FloatArray, h0: FloatArray, m_r: float, m_h: float
) -> FloatArray:
    """Eq. 3: ``W_c = m_R/2 (c0^2 - c^2) + m_H/2 (h0^2 - h^2)`` per DOF."""
    return 0.5 * m_r * (c0 * c0 - c * c) + 0.5 * m_h * (h0 * h0 - h * h)  # Eq. 3


def _positive_int(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < 1:
        raise WEFilterError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _finite_scalar(name: str, value: object, *, minimum: float, strict: bool) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as err:
        raise WEFilterError(f"{name} must be a number, got {value!r}") from err
    bad = (x <= minimum) if strict else (x < minimum)
    if not math.isfinite(x) or bad:
        relation = ">" if strict else ">="
        raise WEFilterError(f"{name} must be finite and {relation} {minimum:g}, got {value!r}")
    return x


def _per_dof(name: str, value: object, dof: int) -> FloatArray:
    """A scalar or a ``(dof,)`` array as a read-only float ``(dof,)`` array (NaN rejected)."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise WEFilterError(
            f"{name} must be a number or a sequence of {dof}, got {value!r}"
        ) from err
    if arr.ndim == 0:
        arr = np.full(dof, float(arr))
    if arr.shape != (dof,):
        raise WEFilterError(
            f"{name} must be a scalar or have shape ({dof},), got shape {arr.shape}"
        )
    if np.isnan(arr).any():
        raise WEFilterError(f"{name} must not contain NaN, got {value!r}")
    arr += 0.0  # -0.0 -> +0.0, so that copysign in Eq. 2 sees +0 (see _StatefulFilter._array)
    arr.setflags(write=False)
    return arr


def _tolerance(value: object, dof: int, name: str = "tolerance") -> FloatArray:
    """A scalar or ``(dof,)`` tolerance (m/s, rad/s), finite and >= 0 in every DOF."""
    tol = _per_dof(name, value, dof)
    if not np.isfinite(tol).all() or (tol < 0.0).any():
        raise WEFilterError(f"{name} must be finite and >= 0 for every DOF, got {value!r}")
    return tol


def _bounds(value: object, dof: int) -> tuple[FloatArray, FloatArray] | None:
    """``None`` or a pair ``(lower, upper)``, each a scalar or ``(dof,)``; zero must be inside."""
    if value is None:
        return None
    if not isinstance(value, Sequence | np.ndarray) or len(value) != 2:
        raise WEFilterError(
            f"bounds must be None or a pair (lower, upper) of scalars or ({dof},) arrays, "
            f"got {value!r}"
        )
    lower = _per_dof("bounds lower", value[0], dof)
    upper = _per_dof("bounds upper", value[1], dof)
    if (lower > 0.0).any() or (upper < 0.0).any():
        raise WEFilterError(
            "bounds must contain zero in every DOF (lower <= 0 <= upper) so that the robot can "
            f"always stop, got lower={lower.tolist()}, upper={upper.tolist()}"
        )
    return lower, upper


class _StatefulFilter:
    """Shared machinery of every filter: input checks and the previous-step state h0, r0, c0.

    The state starts as zeros whose shape is taken from the first step (``(dof,)`` or
    ``(B, dof)``); a later step with another shape is refused until :meth:`reset`.
    Diagnostics of every filter are the WE quantities of its output (Eq. 2 and Eq. 3), so that
    baselines can be compared with the WE-Filter on the same plots.

    Besides ``h0, r0, c0`` the state keeps what the next step needs of them, computed once:
    ``D0 = [r0 - h0, c0 - h0]`` stacked (the Eq. 2 differences, so that both denominators take one
    ufunc call) and ``E0 = m_R/2 c0^2 + m_H/2 h0^2`` (the Eq. 3 energy before the impact).
    """

    def __init__(self, dof: int, *, m_r: float, m_h: float, tolerance: float | ArrayLike) -> None:
        self.dof: int = _positive_int("dof", dof)
        self.m_r: float = _finite_scalar("m_r", m_r, minimum=0.0, strict=True)
        self.m_h: float = _finite_scalar("m_h", m_h, minimum=0.0, strict=False)
        self.tolerance: FloatArray = _tolerance(tolerance, self.dof)
        self._tol_positive: bool = bool((self.tolerance > 0.0).all())
        # Per-DOF constant arrays: array-array ufuncs are cheaper than array-scalar ones.
        self._zero: FloatArray = np.zeros(self.dof)
        self._tol2: FloatArray = np.array([self.tolerance, self.tolerance])  # shaped like D0
        self._tol_list: list[float] = self.tolerance.tolist()
        self._k_r, self._k_h = 0.5 * self.m_r, 0.5 * self.m_h  # the Eq. 3 factors, as floats
        self._dof_shape: tuple[int] = (self.dof,)
        self._half_m_r: FloatArray = np.full(self.dof, 0.5 * self.m_r)
        self._half_m_h: FloatArray = np.full(self.dof, 0.5 * self.m_h)
        self._equal_masses: bool = self.m_r == self.m_h
        self.reset()

    def reset(self) -> None:
        """Previous-step state (h0, r0, c0) back to zero; the next step may set a new batch size."""
        self._shape: tuple[int, ...] | None = None
        self._h0 = self._r0 = self._c0 = self._E0 = self._zero
        self._D0: FloatArray = np.zeros((2, self.dof))  # [r0 - h0, c0 - h0]
        # The same per DOF as floats, for WEFilter's DOF-by-DOF path: (r0 - h0, c0 - h0, E0).
        self._prev: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * self.dof
        self._one_session = self._tol_positive  # that path applies (see WEFilter.step)

    @property
    def state(self) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        """Copies of ``(h0, r0, c0)``, or None before the first step (all zero)."""
        if self._shape is None:
            return None
        h0, r0, c0 = (np.array(x, dtype=np.float64) for x in (self._h0, self._r0, self._c0))
        return h0, r0, c0

    def _array(self, name: str, value: ArrayLike) -> FloatArray:
        """``value`` as a new float array ``(dof,)`` or ``(B, dof)``, finite, with -0.0 as +0.0.

        A fresh array, because the caller may reuse its buffer; ``+ 0.0`` turns -0.0 into +0.0 so
        that no difference of inputs is -0.0 and copysign gives ``s = +1`` at 0 (Eq. 2).
        """
        if (
            type(value) is np.ndarray
            and value.dtype == np.float64
            and value.shape == self._dof_shape
        ):
            arr = value + self._zero  # the common case of one session, in one ufunc call
        else:
            try:
                arr = np.array(value, dtype=np.float64)
            except (TypeError, ValueError) as err:
                raise WEFilterError(f"{name} must be numeric, got {value!r}") from err
            shape = arr.shape
            if not (
                (len(shape) == 1 and shape[0] == self.dof)
                or (len(shape) == 2 and shape[1] == self.dof and shape[0] >= 1)
            ):
                raise WEFilterError(
                    f"{name} must have shape ({self.dof},) or (B, {self.dof}) with B >= 1, "
                    f"got shape {shape}"
                )
            arr += self._zero
        # NaN*0 and inf*0 are NaN: one dot product checks a single session's finiteness.
        if arr.ndim == 1 and not math.isnan(arr.dot(self._zero)):
            return arr
        finite = np.isfinite(arr)
        if finite.all():
            return arr
        where = tuple(int(k) for k in np.argwhere(~finite)[0])
        raise WEFilterError(
            f"{name} must be finite (no NaN or inf), got {arr[where]} at index {where}"
            + (f" of {arr.tolist()}" if arr.ndim == 1 else "")
        )

    def _inputs(self, u_h: ArrayLike, u_r: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Checked ``h, r`` and the stacked Eq. 2 denominators ``[den_R, den_c]`` of this step."""
        h, r = self._checked(u_h, u_r)
        return h, r, self._denominators()

    def _checked(self, u_h: ArrayLike, u_r: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``h, r`` as new finite float arrays of the session's shape (else WEFilterError)."""
        h = self._array("u_h", u_h)
        r = self._array("u_r", u_r)
        if h.shape != r.shape:
            raise WEFilterError(f"u_h shape {h.shape} and u_r shape {r.shape} differ")
        if self._shape is not None and self._shape != h.shape:
            raise WEFilterError(
                f"input shape {h.shape} differs from the session's shape {self._shape}; "
                "call reset() before changing the batch size"
            )
        return h, r

    def _denominators(self) -> FloatArray:
        """The Eq. 2 denominators ``[den_R, den_c]`` of this step, stacked like ``D0``."""
        # tol added to the magnitude of r0 - h0 and c0 - h0, with their sign (+1 at +0.0; no
        # stored difference is -0.0, inputs are normalised).
        D0 = self._D0
        tol = self._tol2 if D0.ndim == 2 else self.tolerance  # same shape: no broadcasting
        return D0 + np.copysign(tol, D0)

    def _finish(
        self,
        h: FloatArray,
        r: FloatArray,
        c: FloatArray,
        accepted: BoolArray,
        den: FloatArray,
        e_r: FloatArray | None = None,
    ) -> FilterResult:
        """WE diagnostics of the command ``c``, then commit the state (only on success)."""
        if e_r is None:
            e_r = self._ratio(h - r, den[0])  # Eq. 2
        e_c = (h - c) / den[1] if self._tol_positive else self._ratio(h - c, den[1])  # Eq. 2, c
        if self._equal_masses:  # one product less (the default masses are equal)
            E = self._half_m_r * (c * c + h * h)
        else:
            E = self._half_m_r * (c * c) + self._half_m_h * (h * h)
        effort = self._E0 - E  # Eq. 3: W_c = m_R/2 (c0^2 - c^2) + m_H/2 (h0^2 - h^2)
        D = np.empty((2, *h.shape))
        np.subtract(r, h, out=D[0])
        np.subtract(c, h, out=D[1])
        self._shape = h.shape
        self._one_session = self._tol_positive and h.shape == self._dof_shape
        self._h0, self._r0, self._c0, self._D0, self._E0 = h, r, c, D, E
        return FilterResult._of(c.copy(), accepted, e_r, e_c, effort)

    def _ratio(self, num: FloatArray, den: FloatArray) -> FloatArray:
        """Eq. 2 ``num / den``; 0/0 (only possible with tol = 0) read as no disagreement."""
        if self._tol_positive:
            return num / den
        with np.errstate(divide="ignore", invalid="ignore"):
            e = num / den
        return np.where(np.isnan(e), 0.0, e)


class WEFilter(_StatefulFilter):
    """The WE-Filter: Eq. 5 acceptance, Eq. 6 replacement in closed form (module docstring).

    Args:
        dof: number of degrees of freedom (7 for ``[vx, vy, vz, wx, wy, wz, g]``).
        m_r: robot virtual mass ``m_R`` (kg, > 0). Scales the effort only.
        m_h: human virtual mass ``m_H`` (kg, >= 0). Scales the effort only.
        e_bound: bound ``e_b`` on the coefficient of restitution (>= 0; the paper uses 1).
        tolerance: ``tol`` (>= 0), a scalar or one per DOF, in the DOF's unit (m/s, rad/s).
        bounds: ``None`` or ``(lower, upper)``, each a scalar or one per DOF, the admissible set
            ``U`` of the command; zero must be admissible in every DOF.

    ``step`` takes ``(dof,)`` arrays for one session or ``(B, dof)`` arrays for B independent
    sessions filtered at once (offline evaluation); the state keeps that shape until ``reset()``.
    Bad configuration or input raises :class:`WEFilterError`; a refused step changes no state.
    """

    def __init__(
        self,
        dof: int = DEFAULT_DOF,
        m_r: float = DEFAULT_M_R,
        m_h: float = DEFAULT_M_H,
        e_bound: float = DEFAULT_E_BOUND,
        tolerance: float | ArrayLike = DEFAULT_TOLERANCE,
        bounds: tuple[float | ArrayLike, float | ArrayLike] | None = None,
    ) -> None:
        super().__init__(dof, m_r=m_r, m_h=m_h, tolerance=tolerance)
        self.e_bound: float = _finite_scalar("e_bound", e_bound, minimum=0.0, strict=False)
        self.bounds: tuple[FloatArray, FloatArray] | None = _bounds(bounds, self.dof)
        self._bound_lists: tuple[list[float], list[float]] | tuple[None, None] = (
            (None, None)
            if self.bounds is None
            else (self.bounds[0].tolist(), self.bounds[1].tolist())
        )
        self._e_b: FloatArray = np.full(self.dof, self.e_bound)

    def __repr__(self) -> str:
        return (
            f"WEFilter(dof={self.dof}, m_r={self.m_r}, m_h={self.m_h}, e_bound={self.e_bound}, "
            f"tolerance={self.tolerance.tolist()}, bounds="
            f"{None if self.bounds is None else tuple(b.tolist() for b in self.bounds)})"
        )

    def step(
        self, u_h: ArrayLike, u_r: ArrayLike, *, grad: ArrayLike | None = None
    ) -> FilterResult:
        """Filter one step: human action ``u_h`` and robot action ``u_r`` -> :class:`FilterResult`.

        ``grad`` (a task-cost gradient, used by :class:`~we_filter.baselines.MIGFilter`) is
        accepted so that every filter has the same ``step`` signature, and ignored.
        """
        if (
            self._one_session
            and type(u_h) is np.ndarray
            and type(u_r) is np.ndarray
            and u_h.dtype is _FLOAT64
            and u_r.dtype is _FLOAT64
            and u_h.shape == self._dof_shape
            and u_r.shape == self._dof_shape
            # NaN*0 and inf*0 are NaN: one sum of two dot products checks both for finiteness
            and not math.isnan(u_h.dot(self._zero) + u_r.dot(self._zero))
        ):
            return self._step_dof_by_dof(u_h, u_r)
        h, r = self._checked(u_h, u_r)
        if self._one_session and h.ndim == 1:
            return self._step_dof_by_dof(h, r)
        den = self._denominators()
        hr = h - r
        # Eq. 2: e_R = (h - r) / ((r0 - h0) + s*tol)
        e_r = hr / den[0] if self._tol_positive else self._ratio(hr, den[0])
        accepted = np.abs(e_r) < self._e_b  # Eq. 5
        # |e_c| <= e_b  <=>  |h - c| <= rho = e_b (|c0 - h0| + tol) = e_b |den_c|  (Eq. 6)
        rho = np.abs(den[1]) if self.e_bound == 1.0 else self._e_b * np.abs(den[1])
        p = h - _clip(hr, -rho, rho)  # far end of F = [h, r] ∩ [h - rho, h + rho]
        c = _clip(self._zero, np.minimum(h, p), np.maximum(h, p))  # Eq. 6: the point of F nearest 0
        if self.bounds is not None:
            lower, upper = self.bounds
            c = _clip(c, lower, upper)  # U wins when F ∩ U is empty
            accepted &= (h >= lower) & (h <= upper)
        np.copyto(c, h, where=accepted)  # Eq. 5: accepted components keep h
        return self._finish(h, r, c, accepted, den, e_r=e_r)

    def _step_dof_by_dof(self, u_h: FloatArray, u_r: FloatArray) -> FilterResult:
        """One session's step (finite ``(dof,)`` inputs, ``tol > 0``), DOF by DOF in Python
        floats, as the paper writes it.

        The same IEEE operations in the same order as the vectorised path of :meth:`step`, so the
        results are identical (test_core checks it) wherever no difference of inputs overflows
        (|x| < 8.9e307; beyond, NaN may propagate differently); for one 7-DOF session this costs
        about half of the ~25 numpy calls of that path, each dearer than the arithmetic it does.
        The comparisons here pick the same values as the path's min/max/clip calls, and no value
        is ever -0.0 (``+ 0.0`` normalises the inputs, tol > 0), so no signed zero can differ.
        """
        e_b, k_r, k_h, equal = self.e_bound, self._k_r, self._k_h, self._equal_masses
        lower, upper = self._bound_lists
        rows = []
        for i, (h, r, tol, (d_r0, d_c0, E0)) in enumerate(
            zip(u_h.tolist(), u_r.tolist(), self._tol_list, self._prev, strict=True)
        ):
            h += 0.0  # -0.0 -> +0.0 (see _array)
            r += 0.0
            den_r = d_r0 + tol if d_r0 >= 0.0 else d_r0 - tol  # Eq. 2 denominators, s = +1 at 0
            den_c = d_c0 + tol if d_c0 >= 0.0 else d_c0 - tol
            hr = h - r
            e_r = hr / den_r  # Eq. 2: e_R = (h - r) / ((r0 - h0) + s*tol)
            accepted = -e_b < e_r < e_b  # Eq. 5: |e_R| < e_b
            if lower is not None:
                accepted = accepted and lower[i] <= h <= upper[i]
            if accepted:
                c = h
            else:
                rho = e_b * (den_c if d_c0 >= 0.0 else -den_c)  # |e_c| <= e_b <=> |h - c| <= rho
                # F = [h, r] ∩ [h - rho, h + rho] is the segment from h to p (Eq. 6)
                p = h - (rho if hr > rho else -rho if hr < -rho else hr)
                # Eq. 6: the point of F = [lo, hi] nearest 0 (lo if lo > 0, hi if hi < 0, else 0)
                if h <= p:
                    c = h if h > 0.0 else p if p < 0.0 else 0.0
                else:
                    c = p if p > 0.0 else h if h < 0.0 else 0.0
                if lower is not None:  # U wins when F ∩ U is empty
                    c = lower[i] if c < lower[i] else upper[i] if c > upper[i] else c
            E = k_r * (c * c + h * h) if equal else k_r * (c * c) + k_h * (h * h)
            e_c = (h - c) / den_c  # Eq. 2 with c
            # W_c = E0 - E is Eq. 3: m_R/2 (c0^2 - c^2) + m_H/2 (h0^2 - h^2)
            rows.append((c, e_r, e_c, E0 - E, accepted, h, r, (r - h, c - h, E)))
        c, e_r, e_c, effort, accepted, h, r, prev = zip(*rows, strict=True)
        self._shape = self._dof_shape
        self._h0, self._r0, self._c0, self._prev = h, r, c, list(prev)
        u_con, e_r, e_c, effort = np.array((c, e_r, e_c, effort))
        return FilterResult._of(u_con, np.array(accepted), e_r, e_c, effort)
