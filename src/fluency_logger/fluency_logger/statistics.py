"""Statistics of the study, as in the paper (section 3.5, Tables V and VI), on top of scipy.stats.

- :func:`describe`: mean and sample standard deviation (ddof = 1) across participants, median, quartiles.
- :func:`shapiro_wilk`: normality per group (alpha 0.05). A constant group (Approach 3's t_s = 0.40 s exactly)
  or one with fewer than 3 values is *not* normal (a degenerate distribution), without calling scipy.
- :func:`paired_t`, :func:`kruskal_wallis`, :func:`wilcoxon_signed_rank`: two-sided p-values; degenerate
  inputs give a defined answer instead of NaN: identical groups -> p = 1, a constant non-zero paired
  difference -> p = 0 (t-test) .
- :func:`percent_difference`: the paper's Delta%, the difference of the two means relative to the *larger*
  one, 100 |a - b| / max(|a|, |b|). Checked on Table V: T-TIME (1-3) = (90.4 - 35.5) / 90.4 = 60.7 %,
  C-ACT-WS (1-3) = (79.8 - 0.6) / 79.8 = 99.2 %, R-STOPS (1-2) = (16.3 - 7.3) / 16.3 = 55.2 %; Table VI
  T-TIME = (55.4 - 45.8) / 55.4 = 17.3 % (tests reproduce these from the published means).
- :func:`compare`: the paper's decision rule for one pair of approaches: the paired-sample t-test where both
  groups are normal (Shapiro-Wilk), the Kruskal-Wallis H-test where not; the Wilcoxon signed-rank test
  (paired, non-parametric) is reported as well. Every p-value is returned, with the name of the test the
  rule picked and its p-value.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats as sps

ALPHA = 0.05  # paper: filled dot for p < 0.05 (and p < 0.01)
PAPER_PAIRS_TEST_A = ((1, 3), (2, 3), (1, 2))  # column order of Table V


class StatisticsError(ValueError):
    """Groups of a paired test differ in length, or hold no finite value."""


def _clean(values: Sequence[float] | np.ndarray) -> np.ndarray:
    array = np.asarray(values, dtype=float).ravel()
    return array[np.isfinite(array)]


def _is_constant(x: np.ndarray) -> bool:
    return x.size > 0 and bool(np.all(x == x[0]))


@dataclass(frozen=True)
class Description:
    n: int
    mean: float
    std: float  # sample standard deviation (ddof = 1); 0 for n = 1
    median: float
    q1: float
    q3: float
    minimum: float
    maximum: float


def describe(values: Sequence[float] | np.ndarray) -> Description:
    """Summary of one group (non-finite values dropped); NaN fields for an empty group."""
    x = _clean(values)
    if x.size == 0:
        nan = math.nan
        return Description(0, nan, nan, nan, nan, nan, nan, nan)
    q1, median, q3 = np.percentile(x, [25, 50, 75])
    constant = _is_constant(x)
    mean = float(x[0]) if constant else math.fsum(x.tolist()) / x.size  # exact for a constant group
    std = 0.0 if constant or x.size < 2 else float(np.std(x, ddof=1))
    return Description(
        int(x.size), mean, std, float(median), float(q1), float(q3), float(x.min()), float(x.max())
    )


@dataclass(frozen=True)
class Normality:
    statistic: float
    p_value: float
    normal: bool
    note: str = ""


def shapiro_wilk(values: Sequence[float] | np.ndarray, alpha: float = ALPHA) -> Normality:
    """Shapiro-Wilk test; normal when p >= alpha. Constant or n < 3: not normal, p NaN, with a note."""
    x = _clean(values)
    if x.size < 3:
        return Normality(math.nan, math.nan, False, f"n = {x.size} < 3")
    if _is_constant(x):
        return Normality(math.nan, math.nan, False, "constant group")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = sps.shapiro(x)
    p = float(result.pvalue)
    return Normality(float(result.statistic), p, bool(p >= alpha), "")


def _paired(a, b) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(a, dtype=float).ravel()
    y = np.asarray(b, dtype=float).ravel()
    if x.shape != y.shape:
        raise StatisticsError(f"paired groups differ in length: {x.size} and {y.size}")
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def paired_t(a, b) -> float:
    """Two-sided p-value of the paired-sample t-test (pairs with a non-finite value are dropped)."""
    x, y = _paired(a, b)
    if x.size < 2:
        return math.nan
    d = x - y
    if _is_constant(d):
        return 1.0 if d[0] == 0 else 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(sps.ttest_rel(x, y).pvalue)


def wilcoxon_signed_rank(a, b) -> float:
    """Two-sided p-value of the Wilcoxon signed-rank test on paired data (zero differences dropped)."""
    x, y = _paired(a, b)
    d = x - y
    if d.size == 0 or np.all(d == 0):
        return 1.0 if d.size else math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = float(sps.wilcoxon(x, y, zero_method="wilcox").pvalue)
    return p if math.isfinite(p) else 1.0


def kruskal_wallis(*groups) -> float:
    """p-value of the Kruskal-Wallis H-test; all values identical -> 1.0."""
    cleaned = [_clean(g) for g in groups]
    if any(g.size == 0 for g in cleaned) or len(cleaned) < 2:
        return math.nan
    pooled = np.concatenate(cleaned)
    if _is_constant(pooled):
        return 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = float(sps.kruskal(*cleaned).pvalue)
    return p if math.isfinite(p) else 1.0


def percent_difference(mean_a: float, mean_b: float) -> float:
    """Paper's Delta% [%]: 100 |a - b| / max(|a|, |b|) (0 if both are 0)."""
    larger = max(abs(mean_a), abs(mean_b))
    if larger == 0:
        return 0.0
    return 100.0 * abs(mean_a - mean_b) / larger


