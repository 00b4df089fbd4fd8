"""Intervals, rliable-style aggregates and decisiveness figures against hand-computed answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from warehouse_marl.analysis import inference as inf
from warehouse_marl.analysis.inference import Estimate

Z = 1.959963984540054 + 0.8416212335729143  # z(97.5%) + z(80%)


def test_estimate_contains_true_mean_and_is_seeded() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(5.0, 1.0, size=30)
    e = inf.estimate(x, n_boot=2000, seed=0)
    assert e.lo < 5.0 < e.hi and e.lo < e.point < e.hi
    assert e.point == pytest.approx(x.mean())
    assert inf.estimate(x, seed=0) == e  # same seed, same interval
    assert inf.estimate(x, seed=1) != e
    assert e.hi - e.lo < 1.0  # about 4 standard errors of 0.18
    assert e.se == pytest.approx(x.std(ddof=1) / math.sqrt(30), rel=0.15)
    assert tuple(e) == (e.point, e.lo, e.hi) and e.n == (30,)


def test_degenerate_estimates() -> None:
    assert tuple(inf.estimate(np.array([2.0, 2.0, 2.0]))) == (2.0, 2.0, 2.0)
    assert tuple(inf.estimate(np.array([7.0]))) == (7.0, 7.0, 7.0)
    assert inf.estimate(np.array([])).is_nan
    assert tuple(inf.diff_estimate(np.zeros(3), np.ones(4))) == (1.0, 1.0, 1.0)
    # Exactly no difference between constant cases: a degenerate interval at 0.
    z = inf.diff_estimate(np.zeros(5), np.zeros(5))
    assert tuple(z) == (0.0, 0.0, 0.0) and z.se == 0.0


def test_diff_estimate_sign_and_stratification() -> None:
    rng = np.random.default_rng(2)
    a, b = rng.normal(0.0, 1.0, 20), rng.normal(3.0, 1.0, 20)
    d = inf.diff_estimate(a, b)
    assert 0.0 < d.lo < d.point < d.hi
    assert d.point == pytest.approx(b.mean() - a.mean())
    assert d.n == (20, 20)
    # The spread of a difference of independent means: sqrt(var_a / n_a + var_b / n_b).
    expect = math.sqrt(a.var(ddof=1) / 20 + b.var(ddof=1) / 20)
    assert d.se == pytest.approx(expect, rel=0.15)


def test_iqm_and_probability_of_improvement_by_hand() -> None:
    x = np.array([0.0, 1.0, 2.0, 3.0, 100.0, 4.0, 5.0, -50.0])
    # 8 values, 25% cut at each end: the middle four of sorted [-50, 0, 1, 2, 3, 4, 5, 100].
    assert float(inf.iqm(x)) == pytest.approx((1 + 2 + 3 + 4) / 4)
    base, other = np.array([0.0, 1.0, 2.0]), np.array([1.0, 2.0, 3.0])
    # Pairs (other > base): 1>0; 2>0,2>1; 3>0,3>1,3>2 = 6 wins, ties 1=1, 2=2 = 2 halves.
    assert float(inf.probability_of_improvement(base, other)) == pytest.approx(7 / 9)
    e = inf.diff_estimate(base, other, paired_stat=inf.probability_of_improvement, n_boot=500)
    assert e.point == pytest.approx(7 / 9) and 0.0 <= e.lo <= e.point <= e.hi <= 1.0


def test_min_detectable_and_seeds_needed_by_hand() -> None:
    e = Estimate(point=Z * 0.1, lo=0.0, hi=0.5, se=0.1, n=(5, 5))
    assert inf.min_detectable(e) == pytest.approx(Z * 0.1)
    # The observed difference equals the detectable one: the seeds it has are enough.
    assert inf.seeds_needed(e) == 5
    # Half the difference needs four times the seeds; unequal counts use 1/na + 1/nb.
    assert inf.seeds_needed(Estimate(Z * 0.05, 0, 1, 0.1, (5, 5))) == 20
    assert inf.seeds_needed(Estimate(Z * 0.1, 0, 1, 0.1, (4, 12))) == 6  # 2 / (1/4 + 1/12)
    assert math.isinf(inf.seeds_needed(Estimate(0.0, -1, 1, 0.1, (5, 5))))
    assert math.isnan(inf.seeds_needed(Estimate(0.3, 0.3, 0.3, 0.0, (5, 5))))
    assert math.isnan(inf.min_detectable(inf.NAN))


def test_standard_error_shrinks_as_assumed() -> None:
    """seeds_needed assumes se ~ 1/sqrt(seeds): check it on the bootstrap itself."""
    rng = np.random.default_rng(3)
    small = inf.diff_estimate(rng.normal(0, 1, 5), rng.normal(0, 1, 5), n_boot=4000)
    se_small = [
        inf.diff_estimate(rng.normal(0, 1, 5), rng.normal(0, 1, 5), n_boot=1000, seed=i).se
        for i in range(40)
    ]
    se_large = [
        inf.diff_estimate(rng.normal(0, 1, 20), rng.normal(0, 1, 20), n_boot=1000, seed=i).se
        for i in range(40)
    ]
    ratio = np.mean(se_small) / np.mean(se_large)
    assert ratio == pytest.approx(2.0, rel=0.25)  # sqrt(20 / 5)
    assert small.se > 0
