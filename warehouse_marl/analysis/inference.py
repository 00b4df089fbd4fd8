"""Intervals over seeds, rliable-style aggregates, and how decisive a comparison can be.

Library choice. The aggregates follow rliable (Agarwal et al., "Deep RL at the Edge of the
Statistical Precipice", NeurIPS 2021): the interquartile mean (IQM) and the mean of the final
returns, the probability of improvement P(X > Y), each with a stratified percentile bootstrap
interval. rliable itself does not fit the project's pins: rliable 1.2.0 (the latest) requires
``arch<8``, and arch 7.2 fails to import with pandas 3.1 (it calls a pandas-internal decorator
whose signature changed). So the resampling is ``scipy.stats.bootstrap`` (a maintained
implementation of the same percentile bootstrap; each sample is resampled on its own, which
is rliable's stratification when every case is a stratum), the IQM is
``scipy.stats.trim_mean(x, 0.25)`` (rliable's ``aggregate_iqm``) and the probability of
improvement is the Mann-Whitney U statistic over ``n * m`` (rliable's
``probability_of_improvement`` on one task). Nothing here resamples by hand.

Decisiveness. For a difference with bootstrap standard error ``se`` at ``n_a`` and ``n_b``
seeds, the minimum detectable difference is ``(z_{1-alpha/2} + z_{power}) * se`` (a two-sided
test at the interval's level with 80% power, normal approximation), and the seeds per case that
would make the observed difference ``d`` detectable follow from ``se ~ sqrt(1/n_a + 1/n_b)``.
These are planning figures, not guarantees: with five seeds the bootstrap ``se`` is itself rough.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

__all__ = [
    "Estimate",
    "POWER",
    "diff_estimate",
    "estimate",
    "iqm",
    "mean",
    "min_detectable",
    "probability_of_improvement",
    "seeds_needed",
]

POWER = 0.8  # power of the detectable-difference figures

Stat = Callable[..., np.ndarray]


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its percentile bootstrap interval and standard error.

    Iterates as ``(point, lo, hi)`` so that it can be passed where a plain triple is expected.
    ``n`` holds the sample sizes (one per sample; two for a difference).
    """

    point: float
    lo: float
    hi: float
    se: float = float("nan")
    n: tuple[int, ...] = ()

    def __iter__(self):  # noqa: ANN204 - a plain tuple iterator
        return iter((self.point, self.lo, self.hi))

    def __getitem__(self, i: int) -> float:
        return (self.point, self.lo, self.hi)[i]

    @property
    def is_nan(self) -> bool:
        return math.isnan(self.point)


NAN = Estimate(float("nan"), float("nan"), float("nan"))


def mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50% (rliable's ``aggregate_iqm``)."""
    return sps.trim_mean(x, 0.25, axis=axis)


def probability_of_improvement(base: np.ndarray, other: np.ndarray, axis: int = -1) -> np.ndarray:
    """P(other > base) + P(other == base) / 2 over all pairs of seeds (Mann-Whitney U / nm)."""
    u = sps.mannwhitneyu(other, base, axis=axis, method="asymptotic").statistic
    return u / (base.shape[axis] * other.shape[axis])


def _bootstrap(
    data: tuple[np.ndarray, ...], stat: Stat, n_boot: int, level: float, seed: int, axis: int
) -> tuple[float, float, float]:
    res = sps.bootstrap(
        data,
        stat,
        n_resamples=n_boot,
        confidence_level=level,
        method="percentile",
        vectorized=True,
        axis=axis,
        rng=np.random.default_rng(seed),
    )
    ci = res.confidence_interval
    return float(ci.low), float(ci.high), float(res.standard_error)


def estimate(
    values: np.ndarray,
    stat: Stat = mean,
    *,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
    axis: int = 0,
) -> Estimate:
    """``stat`` of one case's seeds with its interval; ``values`` has seeds along ``axis``.

    With one seed, or all values equal, the interval is the point itself (the data cannot say
    more; the caller reports the seed count beside it).
    """
    v = np.asarray(values, dtype=float)
    n = v.shape[axis] if v.ndim else 0
    if n == 0:
        return NAN
    point = float(stat(np.moveaxis(v, axis, -1), axis=-1))
    if n == 1 or np.all(v == v.flat[0]):
        return Estimate(point, point, point, 0.0, (n,))
    lo, hi, se = _bootstrap((v,), stat, n_boot, level, seed, axis)
    return Estimate(point, min(lo, point), max(hi, point), se, (n,))


def _diff_stat(stat: Stat) -> Stat:
    def diff(base: np.ndarray, other: np.ndarray, axis: int = -1) -> np.ndarray:
        return stat(other, axis=axis) - stat(base, axis=axis)

    return diff


def diff_estimate(
    base: np.ndarray,
    other: np.ndarray,
    stat: Stat = mean,
    *,
    paired_stat: Stat | None = None,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
    axis: int = 0,
) -> Estimate:
    """``stat(other) - stat(base)`` (or ``paired_stat(base, other)``), each case resampled alone.

    The two cases are independent runs, so the bootstrap is stratified by case: every resample
    draws ``n_base`` seeds from the base case and ``n_other`` from the other.
    """
    a = np.asarray(base, dtype=float)
    b = np.asarray(other, dtype=float)
    na = a.shape[axis] if a.ndim else 0
    nb = b.shape[axis] if b.ndim else 0
    if na == 0 or nb == 0:
        return NAN
    fn = paired_stat or _diff_stat(stat)
    point = float(fn(np.moveaxis(a, axis, -1), np.moveaxis(b, axis, -1), axis=-1))
    degenerate = (na == 1 or np.all(a == a.flat[0])) and (nb == 1 or np.all(b == b.flat[0]))
    if degenerate or na < 2 or nb < 2:
        # scipy needs two seeds per sample; one seed (or constant data) says nothing more.
        return Estimate(point, point, point, 0.0 if degenerate else float("nan"), (na, nb))
    lo, hi, se = _bootstrap((a, b), fn, n_boot, level, seed, axis)
    return Estimate(point, min(lo, point), max(hi, point), se, (na, nb))


def _z_sum(level: float, power: float = POWER) -> float:
    return float(sps.norm.ppf(0.5 + level / 2.0) + sps.norm.ppf(power))


def min_detectable(est: Estimate, level: float = 0.95, power: float = POWER) -> float:
    """Smallest true difference a test at ``level`` would detect with ``power`` at these seeds."""
    if math.isnan(est.se):
        return float("nan")
    return _z_sum(level, power) * est.se


def seeds_needed(
    est: Estimate, target: float | None = None, level: float = 0.95, power: float = POWER
) -> float:
    """Seeds per case at which ``target`` (default: the observed difference) becomes detectable.

    ``inf`` when the target is 0 (no number of seeds detects no difference); NaN when the spread
    is unknown (one seed) or zero (constant data: nothing to plan).
    """
    d = abs(est.point if target is None else target)
    if math.isnan(est.se) or math.isnan(d) or est.se == 0.0 or len(est.n) != 2:
        return float("nan")
    if d == 0.0:
        return float("inf")
    na, nb = est.n
    # se(n) = se * sqrt((2 / n) / (1/na + 1/nb)); solve z * se(n) = d for n.
    ratio = (_z_sum(level, power) * est.se / d) ** 2
    return float(math.ceil(2.0 * ratio / (1.0 / na + 1.0 / nb)))
