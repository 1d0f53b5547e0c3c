"""Evaluation metrics of the paper and the statistics of its Table I.

Per trial (one episode of ``T`` steps of an action of ``dof`` components, ``u_H`` the human's
action, ``u_con`` the command applied in its place):

* :func:`mean_cosine_distance` (Eq. 7): how far ``u_con`` points from ``u_H``, over a trial (per
  step: :func:`we_common.action_metrics.cosine_distance`). Zero vectors, which Eq. 7 leaves
  undefined (0/0): ``D = 0`` when both are zero, ``D = 1`` (orthogonal) when exactly one is.
* :func:`action_acceptance` (Eq. 8, the paper's acceptance ratio): the share of steps with
  ``u_H·u_con > 0`` over the whole action vector; a step with ``u_H = 0`` has ``u_H·u_con = 0``
  and is not accepted. The filter node's ``action_acceptance_eq8`` (``we_filter.diagnostics``).
* :func:`per_dof_acceptance` (Eq. 5): the share of DOF-steps the filter flagged ``accepted``
  (the WE-Filter's ``|e_R| < e_b``, the human component admitted unchanged; a baseline flags by
  its own rule); steps with ``u_H = 0`` are left out. Not the paper's Eq. 8: a DOF the
  WE-Filter replaces (Eq. 6) still moves the operator's way, and Eq. 8 counts such a step as
  accepted. The filter node's ``per_dof_acceptance_eq5`` counts the same flags over the twist
  alone and with idle steps.
* :func:`zero_fallback_slack`: ``1 - Eq. 8 - Eq. 7``, never negative on a run of the paper's
  zero-fallback MDA (Eq. 1 over the whole action, ``u_con = 0`` on rejection; the derivation is
  in its docstring). The paper's Table I has -0.270 for MDA.

A step without an operator (``u_H`` all NaN: mode ``autonomy``, or a gap in a recording) is no
step of the trial: each of the three metrics leaves it out.

Across trials of one mode (:func:`metric_summary`, :func:`summarize_mode`):

* the paper's summary of Eq. 7 and Eq. 8: :func:`geometric_mean` with the 95% t interval
  computed on the logarithms and exponentiated back; beside it ours, the arithmetic mean with
  its sample SD and 95% t interval (the three trial metrics get both).
* :func:`success_rate`: Laplace point estimate ``(s + 1) / (n + 2)`` with the adjusted-Wald
  (Agresti-Coull) interval, which keeps its coverage for the small ``n`` and extreme rates of user
  studies (Sauro & Lewis, *Quantifying the User Experience*, ch. 3).
* :func:`completion_time`: geometric mean with a t interval computed on ``log(t)`` and
  exponentiated back: completion times are positive and right-skewed, and their logarithm is close
  to normal (Sauro & Lewis, ch. 3).

Between two modes (:func:`metric_tests`):

* :func:`student_t_test`: the two-sample t-test the paper names, in its literal reading:
  Student's, pooled variance (equal variances assumed), on the per-trial values.
* :func:`welch_t_test`: ours, Welch's two-sample t-test (unequal variances). Welch, not Student,
  because filters change the spread of the outcome as well as its centre (a filter that rejects
  often makes completion times more variable) and the modes may have different numbers of
  successful trials; Student's pooled test is then anti-conservative, whereas Welch's keeps its
  error rate and loses almost no power when the variances happen to be equal.
  Completion times are compared on the log scale (``log=True``), matching the geometric mean.
* :func:`n1_chi_squared`: the "N-1" chi-squared test of two proportions (Campbell 2007,
  Richardson 2011), Pearson's statistic times ``(N-1)/N``, recommended over Fisher's exact test
  and Yates' correction for 2x2 tables of the sizes of user studies.

:func:`comparison_table` puts several modes side by side (Table I) as markdown or CSV.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import stats
from we_common import action_metrics

from we_evaluation.errors import EvaluationError

__all__ = [
    "TRIAL_METRICS",
    "ChiSquaredTest",
    "ComparisonRow",
    "ComparisonTable",
    "GeometricMean",
    "MetricSummary",
    "MetricTests",
    "ModeSummary",
    "Proportion",
    "TTest",
    "TrialRecord",
    "action_acceptance",
    "comparison_table",
    "completion_time",
    "geometric_mean",
    "json_number",
    "mean_cosine_distance",
    "metric_summary",
    "metric_tests",
    "n1_chi_squared",
    "per_dof_acceptance",
    "student_t_test",
    "success_rate",
    "summarize_mode",
    "welch_t_test",
    "zero_fallback_slack",
]

FloatArray = npt.NDArray[np.float64]


def json_number(x: float | None) -> float | None:
    """``x`` as a float for JSON and CSV output; NaN, inf and None become ``None`` (null,
    an empty cell)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


