"""The experiment's outputs: ``summary.json``, ``table.md`` (Table I), PNG plots and mcap bags.

Statistics come from :mod:`we_evaluation.metrics`, the Fig. 5/6 plots from
:mod:`we_evaluation.plots`; only the bar chart of the figures per mode is drawn here.

``summary.json`` (schema ``we_eval/summary/2``)::

    {"schema": ..., "config": {...}, "paper_table_i": {...},
     "modes": {mode: {"episodes", "successes",
                      "success_rate": {"observed", "laplace", "low", "high"},
                      "completion_time_s": {"n", "geometric_mean", "low", "high"},
                      "cosine_distance_eq7": {"n", "geometric": {"mean", "low", "high", "zeros"},
                                              "arithmetic": {"mean", "sd", "low", "high"}},
                      "action_acceptance_eq8": {...}, "per_dof_acceptance_eq5": {...},
                      "zero_fallback_slack": {"n", "min", "negative_episodes"},
                      "knock_overs", "outcomes": {reason: count},
                      "largest_step": {"linear_m_s", "angular_rad_s", "gripper_m_s"},
                      "by_profile": {profile: {"episodes", "successes", "knock_overs"}},
                      "numeric_solver": {"episodes", "solved", "converged", "returned_x0",
                                         "violated", "converged_share", "returned_x0_share",
                                         "violated_share"} or null,
                      "tests_vs_we": {"success": {"chi2", "p"},
                                      "completion_time": {"student": T, "welch": T},
                                      "cosine_distance_eq7": {"student": T, "welch": T},
                                      "action_acceptance_eq8": {...},
                                      "per_dof_acceptance_eq5": {...}}}},
     "episodes": [one dict per episode]}

with ``T = {"t", "df", "p", "log_scale"}`` (or ``null``: too few values). The metrics:
``cosine_distance_eq7`` (Eq. 7), ``action_acceptance_eq8`` (Eq. 8, the paper's acceptance ratio:
share of steps with ``u_H·u_con > 0``), ``per_dof_acceptance_eq5`` (share of DOF-steps flagged
``accepted``, Eq. 5; not in the paper). ``geometric`` is the paper's summary (geometric mean,
95% log-scale t interval; ``zeros`` counts episodes at 0, which leave the interval undefined),
``arithmetic`` ours (mean, sample SD, 95% t interval). The tests against ``we``: ``student`` the
paper's two-sample t-test read literally (Student's, pooled variance, on the values), ``welch``
ours (Welch's; on log times for completion time). ``zero_fallback_slack`` is ``1 - Eq. 8 - Eq. 7``
per episode (:func:`we_evaluation.metrics.zero_fallback_slack`): its smallest value and the number
of episodes below ``-1e-9``; never negative for one zero-fallback MDA filter over the whole action
(``whole_action``). ``paper_table_i`` holds the paper's values and the slack of its summaries.

``largest_step`` is the largest change of the applied command from one control tick to the next
over every episode of the mode (norm of the linear and of the angular part, and the gripper; the
first tick counts from rest); ``config.output_limiter`` holds the acceleration limits of the
node's output limiter that the session applied (0.0: off, as for Table I).

``numeric_solver`` (mode ``we_numeric``; ``null`` for the modes without a numeric solver) sums the
episodes' solver counts (:class:`~we_evaluation.episode.EpisodeResult` ``numeric_*``): the
DOF-steps Eq. 5 rejected and SLSQP solved (Eq. 6), those it reported converged, those whose command
is the initial value ``x0 = u_R``, those whose command breaks ``|e_c| <= e_b``; each share is of
the solved DOF-steps over all the mode's episodes (``null`` with none solved). ``table.md`` shows
them in a row of their own when a mode has them.

Numbers that do not exist (no successful episode, no operator in ``autonomy``, a test with too
few values) are ``null``. Intervals are 95%.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from we_evaluation.comparisons import (
    INTERVAL_METHOD,
    mode_intervals,
    paired_comparison,
    phase_breakdown,
)
from we_evaluation.episode import EpisodeResult, EpisodeSettings, filter_session_config
from we_evaluation.errors import EvaluationError
from we_evaluation.experiment import ExperimentResult
from we_evaluation.metrics import (
    TRIAL_METRICS,
    MetricSummary,
    MetricTests,
    TrialRecord,
    TTest,
    comparison_table,
    zero_fallback_slack,
)
from we_evaluation.metrics import json_number as _num
from we_evaluation.plots import plot_commands, plot_effort_restitution, save_png
from we_evaluation.provenance import provenance as run_provenance

__all__ = [
    "PAPER_TABLE_I",
    "SLACK_TOLERANCE",
    "SUMMARY_SCHEMA",
    "WrittenReport",
    "episodes_csv",
    "summary",
    "table_markdown",
    "write_report",
]

SUMMARY_SCHEMA = "we_eval/summary/3"

#: Table I of Bowman & Zhang: WE-Filter against MDA over 90 runs each (user study); Eq. 7 and
#: Eq. 8 as the paper summarizes them (geometric means).
PAPER_TABLE_I: dict[str, dict[str, float]] = {
    "we": {
        "success_rate": 0.64,
        "completion_time_s": 38.6,
        "cosine_distance_eq7": 0.206,
        "action_acceptance_eq8": 0.973,
    },
    "mda": {
        "success_rate": 0.39,
        "completion_time_s": 56.2,
        "cosine_distance_eq7": 0.589,
        "action_acceptance_eq8": 0.681,
    },
}
PAPER_RUNS = 90
#: An episode's ``1 - Eq. 8 - Eq. 7`` counts as negative below this (rounding of an identity).
SLACK_TOLERANCE = 1e-9

#: The DOFs drawn in the Fig. 5/6-style plots: the two linear axes that carry most of the
#: motion, the yaw that a grasp preference changes, and the gripper.
PLOT_DOFS: tuple[int, ...] = (0, 2, 5, 6)
DOF_LABELS: tuple[str, ...] = ("vx (m/s)", "vy (m/s)", "vz (m/s)", "wx (rad/s)", "wy (rad/s)",
                               "wz (rad/s)", "g (m/s)")  # fmt: skip


@dataclass(frozen=True)
class WrittenReport:
    """What :func:`write_report` wrote: every path, and the table's markdown text."""

    paths: tuple[Path, ...]
    table_text: str
    summary: dict = field(repr=False)


