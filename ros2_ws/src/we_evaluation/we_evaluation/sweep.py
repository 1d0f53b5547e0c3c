"""``we_sweep``: the closed-loop evaluation on a grid of filter bounds (tolerance × e_bound × mode).

Example::

    we_sweep --out out/sweep --modes we mda --tolerance 0 0.01 0.05 --e-bound 0.5 1 2 \\
        --episodes 4 --seed 0
    we_sweep --out out/sweep_rate --modes we --tolerance-per-second 0 0.3 1.5 --e-bound 1 2
    we_sweep --scheduler tcp://10.0.0.5:8786 --episodes 100 ...   # a full sweep, on a cluster

**The grid.** A cell is a mode with one value of each axis that its filter takes
(:func:`we_evaluation.episode.mode_filter_parameters`): ``we`` and ``we_numeric`` get every
(tolerance, e_bound) pair, ``mda``, ``ocip_robot``, ``mig`` and ``passthrough`` one cell per
tolerance (they have no e_bound: said once, not an error), ``autonomy`` one cell. An axis left out
is the filter node's default; an axis that no selected mode takes is refused. ``--tolerance`` is
``tol`` of Eq. 2 (m/s, rad/s) per control step; ``--tolerance-per-second`` gives ``tol × rate``
(m/s², rad/s²) instead, ``tol = value / control_rate``, so that a sweep at another control rate
compares the same per-second disagreement. ``--m-r`` and ``--m-h`` are one value for every cell.

**The episodes.** Every cell runs episodes ``0 .. episodes-1`` of the same base seed: episode ``i``
of every cell meets the same scene, planner goal errors, operator profile and operator random
stream (common random numbers, :func:`we_evaluation.episode.episode_seeds`), so the cells differ by
their filter alone. Each episode is a pure function of its spec: the results are the same on the
local pool (``--workers``) and on a Dask cluster (``--scheduler``, :mod:`we_evaluation.executors`).
All cells' episodes are handed to the executor at once.

**Outputs** (``--out``): ``sweep.csv`` (one row per cell), ``episodes.csv`` (one row per episode:
its cell and :meth:`~we_evaluation.episode.EpisodeResult.summary`), ``sweep.json`` (the
configuration, the executor, the wall time and the rows) and the trade-off plots: one PNG per
metric against the tolerance, one line per mode and e_bound (``sweep_<metric>.png``), and all of
them in ``sweep.png``. A mode without a tolerance (``autonomy``) is a dashed horizontal line.

**The columns of sweep.csv.** ``mode``; ``tolerance`` (m/s, rad/s, the value in force, also when
given per second), ``tolerance_per_second`` (m/s², as given; empty when ``--tolerance`` was used),
``e_bound``, ``m_r`` (kg), ``m_h`` (kg): the filter's values in force (the node's default for an
axis left out), empty for a mode that has no such parameter; ``episodes``. Then, 95% intervals
throughout:

* ``successes``, ``success_rate`` (Laplace ``(s+1)/(n+2)``) with ``success_low``/``success_high``
  (adjusted Wald, :func:`we_evaluation.metrics.success_rate`);
* ``knock_overs`` (episodes that knocked the object over), ``knock_over_rate`` (observed share)
  with ``knock_over_low``/``knock_over_high`` (adjusted Wald);
* ``completion_time_s`` (geometric mean over successes) with ``completion_time_low_s``/``_high_s``;
* per trial metric ``M``, the arithmetic mean over the cell's episodes with the t interval of the
  mean (:func:`we_evaluation.metrics.metric_summary`): ``M_n`` (episodes with a value),
  ``M_mean``, ``M_low``, ``M_high``, for ``per_dof_acceptance_eq5`` (Eq. 5 flags, [0, 1]),
  ``action_acceptance_eq8`` (Eq. 8, [0, 1]), ``cosine_distance_eq7`` (Eq. 7, [0, 2]),
  ``burst_tempering`` ([0, 1], below), and the largest per-step change of the command
  ``max_linear_step`` (m/s per tick), ``max_angular_step`` (rad/s per tick), ``max_gripper_step``
  (m/s per tick), each of these three also as ``M_max``, the largest over the cell's episodes.

**Burst tempering** (:mod:`we_evaluation.tempering`), the share of an over-fast burst removed: the
simulated operator's bursts multiply its gains and speed limits by ``overspeed_factor``. Over the
steps ``k`` of an episode in a burst, with the linear velocities ``v_H,k`` of the operator's action
and ``v_con,k`` of the command (m/s) and the operator's normal limit ``v̄`` (its profile's
``max_speed``, m/s), the operator's excess speed is ``x_H,k = max(0, ‖v_H,k‖ − v̄)`` (m/s), the
part of it the command still carries ``x_con,k = min(x_H,k, max(0, ‖v_con,k‖ − v̄))`` (m/s), and
``burst_tempering = 1 − Σ x_con,k / Σ x_H,k``, dimensionless in [0, 1]: 1 when the command stayed
within the normal limit throughout, 0 when it carried the whole excess. An episode without an
over-fast step has none (left out of ``burst_tempering_n``).
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from sim_operator.profiles import DEFAULT_PROFILES

from we_evaluation.arguments import (
    add_filter_arguments,
    add_run_arguments,
    check_out,
    finite_float,
    flatten,
    note_ignored,
    run_command,
    settings_from,
    workers_of,
)
from we_evaluation.comparisons import paired_comparison
from we_evaluation.episode import (
    OPERATOR_PARAMETERS,
    EpisodeResult,
    EpisodeSettings,
    EpisodeSpec,
    filter_session_config,
    mode_filter_parameters,
    run_episode,
)
from we_evaluation.errors import EvaluationError
from we_evaluation.executors import Executor, make_executor
from we_evaluation.experiment import (
    ExperimentConfig,
    check_filter_parameters,
    episode_specs,
    ignored_filter_parameters,
    run_specs,
)
from we_evaluation.metrics import completion_time, metric_summary, success_rate
from we_evaluation.metrics import json_number as _num
from we_evaluation.plots import save_png
from we_evaluation.provenance import provenance as run_provenance

__all__ = [
    "SWEEP_METRICS",
    "SweepCell",
    "SweepConfig",
    "SweepResult",
    "build_parser",
    "cell_rows",
    "main",
    "run_sweep",
    "write_sweep",
]

SWEEP_SCHEMA = "we_sweep/1"
#: Default episodes per cell: a quick look; a full sweep has hundreds per cell.
DEFAULT_EPISODES = 4

#: Per-trial metrics averaged per cell: EpisodeResult field -> (upper end of its range, label).
SWEEP_METRICS: dict[str, tuple[float, str]] = {
    "per_dof_acceptance_eq5": (1.0, "per-DOF acceptance (Eq. 5 flags)"),
    "action_acceptance_eq8": (1.0, "action acceptance (Eq. 8)"),
    "cosine_distance_eq7": (2.0, "cosine distance (Eq. 7)"),
    "burst_tempering": (1.0, "burst tempering (share of over-fast burst removed)"),
    "max_linear_step": (math.inf, "largest linear change per tick (m/s)"),
    "max_angular_step": (math.inf, "largest angular change per tick (rad/s)"),
    "max_gripper_step": (math.inf, "largest gripper change per tick (m/s)"),
}
#: The metrics whose largest value over a cell's episodes is a column too (``M_max``).
_LARGEST = ("max_linear_step", "max_angular_step", "max_gripper_step")
#: The plotted rate metrics: row key of the centre -> (low, high, label).
_RATES = {
    "success_rate": ("success_low", "success_high", "success rate (Laplace)"),
    "knock_over_rate": ("knock_over_low", "knock_over_high", "knock-over rate"),
}
_AXES = ("tolerance", "tolerance_per_second", "e_bound")


@dataclass(frozen=True)
class SweepCell:
    """One cell of the grid: a mode and the axis values it takes (``None``: not set, the filter
    node's default, or a parameter the mode does not have), and its episode settings."""

    mode: str
    tolerance: float | None
    tolerance_per_second: float | None
    e_bound: float | None
    settings: EpisodeSettings

    @property
    def operator_params(self) -> tuple[tuple[str, float], ...]:
        """The operator profile values the cell sets (``settings.operator_params``)."""
        return self.settings.operator_params


def _axis(name: str, values: Sequence[float]) -> tuple[float, ...]:
    values = tuple(float(v) for v in values)
    if len(set(values)) != len(values):
        raise EvaluationError(f"{name} values {list(values)} name a value twice")
    return values


@dataclass(frozen=True)
class SweepConfig:
    """The grid and how to run it.

    Attributes:
        modes: Filter modes (``EPISODE_MODES``), each a column of cells.
        tolerances: ``tol`` values (m/s, rad/s); empty: the filter node's default.
        tolerances_per_second: ``tol × control_rate`` values (m/s², rad/s²) instead of
            ``tolerances`` (not both).
        e_bounds: ``e_b`` values; empty: the node's default.
        episodes: Episodes per cell (>= 1).
        seed: Base seed (>= 0), the same for every cell (common random numbers).
        profiles: Operator profiles, assigned to episodes in turn.
        settings: Settings of every episode (control rate, time limit, ``m_r``, ``m_h``...); its
            ``tolerance``, ``tolerance_per_second`` and ``e_bound`` must be unset (the axes).
        workers: Local worker processes (>= 1), unused with ``scheduler``.
        scheduler: Address of a Dask distributed scheduler; ``None``: local processes.
        operator_grid: ``(name, values)`` axes over the simulated operator's profile fields
            (:data:`~we_evaluation.episode.OPERATOR_PARAMETERS`); every combination is a cell
            for every mode, set on every profile of the cell.
        seeds: Several base seeds instead of ``seed`` (every cell runs each).

    Raises:
        EvaluationError: a bad value (named), an axis no mode takes, or a value a filter refuses.
    """

    modes: tuple[str, ...]
    tolerances: tuple[float, ...] = ()
    tolerances_per_second: tuple[float, ...] = ()
    e_bounds: tuple[float, ...] = ()
    episodes: int = DEFAULT_EPISODES
    seed: int = 0
    profiles: tuple[str, ...] = tuple(DEFAULT_PROFILES)
    settings: EpisodeSettings = field(default_factory=EpisodeSettings)
    workers: int = 1
    scheduler: str | None = None
    operator_grid: tuple[tuple[str, tuple[float, ...]], ...] = ()
    seeds: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "operator_grid",
            tuple((name, _axis(name, values)) for name, values in self.operator_grid),
        )
        if self.settings.operator_params:
            raise EvaluationError("settings operator_params must be unset: operator_grid sets them")
        if not self.modes:
            raise EvaluationError("at least one mode is needed")
        if self.tolerances and self.tolerances_per_second:
            raise EvaluationError("tolerances and tolerances_per_second exclude each other")
        for name in ("tolerances", "tolerances_per_second", "e_bounds"):
            object.__setattr__(self, name, _axis(name, getattr(self, name)))
        set_here = [n for n in _AXES if getattr(self.settings, n) is not None]
        if set_here:
            raise EvaluationError(
                f"settings {', '.join(set_here)} must be unset: the sweep's axes set them"
            )
        check_filter_parameters(self.modes, self.representative)
        object.__setattr__(self, "_cells", tuple(self._make_cells()))

    @property
    def representative(self) -> EpisodeSettings:
        """The settings with the first value of each axis: which parameters the sweep sets."""
        return replace(
            self.settings,
            tolerance=self.tolerances[0] if self.tolerances else None,
            tolerance_per_second=(
                self.tolerances_per_second[0] if self.tolerances_per_second else None
            ),
            e_bound=self.e_bounds[0] if self.e_bounds else None,
        )

    @property
    def cells(self) -> tuple[SweepCell, ...]:
        """Every cell: per mode, per e_bound, per tolerance (the axes a mode takes)."""
        return self._cells  # type: ignore[attr-defined]  # set in __post_init__

    @property
    def executor(self) -> Executor:
        """The Dask cluster at ``scheduler``, else a local pool of ``workers`` processes."""
        return make_executor(self.workers, self.scheduler)

    def experiment(self, cell: SweepCell) -> ExperimentConfig:
        """The cell as an experiment of one mode (no traces kept): its episode specs, checked."""
        return ExperimentConfig(
            modes=(cell.mode,),
            episodes=self.episodes,
            seed=self.seed,
            workers=self.workers,
            profiles=self.profiles,
            settings=cell.settings,
            record_index=None,
            scheduler=self.scheduler,
            seeds=self.seeds,
        )

    def _make_cells(self) -> list[SweepCell]:
        names = [name for name, _ in self.operator_grid]
        combos = itertools.product(*(values for _, values in self.operator_grid))
        return [
            cell
            for combo in combos
            for cell in self._filter_cells(
                replace(self.settings, operator_params=tuple(zip(names, combo, strict=True)))
            )
        ]

    def _filter_cells(self, settings: EpisodeSettings) -> list[SweepCell]:
        cells = []
        for mode in self.modes:
            taken = mode_filter_parameters(mode)
            base = replace(settings, **{n: None for n in ("m_r", "m_h") if n not in taken})
            per_second = bool(self.tolerances_per_second)
            tolerances = self.tolerances_per_second if per_second else self.tolerances
            for e_bound in (self.e_bounds or (None,)) if "e_bound" in taken else (None,):
                for tol in (tolerances or (None,)) if "tolerance" in taken else (None,):
                    settings = replace(
                        base,
                        e_bound=e_bound,
                        tolerance=None if per_second else tol,
                        tolerance_per_second=tol if per_second else None,
                    )
                    cell = SweepCell(
                        mode,
                        tolerance=None if per_second else tol,
                        tolerance_per_second=tol if per_second else None,
                        e_bound=e_bound,
                        settings=settings,
                    )
                    self.experiment(cell)  # the filter session checks the values here
                    cells.append(cell)
        return cells