#: The per-trial metrics of a :class:`TrialRecord` and the upper end of their range (the lower
#: is 0): Eq. 7 in [0, 2], Eq. 8 and Eq. 5 in [0, 1].
TRIAL_METRICS: tuple[tuple[str, float], ...] = (
    ("cosine_distance_eq7", 2.0),
    ("action_acceptance_eq8", 1.0),
    ("per_dof_acceptance_eq5", 1.0),
)


def _matrix(
    name: str, value: npt.ArrayLike, dtype: type = np.float64, *, finite: bool = True
) -> np.ndarray:
    """A ``(T, dof)`` array (a ``(dof,)`` vector is one step), finite unless ``finite=False``."""
    return action_metrics.action_matrix(name, value, dtype, finite=finite, error=EvaluationError)


def _present(h: FloatArray) -> npt.NDArray[np.bool_]:
    """The steps with an operator: ``u_H`` not all NaN; the others must be finite."""
    return action_metrics.operator_present(h, error=EvaluationError)


def mean_cosine_distance(u_h: npt.ArrayLike, u_con: npt.ArrayLike) -> float:
    """Eq. 7 over a trial (:func:`we_common.action_metrics.mean_cosine_distance`): the mean
    per-step cosine distance over the steps with an operator (``u_H`` not all NaN); NaN for a
    trial without such steps."""
    return action_metrics.mean_cosine_distance(u_h, u_con, error=EvaluationError)


def action_acceptance(u_h: npt.ArrayLike, u_con: npt.ArrayLike) -> float:
    """Eq. 8, the paper's acceptance ratio (:func:`we_common.action_metrics.action_acceptance`):
    the share of a trial's steps with ``u_H·u_con > 0`` over the whole action vector, in [0, 1].

    A step with ``u_H = 0`` (operator idle) counts, as not accepted (the filter node's
    ``action_acceptance_eq8``); a step without an operator (``u_H`` all NaN) is left out. NaN when
    no step has an operator (or ``T = 0``).
    """
    return action_metrics.action_acceptance(u_h, u_con, error=EvaluationError)


def per_dof_acceptance(
    accepted: npt.ArrayLike, u_h: npt.ArrayLike | None = None, *, per: str = "dof"
) -> float:
    """Eq. 5 flags: the share of DOF-steps the filter flagged ``accepted``, in [0, 1].

    Not the paper's Eq. 8 (:func:`action_acceptance`): the flag says the human's component was
    admitted unchanged (the WE-Filter's ``|e_R| < e_b``; a baseline sets it by its own rule), so
    a DOF the WE-Filter replaced by its bounded command (Eq. 6) counts as rejected although it
    still moves the operator's way.

    Args:
        accepted: ``(T, dof)`` bool, the filters' ``accepted`` per step.
        u_h: the human's actions ``(T, dof)``. A step whose ``u_H`` is the zero vector (operator
            idle, e.g. hand not tracked) is not an action: it counts neither as accepted nor as
            rejected; nor does a step without an operator (``u_H`` all NaN). Without ``u_h``
            every step counts.
        per: ``"dof"`` counts DOF-steps (the WE-Filter decides per DOF); ``"step"`` counts whole
            steps, a step being accepted when every DOF was accepted (Eq. 1's whole-vector view).

    Returns:
        The ratio; NaN when no step counts (every step idle, or ``T = 0``).
    """
    acc = _matrix("accepted", accepted, dtype=bool)
    if per not in ("dof", "step"):
        raise EvaluationError(f"per must be 'dof' or 'step', got {per!r}")
    keep = np.ones(len(acc), dtype=bool)
    if u_h is not None:
        h = _matrix("u_h", u_h, finite=False)
        if h.shape != acc.shape:
            raise EvaluationError(f"u_h shape {h.shape} and accepted shape {acc.shape} differ")
        keep = _present(h) & np.any(np.nan_to_num(h, nan=0.0) != 0.0, axis=1)
    if not keep.any():
        return math.nan
    kept = acc[keep]
    return float(kept.all(axis=1).mean() if per == "step" else kept.mean())  # Eq. 5 flags


