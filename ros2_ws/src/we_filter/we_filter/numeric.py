"""The WE-Filter with Eq. 6 solved by a numeric optimiser as the paper describes (``we_numeric``).

This is *a reading* of the paper's method, not the paper's code. The paper says Eq. 6 was solved
with a numeric optimiser, with the bounds "between u_H and u_R" and "the initial value set to
u_R"; it gives no tolerance in the denominator of ``e_c``. Written literally, per degree of
freedom (DOF) and per step, with the symbols of :mod:`we_filter.core` (``h = u_H``, ``r = u_R``,
``c = u_con``; ``h0``, ``r0``, ``c0`` the previous step's values)::

    accept c = h           if |e_R| < e_b                                     (Eq. 5)
    otherwise  c = argmax_x W_c(x)                                             (Eq. 6)
               subject to  min(h, r) <= x <= max(h, r),  -e_b <= e_c(x) <= e_b
    e_c(x) = (h - x) / ((c0 - h0) + s'*epsilon),  s' = sign(c0 - h0), +1 at 0  (Eq. 4)
    W_c(x) = m_R/2 (c0^2 - x^2) + m_H/2 (h0^2 - h^2)                          (Eq. 3)

solved by ``scipy.optimize.minimize(-W_c, x0=r, method="SLSQP", bounds=..., constraints=...)``
with SciPy's defaults (finite-difference gradients, ``ftol = 1e-6``, ``maxiter = 100``). The
paper's bound is ``-1 <= e_c <= 1``, i.e. ``e_b = 1``. Eq. 4 is the issue-12 numbering of ``e_c``;
:mod:`we_filter.core` writes it as Eq. 2 applied to ``c``, with ``tol`` where ``epsilon`` is here.
Eq. 5 is exactly :class:`~we_filter.core.WEFilter`'s (same ``e_bound`` and ``tolerance`` in the
denominator of ``e_R``), so both filters accept the same DOF-steps on the same inputs: Eq. 5 reads
``h``, ``r``, ``h0``, ``r0`` only, never ``c0``.

Why the constraint degenerates
------------------------------
After an accepted step ``c0 = h0`` (Eq. 5 applies ``c = h``), and at the start (everything zero)
as well. With ``epsilon = 0`` the denominator of Eq. 4 is then exactly 0: ``e_c(x)`` is ``±inf``
for every ``x != h`` and ``0/0`` at ``x = h``, so the only point that could satisfy
``|e_c| <= e_b`` is ``x = h``, which SLSQP cannot reach from a linearisation with infinite values.
It stops at its first iteration with exit mode 4, "Inequality constraints incompatible", and
returns ``x0 = r`` unchanged: a rejected human component is replaced by the robot's action, with
``|e_c| = inf``. (The closed form of :mod:`we_filter.core` adds ``tol`` to the magnitude of the
denominator; its feasible interval then has width ``e_b*tol``, and with ``tol -> 0`` it is the
identity.) Every rejected DOF-step whose previous step was accepted (or that is the first step)
is such a case; a positive ``epsilon`` removes the degeneracy. In the burst of the tests (``u_H``
0.1 -> 1.0, ``u_R = 0.1``, tol 0.01) the first burst step gives 0.1 (the closed form: 0.99);
the later ones are accepted by Eq. 5 (``|e_R| = 0.9/0.91``) and give 1.0 in both.

Measured with SciPy 1.13.1 (``test/test_numeric.py``, seed 0): on a 2000-step, 6-DOF stream at
30 Hz of slow sines with tracker noise (sigma 0.01 m/s) against a lagged planner, tolerance 0.01
and ``epsilon = 0``, Eq. 5 rejects 2760 DOF-steps (23%); 2562 of these solves (92.8%) fail, every
one with exit mode 4 returning ``x0 = r`` (92.3-94.2% on seeds 0-9). The 198 converged solves
agree with a grid maximisation of Eq. 6 to SciPy's ``ftol``: ``|dW_c| <= 4.4e-7`` but
``|dx| <= 1.3e-3``: ``W_c`` is flat near its maximum (``m_R/2 x^2`` is below ``ftol`` for
``|x| < 2e-3``), so SLSQP reports success up to 1.3e-3 away from an optimum at 0. Also seen with
the defaults on random inputs: converged commands that break ``|e_c| <= e_b`` by ~3e-7, commands
beyond the box by ~5e-17 (clipped here), and exit mode 8 away from ``x0`` when ``c0 - h0`` is a
rounding residue (~1e-16) rather than 0. A solve costs about 1 ms.

Diagnostics: :class:`NumericResult` adds per-DOF solver outcomes to the fields of
:class:`~we_filter.core.FilterResult` (whose ``e_c`` stays the core's, with ``tol``, so that every
mode is plotted on the same axes); :attr:`NumericWEFilter.stats` counts them over the filter's
life. SciPy is imported when the first :class:`NumericWEFilter` is built, never by
``import we_filter`` or by the other modes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from we_filter.core import (
    DEFAULT_DOF,
    DEFAULT_E_BOUND,
    DEFAULT_M_H,
    DEFAULT_M_R,
    DEFAULT_TOLERANCE,
    FilterResult,
    _finite_scalar,
    _StatefulFilter,
    _tolerance,
)
from we_filter.errors import WEFilterError

__all__ = [
    "FIXED_BY_BOUNDS",
    "METHODS",
    "NOT_SOLVED",
    "SOLVER_ERROR",
    "SOLVER_ATOL",
    "NumericResult",
    "NumericStats",
    "NumericWEFilter",
]

SOLVER_ATOL: float = 1e-9
"""Absolute tolerance (unit of the DOF) for "returned x0" and, on ``|e_c|``, for "violated"."""

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

_OUTSIDE_BOUNDS = "Values in x were outside bounds"

NOT_SOLVED: int = -1
"""``NumericResult.status`` of a DOF that Eq. 5 accepted (no solve)."""

FIXED_BY_BOUNDS: int = -2
"""``NumericResult.status`` when ``u_H = u_R`` (only rejected with ``e_b = 0``): the box is one
point and SciPy returns it without running SLSQP, ``converged`` telling whether it is feasible."""

SOLVER_ERROR: int = -3
"""``NumericResult.status`` when the solver raised (seen with trust-constr on an infinite
constraint): the command is ``x0 = u_R``, not converged."""

#: The SciPy methods of :class:`NumericWEFilter` (``method``).
METHODS: tuple[str, ...] = ("SLSQP", "trust-constr")


@dataclass(frozen=True)
class NumericResult(FilterResult):
    """A :class:`~we_filter.core.FilterResult` with the outcome of each numeric solve of Eq. 6.

    Every extra array is shaped like ``u_h``; on an accepted DOF (no solve) the bools are False.

    Attributes:
        solved: True where Eq. 5 rejected the DOF and Eq. 6 was solved numerically.
        converged: True where SLSQP reported success (exit mode 0).
        returned_x0: True where the command is the initial value ``x0 = u_R`` (to
            :data:`SOLVER_ATOL`), a failure or an optimum at ``u_R``.
        violated: True where the command breaks ``|e_c| <= e_b`` (Eq. 4 with ``epsilon``) by more
            than :data:`SOLVER_ATOL`.
        status: SLSQP exit mode (0 success, 4 "Inequality constraints incompatible", ...);
            :data:`NOT_SOLVED` where no solve ran, :data:`FIXED_BY_BOUNDS` where the box is a point.
        e_c_literal: ``e_c`` of the command with the Eq. 4 denominator ``(c0 - h0) + s'*epsilon``
            (``±inf`` where it is 0 and ``c != h``; ``0/0`` read as 0), dimensionless.
    """

    solved: BoolArray
    converged: BoolArray
    returned_x0: BoolArray
    violated: BoolArray
    status: IntArray
    e_c_literal: FloatArray


@dataclass(frozen=True)
class NumericStats:
    """Counts of rejected DOF-steps over a filter's life (kept across :meth:`reset`).

    Attributes:
        solved: rejected DOF-steps, each solved numerically (Eq. 6).
        converged: solves SLSQP reported as successful.
        returned_x0: solves whose command is ``x0 = u_R`` (to :data:`SOLVER_ATOL`).
        violated: solves whose command breaks ``|e_c| <= e_b`` beyond :data:`SOLVER_ATOL`.
    """

    solved: int = 0
    converged: int = 0
    returned_x0: int = 0
    violated: int = 0

    @property
    def failure_rate(self) -> float:
        """Share of solves that did not converge (0 before the first solve)."""
        return (self.solved - self.converged) / self.solved if self.solved else 0.0

    @property
    def x0_rate(self) -> float:
        """Share of solves that returned ``x0 = u_R`` (0 before the first solve)."""
        return self.returned_x0 / self.solved if self.solved else 0.0


def _load_minimize() -> Callable[..., Any]:
    # Imported here, not at module level: only this mode needs SciPy.
    try:
        from scipy.optimize import minimize
    except ImportError as err:
        raise WEFilterError(
            f"filter mode 'we_numeric' needs SciPy (scipy.optimize), which is not importable: {err}"
        ) from err
    return minimize


class NumericWEFilter(_StatefulFilter):
    """The WE-Filter with Eq. 6 solved per rejected DOF by SLSQP, read literally (module docstring).

    Args:
        dof: number of degrees of freedom (7 for ``[vx, vy, vz, wx, wy, wz, g]``).
        m_r: robot virtual mass ``m_R`` (kg, > 0); the objective's curvature.
        m_h: human virtual mass ``m_H`` (kg, >= 0); a constant of the objective.
        e_bound: bound ``e_b`` of Eq. 5 and of Eq. 6's ``|e_c| <= e_b`` (>= 0; the paper uses 1).
        tolerance: ``tol`` (>= 0) of the Eq. 5 denominator, as for
            :class:`~we_filter.core.WEFilter`; also the ``tol`` of the reported ``e_c``.
        epsilon: ``epsilon`` (>= 0) added to the magnitude of the Eq. 4 denominator of the
            constraint, a scalar or one per DOF, in the DOF's unit (m/s, rad/s); 0 is the literal
            reading, under which the constraint degenerates after every accepted step.
        method: the SciPy solver, one of :data:`METHODS`: ``"SLSQP"`` (the default) or
            ``"trust-constr"`` (an interior-point / trust-region method, SciPy's defaults). The
            paper names no solver. ``status`` is then trust-constr's (1: gradient, 2: step
            tolerance met, 0: iteration limit); a solve that raises is reported with status
            :data:`SOLVER_ERROR`, not converged, command ``x0 = u_R``.

    ``step`` takes ``(dof,)`` or ``(B, dof)`` arrays like :class:`~we_filter.core.WEFilter`'s and
    returns a :class:`NumericResult`; one SLSQP solve per rejected DOF, so it is slow (about a
    millisecond per solve). Bad configuration or input raises :class:`WEFilterError`; a refused
    step changes neither the state nor :attr:`stats`. The command is SLSQP's ``x`` as returned,
    failures included; the failure is reported, not corrected.
    """

    def __init__(
        self,
        dof: int = DEFAULT_DOF,
        m_r: float = DEFAULT_M_R,
        m_h: float = DEFAULT_M_H,
        e_bound: float = DEFAULT_E_BOUND,
        tolerance: float | ArrayLike = DEFAULT_TOLERANCE,
        epsilon: float | ArrayLike = 0.0,
        method: str = "SLSQP",
    ) -> None:
        super().__init__(dof, m_r=m_r, m_h=m_h, tolerance=tolerance)
        if method not in METHODS:
            raise WEFilterError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
        self.method: str = method
        self.e_bound: float = _finite_scalar("e_bound", e_bound, minimum=0.0, strict=False)
        self.epsilon: FloatArray = _tolerance(epsilon, self.dof, "epsilon")
        self._e_b: FloatArray = np.full(self.dof, self.e_bound)
        self._minimize = _load_minimize()
        self._stats = NumericStats()

    def __repr__(self) -> str:
        return (
            f"NumericWEFilter(dof={self.dof}, m_r={self.m_r}, m_h={self.m_h}, "
            f"e_bound={self.e_bound}, tolerance={self.tolerance.tolist()}, "
            f"epsilon={self.epsilon.tolist()}, method={self.method!r})"
        )

    @property
    def stats(self) -> NumericStats:
        """Solver outcomes counted over every step since construction or :meth:`clear_stats`."""
        return self._stats

    def clear_stats(self) -> None:
        """Counters of :attr:`stats` back to zero (``reset()`` keeps them)."""
        self._stats = NumericStats()

    def step(
        self, u_h: ArrayLike, u_r: ArrayLike, *, grad: ArrayLike | None = None
    ) -> NumericResult:
        """Filter one step: Eq. 5 per DOF, then Eq. 6 by SLSQP on each rejected DOF.

        ``grad`` is accepted so that every filter has the same ``step`` signature, and ignored.
        """
        h, r, den = self._inputs(u_h, u_r)
        hr = h - r
        e_r = hr / den[0] if self._tol_positive else self._ratio(hr, den[0])  # Eq. 2
        accepted = np.abs(e_r) < self._e_b  # Eq. 5, as WEFilter
        d0 = self._D0[1]  # c0 - h0
        den_c = np.broadcast_to(d0 + np.copysign(self.epsilon, d0), h.shape)  # Eq. 4 denominator
        h0 = np.broadcast_to(self._h0, h.shape)
        c0 = np.broadcast_to(self._c0, h.shape)

        c = h.copy()  # Eq. 5: accepted components keep h
        solved = ~accepted
        converged = np.zeros(h.shape, dtype=bool)
        status = np.full(h.shape, NOT_SOLVED, dtype=np.int64)
        for idx in zip(*np.nonzero(solved), strict=True):
            c[idx], converged[idx], status[idx] = self._solve(
                float(h[idx]), float(r[idx]), float(h0[idx]), float(c0[idx]), float(den_c[idx])
            )

        with np.errstate(divide="ignore", invalid="ignore"):
            e_c_literal = (h - c) / den_c  # Eq. 4
        e_c_literal = np.where(np.isnan(e_c_literal), 0.0, e_c_literal)
        returned_x0 = solved & (np.abs(c - r) <= SOLVER_ATOL)
        violated = solved & (np.abs(e_c_literal) > self.e_bound + SOLVER_ATOL)

        res = self._finish(h, r, c, accepted, den, e_r=e_r)
        s = self._stats
        self._stats = replace(
            s,
            solved=s.solved + int(solved.sum()),
            converged=s.converged + int(converged.sum()),
            returned_x0=s.returned_x0 + int(returned_x0.sum()),
            violated=s.violated + int(violated.sum()),
        )
        return NumericResult(
            **vars(res),
            solved=solved,
            converged=converged,
            returned_x0=returned_x0,
            violated=violated,
            status=status,
            e_c_literal=e_c_literal,
        )

    def _solve(
        self, h: float, r: float, h0: float, c0: float, den: float
    ) -> tuple[float, bool, int]:
        """Eq. 6 for one DOF by SLSQP from ``x0 = r``: ``(command, converged, exit mode)``."""
        e_b = self.e_bound
        half_m_r, half_m_h = 0.5 * self.m_r, 0.5 * self.m_h
        den64 = np.float64(den)  # so that a zero denominator gives ±inf, not ZeroDivisionError

        def neg_effort(x: FloatArray) -> float:
            return -(half_m_r * (c0 * c0 - x[0] * x[0]) + half_m_h * (h0 * h0 - h * h))  # Eq. 3

        def e_c(x: FloatArray) -> np.float64:
            return (h - x[0]) / den64  # Eq. 4

        constraints = (
            {"type": "ineq", "fun": lambda x: e_b - e_c(x)},  # e_c <= e_b
            {"type": "ineq", "fun": lambda x: e_c(x) + e_b},  # e_c >= -e_b
        )
        # A degenerate constraint makes SLSQP's finite differences inf - inf, and its line search
        # may step outside the box (SciPy clips and warns); both are the behaviour under study,
        # reported through the exit mode and the result's flags, so their warnings are silenced.
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.filterwarnings("ignore", _OUTSIDE_BOUNDS, RuntimeWarning)
            if self.method != "SLSQP":  # trust-constr's notes on degenerate problems
                warnings.simplefilter("ignore")
            try:
                sol = self._minimize(
                    neg_effort,
                    np.array([r]),
                    method=self.method,
                    bounds=[(min(h, r), max(h, r))],
                    constraints=constraints,
                )
            except (ValueError, ArithmeticError, np.linalg.LinAlgError):
                return r, False, SOLVER_ERROR  # reported, never a silent command
        x = float(sol.x[0])
        status = int(sol.get("status", FIXED_BY_BOUNDS))
        if not math.isfinite(x):  # never a NaN command: the initial value, reported as failed
            return r, False, status
        # SLSQP may return a point beyond the box by rounding (measured: up to 5e-17).
        return min(max(x, min(h, r)), max(h, r)), bool(sol.success), status
