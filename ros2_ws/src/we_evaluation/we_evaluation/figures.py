"""The paper's Fig. 2 (effort against restitution) and a Fig. 6-style view of the bound on e_c.

Both figures are drawn on an Agg canvas without pyplot (as in :mod:`we_evaluation.plots`) and
need no simulation: ``we_figures --out DIR [--scenario NAME]`` (or
``python -m we_evaluation.figures``) writes ``fig2.png`` and ``ec_active.png``.

Fig. 2: W_c as a function of e_c
--------------------------------
For one DOF with previous human action ``h0``, previous command ``c0`` and this step's human
action ``h``, Eq. 2 for the command, ``e_c = (h - c) / d`` with ``d = (c0 - h0) + s'*tol``
(``s'`` the sign of ``c0 - h0``, +1 at 0), inverts to ``c = h - e_c*d``. Put into Eq. 3,
``W_c = m_R/2 (c0^2 - c^2) + m_H/2 (h0^2 - h^2)``, it gives the parabola::

    W_c(e_c) = -m_R/2 d^2 e_c^2 + m_R h d e_c + m_R/2 (c0^2 - h^2) + m_H/2 (h0^2 - h^2)

with curvature ``W_c'' = -m_R d^2`` (``d^2 = (|c0 - h0| + tol)^2``, ``(c0 - h0)^2`` for
``tol = 0``) and vertex ``e_c = h/d`` (where ``c = 0``) of height
``m_R/2 c0^2 + m_H/2 (h0^2 - h^2)``. When ``c0 = h0`` (after every accepted step) ``d = tol``:
with ``tol = 0`` the command no longer depends on ``e_c`` and the curve is flat; with the default
tolerance it is a parabola of curvature ``-m_R tol^2``, flat to the eye over ``|e_c| <= 1.5``.
Eq. 6 picks the highest point of the curve over the feasible ``e_c``: ``|e_c| <= e_b`` and ``c``
between ``h`` and ``r``, i.e. ``e_c`` between 0 and ``(h - r)/d``. The point drawn on each curve
is the decision of :class:`we_filter.core.WEFilter` itself, stepped into that state.

Fig. 6 style: when the bound is active
--------------------------------------
Per DOF and step a filter step falls in one of the :data:`REGIMES`: the human's component was
accepted (Eq. 5), or replaced (Eq. 6) by a command strictly inside the bound ``|e_c| < e_b``
("interior": the vertex ``c = 0`` or the robot's action was reachable), on the bound
``|e_c| = e_b`` ("on bound": the restitution constraint is active), beyond it (only when the
admissible set ``U`` wins, see we_filter.core) or with no filter step (``e_c`` NaN, as in mode
``autonomy``). "On bound" means ``||e_c| - e_b| <= atol`` with :data:`BOUND_ATOL`: on the bound
the filter's ``h - c`` is ``±rho`` up to the rounding of ``h - (h - rho)``, a relative error of
about ``1e-16 |h| / rho`` in ``e_c``, far below ``1e-9`` for any action scale in use. Limitation:
a replacement with a zero-width bound (``rho = 0``: ``tol = 0`` and ``c0 = h0``, or ``e_b = 0``)
is forced to ``c = h`` and reported with ``e_c = 0``; it reads as "interior".
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from we_filter.core import DEFAULT_E_BOUND, DEFAULT_M_H, DEFAULT_M_R, DEFAULT_TOLERANCE, WEFilter
from we_filter.errors import WEFilterError

from we_evaluation.errors import EvaluationError
from we_evaluation.plots import save_png
from we_evaluation.scenarios import DOF_LABELS, make_scenario, run_filter, scenario_names

__all__ = [
    "BOUND_ATOL",
    "REGIMES",
    "EffortCurve",
    "Fig2State",
    "bound_active",
    "ec_active_view",
    "fig2_effort_vs_restitution",
    "fig2_states",
    "main",
    "restitution_regimes",
]

BOUND_ATOL: float = 1e-9
"""Absolute tolerance (dimensionless) of ``|e_c| = e_b``; see the module docstring."""

REGIMES: tuple[str, ...] = ("accepted", "interior", "on bound", "beyond bound", "no filter")
"""Names of the codes :func:`restitution_regimes` returns (the code is the index)."""

ACCEPTED, INTERIOR, ON_BOUND, BEYOND_BOUND, NO_FILTER = range(len(REGIMES))
_REGIME_COLORS = ("tab:green", "tab:blue", "tab:red", "tab:purple", "0.75")

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


# ---------------------------------------------------------------------- Fig. 2


@dataclass(frozen=True)
class EffortCurve:
    """``W_c`` (Eq. 3) of one DOF as a function of ``e_c`` (Eq. 2 for c), a parabola.

    Attributes: ``h`` this step's human action, ``h0``/``c0`` the previous human action and
    command (m/s or rad/s), ``tolerance`` the Eq. 2 ``tol`` (same unit), ``m_r``/``m_h`` the
    virtual masses (kg).
    """

    h: float
    h0: float
    c0: float
    tolerance: float
    m_r: float
    m_h: float

    @property
    def denominator(self) -> float:
        """``d = (c0 - h0) + s'*tol``, ``s' = sign(c0 - h0)`` (+1 at 0): Eq. 2's denominator."""
        diff = self.c0 - self.h0
        return diff - self.tolerance if diff < 0.0 else diff + self.tolerance

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """``(a, b, k)`` of ``W_c = a e_c^2 + b e_c + k`` (module docstring)."""
        d, h = self.denominator, self.h
        a = -0.5 * self.m_r * d * d
        b = self.m_r * h * d
        k = 0.5 * self.m_r * (self.c0**2 - h * h) + 0.5 * self.m_h * (self.h0**2 - h * h)
        return a, b, k

    @property
    def vertex(self) -> tuple[float, float] | None:
        """``(e_c, W_c)`` of the maximum (``c = 0``), or None when the curve is flat (``d = 0``)."""
        d = self.denominator
        if d == 0.0:
            return None
        peak = 0.5 * self.m_r * self.c0**2 + 0.5 * self.m_h * (self.h0**2 - self.h**2)
        return self.h / d, peak

    def command(self, e_c: npt.ArrayLike) -> FloatArray:
        """``c = h - e_c*d``, the command of restitution ``e_c`` (Eq. 2 inverted)."""
        return self.h - np.asarray(e_c, dtype=np.float64) * self.denominator

    def __call__(self, e_c: npt.ArrayLike) -> FloatArray:
        a, b, k = self.coefficients
        e = np.asarray(e_c, dtype=np.float64)
        return (a * e + b) * e + k