def zero_fallback_slack(cosine_distance_eq7: float, action_acceptance_eq8: float) -> float:
    """``1 - Eq. 8 - Eq. 7`` of a trial (or of summaries of trials): never negative for the
    paper's zero-fallback MDA, one filter applying Eq. 1 to the whole action.

    Why: that filter's command is ``u_con = u_H`` (accepted, ``u_H·u_R > 0``) or ``0``. Per step,
    with ``a = [u_H·u_con > 0]`` (Eq. 8) and ``D`` its Eq. 7 distance (zero vectors as in
    :func:`we_common.action_metrics.cosine_distance`):

    * accepted, ``u_H != 0``: ``u_con = u_H``, ``a = 1``, ``D = 0``;
    * rejected, ``u_H != 0``: ``u_con = 0``, ``a = 0``, ``D = 1`` (exactly one zero vector);
    * idle, ``u_H = 0``: ``u_H·u_R = 0`` is not ``> 0``, ``u_con = 0``, ``a = 0``, ``D = 0``.

    So ``D + a = 1 - [u_H = 0]`` and over a trial ``Eq. 7 = 1 - Eq. 8 - (share of idle
    steps)``: the slack is the share of idle steps, 0 without any. The inequality (not the
    identity) holds under any convention that gives a zero vector a distance of at most 1, or
    leaves such steps out of Eq. 7 (Eq. 7 is then 0). It holds for summaries too: when every trial
    has ``D_i <= 1 - a_i``, ``GM(D) <= AM(D) <= 1 - AM(a) <= 1 - GM(a)`` (GM, AM: geometric and
    arithmetic mean), and the smallest slack of the trials is at most that of any such pair of
    summaries.

    It does not hold in general for two filters (the node's twist and gripper channels): one can
    accept its part and the other reject its own, ``a = 1`` with ``D = 1 - |u_H,part| / |u_H|``
    above 0. Nor for a command clamped after the filter with different factors on its parts
    (``D > 0`` on an accepted step).
    """
    return 1.0 - float(action_acceptance_eq8) - float(cosine_distance_eq7)


def _z(confidence: float) -> float:
    if not 0.0 < confidence < 1.0:
        raise EvaluationError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(stats.norm.ppf(0.5 + confidence / 2.0))


def _t_quantile(confidence: float, df: int) -> float:
    return float(stats.t.ppf(0.5 + confidence / 2.0, df))


@dataclass(frozen=True)
class Proportion:
    """A success rate: ``successes`` of ``trials``, Laplace estimate and adjusted-Wald interval."""

    successes: int
    trials: int
    laplace: float
    low: float
    high: float
    confidence: float = 0.95

    @property
    def observed(self) -> float:
        """The raw rate ``successes / trials`` (NaN without trials)."""
        return self.successes / self.trials if self.trials else math.nan


