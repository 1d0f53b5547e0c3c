"""Paired statistics: every mode runs the same episodes, so its episodes pair with the reference's.

Episode ``(seed, index)`` of every mode meets the same scene, goal errors and operator stream
(:func:`we_evaluation.episode.episode_seeds`), so two modes are compared pair by pair:

* :func:`mcnemar_exact`: a binary outcome (success, knock-over) by McNemar's exact test, the
  two-sided binomial test of the discordant pairs (``b`` pairs where only the first mode succeeds
  against ``c`` where only the second does, ``Binomial(b + c, 1/2)`` under no difference). The
  concordant pairs carry no information on the difference.
* :func:`wilcoxon_signed_rank`: a continuous figure by the Wilcoxon signed-rank test of the
  paired differences (SciPy, zero differences dropped, Wilcox's convention; exact for small
  samples without ties, normal approximation otherwise).
* :func:`paired_t_log`: Student's paired t-test on the logarithms, for the figures the paper
  summarises by geometric means (Eq. 7, Eq. 8, completion time): the test of the ratio of the
  geometric means. Pairs with a value ``<= 0`` have no logarithm and are left out (counted).

Intervals (:func:`stratified_bootstrap`): a percentile bootstrap that resamples whole episodes
(the cluster: one ``(seed, index)`` scenario, whose pair of modes stays together) within each
operator profile (the stratum). The profile is a fixed part of the design (episodes get the
profiles in turn), and with three profiles resampling the profiles themselves would give an
interval out of three clusters; resampling within profiles keeps their mix and gives each its own
variance. Fixed bootstrap seed, so a summary is reproducible.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import stats

from we_evaluation.errors import EvaluationError

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "Interval",
    "McNemarTest",
    "PairedTest",
    "mcnemar_exact",
    "paired_t_log",
    "stratified_bootstrap",
    "wilcoxon_signed_rank",
]

FloatArray = npt.NDArray[np.float64]

#: Resamples of :func:`stratified_bootstrap` and the seed of its generator.
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 20


@dataclass(frozen=True)
class McNemarTest:
    """McNemar's exact test: ``pairs`` pairs, ``only_a`` where only the first is true, ``only_b``
    where only the second is, two-sided ``p_value``."""

    pairs: int
    only_a: int
    only_b: int
    p_value: float


@dataclass(frozen=True)
class PairedTest:
    """A paired test over ``n`` pairs (``dropped`` left out: no value or no logarithm)."""

    n: int
    statistic: float
    p_value: float
    dropped: int = 0


@dataclass(frozen=True)
class Interval:
    """An estimate with its ``confidence`` interval over ``n`` values (NaN bounds: none)."""

    estimate: float
    low: float
    high: float
    n: int
    confidence: float = 0.95


def _bools(name: str, values: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    arr = np.asarray(values)
    if arr.ndim != 1 or not (arr.dtype == bool or np.isin(arr, (0, 1)).all()):
        raise EvaluationError(f"{name} must be a 1-D sequence of booleans, got {values!r}")
    return arr.astype(bool)


def _floats(name: str, values: npt.ArrayLike) -> FloatArray:
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise EvaluationError(f"{name} must be numeric, got {values!r}") from err
    if arr.ndim != 1:
        raise EvaluationError(f"{name} must be 1-D, got shape {arr.shape}")
    return arr


def _same_length(a: np.ndarray, b: np.ndarray) -> None:
    if len(a) != len(b):
        raise EvaluationError(f"paired samples differ in length: {len(a)} and {len(b)}")


def mcnemar_exact(a: npt.ArrayLike, b: npt.ArrayLike) -> McNemarTest:
    """McNemar's exact test of paired booleans ``a[i]``, ``b[i]`` (the same episode ``i``).

    ``p = min(1, 2 P[X <= min(only_a, only_b)])`` with ``X ~ Binomial(only_a + only_b, 1/2)``;
    ``p = 1`` without discordant pairs.
    """
    x, y = _bools("a", a), _bools("b", b)
    _same_length(x, y)
    only_a, only_b = int(np.sum(x & ~y)), int(np.sum(~x & y))
    n = only_a + only_b
    p = 1.0 if n == 0 else min(1.0, 2.0 * float(stats.binom.cdf(min(only_a, only_b), n, 0.5)))
    return McNemarTest(len(x), only_a, only_b, p)


def _finite_pairs(a: npt.ArrayLike, b: npt.ArrayLike) -> tuple[FloatArray, FloatArray, int]:
    x, y = _floats("a", a), _floats("b", b)
    _same_length(x, y)
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep], int(np.sum(~keep))


def wilcoxon_signed_rank(a: npt.ArrayLike, b: npt.ArrayLike) -> PairedTest | None:
    """The Wilcoxon signed-rank test of ``a - b`` (pairs with a NaN left out, ``dropped``).

    ``p = 1`` (statistic 0) when every difference is zero; ``None`` without any pair.
    """
    x, y, dropped = _finite_pairs(a, b)
    if len(x) == 0:
        return None
    d = x - y
    if not np.any(d != 0.0):
        return PairedTest(len(x), 0.0, 1.0, dropped)
    with warnings.catch_warnings():  # SciPy's note that a tiny sample is not approximated
        warnings.simplefilter("ignore", UserWarning)
        res = stats.wilcoxon(d, zero_method="wilcox", alternative="two-sided")
    return PairedTest(len(x), float(res.statistic), float(res.pvalue), dropped)


def paired_t_log(a: npt.ArrayLike, b: npt.ArrayLike) -> PairedTest | None:
    """Student's paired t-test on ``log a - log b`` over the pairs where both are ``> 0``.

    ``dropped`` counts the pairs left out (a NaN or a value ``<= 0``); ``None`` with fewer than 2
    pairs left; ``p = 1`` when every log difference is the same zero, ``p = 0`` when it is the
    same non-zero value (no variance: the ratio is exact).
    """
    x, y, dropped = _finite_pairs(a, b)
    keep = (x > 0.0) & (y > 0.0)
    dropped += int(np.sum(~keep))
    if int(keep.sum()) < 2:
        return None
    d = np.log(x[keep]) - np.log(y[keep])
    if np.ptp(d) == 0.0:
        return PairedTest(len(d), 0.0 if d[0] == 0.0 else math.copysign(math.inf, d[0]),
                          1.0 if d[0] == 0.0 else 0.0, dropped)  # fmt: skip
    res = stats.ttest_rel(np.log(x[keep]), np.log(y[keep]))
    return PairedTest(len(d), float(res.statistic), float(res.pvalue), dropped)


def stratified_bootstrap(
    values: npt.ArrayLike,
    strata: Sequence[Hashable],
    statistic: Callable[..., FloatArray] = np.mean,
    *,
    confidence: float = 0.95,
    resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> Interval:
    """``statistic`` of ``values`` (one per episode) with a percentile bootstrap interval that
    resamples the episodes with replacement within each stratum (operator profile).

    ``statistic`` takes an array and ``axis=1``. NaN values are left out first (with their
    strata); ``n = 0`` gives NaN throughout, one value a zero-width interval.
    """
    x = _floats("values", values)
    if len(strata) != len(x):
        raise EvaluationError(f"{len(x)} values but {len(strata)} strata")
    if not 0.0 < confidence < 1.0:
        raise EvaluationError(f"confidence must be in (0, 1), got {confidence!r}")
    keep = np.isfinite(x)
    x = x[keep]
    kept = [s for s, k in zip(strata, keep, strict=True) if k]
    if len(x) == 0:
        return Interval(math.nan, math.nan, math.nan, 0, confidence)
    estimate = float(statistic(x[np.newaxis, :], axis=1)[0])
    rng = np.random.default_rng(seed)
    parts = []
    for stratum in dict.fromkeys(kept):
        group = x[[s == stratum for s in kept]]
        parts.append(group[rng.integers(0, len(group), size=(resamples, len(group)))])
    boot = statistic(np.concatenate(parts, axis=1), axis=1)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(boot, [alpha, 1.0 - alpha])
    return Interval(estimate, float(low), float(high), len(x), confidence)