@dataclass(frozen=True)
class Fig2State:
    """One curve of Fig. 2 and the WE-Filter's decision on it.

    ``gap`` is the nominal ``c0 - h0``; ``curve`` is built from the filter's actual state;
    ``u_con``, ``accepted``, ``e_c``, ``effort`` are the filter's :class:`FilterResult` of the
    step ``(h, r)`` (1 DOF); ``feasible`` is the ``e_c`` interval Eq. 6 maximises over.
    """

    gap: float
    tolerance: float
    e_bound: float
    r: float
    curve: EffortCurve
    u_con: float
    accepted: bool
    e_c: float
    effort: float

    @property
    def feasible(self) -> tuple[float, float]:
        """``e_c`` with ``|e_c| <= e_b`` and ``c`` between ``h`` and ``r``, as ``(lo, hi)``."""
        d = self.curve.denominator
        if d == 0.0:
            return -self.e_bound, self.e_bound  # every e_c gives c = h
        end = (self.curve.h - self.r) / d
        lo, hi = min(0.0, end), max(0.0, end)
        return max(lo, -self.e_bound), min(hi, self.e_bound)


def _finite(name: str, value: float) -> float:
    x = float(value)
    if not np.isfinite(x):
        raise EvaluationError(f"{name} must be finite, got {value!r}")
    return x