def success_rate(
    successes: int | Iterable[bool], trials: int | None = None, *, confidence: float = 0.95
) -> Proportion:
    """Success rate of ``successes`` out of ``trials`` (or of a sequence of bools).

    Laplace estimate ``(s + 1) / (n + 2)``; adjusted-Wald interval: with ``z`` the normal quantile,
    ``p' = (s + z²/2) / (n + z²)`` and ``p' ± z sqrt(p'(1 - p') / (n + z²))``, clipped to [0, 1].
    With no trials the estimate is 0.5 and the interval [0, 1].
    """
    if trials is None:
        outcomes = [bool(x) for x in successes]  # type: ignore[union-attr]
        s, n = sum(outcomes), len(outcomes)
    else:
        s, n = successes, trials  # type: ignore[assignment]
        if (
            isinstance(s, bool)
            or not isinstance(s, int | np.integer)
            or not isinstance(n, int | np.integer)
        ):
            raise EvaluationError(
                f"successes and trials must be integers, got {successes!r}, {trials!r}"
            )
        s, n = int(s), int(n)
    if n < 0 or not 0 <= s <= n:
        raise EvaluationError(f"need 0 <= successes <= trials, got {s} of {n}")
    z = _z(confidence)
    p_adj = (s + z * z / 2.0) / (n + z * z)
    half = z * math.sqrt(p_adj * (1.0 - p_adj) / (n + z * z))
    return Proportion(
        successes=s,
        trials=n,
        laplace=(s + 1.0) / (n + 2.0),
        low=max(0.0, p_adj - half),
        high=min(1.0, p_adj + half),
        confidence=confidence,
    )


@dataclass(frozen=True)
class GeometricMean:
    """Geometric mean of values >= 0 with its interval from the log-transformed data.

    ``low``/``high`` are NaN with fewer than two values, or when a value is zero (``zeros`` of
    them: the geometric mean is then 0 and its logarithm undefined); every field is NaN with no
    values.
    """

    n: int
    mean: float
    low: float
    high: float
    log_mean: float
    log_sd: float
    confidence: float = 0.95
    zeros: int = 0


def _values(name: str, values: npt.ArrayLike, *, positive: bool) -> FloatArray:
    try:
        x = np.array(values, dtype=np.float64).ravel()
    except (TypeError, ValueError) as err:
        raise EvaluationError(f"{name} must be numeric, got {values!r}") from err
    bad = (x <= 0.0) if positive else (x < 0.0)
    if not np.isfinite(x).all() or bad.any():
        raise EvaluationError(
            f"{name} must be finite and {'>' if positive else '>='} 0, got {x.tolist()}"
        )
    return x


def _positive(name: str, values: npt.ArrayLike) -> FloatArray:
    return _values(name, values, positive=True)


def geometric_mean(
    values: npt.ArrayLike, *, confidence: float = 0.95, upper: float | None = None
) -> GeometricMean:
    """Geometric mean ``exp(mean(log x))`` of values >= 0 with the t interval of the mean of
    ``log x``, ``exp(mean ± t_{n-1} sd / sqrt(n))``, its upper end clipped to ``upper``.

    The paper's summary of Eq. 7 and Eq. 8. A zero value makes the geometric mean 0 and its log
    interval undefined (NaN; ``zeros`` counts them): pass-through's Eq. 7 is 0 in every trial.
    """
    _z(confidence)
    x = _values("values", values, positive=False)
    n, zeros = len(x), int(np.count_nonzero(x == 0.0))
    nan = math.nan
    if n == 0:
        return GeometricMean(0, nan, nan, nan, nan, nan, confidence)
    if zeros:
        return GeometricMean(n, 0.0, nan, nan, nan, nan, confidence, zeros)
    logs = np.log(x)
    m = float(logs.mean())
    if n < 2:
        return GeometricMean(1, math.exp(m), nan, nan, m, nan, confidence)
    sd = float(logs.std(ddof=1))
    half = _t_quantile(confidence, n - 1) * sd / math.sqrt(n)
    high = math.exp(m + half) if upper is None else min(upper, math.exp(m + half))
    return GeometricMean(n, math.exp(m), math.exp(m - half), high, m, sd, confidence)


def completion_time(times: npt.ArrayLike, *, confidence: float = 0.95) -> GeometricMean:
    """Geometric mean of completion times (s), 95% t interval on ``log(t)`` exponentiated back."""
    _z(confidence)
    return geometric_mean(_positive("completion times", times), confidence=confidence)


@dataclass(frozen=True)
class MetricSummary:
    """A per-trial metric over the trials of one mode (NaN trials left out), in both summaries.

    ``geometric``: the paper's, geometric mean with its log-scale interval. ``mean``, ``sd``,
    ``low``, ``high``: ours, arithmetic mean, sample SD and t interval of the mean clipped to the
    metric's range (NaN where there are too few values).
    """

    n: int
    mean: float
    sd: float
    low: float
    high: float
    geometric: GeometricMean