def _nan(x: float | None) -> float:
    return math.nan if x is None else x


def _trial(result: EpisodeResult) -> TrialRecord:
    return TrialRecord(
        mode=result.mode,
        success=result.success,
        completion_time=result.completion_time,
        cosine_distance_eq7=_nan(result.cosine_distance_eq7),
        action_acceptance_eq8=_nan(result.action_acceptance_eq8),
        per_dof_acceptance_eq5=_nan(result.per_dof_acceptance_eq5),
    )


def _metric(m: MetricSummary) -> dict:
    g = m.geometric
    return {
        "n": m.n,
        "geometric": {"mean": _num(g.mean), "low": _num(g.low), "high": _num(g.high),
                      "zeros": g.zeros},
        "arithmetic": {"mean": _num(m.mean), "sd": _num(m.sd), "low": _num(m.low),
                       "high": _num(m.high)},
    }  # fmt: skip


def _test(test: TTest | None) -> dict | None:
    if test is None:
        return None
    return {"t": _num(test.statistic), "df": _num(test.df), "p": _num(test.p_value),
            "log_scale": test.log_scale}  # fmt: skip


def _tests(tests: MetricTests | None) -> dict:
    return {"student": None, "welch": None} if tests is None else {
        "student": _test(tests.student), "welch": _test(tests.welch)}  # fmt: skip


def _slack(results: Sequence[EpisodeResult]) -> dict[str, float | int | None]:
    """``1 - Eq. 8 - Eq. 7`` per episode: its smallest value, episodes below -SLACK_TOLERANCE."""
    slack = [
        zero_fallback_slack(r.cosine_distance_eq7, r.action_acceptance_eq8)
        for r in results
        if r.cosine_distance_eq7 is not None and r.action_acceptance_eq8 is not None
    ]
    slack = [x for x in slack if math.isfinite(x)]  # fmt: skip
    return {
        "n": len(slack),
        "min": _num(min(slack, default=None)),
        "negative_episodes": sum(x < -SLACK_TOLERANCE for x in slack),
    }


def _by_profile(results: Sequence[EpisodeResult]) -> dict[str, dict[str, int]]:
    """Episodes, successes and knock-overs per operator profile."""
    out: dict[str, dict[str, int]] = {}
    for r in results:
        entry = out.setdefault(r.profile, {"episodes": 0, "successes": 0, "knock_overs": 0})
        entry["episodes"] += 1
        entry["successes"] += int(r.success)
        entry["knock_overs"] += int(r.knocked_over)
    return dict(sorted(out.items()))


def _largest_step(results: Sequence[EpisodeResult]) -> dict[str, float | None]:
    """The largest per-tick change of the applied command over the episodes (None: none run)."""
    names = (("linear_m_s", "max_linear_step"), ("angular_rad_s", "max_angular_step"),
             ("gripper_m_s", "max_gripper_step"))  # fmt: skip
    return {key: _num(max((getattr(r, attr) for r in results), default=None))
            for key, attr in names}  # fmt: skip