@dataclass(frozen=True)
class SweepResult:
    """Each cell's episode results (in episode order), in the order of ``config.cells``."""

    config: SweepConfig
    results: tuple[tuple[EpisodeResult, ...], ...]
    executor: str = ""
    wall_time: float = field(default=0.0, compare=False)


def run_sweep(
    config: SweepConfig,
    on_result: Callable[[EpisodeResult], None] | None = None,
    executor: Executor | None = None,
    runner: Callable[[EpisodeSpec], EpisodeResult] = run_episode,
) -> SweepResult:
    """Run every cell's episodes (all at once, on ``executor``, default ``config.executor``).

    Raises:
        EvaluationError: an episode failed (named) or the executor could not run them.
    """
    start = time.monotonic()
    executor = config.executor if executor is None else executor
    per_cell = [episode_specs(config.experiment(cell)) for cell in config.cells]
    ran = run_specs([spec for specs in per_cell for spec in specs], executor, on_result, runner)
    results, at = [], 0
    for specs in per_cell:
        results.append(tuple(ran[at : at + len(specs)]))
        at += len(specs)
    return SweepResult(config, tuple(results), executor.description, time.monotonic() - start)


def _in_force(cell: SweepCell) -> dict[str, float | None]:
    """The cell's axes and masses: the filter's values in force (``None`` where its mode has no
    such parameter), ``tolerance_per_second`` as given."""
    taken = mode_filter_parameters(cell.mode)
    session = filter_session_config(cell.mode, cell.settings) if taken else None
    values = {n: getattr(session, n) if n in taken else None for n in ("tolerance", "e_bound",
                                                                        "m_r", "m_h")}  # fmt: skip
    return {"tolerance": values["tolerance"], "tolerance_per_second": cell.tolerance_per_second,
            "e_bound": values["e_bound"], "m_r": values["m_r"], "m_h": values["m_h"]}  # fmt: skip