def metric_summary(
    values: npt.ArrayLike, *, upper: float, confidence: float = 0.95
) -> MetricSummary:
    """Both summaries of per-trial values in ``[0, upper]``, NaN values left out."""
    try:
        x = np.array(values, dtype=np.float64).ravel()
    except (TypeError, ValueError) as err:
        raise EvaluationError(f"per-trial values must be numeric, got {values!r}") from err
    x = x[~np.isnan(x)]
    if ((x < 0.0) | (x > upper)).any():
        raise EvaluationError(f"per-trial values must be in [0, {upper:g}], got {x.tolist()}")
    geometric = geometric_mean(x, confidence=confidence, upper=upper)
    nan = math.nan
    n = len(x)
    if n == 0:
        return MetricSummary(0, nan, nan, nan, nan, geometric)
    mean = float(x.mean())
    if n < 2:
        return MetricSummary(1, mean, nan, nan, nan, geometric)
    sd = float(x.std(ddof=1))
    half = _t_quantile(confidence, n - 1) * sd / math.sqrt(n)
    return MetricSummary(n, mean, sd, max(0.0, mean - half), min(upper, mean + half), geometric)


@dataclass(frozen=True)
class TTest:
    """A two-sided two-sample t-test: statistic, degrees of freedom, p value. ``pooled``:
    Student's (pooled variance), else Welch's (Welch-Satterthwaite degrees of freedom)."""

    statistic: float
    df: float
    p_value: float
    mean_difference: float
    log_scale: bool
    pooled: bool = False


def _t_test(a: npt.ArrayLike, b: npt.ArrayLike, *, log: bool, pooled: bool) -> TTest:
    if log:
        xa, xb = np.log(_positive("a", a)), np.log(_positive("b", b))
    else:
        xa, xb = (np.array(v, dtype=np.float64).ravel() for v in (a, b))
        if not (np.isfinite(xa).all() and np.isfinite(xb).all()):
            raise EvaluationError("t-test samples must be finite")
    na, nb = len(xa), len(xb)
    if na < 2 or nb < 2:
        raise EvaluationError(f"t-test needs at least 2 values per sample, got {na} and {nb}")
    diff = float(xa.mean() - xb.mean())
    va, vb = xa.var(ddof=1), xb.var(ddof=1)
    if pooled:
        df = float(na + nb - 2)
        se2 = ((na - 1) * va + (nb - 1) * vb) / df * (1.0 / na + 1.0 / nb)
    else:
        va, vb = va / na, vb / nb
        se2 = va + vb
        df = se2 * se2 / (va * va / (na - 1) + vb * vb / (nb - 1)) if se2 > 0.0 else math.nan
    if se2 == 0.0:
        return TTest(math.nan, math.nan, math.nan, diff, log, pooled)
    t = diff / math.sqrt(se2)
    return TTest(float(t), float(df), float(2.0 * stats.t.sf(abs(t), df)), diff, log, pooled)


def student_t_test(a: npt.ArrayLike, b: npt.ArrayLike, *, log: bool = False) -> TTest:
    """Two-sided Student t-test (equal variances) of the means of ``a`` and ``b`` (of ``log``
    values when ``log``): the paper's "two-sample t-test" read literally.

    ``t = (mean_a - mean_b) / sqrt(s_p^2 (1/n_a + 1/n_b))`` with the pooled variance
    ``s_p^2 = ((n_a-1) v_a + (n_b-1) v_b) / (n_a + n_b - 2)`` and ``df = n_a + n_b - 2``.
    Needs two values per sample; NaN statistic and p when both samples have zero variance.
    """
    return _t_test(a, b, log=log, pooled=True)


def welch_t_test(a: npt.ArrayLike, b: npt.ArrayLike, *, log: bool = False) -> TTest:
    """Two-sided Welch t-test of the means of ``a`` and ``b`` (of ``log`` values when ``log``).

    ``t = (mean_a - mean_b) / sqrt(v_a/n_a + v_b/n_b)`` with
    ``df = (v_a/n_a + v_b/n_b)^2 / ((v_a/n_a)^2/(n_a-1) + (v_b/n_b)^2/(n_b-1))``.
    Needs two values per sample; NaN statistic and p when both samples have zero variance.
    """
    return _t_test(a, b, log=log, pooled=False)