_SOLVER_COUNTS = ("solved", "converged", "returned_x0", "violated")


def _numeric_solver(results: Sequence[EpisodeResult]) -> dict[str, int | float | None] | None:
    """The numeric solver's counts summed over the episodes that have them, with the shares of
    the solved DOF-steps; None when none has (a mode without a numeric solver)."""
    counted = [r for r in results if getattr(r, "numeric_solved", None) is not None]
    if not counted:
        return None
    totals = {name: sum(int(getattr(r, f"numeric_{name}")) for r in counted)
              for name in _SOLVER_COUNTS}  # fmt: skip
    solved = totals["solved"]
    shares = {f"{name}_share": totals[name] / solved if solved else None
              for name in _SOLVER_COUNTS[1:]}  # fmt: skip
    return {"episodes": len(counted), **totals, **shares}


def _limiter(settings: EpisodeSettings) -> dict[str, float]:
    config = filter_session_config("passthrough", settings)
    return {"max_linear_accel": config.max_linear_accel,
            "max_angular_accel": config.max_angular_accel}  # fmt: skip


def _paper() -> dict:
    out: dict = {"runs": PAPER_RUNS, "summary": "geometric mean"}
    for mode, values in PAPER_TABLE_I.items():
        slack = zero_fallback_slack(values["cosine_distance_eq7"], values["action_acceptance_eq8"])
        out[mode] = {**values, "zero_fallback_slack": round(slack, 12)}
    return out


def _eq7_sum(results: Sequence[EpisodeResult]) -> dict:
    """Eq. 7 as the paper writes it, ``Σ_t D_t`` per episode: its arithmetic and geometric mean
    over the episodes (it grows with the episode's length: compare like with like)."""
    values = np.array([np.nan if r.cosine_distance_eq7_sum is None else r.cosine_distance_eq7_sum
                       for r in results], dtype=float)  # fmt: skip
    values = values[np.isfinite(values)]
    positive = values[values > 0.0]
    return {
        "n": len(values),
        "arithmetic_mean": _num(values.mean()) if len(values) else None,
        "geometric_mean": _num(np.exp(np.log(positive).mean()))
        if len(positive) == len(values) and len(values)
        else (0.0 if len(values) else None),
        "zeros": int(len(values) - len(positive)),
    }


def summary(result: ExperimentResult, provenance: dict | None = None) -> dict:
    """The content of ``summary.json`` (see the module docstring); ``provenance`` (default:
    :func:`~we_evaluation.provenance.provenance` now) is written as it is."""
    table = comparison_table(
        {m: [_trial(r) for r in rs] for m, rs in result.episodes.items()},
        reference="we" if "we" in result.episodes else None,
    )
    rows = {row.summary.mode: row for row in table.rows}
    modes = {}
    for mode, results in result.episodes.items():
        row = rows[mode]
        s = row.summary
        tests = None
        if table.reference is not None and mode != table.reference:
            tests = {
                "success": None
                if row.success_test is None
                else {"chi2": _num(row.success_test.statistic), "p": _num(row.success_test.p_value)}
            }
            tests.update({name: _tests(row.tests.get(name))
                          for name in ("completion_time", *dict(TRIAL_METRICS))})  # fmt: skip
        modes[mode] = {
            "episodes": len(results),
            "successes": s.success.successes,
            "success_rate": {
                "observed": _num(s.success.observed),
                "laplace": _num(s.success.laplace),
                "low": _num(s.success.low),
                "high": _num(s.success.high),
            },
            "completion_time_s": {
                "n": s.time.n,
                "geometric_mean": _num(s.time.mean),
                "low": _num(s.time.low),
                "high": _num(s.time.high),
            },
            **{name: _metric(s.metric(name)) for name, _ in TRIAL_METRICS},
            "zero_fallback_slack": _slack(results),
            "knock_overs": sum(r.knocked_over for r in results),
            "largest_step": _largest_step(results),
            "outcomes": dict(sorted(Counter(r.outcome for r in results).items())),
            "by_profile": _by_profile(results),
            "tests_vs_we": tests,
            "paired_vs_we": None
            if mode == "we" or "we" not in result.episodes
            else paired_comparison(results, result.episodes["we"]),
            "intervals": mode_intervals(results),
            "cosine_distance_eq7_sum": _eq7_sum(results),
            "phases": phase_breakdown(results),
            "numeric_solver": _numeric_solver(results),
        }
    cfg = result.config
    return {
        "schema": SUMMARY_SCHEMA,
        "config": {
            "modes": list(cfg.modes),
            "episodes": cfg.episodes,
            "seed": cfg.seed,
            "seeds": list(getattr(cfg, "run_seeds", (cfg.seed,))),
            "workers": None if getattr(cfg, "scheduler", None) else cfg.workers,
            "scheduler": getattr(cfg, "scheduler", None),
            "profiles": list(cfg.profiles),
            "control_rate_hz": cfg.settings.control_rate,
            "time_limit_s": cfg.settings.time_limit,
            "goal_noise_m": cfg.settings.goal_noise,
            "operator_bag": cfg.settings.operator_bag,
            "whole_action": cfg.settings.whole_action,
            "adaptive": cfg.settings.adaptive,
            "filter_parameters": {
                name: getattr(cfg.settings, name)
                for name in ("m_r", "m_h", "e_bound", "tolerance", "tolerance_per_second")
            },
            "output_limiter": _limiter(cfg.settings),
            "wall_time_s": round(result.wall_time, 3),
            "interval_method": INTERVAL_METHOD,
        },
        "provenance": run_provenance() if provenance is None else provenance,
        "paper_table_i": _paper(),
        "modes": modes,
        "episodes": [r.summary() for rs in result.episodes.values() for r in rs],
    }