def cell_rows(result: SweepResult) -> list[dict[str, object]]:
    """One row per cell with the columns of ``sweep.csv`` (module docstring)."""
    rows = []
    for cell, episodes in zip(result.config.cells, result.results, strict=True):
        n = len(episodes)
        success = success_rate([r.success for r in episodes])
        knocks = success_rate([r.knocked_over for r in episodes])
        times = completion_time([r.completion_time for r in episodes if r.success])
        row: dict[str, object] = {"mode": cell.mode, **_in_force(cell)}
        row.update({f"operator_{name}": value for name, value in cell.operator_params})
        row.update(
            episodes=n,
            successes=success.successes,
            success_rate=success.laplace,
            success_low=success.low,
            success_high=success.high,
            knock_overs=knocks.successes,
            knock_over_rate=knocks.observed,
            knock_over_low=knocks.low,
            knock_over_high=knocks.high,
            completion_time_s=_num(times.mean),
            completion_time_low_s=_num(times.low),
            completion_time_high_s=_num(times.high),
        )
        for name, (upper, _) in SWEEP_METRICS.items():
            values = [getattr(r, name) for r in episodes if getattr(r, name) is not None]
            s = metric_summary(np.array(values, dtype=float), upper=upper)
            row.update({f"{name}_n": s.n, f"{name}_mean": _num(s.mean),
                        f"{name}_low": _num(s.low), f"{name}_high": _num(s.high)})  # fmt: skip
            if name in _LARGEST:
                row[f"{name}_max"] = _num(max(values, default=None))
        row.update(_against_passthrough(result, cell, episodes))
        rows.append(row)
    return rows