@dataclass(frozen=True)
class MetricTests:
    """One figure of a mode against the reference mode's: the paper's test (``student``, on the
    values) and ours (``welch``; on log values for completion times). None: too few values."""

    student: TTest | None
    welch: TTest | None


def metric_tests(a: npt.ArrayLike, b: npt.ArrayLike, *, welch_log: bool = False) -> MetricTests:
    """:func:`student_t_test` and :func:`welch_t_test` (on logs with ``welch_log``) of the finite
    values of ``a`` against those of ``b``; None where a sample has fewer than two."""
    xa, xb = (np.array(v, dtype=np.float64).ravel() for v in (a, b))
    xa, xb = xa[np.isfinite(xa)], xb[np.isfinite(xb)]
    if len(xa) < 2 or len(xb) < 2:
        return MetricTests(None, None)
    return MetricTests(student_t_test(xa, xb), welch_t_test(xa, xb, log=welch_log))


@dataclass(frozen=True)
class ChiSquaredTest:
    """The N-1 chi-squared test of two proportions (1 degree of freedom)."""

    statistic: float
    p_value: float


def n1_chi_squared(
    successes_a: int, trials_a: int, successes_b: int, trials_b: int
) -> ChiSquaredTest:
    """N-1 chi-squared test of ``successes_a/trials_a`` against ``successes_b/trials_b``.

    With the 2x2 table ``[[a, b], [c, d]]`` (rows: modes; columns: success, failure), row totals
    ``m, n``, column totals ``r, s`` and ``N = m + n``: ``χ² = (ad - bc)² (N - 1) / (m n r s)``,
    p from the chi-squared distribution with 1 degree of freedom. When a column is empty (both
    modes always or never succeed) there is no evidence of a difference: ``χ² = 0``, ``p = 1``.
    """
    for name, s, n in (("a", successes_a, trials_a), ("b", successes_b, trials_b)):
        if n < 1 or not 0 <= s <= n:
            raise EvaluationError(
                f"sample {name}: need 0 <= successes <= trials and trials >= 1, got {s} of {n}"
            )
    a, b = successes_a, trials_a - successes_a
    c, d = successes_b, trials_b - successes_b
    m, n = a + b, c + d
    r, s = a + c, b + d
    N = m + n
    if r == 0 or s == 0:
        return ChiSquaredTest(0.0, 1.0)
    chi2 = (a * d - b * c) ** 2 * (N - 1) / (m * n * r * s)
    return ChiSquaredTest(float(chi2), float(stats.chi2.sf(chi2, 1)))


@dataclass(frozen=True)
class TrialRecord:
    """The outcome of one trial (episode) of one mode.

    ``completion_time`` (s) is None for a failed trial. ``cosine_distance_eq7`` (Eq. 7, mean
    over the trial), ``action_acceptance_eq8`` (Eq. 8) and ``per_dof_acceptance_eq5`` (Eq. 5
    flags) may be NaN (no counted step, or no operator).
    """

    mode: str
    success: bool
    completion_time: float | None
    cosine_distance_eq7: float
    action_acceptance_eq8: float
    per_dof_acceptance_eq5: float


@dataclass(frozen=True)
class ModeSummary:
    """Table I row content of one mode.

    Completion time is over successful trials only (a failed trial has none). The three trial
    metrics (:data:`TRIAL_METRICS`) are summarized both ways (:class:`MetricSummary`), NaN
    trials left out.
    """

    mode: str
    success: Proportion
    time: GeometricMean
    cosine_distance_eq7: MetricSummary
    action_acceptance_eq8: MetricSummary
    per_dof_acceptance_eq5: MetricSummary
    times: tuple[float, ...]

    def metric(self, name: str) -> MetricSummary:
        """The summary of the trial metric ``name`` (one of :data:`TRIAL_METRICS`)."""
        if name not in dict(TRIAL_METRICS):
            raise EvaluationError(f"unknown trial metric {name!r}; known: {dict(TRIAL_METRICS)}")
        return getattr(self, name)