def _fmt(x: float | None, digits: int) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def _interval(d: dict, key: str, digits: int) -> str:
    if d[key] is None:
        return "n/a"
    if d.get("zeros"):  # a geometric mean of values with zeros: 0, no log interval
        return f"{_fmt(d[key], digits)} ({d['zeros']} at 0)"
    if d.get("low") is None or d.get("high") is None:
        return _fmt(d[key], digits)
    return f"{_fmt(d[key], digits)} [{_fmt(d['low'], digits)}, {_fmt(d['high'], digits)}]"


def _p(test: dict | None) -> str:
    if test is None or test.get("p") is None:
        return "n/a"
    p = test["p"]
    return f"{p:.3f}" if p >= 0.001 else "<0.001"


def _p_cell(tests: dict | None, name: str, which: tuple[str, ...]) -> str:
    """`` (p=...)`` of figure ``name`` against ``we``: of its tests ``which`` (``()``: the entry
    is the test itself); "" for ``we`` itself or without any p value."""
    if tests is None or tests.get(name) is None:
        return ""
    found = [_p(tests[name].get(w)) for w in which] if which else [_p(tests[name])]
    if all(p == "n/a" for p in found):
        return ""
    text = " / ".join(found)
    return f" (p{text})" if text.startswith("<") else f" (p={text})"


#: Table I's figures as rows: label, summary key, where the value is, digits, the test's key in
#: ``tests_vs_we`` and which of its tests give the p value (the paper's ``student``, our
#: ``welch``), the paper's key.
_ROWS: tuple[tuple[str, str, tuple[str, ...], int, str, tuple[str, ...], str | None], ...] = (
    ("Success rate (Laplace)", "success_rate", ("laplace",), 2, "success", (), "success_rate"),
    ("Completion time (s, geo. mean; p: Student / Welch log)", "completion_time_s",
     ("geometric_mean",), 1, "completion_time", ("student", "welch"), "completion_time_s"),
    ("Cosine distance (Eq. 7), geo. mean (paper's summary; p: Student)", "cosine_distance_eq7",
     ("geometric", "mean"), 3, "cosine_distance_eq7", ("student",), "cosine_distance_eq7"),
    ("Cosine distance (Eq. 7), mean (ours; p: Welch)", "cosine_distance_eq7",
     ("arithmetic", "mean"), 3, "cosine_distance_eq7", ("welch",), None),
    ("Action acceptance (Eq. 8: u_H·u_con > 0), geo. mean (paper's summary; p: Student)",
     "action_acceptance_eq8", ("geometric", "mean"), 3, "action_acceptance_eq8", ("student",),
     "action_acceptance_eq8"),
    ("Action acceptance (Eq. 8), mean (ours; p: Welch)", "action_acceptance_eq8",
     ("arithmetic", "mean"), 3, "action_acceptance_eq8", ("welch",), None),
    ("Per-DOF acceptance (Eq. 5 flags), mean (ours, not in the paper; p: Welch)",
     "per_dof_acceptance_eq5", ("arithmetic", "mean"), 3, "per_dof_acceptance_eq5", ("welch",),
     None),
)  # fmt: skip


def _at(entry: dict, where: tuple[str, ...]) -> tuple[dict, str]:
    """The dict holding the value at path ``where`` in ``entry`` (its interval beside it), and
    the value's key."""
    *outer, key = where
    for k in outer:
        entry = entry[k]
    return entry, key