#: The figures compared with pass-through in each cell (``vs_passthrough_<figure>_*`` columns).
PASSTHROUGH_FIGURES: tuple[str, ...] = (
    "success",
    "knocked_over",
    "cosine_distance_eq7",
    "max_linear_step",
)


def _against_passthrough(
    result: SweepResult, cell: SweepCell, episodes: Sequence[EpisodeResult]
) -> dict[str, object]:
    """The paired differences of the cell's episodes minus those of the ``passthrough`` cell
    with the same operator values (:func:`~we_evaluation.comparisons.paired_comparison`), with
    their bootstrap interval and p value (McNemar exact for the binary figures, Wilcoxon for
    the others); empty values without such a cell or for pass-through itself."""
    reference = None
    if cell.mode != "passthrough":
        for other, rs in zip(result.config.cells, result.results, strict=True):
            if other.mode == "passthrough" and other.operator_params == cell.operator_params:
                reference = rs
                break
    compared = None if reference is None else paired_comparison(episodes, reference)
    out: dict[str, object] = {}
    for name in PASSTHROUGH_FIGURES:
        entry = None if compared is None else compared[name]
        diff = {} if entry is None else entry["difference"]
        p = None if entry is None else entry.get("mcnemar_p", entry.get("wilcoxon_p"))
        out.update({f"vs_passthrough_{name}_diff": diff.get("mean"),
                    f"vs_passthrough_{name}_low": diff.get("low"),
                    f"vs_passthrough_{name}_high": diff.get("high"),
                    f"vs_passthrough_{name}_p": p})  # fmt: skip
    return out