def fig2_states(
    *,
    h: float = 0.2,
    r: float = -0.1,
    c0: float = -0.3,
    gaps: Sequence[float] = (0.3, 0.1, 0.0),
    tolerances: Sequence[float] = (DEFAULT_TOLERANCE, 0.0),
    e_bound: float = DEFAULT_E_BOUND,
    m_r: float = DEFAULT_M_R,
    m_h: float = DEFAULT_M_H,
) -> tuple[Fig2State, ...]:
    """Step a 1-DOF :class:`WEFilter` into each state ``c0 - h0 = gap``, then filter ``(h, r)``.

    A state with ``c0 != h0`` is reached the way the filter produces one: the admissible set
    ``U = [c0, inf)`` holds the command at ``c0`` while the previous human action is
    ``h0 = c0 - gap`` below it (from the zero start, ``r0 = h0``). ``U`` does not bind on the
    shown step as long as ``c0 <= min(0, h, r)``, which is required. One state per tolerance and
    gap, tolerance-major.

    Raises:
        EvaluationError: a value is not finite, a gap is negative, ``c0 > min(0, h, r)``, or the
            filter refuses a parameter.
    """
    h, r, c0 = _finite("h", h), _finite("r", r), _finite("c0", c0)
    if c0 > min(0.0, h, r):
        raise EvaluationError(f"c0 must be <= min(0, h, r) = {min(0.0, h, r):g}, got {c0:g}")
    states = []
    for tol in tolerances:
        for gap in gaps:
            if not _finite("gap", gap) >= 0.0:
                raise EvaluationError(f"gaps c0 - h0 must be >= 0, got {gap!r}")
            try:
                filt = WEFilter(
                    dof=1, m_r=m_r, m_h=m_h, e_bound=e_bound, tolerance=tol, bounds=(c0, np.inf)
                )
            except WEFilterError as err:
                raise EvaluationError(f"WEFilter refused the Fig. 2 parameters: {err}") from err
            h0 = c0 - gap
            filt.step([h0], [h0])
            prev_h, _, prev_c = filt.state  # type: ignore[misc]
            res = filt.step([h], [r])
            curve = EffortCurve(h, float(prev_h[0]), float(prev_c[0]), float(tol), m_r, m_h)
            states.append(
                Fig2State(
                    float(gap),
                    float(tol),
                    float(e_bound),
                    r,
                    curve,
                    float(res.u_con[0]),
                    bool(res.accepted[0]),
                    float(res.e_c[0]),
                    float(res.effort[0]),
                )  # fmt: skip
            )
    return tuple(states)