def table_markdown(data: dict) -> str:
    """``table.md``: Table I's layout (a row per figure, a column per mode), the paper beside it
    (its values in the rows of its own summaries)."""
    modes = data["modes"]
    names = list(modes)
    head = "| | " + " | ".join(names) + " | paper WE | paper MDA |"
    seeds = data["config"].get("seeds") or [data["config"]["seed"]]
    lines = [
        f"# Closed-loop evaluation ({data['config']['episodes']} episodes per mode and seed, "
        f"seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))})",
        "",
        "Table I layout; 95% intervals in brackets; p: each mode against `we` (N-1 χ² for "
        "success). Eq. 7 and Eq. 8 in the paper's summary (geometric mean, log-scale interval, "
        "Student's two-sample t-test) and in ours (arithmetic mean, t interval, Welch's t-test). "
        "Eq. 8, action acceptance, is the paper's acceptance ratio: the share of steps with "
        "u_H·u_con > 0 over the whole action (an idle step is not accepted). Eq. 5, per-DOF "
        "acceptance, is the share of DOF-steps the filter flagged accepted (idle steps left "
        "out); the paper has no such figure. Slack: 1 − Eq. 8 − Eq. 7 per episode, never "
        "negative for one zero-fallback MDA filter over the whole action (`--whole-action`); "
        "the paper's summaries give the smallest slack of their runs an upper bound, negative "
        "for both filters. Paper: 90 user-study runs per filter.",
        "",
        head,
        "|" + "---|" * (len(names) + 3),
    ]
    limiter = data["config"].get("output_limiter") or {}
    if limiter.get("max_linear_accel") or limiter.get("max_angular_accel"):
        lines[2:2] = [
            f"Output limiter on (max_linear_accel {limiter['max_linear_accel']:g} m/s², "
            f"max_angular_accel {limiter['max_angular_accel']:g} rad/s²): not the paper's filter "
            "alone.",
            "",
        ]
    paper = data["paper_table_i"]
    for label, key, where, digits, test, which, paper_key in _ROWS:
        cells = [_interval(*_at(modes[m][key], where), digits)
                 + _p_cell(modes[m]["tests_vs_we"], test, which) for m in names]  # fmt: skip
        theirs = " | |" if paper_key is None else "".join(
            f" | {paper[m][paper_key]:.{digits}f}" for m in ("we", "mda"))  # fmt: skip
        lines.append(f"| {label} | " + " | ".join(cells) + theirs + " |")
    slack_cells = []
    for m in names:
        slack = modes[m]["zero_fallback_slack"]
        below = f"{slack['negative_episodes']}/{slack['n']} < 0"
        low = slack["min"]
        shown = "n/a" if low is None else f"{low:.3f}" if abs(low) >= 1e-3 else f"{low:.2e}"
        slack_cells.append(shown if low is None else f"{shown} ({below})")
    lines.append(
        "| Slack 1 − Eq. 8 − Eq. 7, smallest episode (episodes below 0) | "
        + " | ".join(slack_cells)
        + " | "
        + " | ".join(f"≤ {paper[m]['zero_fallback_slack']:.3f}" for m in ("we", "mda"))
        + " |"
    )
    lines.append(
        "| Successes / episodes | "
        + " | ".join(f"{modes[m]['successes']}/{modes[m]['episodes']}" for m in names)
        + " | | |"
    )
    lines.append(
        "| Knock-overs | " + " | ".join(str(modes[m]["knock_overs"]) for m in names) + " | | |"
    )
    for label, key in (("Largest step, linear (m/s per tick)", "linear_m_s"),
                       ("Largest step, angular (rad/s per tick)", "angular_rad_s")):  # fmt: skip
        cells = [_fmt(modes[m]["largest_step"][key], 3) for m in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " | | |")
    lines.append(
        "| Outcomes | "
        + " | ".join(", ".join(f"{k} {v}" for k, v in modes[m]["outcomes"].items()) for m in names)
        + " | | |"
    )
    lines.extend(_paired_rows(modes, names))
    if any(modes[m].get("numeric_solver") for m in names):
        lines.append(
            "| Numeric solver (Eq. 6 by the mode's solver: SLSQP, trust-constr for "
            "we_numeric_tc*): converged / returned x0 = u_R / violates the e_c bound, share of "
            "the solved DOF-steps | "
            + " | ".join(_solver_cell(modes[m].get("numeric_solver")) for m in names)
            + " | | |"
        )
    lines.extend(["", *phase_table(modes)])
    return "\n".join(lines) + "\n"