def _csv(rows: Sequence[dict[str, object]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return buf.getvalue()


def _episode_rows(result: SweepResult) -> list[dict[str, object]]:
    return [
        {"cell": i, "tolerance": c.tolerance, "tolerance_per_second": c.tolerance_per_second,
         "e_bound": c.e_bound, **{f"operator_{n}": v for n, v in c.operator_params},
         **{k: json.dumps(v, sort_keys=True) if isinstance(v, dict) else v
            for k, v in r.summary().items()}}
        for i, (c, rs) in enumerate(zip(result.config.cells, result.results, strict=True))
        for r in rs
    ]  # fmt: skip


def _config(result: SweepResult) -> dict[str, object]:
    cfg = result.config
    s = cfg.settings
    return {
        "modes": list(cfg.modes),
        "tolerances": list(cfg.tolerances),
        "tolerances_per_second": list(cfg.tolerances_per_second),
        "e_bounds": list(cfg.e_bounds),
        "m_r": s.m_r,
        "m_h": s.m_h,
        "episodes": cfg.episodes,
        "seed": cfg.seed,
        "seeds": [cfg.seed] if cfg.seeds is None else list(cfg.seeds),
        "operator_grid": {name: list(values) for name, values in cfg.operator_grid},
        "profiles": list(cfg.profiles),
        "control_rate_hz": s.control_rate,
        "time_limit_s": s.time_limit,
        "goal_noise_m": s.goal_noise,
        "whole_action": s.whole_action,
        "output_limiter": s.output_limiter,
        "executor": result.executor,
        "wall_time_s": round(result.wall_time, 3),
    }


def _panel(ax, rows: Sequence[dict[str, object]], key: str, low: str, high: str, x_key: str):
    """One metric against the tolerance: a line per (mode, e_bound), 95% intervals as bars; a mode
    without a tolerance as a dashed line across."""
    lines: dict[str, list[dict[str, object]]] = {}
    for row in rows:
        label = str(row["mode"]) + ("" if row["e_bound"] is None else f", e_b={row['e_bound']:g}")
        lines.setdefault(label, []).append(row)
    xs = [float(r[x_key]) for r in rows if r[x_key] is not None] or [0.0]
    for label, members in lines.items():
        y = np.array([np.nan if r[key] is None else r[key] for r in members], dtype=float)
        lo = np.array([np.nan if r[low] is None else r[low] for r in members], dtype=float)
        hi = np.array([np.nan if r[high] is None else r[high] for r in members], dtype=float)
        if members[0][x_key] is None:
            ax.hlines(y[0], min(xs), max(xs), linestyles="dashed", colors="gray", label=label)
            continue
        x = np.array([float(r[x_key]) for r in members])
        err = np.vstack([np.nan_to_num(y - lo), np.nan_to_num(hi - y)])
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label)
    ax.grid(True, alpha=0.3)


def _figures(rows: Sequence[dict[str, object]], per_second: bool) -> dict[str, Figure]:
    x_key = "tolerance_per_second" if per_second else "tolerance"
    x_label = "tol × rate (m/s², rad/s²)" if per_second else "tolerance tol (m/s, rad/s)"
    panels = {k: v for k, v in _RATES.items()}
    panels.update({name: (f"{name}_low", f"{name}_high", label)
                   for name, (_, label) in SWEEP_METRICS.items()})  # fmt: skip
    figures = {}
    overview = Figure(figsize=(15.0, 12.0), layout="constrained")
    FigureCanvasAgg(overview)
    grid = overview.subplots(3, 3).flat
    for (name, (low, high, label)), big in zip(panels.items(), grid, strict=True):
        key = name if name in _RATES else f"{name}_mean"
        fig = Figure(figsize=(7.0, 4.5), layout="constrained")
        FigureCanvasAgg(fig)
        for ax in (fig.subplots(), big):
            _panel(ax, rows, key, low, high, x_key)
            ax.set_xlabel(x_label)
            ax.set_title(label)
        fig.axes[0].legend(fontsize="small")
        figures[f"sweep_{name}.png"] = fig
    grid_axes = overview.axes
    grid_axes[0].legend(fontsize="small")
    overview.suptitle("Trade-off of the filter bounds: per cell mean or rate, 95% intervals")
    figures["sweep.png"] = overview
    return figures


def write_sweep(
    result: SweepResult,
    out: str | Path,
    *,
    plots: bool = True,
    provenance: dict | None = None,
) -> list[Path]:
    """Write ``sweep.csv``, ``episodes.csv``, ``sweep.json`` and (optionally) the PNG plots.

    Raises:
        EvaluationError: the folder or a file cannot be written.
    """
    out = Path(out)
    rows = cell_rows(result)
    texts = {
        "table.md": sweep_table(result.config, rows),
        "sweep.csv": _csv(rows),
        "episodes.csv": _csv(_episode_rows(result)),
        "sweep.json": json.dumps(
            {
                "schema": SWEEP_SCHEMA,
                "config": _config(result),
                "provenance": run_provenance() if provenance is None else provenance,
                "cells": rows,
            },
            indent=2,
        )
        + "\n",
    }
    paths = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name, text in texts.items():
            (out / name).write_text(text, encoding="utf-8")
            paths.append(out / name)
    except OSError as err:
        raise EvaluationError(f"cannot write the sweep into {str(out)!r}: {err}") from err
    if plots:
        per_second = bool(result.config.tolerances_per_second)
        for name, fig in _figures(rows, per_second).items():
            paths.append(save_png(fig, out / name))
    return paths


def _cell(row: dict[str, object], name: str, digits: int) -> str:
    diff = row[f"vs_passthrough_{name}_diff"]
    if diff is None:
        return ""
    low, high, p = (row[f"vs_passthrough_{name}_{k}"] for k in ("low", "high", "p"))
    shown_p = "=n/a" if p is None else f"={p:.3f}" if p >= 0.001 else "<0.001"
    return f"{diff:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}] p{shown_p}"


def sweep_table(config: SweepConfig, rows: Sequence[dict[str, object]]) -> str:
    """``table.md``: a row per cell, its operator values and bounds, its figures and its paired
    differences to pass-through at the same operator values (bootstrap 95% interval; p: McNemar
    exact for success and knock-overs, Wilcoxon for Eq. 7 and the largest step)."""
    names = [name for name, _ in config.operator_grid]
    seeds = [config.seed] if config.seeds is None else list(config.seeds)
    head = ["mode", *names, "tol", "e_b", "successes", "knock-overs", "Eq. 7 mean",
            "largest step lin (m/s)", "Δ success vs passthrough", "Δ knock-over rate",
            "Δ Eq. 7", "Δ largest step lin"]  # fmt: skip
    lines = [
        f"# Sweep ({config.episodes} episodes per cell and seed, seeds "
        f"{', '.join(map(str, seeds))}, profiles {', '.join(config.profiles)})",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for row in rows:
        cells = [str(row["mode"]), *(f"{row[f'operator_{n}']:g}" for n in names),
                 "" if row["tolerance"] is None else f"{row['tolerance']:g}",
                 "" if row["e_bound"] is None else f"{row['e_bound']:g}",
                 f"{row['successes']}/{row['episodes']}", str(row["knock_overs"]),
                 "n/a" if row["cosine_distance_eq7_mean"] is None
                 else f"{row['cosine_distance_eq7_mean']:.3f}",
                 "n/a" if row["max_linear_step_max"] is None
                 else f"{row['max_linear_step_max']:.3f}",
                 _cell(row, "success", 3), _cell(row, "knocked_over", 3),
                 _cell(row, "cosine_distance_eq7", 3),
                 _cell(row, "max_linear_step", 3)]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    """The ``we_sweep`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="we_sweep",
        description=(
            "The closed-loop evaluation over a grid of filter bounds (tolerance x e_bound x "
            "mode): writes sweep.csv (one row per cell), episodes.csv, sweep.json and the "
            "trade-off plots."
        ),
    )
    add_run_arguments(parser, episodes=DEFAULT_EPISODES, what="cell")
    add_filter_arguments(parser, grid=True)
    parser.add_argument(
        "--operator-param",
        action="append",
        default=[],
        type=_operator_axis,
        metavar="NAME=V1,V2,...",
        help="an axis over a field of the simulated operator's profiles, set on every profile "
        f"(repeatable; names: {', '.join(OPERATOR_PARAMETERS)}), e.g. tremor=0.004,0.016 "
        "or overspeed_rate=0.02,0.3,1",
    )
    parser.add_argument("--no-plots", action="store_true", help="do not draw the PNG plots")
    return parser


def _operator_axis(text: str) -> tuple[str, tuple[float, ...]]:
    """``NAME=V1,V2,...`` of ``--operator-param``."""
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or name not in OPERATOR_PARAMETERS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected NAME=V1,V2,... with NAME one of {', '.join(OPERATOR_PARAMETERS)}"
        )
    try:
        parsed = tuple(finite_float(v) for v in values.split(",") if v.strip())
    except argparse.ArgumentTypeError as err:
        raise argparse.ArgumentTypeError(f"{text!r}: {err}") from err
    if not parsed:
        raise argparse.ArgumentTypeError(f"{text!r}: no values")
    return name, parsed


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``we_sweep``; returns the process exit code (2 for bad arguments)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    started = run_provenance(None if argv is None else [parser.prog, *argv])
    check_out(parser, args.out)
    names = [name for name, _ in args.operator_param]
    if len(set(names)) != len(names):
        parser.error(f"--operator-param names a parameter twice: {names}")
    workers = workers_of(parser, args)
    try:
        config = SweepConfig(
            modes=flatten(args.modes),
            tolerances=args.tolerance or (),
            tolerances_per_second=args.tolerance_per_second or (),
            e_bounds=args.e_bound or (),
            episodes=args.episodes,
            seed=args.seed,
            profiles=flatten(args.profiles),
            settings=settings_from(args),
            workers=workers,
            scheduler=args.scheduler,
            operator_grid=tuple(args.operator_param),
            seeds=None if args.seeds is None else tuple(args.seeds),
        )
    except EvaluationError as err:
        parser.error(str(err))
    note_ignored(parser.prog, ignored_filter_parameters(config.modes, config.representative))
    cells = config.cells
    seeds = 1 if config.seeds is None else len(config.seeds)
    print(
        f"we_sweep: {len(cells)} cells x {config.episodes} episodes x {seeds} seed(s) = "
        f"{len(cells) * config.episodes * seeds} episodes on {config.executor.description}",
        file=sys.stderr,
    )

    def finish(result: SweepResult) -> None:
        paths = write_sweep(result, args.out, plots=not args.no_plots, provenance=started)
        print(
            f"we_sweep: {len(cells)} cells in {result.wall_time:.1f} s; wrote "
            f"{', '.join(sorted(p.name for p in paths))} to {args.out}"
        )

    total = len(cells) * config.episodes * seeds
    run = partial(run_sweep, config)
    return run_command(parser.prog, total, args.quiet, lambda on: run(on_result=on), finish)


if __name__ == "__main__":
    sys.exit(main())
