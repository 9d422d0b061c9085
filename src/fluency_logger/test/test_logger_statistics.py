"""statistics: the paper's Delta% from its own means, the decision rule, degenerate groups."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from fluency_logger.statistics import (
    StatisticsError,
    compare,
    compare_approaches,
    describe,
    kruskal_wallis,
    paired_t,
    percent_difference,
    shapiro_wilk,
    wilcoxon_signed_rank,
)

# Tables V and VI of the paper (means of approaches 1, 2, 3 and the printed Delta%), as in
# src/ssm_bringup/ssm_bringup/data/paper_results.json.
TABLES = {
    "test_A": {
        "t_s_s": ([0.17, 0.20, 0.40], {"1-3": 57.5, "2-3": 50.0, "1-2": 15.0}),
        "r_sz1_m": ([0.46, 0.60, 1.75], {"1-3": 73.7, "2-3": 65.7, "1-2": 23.3}),
        "r_sz2_m": ([0.47, 0.62, 1.75], {"1-3": 73.1, "2-3": 64.6, "1-2": 25.0}),
        "r_sz3_m": ([0.47, 0.62, 1.75], {"1-3": 73.1, "2-3": 64.6, "1-2": 25.0}),
        "r_sz4_m": ([0.47, 0.62, 1.75], {"1-3": 73.1, "2-3": 64.6, "1-2": 25.0}),
        "T_TIME_s": ([35.5, 42.5, 90.4], {"1-3": 60.7, "2-3": 53.0, "1-2": 16.5}),
        "R_IDLE_pct": ([15.8, 21.8, 65.0], {"1-3": 75.9, "2-3": 66.7, "1-2": 27.5}),
        "C_ACT_WS_pct": ([79.8, 65.2, 0.6], {"1-3": 99.2, "2-3": 81.0, "1-2": 18.3}),
        "R_STOPS_n": ([7.3, 16.3, 20.1], {"1-3": 63.7, "2-3": 18.9, "1-2": 55.2}),
    },
    "test_B": {
        "t_s_s": ([0.19, 0.21], {"1-2": 9.5}),
        "r_sz1_m": ([0.47, 0.60], {"1-2": 21.7}),
        "r_sz2_m": ([0.48, 0.62], {"1-2": 22.6}),
        "r_sz3_m": ([0.49, 0.64], {"1-2": 23.4}),
        "r_sz4_m": ([0.49, 0.65], {"1-2": 24.6}),
        "T_TIME_s": ([45.8, 55.4], {"1-2": 17.3}),
        "R_IDLE_pct": ([28.1, 36.8], {"1-2": 23.6}),
        "C_ACT_WS_pct": ([45.6, 27.1], {"1-2": 40.6}),
        "R_STOPS_n": ([28.3, 35.6], {"1-2": 20.5}),
    },
}
# Cells the printed means cannot reproduce: r_sz,2..4 (1-2) of Test A are 24.2 % from the rounded means
# 0.47 / 0.62 (the paper's 25.0 % comes from unrounded means), and C-ACT-WS (2-3) of Test A is printed as
# 81.0 % although (65.2 - 0.6) / 65.2 = 99.1 % (81.0 % = (65.2 - 0.6) / 79.8: apparently a slip in the paper).
NOT_FROM_ROUNDED_MEANS = {
    ("test_A", "r_sz2_m", "1-2"),
    ("test_A", "r_sz3_m", "1-2"),
    ("test_A", "r_sz4_m", "1-2"),
    ("test_A", "C_ACT_WS_pct", "2-3"),
}


def _paper_cells():
    for test, metrics in TABLES.items():
        for metric, (means, deltas) in metrics.items():
            for pair, delta in deltas.items():
                i, j = (int(v) for v in pair.split("-"))
                yield test, metric, pair, means[i - 1], means[j - 1], delta


def test_percent_difference_reproduces_tables_v_and_vi() -> None:
    checked = 0
    for test, metric, pair, a, b, delta in _paper_cells():
        if (test, metric, pair) in NOT_FROM_ROUNDED_MEANS:
            continue
        assert percent_difference(a, b) == pytest.approx(delta, abs=0.35), (test, metric, pair)
        checked += 1
    assert checked >= 30
    assert percent_difference(35.5, 90.4) == pytest.approx(60.7, abs=0.05)  # T-TIME (1-3), section 4
    assert percent_difference(45.8, 55.4) == pytest.approx(17.3, abs=0.05)  # Table VI
    assert percent_difference(0.0, 0.0) == 0.0


def test_decision_rule_picks_the_test_and_reports_every_p_value() -> None:
    rng = np.random.default_rng(1)
    quantiles = norm.ppf((np.arange(1, 28) - 0.375) / 27.25)  # an exactly normal-looking sample
    a = 35.5 + 3.9 * rng.permutation(quantiles)
    b = a + 7.0 + 2.0 * rng.permutation(quantiles)
    result = compare(a, b)
    assert result.normal_a and result.normal_b and result.test == "paired_t"
    assert result.p_value == result.p_paired_t < 1e-6 and result.significant
    assert 0 <= result.p_kruskal_wallis <= 1 and 0 <= result.p_wilcoxon < 1e-4
    skewed = rng.exponential(1.0, 27) ** 3
    result = compare(skewed, skewed + 5.0)
    assert (
        not result.normal_a and result.test == "kruskal_wallis" and result.p_value == result.p_kruskal_wallis
    )
    assert result.delta_pct == pytest.approx(percent_difference(skewed.mean(), skewed.mean() + 5.0))
    table = compare_approaches({1: a, 2: b, 3: np.full(27, 90.0)})
    assert list(table) == ["1-3", "2-3", "1-2"]
    assert compare_approaches({1: a, 2: b}).keys() == {"1-2"}


def test_degenerate_groups_do_not_crash() -> None:
    constant = np.full(27, 0.40)  # Approach 3's stop time, exactly
    varying = np.random.default_rng(2).normal(0.17, 0.01, 27)
    normality = shapiro_wilk(constant)
    assert not normality.normal and math.isnan(normality.p_value) and normality.note == "constant group"
    assert not shapiro_wilk([1.0, 2.0]).normal
    d = describe(constant)
    assert d.mean == 0.40 and d.std == 0.0 and d.n == 27
    assert math.isnan(describe([]).mean)
    result = compare(varying, constant)
    assert result.test == "kruskal_wallis" and result.significant and result.mean_b == 0.40
    assert result.delta_pct == pytest.approx(100 * (0.40 - varying.mean()) / 0.40)
    same = compare(constant, constant)
    assert same.p_value == 1.0 and same.p_paired_t == 1.0 and same.p_wilcoxon == 1.0 and not same.significant
    assert paired_t(constant + 0.1, constant) == 0.0  # constant non-zero difference
    assert kruskal_wallis(constant, constant) == 1.0
    ties = np.array([1, 1, 2, 2, 2, 3, 3, 3, 3] * 3, dtype=float)
    assert 0.0 <= wilcoxon_signed_rank(ties, ties[::-1]) <= 1.0
    with_nan = np.append(varying[:-1], np.nan)
    assert describe(with_nan).n == 26 and math.isfinite(compare(with_nan, varying).p_paired_t)
    with pytest.raises(StatisticsError):
        paired_t([1.0, 2.0], [1.0])