def _boot(entry: dict | None, digits: int) -> str:
    """``mean [low, high]`` of a bootstrap entry (``n/a`` without values)."""
    if entry is None or entry.get("mean") is None:
        return "n/a"
    if entry.get("low") is None:
        return _fmt(entry["mean"], digits)
    low, high = _fmt(entry["low"], digits), _fmt(entry["high"], digits)
    return f"{_fmt(entry['mean'], digits)} [{low}, {high}]"


def _pv(p: float | None) -> str:
    return "n/a" if p is None else f"{p:.3f}" if p >= 0.001 else "<0.001"


def _paired_cell(paired: dict | None, name: str, digits: int) -> str:
    """The paired comparison of figure ``name`` against ``we``: difference [interval] and p."""
    if paired is None:
        return "(reference)"
    entry = paired[name]
    diff = _boot(entry["difference"], digits)
    if "mcnemar_p" in entry:
        return (f"{diff}; McNemar p={_pv(entry['mcnemar_p'])} "
                f"({entry['mode_only']} vs {entry['reference_only']} discordant)")  # fmt: skip
    logp = (
        ""
        if entry["paired_t_log_p"] is None
        else f", paired t log p={_pv(entry['paired_t_log_p'])}"
    )
    return f"{diff}; Wilcoxon p={_pv(entry['wilcoxon_p'])}{logp}; {entry['pairs']} pairs"


#: The rows of the paired comparisons and bootstrap intervals: label, digits, the cell.
_PAIRED_ROWS: tuple[tuple[str, str, int], ...] = (
    ("Success, paired: difference to `we` [bootstrap 95%]; McNemar exact p", "success", 3),
    ("Knock-overs, paired: difference in rate to `we`; McNemar exact p", "knocked_over", 3),
    ("Completion time (s), paired (both succeeded): mean difference; Wilcoxon, paired t on logs",
     "completion_time", 1),
    ("Eq. 7 (per-step mean), paired: mean difference; Wilcoxon, paired t on logs",
     "cosine_distance_eq7", 3),
    ("Eq. 7 (paper's Σ_t), paired: mean difference; Wilcoxon, paired t on logs",
     "cosine_distance_eq7_sum", 1),
    ("Eq. 8, paired: mean difference; Wilcoxon, paired t on logs", "action_acceptance_eq8", 3),
    ("Largest step per episode, linear (m/s), paired: mean difference; Wilcoxon",
     "max_linear_step", 3),
    ("Burst tempering, paired (both with a burst): mean difference; Wilcoxon",
     "burst_tempering", 3),
)  # fmt: skip

#: The bootstrap rows of every mode: label, key in ``intervals``, digits.
_INTERVAL_ROWS: tuple[tuple[str, str, int], ...] = (
    ("Success rate, observed [bootstrap 95%, episodes within profiles]", "success_rate", 3),
    ("Knock-over rate [bootstrap 95%]", "knock_over_rate", 3),
    ("Eq. 7 as the paper writes it, Σ_t D_t per episode: mean [bootstrap 95%]",
     "cosine_distance_eq7_sum_mean", 1),
    ("Largest step per episode, linear (m/s per tick): mean [bootstrap 95%]",
     "max_linear_step_mean", 3),
    ("Largest step per episode, angular (rad/s per tick): mean [bootstrap 95%]",
     "max_angular_step_mean", 3),
    ("Burst tempering: mean over episodes with a burst [bootstrap 95%]",
     "burst_tempering_mean", 3),
)  # fmt: skip


def _paired_rows(modes: dict, names: Sequence[str]) -> list[str]:
    """The bootstrap rows of every mode, then the paired comparisons against ``we``."""
    lines = []
    for label, key, digits in _INTERVAL_ROWS:
        cells = [_boot((modes[m].get("intervals") or {}).get(key), digits) for m in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " | | |")
    if any(modes[m].get("paired_vs_we") for m in names):
        for label, key, digits in _PAIRED_ROWS:
            cells = [_paired_cell(modes[m].get("paired_vs_we"), key, digits) for m in names]
            lines.append(f"| {label} | " + " | ".join(cells) + " | | |")
    return lines