def summarize_mode(
    mode: str, trials: Sequence[TrialRecord], *, confidence: float = 0.95
) -> ModeSummary:
    """Aggregate the trials of one mode (they must all carry ``mode``)."""
    other = sorted({t.mode for t in trials} - {mode})
    if other:
        raise EvaluationError(f"trials of mode(s) {other} passed to summarize_mode({mode!r})")
    times = tuple(t.completion_time for t in trials if t.success and t.completion_time is not None)
    metrics = {
        name: metric_summary([getattr(t, name) for t in trials], upper=upper, confidence=confidence)
        for name, upper in TRIAL_METRICS
    }
    return ModeSummary(
        mode=mode,
        success=success_rate([t.success for t in trials], confidence=confidence),
        time=completion_time(times, confidence=confidence),
        times=times,
        **metrics,
    )


@dataclass(frozen=True)
class ComparisonRow:
    """One mode of the comparison table, with its tests against the reference mode.

    ``tests`` has ``"completion_time"`` (Student on the times, Welch on log times) and each of
    :data:`TRIAL_METRICS` (Student and Welch on the per-trial values); empty for the reference.
    """

    summary: ModeSummary
    success_test: ChiSquaredTest | None
    tests: Mapping[str, MetricTests]

    @property
    def time_test(self) -> TTest | None:
        """Ours: Welch's t-test of log completion times against the reference."""
        tests = self.tests.get("completion_time")
        return None if tests is None else tests.welch


_GEO_KEYS = ("geomean", "geo_ci_low", "geo_ci_high")
_ARITH_KEYS = ("mean", "sd", "ci_low", "ci_high")
_TEST_KEYS = ("p_student_vs_ref", "p_welch_vs_ref")

_COLUMNS = (
    "mode",
    "trials",
    "successes",
    "success_rate_laplace",
    "success_ci_low",
    "success_ci_high",
    "success_p_vs_ref",
    "time_geomean_s",
    "time_ci_low_s",
    "time_ci_high_s",
    "time_p_student_vs_ref",
    "time_p_welch_log_vs_ref",
    *(f"{name}_{key}" for name, _ in TRIAL_METRICS for key in _GEO_KEYS + _ARITH_KEYS + _TEST_KEYS),
)


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.{digits}f}"


def _p_values(tests: MetricTests | None) -> tuple[float | None, float | None]:
    if tests is None:
        return None, None
    return tuple(None if t is None else t.p_value for t in (tests.student, tests.welch))  # type: ignore[return-value]


