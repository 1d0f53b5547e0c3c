"""The paired comparisons, bootstrap intervals and phase breakdown of ``summary.json``.

Built from :class:`~we_evaluation.episode.EpisodeResult` lists with the statistics of
:mod:`we_evaluation.paired`. Episodes pair across modes by ``(seed, index)``; intervals
resample episodes within operator profiles (:func:`~we_evaluation.paired.stratified_bootstrap`).

:func:`paired_comparison` (a mode against a reference mode, e.g. ``we`` in Table I or
``passthrough`` in the operator sweep), per figure::

    binary (success, knocked_over):
        {"pairs", "mode_only", "reference_only", "mcnemar_p",
         "difference": {"mean", "low", "high"}}         # rate of the mode minus the reference's
    continuous (PAIRED_FIGURES):
        {"pairs", "difference": {"mean", "low", "high"},  # mean of (mode - reference)
         "wilcoxon_p", "wilcoxon_statistic",
         "paired_t_log_p", "paired_t_log_pairs"}        # only for LOG_FIGURES, else null

A continuous figure pairs only the episodes where both have a value (completion time: both
succeeded; burst tempering: both had a burst step). :func:`mode_intervals` gives each mode's
rates and means with bootstrap intervals, :func:`phase_breakdown` its steps, zero-command share
and failures per task phase.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from we_evaluation.episode import TASK_PHASES, EpisodeResult
from we_evaluation.metrics import json_number as _num
from we_evaluation.paired import (
    BOOTSTRAP_RESAMPLES,
    Interval,
    mcnemar_exact,
    paired_t_log,
    stratified_bootstrap,
    wilcoxon_signed_rank,
)

__all__ = [
    "BINARY_FIGURES",
    "INTERVAL_METHOD",
    "LOG_FIGURES",
    "PAIRED_FIGURES",
    "mode_intervals",
    "paired_comparison",
    "phase_breakdown",
]

#: How the intervals are computed (written into ``summary.json``).
INTERVAL_METHOD = (
    f"95% percentile bootstrap, {BOOTSTRAP_RESAMPLES} resamples of the episodes (paired "
    "episodes together) with replacement within each operator profile"
)
BINARY_FIGURES: tuple[str, ...] = ("success", "knocked_over")
#: The continuous figures compared pair by pair (EpisodeResult attributes).
PAIRED_FIGURES: tuple[str, ...] = (
    "completion_time",
    "cosine_distance_eq7",
    "cosine_distance_eq7_sum",
    "action_acceptance_eq8",
    "per_dof_acceptance_eq5",
    "max_linear_step",
    "max_angular_step",
    "burst_tempering",
)
#: The figures the paper summarises by geometric means: their paired t-test is on logarithms.
LOG_FIGURES: frozenset[str] = frozenset(
    ("completion_time", "cosine_distance_eq7", "cosine_distance_eq7_sum", "action_acceptance_eq8")
)
#: The per-mode figures with a bootstrap interval: (summary key, attribute, statistic).
_INTERVAL_FIGURES: tuple[tuple[str, str], ...] = (
    ("success_rate", "success"),
    ("knock_over_rate", "knocked_over"),
    ("cosine_distance_eq7_sum_mean", "cosine_distance_eq7_sum"),
    ("max_linear_step_mean", "max_linear_step"),
    ("max_angular_step_mean", "max_angular_step"),
    ("burst_tempering_mean", "burst_tempering"),
)


def _value(result: EpisodeResult, name: str) -> float:
    value = getattr(result, name)
    return math.nan if value is None else float(value)


def _interval(interval: Interval) -> dict[str, float | int | None]:
    return {"mean": _num(interval.estimate), "low": _num(interval.low),
            "high": _num(interval.high), "n": interval.n}  # fmt: skip


def mode_intervals(results: Sequence[EpisodeResult]) -> dict[str, dict]:
    """Each of a mode's rates and means (:data:`_INTERVAL_FIGURES`) with its bootstrap interval."""
    strata = [r.profile for r in results]
    return {
        key: _interval(stratified_bootstrap([_value(r, name) for r in results], strata))
        for key, name in _INTERVAL_FIGURES
    }


def _pairs(
    results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult]
) -> list[tuple[EpisodeResult, EpisodeResult]]:
    by_key = {(r.seed, r.index): r for r in reference}
    return [(r, by_key[(r.seed, r.index)]) for r in results if (r.seed, r.index) in by_key]


def paired_comparison(
    results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult]
) -> dict[str, dict]:
    """The mode's episodes against the reference's, pair by pair (module docstring)."""
    pairs = _pairs(results, reference)
    strata = [a.profile for a, _ in pairs]
    out: dict[str, dict] = {}
    for name in BINARY_FIGURES:
        a = np.array([bool(getattr(x, name)) for x, _ in pairs], dtype=bool)
        b = np.array([bool(getattr(y, name)) for _, y in pairs], dtype=bool)
        test = mcnemar_exact(a, b)
        diff = stratified_bootstrap(a.astype(float) - b.astype(float), strata)
        out[name] = {"pairs": test.pairs, "mode_only": test.only_a,
                     "reference_only": test.only_b, "mcnemar_p": _num(test.p_value),
                     "difference": _interval(diff)}  # fmt: skip
    for name in PAIRED_FIGURES:
        a = np.array([_value(x, name) for x, _ in pairs])
        b = np.array([_value(y, name) for _, y in pairs])
        wilcoxon = wilcoxon_signed_rank(a, b)
        logt = paired_t_log(a, b) if name in LOG_FIGURES else None
        diff = stratified_bootstrap(a - b, strata)
        out[name] = {
            "pairs": diff.n,
            "difference": _interval(diff),
            "wilcoxon_p": None if wilcoxon is None else _num(wilcoxon.p_value),
            "wilcoxon_statistic": None if wilcoxon is None else _num(wilcoxon.statistic),
            "paired_t_log_p": None if logt is None else _num(logt.p_value),
            "paired_t_log_pairs": None if logt is None else logt.n,
        }
    return out


def phase_breakdown(results: Sequence[EpisodeResult]) -> dict[str, dict]:
    """Per task phase (:data:`~we_evaluation.episode.TASK_PHASES`): the operator steps spent in
    it, the share of them with a zero command (``u_con = 0``, all 7 DOF), the failed episodes
    that ended in it, and those failures' reasons."""
    out: dict[str, dict] = {}
    for phase in TASK_PHASES:
        steps = sum(r.phase_steps.get(phase, 0) for r in results)
        zero = sum(r.phase_zero_steps.get(phase, 0) for r in results)
        failed = [r for r in results if not r.success and r.end_phase == phase]
        reasons: dict[str, int] = {}
        for r in failed:
            reasons[r.outcome] = reasons.get(r.outcome, 0) + 1
        out[phase] = {
            "steps": steps,
            "zero_command_share": _num(zero / steps) if steps else None,
            "failures_ended": len(failed),
            "failure_outcomes": dict(sorted(reasons.items())),
        }
    return out