def fig2_effort_vs_restitution(
    states: Sequence[Fig2State] | None = None,
    *,
    e_range: tuple[float, float] = (-1.5, 1.5),
    samples: int = 301,
) -> Figure:
    """Fig. 2: ``W_c`` against ``e_c`` for each state (default :func:`fig2_states`), one panel
    per tolerance.

    Each panel shades the band ``|e_c| <= e_b``, draws each curve thick over its feasible
    ``e_c`` (Eq. 6), marks its vertex (x) and the WE-Filter's choice (o).
    """
    states = fig2_states() if states is None else tuple(states)
    if not states:
        raise EvaluationError("Fig. 2 needs at least one state")
    lo, hi = _finite("e_range[0]", e_range[0]), _finite("e_range[1]", e_range[1])
    if not lo < hi or samples < 2:
        raise EvaluationError(f"need e_range lo < hi and samples >= 2, got {e_range}, {samples}")
    tolerances = list(dict.fromkeys(s.tolerance for s in states))
    fig = Figure(figsize=(5.0 * len(tolerances), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(tolerances), sharey=True, squeeze=False)[0]
    e = np.linspace(lo, hi, samples)
    for ax, tol in zip(axes, tolerances, strict=True):
        group = [s for s in states if s.tolerance == tol]
        e_b = group[0].e_bound
        ax.axvspan(-e_b, e_b, color="0.92", label=f"|e_c| <= e_b = {e_b:g}")
        for s in group:
            (line,) = ax.plot(e, s.curve(e), lw=1.2, label=f"c0 - h0 = {s.gap:g}")
            color = line.get_color()
            f_lo, f_hi = s.feasible
            ef = np.linspace(f_lo, f_hi, 50)
            ax.plot(ef, s.curve(ef), lw=4.0, alpha=0.45, color=color)
            vertex = s.curve.vertex
            if vertex is not None and lo <= vertex[0] <= hi:
                ax.plot(*vertex, "x", ms=7, color=color)
            ax.plot(s.e_c, s.effort, "o", ms=7, mfc=color, mec="black", zorder=5)
        ax.set_title(f"tol = {tol:g}")
        ax.set_xlabel("e_c (Eq. 2)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower center", fontsize="small")
    axes[0].set_ylabel("W_c (Eq. 3, kg·unit²)")
    first = states[0]
    fig.suptitle(
        f"Fig. 2: effort against restitution, h = {first.curve.h:g}, r = {first.r:g}; "
        "thick: feasible (Eq. 6), x: vertex (c = 0), o: WE-Filter's choice"
    )
    return fig


# ---------------------------------------------------------------------- Fig. 6 style


def _pair(e_c: npt.ArrayLike, accepted: npt.ArrayLike) -> tuple[FloatArray, BoolArray]:
    e = np.asarray(e_c, dtype=np.float64)
    acc = np.asarray(accepted)
    if e.ndim != 2 or acc.shape != e.shape or acc.dtype != np.bool_:
        raise EvaluationError(
            "e_c and accepted must be (steps, dof) arrays of one shape, accepted of bools; "
            f"got e_c {e.shape}, accepted {acc.shape} {acc.dtype}"
        )
    return e, acc


def bound_active(
    e_c: npt.ArrayLike,
    accepted: npt.ArrayLike,
    e_bound: float = DEFAULT_E_BOUND,
    atol: float = BOUND_ATOL,
) -> BoolArray:
    """``(steps, dof)`` mask of replaced components that sit on the bound, ``|e_c| = e_b``.

    True where not ``accepted`` and ``||e_c| - e_b| <= atol`` (``atol`` dimensionless, see the
    module docstring); NaN ``e_c`` is never active.
    """
    e, acc = _pair(e_c, accepted)
    with np.errstate(invalid="ignore"):
        return ~acc & (np.abs(np.abs(e) - e_bound) <= atol)


def restitution_regimes(
    e_c: npt.ArrayLike,
    accepted: npt.ArrayLike,
    e_bound: float = DEFAULT_E_BOUND,
    atol: float = BOUND_ATOL,
) -> npt.NDArray[np.int8]:
    """``(steps, dof)`` codes, indices into :data:`REGIMES`, of each filter step.

    ``accepted`` wins; NaN ``e_c`` without acceptance is "no filter"; a replacement is "on bound"
    per :func:`bound_active`, else "beyond bound" when ``|e_c| > e_b``, else "interior".
    """
    e, acc = _pair(e_c, accepted)
    codes = np.full(e.shape, INTERIOR, dtype=np.int8)
    with np.errstate(invalid="ignore"):
        codes[np.abs(e) > e_bound] = BEYOND_BOUND
    codes[bound_active(e, acc, e_bound, atol)] = ON_BOUND
    codes[np.isnan(e)] = NO_FILTER
    codes[acc] = ACCEPTED
    return codes


def _runs(mask: BoolArray) -> list[tuple[int, int]]:
    """``(start, length)`` of each run of True in a 1-D mask."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, stops, strict=True)]


def ec_active_view(
    e_c: npt.ArrayLike,
    accepted: npt.ArrayLike,
    labels: Sequence[str] | None = None,
    dt: float = 1.0 / 30.0,
    *,
    e_bound: float = DEFAULT_E_BOUND,
    atol: float = BOUND_ATOL,
    e_clip: float = 2.0,
    title: str | None = None,
) -> Figure:
    """Per DOF over time, stacked strips of when ``|e_c| = e_b`` is active (Fig. 6 style).

    Each strip is one DOF: its background is coloured by :func:`restitution_regimes` (one bar per
    step of ``dt`` seconds, step ``k`` at ``t = k*dt``), over it ``e_c`` clipped to ``±e_clip``
    and the bound ``±e_b`` dotted; the strip's label counts the steps on the bound.
    """
    e, acc = _pair(e_c, accepted)
    steps, dof = e.shape
    if not (np.isfinite(dt) and dt > 0.0):
        raise EvaluationError(f"dt must be a finite number of seconds > 0, got {dt!r}")
    if labels is None:
        labels = [f"DOF {i}" for i in range(dof)]
    if len(labels) != dof:
        raise EvaluationError(f"need {dof} DOF labels, got {len(labels)}")
    codes = restitution_regimes(e, acc, e_bound, atol)
    t = np.arange(steps) * dt
    fig = Figure(figsize=(9.0, 0.95 * dof + 1.3), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(dof, 1, sharex=True, squeeze=False)[:, 0]
    for i, ax in enumerate(axes):
        for code, color in enumerate(_REGIME_COLORS):
            spans = [((k - 0.5) * dt, n * dt) for k, n in _runs(codes[:, i] == code)]
            ax.broken_barh(spans, (0.0, 1.0), transform=ax.get_xaxis_transform(),
                           color=color, alpha=0.35, lw=0, label=REGIMES[code])  # fmt: skip
        ax.plot(t, np.clip(e[:, i], -e_clip, e_clip), color="black", lw=1.0)
        for sign in (-1.0, 1.0):
            ax.axhline(sign * e_bound, color="black", ls=":", lw=0.8)
        ax.set_ylim(-e_clip * 1.05, e_clip * 1.05)
        on = int((codes[:, i] == ON_BOUND).sum())
        ax.set_ylabel(f"{labels[i]}\n{on}/{steps} on bound", fontsize="small")
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(-0.5 * dt, (steps - 0.5) * dt)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=len(REGIMES), fontsize="small")
    fig.suptitle(title or f"e_c per DOF; |e_c| = e_b = {e_bound:g} active where red")
    return fig


# ---------------------------------------------------------------------- command line


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="we_figures",
        description="Write the WE-Filter paper's Fig. 2 (W_c against e_c) as fig2.png and a "
        "Fig. 6-style per-DOF view of when |e_c| = e_b is active, on a scripted scenario run "
        "through the WE-Filter, as ec_active.png.",
    )
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument(
        "--scenario",
        choices=scenario_names(),
        default="aggressive_rotation",
        help="scripted scenario for ec_active.png (default: aggressive_rotation)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point of ``we_figures``: 0 on success, 1 when writing fails, 2 bad usage."""
    args = _parser().parse_args(argv)
    try:
        fig2 = save_png(fig2_effort_vs_restitution(), args.out / "fig2.png")
        scenario = make_scenario(args.scenario)
        filt = WEFilter()
        trace = run_filter(filt, scenario.u_h, scenario.u_r)
        view = ec_active_view(
            trace.e_c, trace.accepted, DOF_LABELS, 1.0 / scenario.rate_hz,
            e_bound=filt.e_bound,
            title=f"{args.scenario}: WE-Filter e_c per DOF, |e_c| = e_b active where red",
        )  # fmt: skip
        active = save_png(view, args.out / "ec_active.png")
    except EvaluationError as err:
        print(f"we_figures: error: {err}", file=sys.stderr)
        return 1
    print(f"wrote {fig2} and {active}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