@dataclass(frozen=True)
class ComparisonTable:
    """Table I: one row per mode; tests are against ``reference`` (N-1 χ² for success; Student's
    and Welch's t for completion time, Welch's on log times, and for the trial metrics)."""

    rows: tuple[ComparisonRow, ...]
    reference: str | None

    def records(self) -> list[dict[str, float | int | str | None]]:
        """One dict per mode with the :data:`_COLUMNS` keys (numbers unformatted; None = n/a)."""
        out: list[dict[str, float | int | str | None]] = []
        for row in self.rows:
            s = row.summary
            time_p = _p_values(row.tests.get("completion_time"))
            rec: dict[str, float | int | str | None] = {
                "mode": s.mode,
                "trials": s.success.trials,
                "successes": s.success.successes,
                "success_rate_laplace": s.success.laplace,
                "success_ci_low": s.success.low,
                "success_ci_high": s.success.high,
                "success_p_vs_ref": None if row.success_test is None else row.success_test.p_value,
                "time_geomean_s": s.time.mean,
                "time_ci_low_s": s.time.low,
                "time_ci_high_s": s.time.high,
                "time_p_student_vs_ref": time_p[0],
                "time_p_welch_log_vs_ref": time_p[1],
            }
            for name, _ in TRIAL_METRICS:
                m = s.metric(name)
                values = (m.geometric.mean, m.geometric.low, m.geometric.high,
                          m.mean, m.sd, m.low, m.high, *_p_values(row.tests.get(name)))  # fmt: skip
                keys = _GEO_KEYS + _ARITH_KEYS + _TEST_KEYS
                rec.update({f"{name}_{k}": v for k, v in zip(keys, values, strict=True)})
            out.append(rec)
        return out

    def to_csv(self) -> str:
        """CSV with a header of :data:`_COLUMNS`; NaN and missing values are empty fields."""
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=_COLUMNS, lineterminator="\n")
        writer.writeheader()
        for rec in self.records():
            writer.writerow(
                {
                    k: "" if v is None or (isinstance(v, float) and math.isnan(v)) else v
                    for k, v in rec.items()
                }
            )
        return buf.getvalue()

    def to_markdown(self) -> str:
        """Markdown: success (Laplace, 95% CI), time (geometric mean, 95% CI), Eq. 7 and Eq. 8
        (the paper's geometric mean [95% CI] and our mean ± SD), Eq. 5 (mean ± SD); p values
        of the paper's test (Student) / ours (Welch; log times)."""
        ref = self.reference or "ref"
        head = (
            f"| mode | n | success (Laplace) [95% CI] | p vs {ref} "
            f"| time (s, geo. mean) [95% CI] | p vs {ref} (Student / Welch log) "
            "| cosine distance (Eq. 7): geo. mean [95% CI] | Eq. 7: mean ± SD "
            "| action acceptance (Eq. 8): geo. mean [95% CI] | Eq. 8: mean ± SD "
            "| per-DOF acceptance (Eq. 5): mean ± SD |"
        )
        lines = [head, "|" + "---|" * 11]
        for row in self.rows:
            s = row.summary
            cells = [
                s.mode,
                str(s.success.trials),
                f"{_fmt(s.success.laplace, 2)} [{_fmt(s.success.low, 2)}, "
                f"{_fmt(s.success.high, 2)}]",
                _fmt(None if row.success_test is None else row.success_test.p_value),
                f"{_fmt(s.time.mean, 2)} [{_fmt(s.time.low, 2)}, {_fmt(s.time.high, 2)}]",
                " / ".join(_fmt(p) for p in _p_values(row.tests.get("completion_time"))),
            ]
            for name, _ in TRIAL_METRICS:
                m = s.metric(name)
                if name != "per_dof_acceptance_eq5":
                    g = m.geometric
                    cells.append(f"{_fmt(g.mean)} [{_fmt(g.low)}, {_fmt(g.high)}]")
                cells.append(f"{_fmt(m.mean)} ± {_fmt(m.sd)}")
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"


def comparison_table(
    trials_by_mode: Mapping[str, Sequence[TrialRecord]],
    *,
    reference: str | None = "we",
    confidence: float = 0.95,
) -> ComparisonTable:
    """Table I from the trials of several modes, in the mapping's order.

    Each mode other than ``reference`` is tested against it: success with :func:`n1_chi_squared`,
    completion time and each trial metric with :func:`metric_tests` (completion times of
    successful trials, Welch's on log times; a test is None when either mode has fewer than two
    values). ``reference=None`` (or a mode not in the mapping) skips the tests.
    """
    if not trials_by_mode:
        raise EvaluationError("comparison_table needs at least one mode")
    summaries = {m: summarize_mode(m, t, confidence=confidence) for m, t in trials_by_mode.items()}
    ref = summaries.get(reference) if reference is not None else None
    rows = []
    for mode, s in summaries.items():
        chi = None
        tests: dict[str, MetricTests] = {}
        if ref is not None and mode != reference:
            if s.success.trials and ref.success.trials:
                chi = n1_chi_squared(
                    s.success.successes, s.success.trials, ref.success.successes, ref.success.trials
                )
            tests["completion_time"] = metric_tests(s.times, ref.times, welch_log=True)
            ours, theirs = trials_by_mode[mode], trials_by_mode[reference]  # type: ignore[index]
            for name, _ in TRIAL_METRICS:
                tests[name] = metric_tests(
                    [getattr(t, name) for t in ours], [getattr(t, name) for t in theirs]
                )
        rows.append(ComparisonRow(s, chi, tests))
    return ComparisonTable(tuple(rows), reference if ref is not None else None)