def phase_table(modes: dict) -> list[str]:
    """Markdown lines: per mode and task phase, the failed episodes that ended in the phase and
    the share of the phase's operator steps with a zero command (``u_con = 0``)."""
    names = [m for m in modes if modes[m].get("phases")]
    if not names:
        return []
    phases = list(modes[names[0]]["phases"])
    lines = [
        "Failures by the task phase they ended in (the simulated operator's phase), and the "
        "share of each phase's steps with u_con = 0 (all 7 DOF):",
        "",
        "| mode | " + " | ".join(phases) + " |",
        "|---|" + "---|" * len(phases),
    ]
    for m in names:
        cells = []
        for phase in phases:
            entry = modes[m]["phases"][phase]
            share = (
                "n/a"
                if entry["zero_command_share"] is None
                else f"{entry['zero_command_share']:.2f}"
            )
            cells.append(f"{entry['failures_ended']} failed, u_con=0 {share}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return lines


def _solver_cell(solver: dict | None) -> str:
    """``converged / returned x0 / violated`` shares and the number of solves; n/a without any."""
    if solver is None:
        return "n/a"
    shares = " / ".join(
        _fmt(solver[f"{name}_share"], 3) for name in ("converged", "returned_x0", "violated")
    )
    return f"{shares} of {solver['solved']}"


def _centre_interval(entry: dict, where: tuple[str, ...]) -> tuple[float, float, float]:
    d, key = _at(entry, where)
    return tuple(np.nan if d.get(k) is None else d[k] for k in (key, "low", "high"))  # type: ignore[return-value]


#: The bar chart's panels: title, summary key, where the bar's value is, the paper's key.
_PANELS: tuple[tuple[str, str, tuple[str, ...], str | None], ...] = (
    ("success rate (Laplace)", "success_rate", ("laplace",), "success_rate"),
    ("completion time (s, geo. mean)", "completion_time_s", ("geometric_mean",),
     "completion_time_s"),
    ("cosine distance (Eq. 7)\nbars: geo. mean (paper's summary), dots: mean",
     "cosine_distance_eq7", ("geometric", "mean"), "cosine_distance_eq7"),
    ("action acceptance (Eq. 8: u_H·u_con > 0)\nbars: geo. mean (paper's summary), dots: mean",
     "action_acceptance_eq8", ("geometric", "mean"), "action_acceptance_eq8"),
    ("per-DOF acceptance (Eq. 5 flags), mean\n(not in the paper)", "per_dof_acceptance_eq5",
     ("arithmetic", "mean"), None),
)  # fmt: skip


def _bar_chart(data: dict, episodes: Sequence[dict]) -> Figure:
    """The figures per mode with their 95% intervals, the paper's values as crosses; the last
    panel is Eq. 8 against Eq. 7 per episode with the zero-fallback MDA bound."""
    modes = data["modes"]
    names = list(modes)
    fig = Figure(figsize=(15.0, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3)
    x = np.arange(len(names))
    for ax, (title, key, where, paper_key) in zip(axes.flat, _PANELS, strict=False):
        values = np.array([_centre_interval(modes[m][key], where) for m in names], dtype=float)
        centre, low, high = values.T
        err = np.vstack([np.nan_to_num(centre - low), np.nan_to_num(high - centre)])
        ax.bar(x, np.nan_to_num(centre), yerr=err, capsize=4, color="tab:blue", alpha=0.8)
        if where[0] == "geometric":
            mean = [np.nan if modes[m][key]["arithmetic"]["mean"] is None
                    else modes[m][key]["arithmetic"]["mean"] for m in names]  # fmt: skip
            ax.plot(x, mean, "o", color="tab:orange", label="arithmetic mean (ours)")
            ax.legend(loc="best", fontsize="small")
        for i, m in enumerate(names):
            if paper_key is not None and m in PAPER_TABLE_I:
                ax.plot(i, PAPER_TABLE_I[m][paper_key], "kx", ms=9, mew=2,
                        label="paper Table I" if m == "we" else None)  # fmt: skip
            zeros = (
                modes[m][key].get("geometric", {}).get("zeros") if where[0] == "geometric" else 0
            )
            if np.isnan(centre[i]) or zeros:
                text = f"0: {zeros} at 0" if zeros else "n/a"
                ax.text(i, 0.0, text, ha="center", va="bottom", fontsize="small")
        ax.set_xticks(x, names, rotation=20)
        ax.set_title(title, fontsize="medium")
        ax.grid(True, axis="y", alpha=0.3)
    axes.flat[0].legend(loc="best", fontsize="small")
    _slack_panel(axes.flat[5], names, episodes)
    fig.suptitle(f"{data['config']['episodes']} episodes per mode, 95% intervals")
    return fig


def _slack_panel(ax, names: Sequence[str], episodes: Sequence[dict]) -> None:
    """Eq. 8 against Eq. 7 per episode, the line Eq. 7 = 1 − Eq. 8 (one zero-fallback MDA
    filter stays on or below it) and the paper's pairs."""
    for m in names:
        pts = [(e["action_acceptance_eq8"], e["cosine_distance_eq7"]) for e in episodes
               if e["mode"] == m and e["action_acceptance_eq8"] is not None
               and e["cosine_distance_eq7"] is not None]  # fmt: skip
        if pts:
            a, d = np.array(pts, dtype=float).T
            ax.plot(a, d, ".", ms=5, label=m)
    ax.plot([0.0, 1.0], [1.0, 0.0], "k--", lw=1.0, label="Eq. 7 = 1 − Eq. 8")
    for m, marker in (("we", "X"), ("mda", "P")):
        p = PAPER_TABLE_I[m]
        ax.plot(p["action_acceptance_eq8"], p["cosine_distance_eq7"], marker, color="black",
                ms=10, label=f"paper {m.upper()}")  # fmt: skip
    ax.set_xlabel("action acceptance (Eq. 8)")
    ax.set_ylabel("cosine distance (Eq. 7)")
    ax.set_title("per episode; one zero-fallback MDA filter over the\nwhole action stays on "
                 "or below the line", fontsize="medium")  # fmt: skip
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="x-small")


def _trace_plots(result: ExperimentResult, out: Path) -> list[Path]:
    """Fig. 5 (u_H against u_con) and Fig. 6 (W_c, e_c) of each mode's recorded episode."""
    paths = []
    labels = [DOF_LABELS[i] for i in PLOT_DOFS]
    cols = list(PLOT_DOFS)
    for mode in result.episodes:
        recorded = result.recorded(mode)
        if recorded is None or mode == "autonomy":
            continue
        tr = recorded.trace
        title = f"{mode}, episode {recorded.index} ({recorded.profile}, {recorded.outcome})"
        figures = (
            f"Eq. 8 action acceptance {_fmt(recorded.action_acceptance_eq8, 3)}, "
            f"Eq. 5 per-DOF {_fmt(recorded.per_dof_acceptance_eq5, 3)}, "
            f"Eq. 7 {_fmt(recorded.cosine_distance_eq7, 3)}"
        )
        fig5 = plot_commands(
            tr.t, tr.u_h[:, cols], {mode: tr.u_con[:, cols]}, u_r=tr.u_r[:, cols],
            accepted={mode: tr.accepted[:, cols]}, labels=labels,
            title=f"Fig. 5 style: {title}\n{figures}",
        )  # fmt: skip
        paths.append(save_png(fig5, out / f"fig5_commands_{mode}.png"))
        fig6 = plot_effort_restitution(
            tr.t, tr.effort[:, cols], tr.e_c[:, cols], labels=labels,
            title=f"Fig. 6 style: {title}",
        )  # fmt: skip
        paths.append(save_png(fig6, out / f"fig6_effort_{mode}.png"))
    return paths


def write_report(
    result: ExperimentResult,
    out: str | Path,
    *,
    plots: bool = True,
    bags: bool = True,
    provenance: dict | None = None,
    episode_list: bool = True,
) -> WrittenReport:
    """Write ``summary.json``, ``table.md`` and (optionally) the plots and bags into ``out``.

    ``episodes.csv`` holds one row per episode (the fields of ``summary.json``'s ``episodes``,
    phase counts as JSON); ``episode_list=False`` leaves that list out of ``summary.json`` (the
    committed ``results/`` keep it in the CSV only). Files of an earlier run with the same names
    are replaced; a bag is replaced only once its successor is complete.
    """
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise EvaluationError(f"cannot create output directory {str(out)!r}: {err}") from err
    data = summary(result, provenance)
    text = table_markdown(data)
    written = data if episode_list else {k: v for k, v in data.items() if k != "episodes"}
    paths = [_write_text(out / "summary.json", json.dumps(written, indent=2) + "\n"),
             _write_text(out / "table.md", text),
             _write_text(out / "episodes.csv", episodes_csv(data["episodes"]))]  # fmt: skip
    if plots:
        paths.append(save_png(_bar_chart(data, data["episodes"]), out / "figures_per_mode.png"))
        paths.extend(_trace_plots(result, out))
    if bags:
        from we_evaluation.bags import write_episode_bag

        for mode in result.episodes:
            recorded = result.recorded(mode)
            if recorded is not None:
                paths.append(write_episode_bag(recorded, out / f"bag_{mode}"))
    return WrittenReport(tuple(paths), text, data)


def episodes_csv(episodes: Sequence[dict]) -> str:
    """One CSV row per episode dict (columns of the first; dicts as compact JSON)."""
    if not episodes:
        return ""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(episodes[0]), lineterminator="\n")
    writer.writeheader()
    for e in episodes:
        writer.writerow({k: json.dumps(v, sort_keys=True, separators=(",", ":"))
                         if isinstance(v, dict) else v for k, v in e.items()})  # fmt: skip
    return buf.getvalue()


def _write_text(path: Path, text: str) -> Path:
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    except OSError as err:
        raise EvaluationError(f"cannot write {str(path)!r}: {err}") from err
    return path