@dataclass(frozen=True)
class PairComparison:
    """Comparison of two approaches on one metric (paired: the same participants in both groups)."""

    mean_a: float
    mean_b: float
    std_a: float
    std_b: float
    delta_pct: float
    normal_a: bool
    normal_b: bool
    shapiro_p_a: float
    shapiro_p_b: float
    test: str  # "paired_t" or "kruskal_wallis" (the paper's rule)
    p_value: float  # of ``test``
    p_paired_t: float
    p_kruskal_wallis: float
    p_wilcoxon: float
    significant: bool  # p_value < alpha

    def as_dict(self) -> dict:
        return asdict(self)


def compare(a, b, alpha: float = ALPHA) -> PairComparison:
    """Apply the paper's rule to two paired groups (see module docstring)."""
    da, db = describe(a), describe(b)
    na, nb = shapiro_wilk(a, alpha), shapiro_wilk(b, alpha)
    p_t = paired_t(a, b)
    p_kw = kruskal_wallis(a, b)
    p_w = wilcoxon_signed_rank(a, b)
    test, p = ("paired_t", p_t) if (na.normal and nb.normal) else ("kruskal_wallis", p_kw)
    return PairComparison(
        mean_a=da.mean,
        mean_b=db.mean,
        std_a=da.std,
        std_b=db.std,
        delta_pct=percent_difference(da.mean, db.mean),
        normal_a=na.normal,
        normal_b=nb.normal,
        shapiro_p_a=na.p_value,
        shapiro_p_b=nb.p_value,
        test=test,
        p_value=p,
        p_paired_t=p_t,
        p_kruskal_wallis=p_kw,
        p_wilcoxon=p_w,
        significant=bool(math.isfinite(p) and p < alpha),
    )


def compare_approaches(
    groups: Mapping[int, Sequence[float] | np.ndarray],
    pairs: Sequence[tuple[int, int]] | None = None,
    alpha: float = ALPHA,
) -> dict[str, PairComparison]:
    """Comparisons keyed ``"1-3"`` etc. for the given pairs (default: every pair, in the paper's order)."""
    if pairs is None:
        keys = sorted(groups)
        pairs = (
            PAPER_PAIRS_TEST_A
            if tuple(keys) == (1, 2, 3)
            else tuple((keys[i], keys[j]) for i in range(len(keys)) for j in range(i + 1, len(keys)))
        )
    return {f"{i}-{j}": compare(groups[i], groups[j], alpha) for i, j in pairs}
