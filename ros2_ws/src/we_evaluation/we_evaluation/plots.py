"""Fig. 5- and Fig. 6-style plots from plain arrays (matplotlib, Agg canvas, no pyplot).

The functions take numpy arrays only, so that the scripted demo, the rosbag replay and the
closed-loop evaluation draw the same figures. They build a :class:`matplotlib.figure.Figure`
on an Agg canvas without touching pyplot's global state (safe in headless runs and threads);
:func:`save_png` writes one and creates the folder.

* :func:`plot_commands` (Fig. 5): per DOF, the human's action ``u_H`` against the applied
  command ``u_con`` of one or several modes (and optionally the planner's ``u_R``) over time,
  with the DOF-steps the filter flagged rejected (its per-DOF Eq. 5 flag, not the paper's
  Eq. 8 test of the whole action) marked.
* :func:`plot_effort_restitution` (Fig. 6): per DOF, the effort ``W_c`` (Eq. 3) and the
  coefficient of restitution ``e_c`` (Eq. 2) over time, with the bound ``±e_b``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from we_filter.core import DEFAULT_E_BOUND

from we_evaluation.errors import EvaluationError

__all__ = ["plot_commands", "plot_effort_restitution", "save_png"]

ArrayLike = npt.ArrayLike


def _series(name: str, value: ArrayLike, steps: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, np.newaxis]
    if arr.ndim != 2 or (steps is not None and arr.shape[0] != steps):
        expected = "(T, dof)" if steps is None else f"({steps}, dof)"
        raise EvaluationError(f"{name} must have shape {expected}, got {np.shape(value)}")
    return arr


def _labels(labels: Sequence[str] | None, dof: int) -> list[str]:
    if labels is None:
        return [f"DOF {i}" for i in range(dof)]
    if len(labels) != dof:
        raise EvaluationError(f"need {dof} DOF labels, got {len(labels)}")
    return list(labels)


def _figure(rows: int, cols: int, title: str | None) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(max(4.0 * cols, 7.0), 1.9 * rows + 0.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_2d(fig.subplots(rows, cols, sharex=True, squeeze=False))
    if title:
        fig.suptitle(title)
    return fig, axes


def plot_commands(
    t: ArrayLike,
    u_h: ArrayLike,
    u_con: ArrayLike | Mapping[str, ArrayLike],
    *,
    u_r: ArrayLike | None = None,
    accepted: ArrayLike | Mapping[str, ArrayLike] | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Fig. 5: ``u_H`` against ``u_con`` per DOF over time ``t`` (s).

    Args:
        t: ``(T,)`` sample times (s).
        u_h: ``(T, dof)`` human actions.
        u_con: ``(T, dof)`` commands, or a mapping mode name -> ``(T, dof)`` to compare modes.
        u_r: optional ``(T, dof)`` planner actions, drawn dashed.
        accepted: optional ``(T, dof)`` bools (or a mapping like ``u_con``), the filter's
            per-DOF Eq. 5 flags; the samples flagged rejected are marked with dots, labelled
            ``"<mode>: Eq. 5 rejected"``.
        labels: one axis label per DOF (e.g. :data:`we_evaluation.scenarios.DOF_LABELS`).
        title: figure title.
    """
    time = np.asarray(t, dtype=np.float64).ravel()
    h = _series("u_h", u_h, len(time))
    commands = dict(u_con) if isinstance(u_con, Mapping) else {"u_con": u_con}
    if not commands:
        raise EvaluationError("u_con mapping is empty")
    cons = {k: _series(f"u_con[{k}]", v, len(time)) for k, v in commands.items()}
    accs: dict[str, np.ndarray] = {}
    if accepted is not None:
        raw = dict(accepted) if isinstance(accepted, Mapping) else {next(iter(cons)): accepted}
        for k, v in raw.items():
            acc = np.asarray(v, dtype=bool)
            if k not in cons or acc.shape != cons[k].shape:
                raise EvaluationError(
                    f"accepted[{k}] must match a command of shape "
                    f"{cons[k].shape if k in cons else '(no such mode)'}, got {acc.shape}"
                )
            accs[k] = acc
    r = None if u_r is None else _series("u_r", u_r, len(time))
    dof = h.shape[1]
    for k, c in cons.items():
        if c.shape[1] != dof:
            raise EvaluationError(f"u_con[{k}] has {c.shape[1]} DOF, u_h has {dof}")
    names = _labels(labels, dof)
    cols = 2 if dof > 3 else 1
    rows = -(-dof // cols)
    fig, axes = _figure(rows, cols, title)
    for i in range(rows * cols):
        ax = axes.flat[i]
        if i >= dof:
            ax.set_visible(False)
            continue
        ax.plot(time, h[:, i], color="black", lw=2.0, label="u_H")
        if r is not None:
            ax.plot(time, r[:, i], color="grey", ls="--", lw=1.2, label="u_R")
        for k, c in cons.items():
            (line,) = ax.plot(time, c[:, i], lw=1.2, label=k)
            if k in accs:
                rejected = ~accs[k][:, i]
                ax.plot(time[rejected], c[rejected, i], ".", ms=3, color=line.get_color(),
                        label=f"{k}: Eq. 5 rejected")  # fmt: skip
        ax.set_ylabel(names[i])
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    axes.flat[0].legend(loc="best", fontsize="small")
    return fig


def plot_effort_restitution(
    t: ArrayLike,
    effort: ArrayLike,
    e_c: ArrayLike,
    *,
    e_bound: float = DEFAULT_E_BOUND,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    e_clip: float = 5.0,
) -> Figure:
    """Fig. 6: effort ``W_c`` (Eq. 3) and restitution ``e_c`` (Eq. 2) per DOF over time.

    ``e_c`` is drawn clipped to ``±e_clip`` (it is unbounded where the filter yields to U or at
    zero denominators); the bound ``±e_b`` is drawn as dotted lines.
    """
    time = np.asarray(t, dtype=np.float64).ravel()
    w = _series("effort", effort, len(time))
    e = _series("e_c", e_c, len(time))
    if w.shape != e.shape:
        raise EvaluationError(f"effort shape {w.shape} and e_c shape {e.shape} differ")
    names = _labels(labels, w.shape[1])
    fig, axes = _figure(2, 1, title)
    ax_w, ax_e = axes[0, 0], axes[1, 0]
    for i, name in enumerate(names):
        ax_w.plot(time, w[:, i], lw=1.2, label=name)
        ax_e.plot(time, np.clip(e[:, i], -e_clip, e_clip), lw=1.2, label=name)
    for sign in (-1.0, 1.0):
        ax_e.axhline(sign * e_bound, color="black", ls=":", lw=1.0)
    ax_w.set_ylabel("W_c (kg·unit²)")
    ax_e.set_ylabel("e_c")
    ax_e.set_xlabel("t (s)")
    for ax in (ax_w, ax_e):
        ax.grid(True, alpha=0.3)
    ax_w.legend(loc="best", fontsize="small", ncol=2)
    return fig


def save_png(fig: Figure, path: str | Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG to ``path`` (folders created) and return the path."""
    out = Path(path)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, format="png", dpi=dpi)
    except OSError as err:
        raise EvaluationError(f"cannot write plot {str(out)!r}: {err}") from err
    return out
