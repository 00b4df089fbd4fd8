"""The paper's claims (section 4.5) checked against a sweep's numbers.

Each claim is judged from a bootstrap interval over seeds, never from a point estimate alone,
by one rule (``judge``) for a claimed direction:

- ``True`` (supported): the interval lies wholly on the side the paper claims;
- ``False`` (contradicted): the interval lies wholly on the other side, or for a count ("no
  failed runs") the count contradicts it;
- ``None`` (can't tell): the interval includes no difference (0 inside it or at an end, an
  estimate of exactly 0 included), too few seeds, or nothing to compare (a case is missing, no
  run reached the onset threshold).

A claim of similarity ("DQN and DDQN give similar results") is judged against a tolerance
(``judge_within``): supported when the interval lies inside +-tolerance, contradicted when it
lies wholly outside, can't tell otherwise. A claim made of several tests (DDQN ahead: final
return and onset) is supported when all are, contradicted when any is.

The evidence string always carries the numbers and the reason for the verdict, so a reader can
disagree with the rule; every test also says how decisive it could be at this seed count
(``Test.min_detectable``, ``Test.seeds_needed``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from warehouse_marl.analysis import inference as inf
from warehouse_marl.analysis.cases import ALGO, REWARD
from warehouse_marl.analysis.inference import Estimate
from warehouse_marl.analysis.summary import DUAL, SPARSE, CaseStats, Comparison, Summary
from warehouse_marl.analysis.tables import fmt_ci, fmt_count, fmt_step

__all__ = ["VERDICT", "Claim", "Test", "claims", "judge", "judge_within"]

VERDICT = {True: "Supported", False: "Contradicted", None: "Can't tell"}


def judge(ci: Estimate | tuple[float, float, float], sign: int) -> bool | None:
    """The rule above for a difference whose claimed sign is ``sign`` (+1 or -1)."""
    p, lo, hi = ci
    if any(math.isnan(x) for x in (p, lo, hi)):
        return None
    if sign > 0:
        return True if lo > 0 else (False if hi < 0 else None)
    return True if hi < 0 else (False if lo > 0 else None)


def judge_within(ci: Estimate | tuple[float, float, float], tol: float) -> bool | None:
    """Similarity within ``+-tol``: inside (True), wholly outside (False), or can't tell."""
    p, lo, hi = ci
    if any(math.isnan(x) for x in (p, lo, hi)):
        return None
    if -tol <= lo and hi <= tol:
        return True
    return False if (lo > tol or hi < -tol) else None


@dataclass(frozen=True)
class Test:
    """One interval a claim is judged on."""

    what: str  # e.g. "onset, dual - sparse"
    est: Estimate
    sign: int  # claimed direction: +1, -1, or 0 for "within +-tol"
    level: float
    step: bool = False  # the difference is in env steps
    tol: float = 0.0

    @property
    def verdict(self) -> bool | None:
        return judge_within(self.est, self.tol) if self.sign == 0 else judge(self.est, self.sign)

    @property
    def min_detectable(self) -> float:
        return inf.min_detectable(self.est, self.level)

    @property
    def seeds_needed(self) -> float:
        """Seeds per case for the observed difference to be detectable (for similarity: for
        the interval to fit inside the tolerance); inf when no number of seeds would do."""
        if self.sign == 0:
            margin = self.tol - abs(self.est.point)
            if math.isnan(margin):
                return float("nan")
            return inf.seeds_needed(self.est, max(margin, 0.0), self.level)
        return inf.seeds_needed(self.est, level=self.level)

    def cell(self, digits: int = 3) -> str:
        return fmt_ci(self.est, step=self.step, digits=digits)

    def fmt(self, x: float) -> str:
        if math.isnan(x):
            return "-"
        return fmt_step(x) if self.step else f"{x:.3g}"

    def power_text(self) -> str:
        """'at 5 and 5 seeds this detects a difference of 0.42 (80% power); the observed
        0.029 would need about 1,050 seeds per case'."""
        n = " and ".join(str(k) for k in self.est.n)
        mdd, need = self.min_detectable, self.seeds_needed
        if math.isnan(mdd):
            return f"{self.what}: spread unknown at {n} seeds"
        head = (
            f"{self.what}: at {n} seeds a true difference of {self.fmt(mdd)} would be "
            f"detected ({inf.POWER:.0%} power)"
        )
        if self.sign == 0:
            if math.isinf(need) or math.isnan(need):
                return f"{head}; no seed count fits the interval inside +-{self.tol:.3g}"
            return (
                f"{head}; about {fmt_count(need)} seeds per case would fit it inside "
                f"+-{self.tol:.3g}"
            )
        if math.isinf(need):
            return f"{head}; no seed count detects the observed difference of 0"
        if math.isnan(need):
            return head
        return (
            f"{head}; the observed {self.fmt(abs(self.est.point))} would need about "
            f"{fmt_count(need)} seeds per case"
        )


@dataclass(frozen=True)
class Claim:
    """A claim, its verdict and the evidence; ``key`` matches it across sweeps."""

    key: str
    text: str
    verdict: bool | None
    evidence: str
    tests: tuple[Test, ...] = ()
    short: str = ""  # the deciding numbers in a few words (the side-by-side table)

    @property
    def verdict_text(self) -> str:
        return VERDICT[self.verdict]

    def __iter__(self):  # noqa: ANN204 - (text, verdict, evidence), as the report reads it
        return iter((self.text, self.verdict, self.evidence))


def _few(summary: Summary, *cases: CaseStats) -> str | None:
    small = [f"{c.label}: {c.n}" for c in cases if c.n < summary.params.min_seeds]
    if small:
        return (
            f"too few seeds to tell ({', '.join(small)}; need {summary.params.min_seeds} per case)"
        )
    return None


def _onset_desc(cs: CaseStats) -> str:
    got = [o for o in cs.onsets if o is not None]
    parts = [f"{cs.label}: onset in {len(got)}/{cs.n} runs"]
    if got:
        parts.append(
            f"range {fmt_step(min(got))}-{fmt_step(max(got))}, median {fmt_step(cs.onset_median)}"
        )
    if cs.n_failures:
        parts.append(f"{cs.n_failures} failed")
    if cs.n_pending:
        parts.append(f"{cs.n_pending} pending")
    return ", ".join(parts)


def _prefix(cs: CaseStats) -> str:
    rest = cs.case.rest_label
    return f"{cs.case.algo_role}" + (f" ({rest})" if rest else "")


def _rest_key(cs: CaseStats) -> str:
    rest = cs.case.rest_label
    return f"[{rest}]" if rest else ""


def _test(
    summary: Summary, what: str, est: Estimate, sign: int, step: bool = False, tol: float = 0.0
) -> Test:
    return Test(what=what, est=est, sign=sign, level=summary.params.level, step=step, tol=tol)


def _claim(
    key: str,
    text: str,
    verdict: bool | None,
    ev: str,
    tests: tuple[Test, ...] = (),
    short: str | None = None,
) -> Claim:
    if short is None:
        short = "; ".join(f"{t.what} {t.cell()}" for t in tests)
    return Claim(key=key, text=text, verdict=verdict, evidence=ev, tests=tests, short=short)


def _judged(
    summary: Summary,
    key: str,
    text: str,
    tests: tuple[Test, ...],
    ev: str,
    cases: tuple[CaseStats, ...],
) -> Claim:
    if few := _few(summary, *cases):
        return _claim(key, text, None, f"{few}; {ev}", tests)
    verdicts = [t.verdict for t in tests]
    if False in verdicts:
        v: bool | None = False
    elif all(x is True for x in verdicts):
        v = True
    else:
        v = None
    reason = {
        True: "the interval lies wholly on the claimed side",
        False: "the interval lies wholly on the other side",
        None: "the interval includes no difference",
    }[v]
    if len(tests) > 1:
        reason = "; ".join(f"{t.what}: {VERDICT[t.verdict].lower()}" for t in tests)
    return _claim(key, text, v, f"{reason}; {ev}", tests)


def _pairs(summary: Summary, base_role: str, other_role: str, key: str) -> list[Comparison]:
    out = []
    for c in summary.comparisons:
        b, o = c.base.case, c.other.case
        if not b.differs_only_in(o, key):
            continue
        if key == REWARD and (b.reward_role, o.reward_role) == (base_role, other_role):
            out.append(c)
        if key == ALGO and (b.algo_role, o.algo_role, b.reward_role) == ("DQN", "DDQN", base_role):
            out.append(c)
    return out


def _onset_claim(summary: Summary, c: Comparison) -> Claim:
    text = (
        f"{_prefix(c.base)}: the dual reward starts learning earlier than the sparse reward "
        "(paper: dual 100k-200k steps, sparse 100k-700k)"
    )
    t = _test(summary, "onset, dual - sparse", c.metrics["onset"], -1, step=True)
    ev = (
        f"onset dual - sparse: {t.cell()} steps ({summary.threshold:g} threshold; runs "
        f"without onset counted at their last step); {_onset_desc(c.base)}; "
        f"{_onset_desc(c.other)}"
    )
    key = f"onset:{c.base.case.algo_role}{_rest_key(c.base)}"
    if not _few(summary, c.base, c.other) and c.base.n_onsets == c.other.n_onsets == 0:
        return _claim(key, text, None, f"no run reached the threshold in either case; {ev}", (t,))
    return _judged(summary, key, text, (t,), ev, (c.base, c.other))


def _band_claim(summary: Summary, c: Comparison) -> Claim:
    text = f"{_prefix(c.base)}: the dual reward narrows the min-max band over seeds (Fig. 16)"
    t = _test(summary, "band width, dual - sparse", c.metrics["band_width"], -1)
    ev = (
        f"mean band width (task return) dual - sparse: {t.cell()}; sparse "
        f"{fmt_ci(c.base.band_width['task'])}, dual {fmt_ci(c.other.band_width['task'])}"
    )
    return _judged(
        summary,
        f"band:{c.base.case.algo_role}{_rest_key(c.base)}",
        text,
        (t,),
        ev,
        (c.base, c.other),
    )


def _failure_claims(summary: Summary) -> list[Claim]:
    groups: dict[tuple, list[CaseStats]] = {}
    for cs in summary.cases.values():
        if cs.case.reward_role in (DUAL, SPARSE):
            groups.setdefault(cs.case.rest, []).append(cs)
    out = []
    for members in groups.values():
        duals = [cs for cs in members if cs.case.reward_role == DUAL]
        if not duals:
            continue
        rl = duals[0].case.rest_label
        text = (
            ("" if not rl else f"{rl}: ") + "No learning failures with the dual reward "
            "(the paper saw occasional failures with the sparse reward)"
        )
        parts = []
        for cs in members:
            pend = f", {cs.n_pending} still pending" if cs.n_pending else ""
            parts.append(
                f"{cs.label}: {cs.n_failures} of {cs.n_complete} complete runs without onset{pend}"
            )
        ev = "; ".join(parts)
        fails = sum(cs.n_failures for cs in duals)
        complete = sum(cs.n_complete for cs in duals)
        short = f"{fails} of {complete} complete dual runs without onset"
        key = "failures" + (f"[{rl}]" if rl else "")
        if fails:
            out.append(
                _claim(
                    key,
                    text,
                    False,
                    f"{fails} dual run(s) never reached the threshold; {ev}",
                    short=short,
                )
            )
        elif complete < summary.params.min_seeds:
            out.append(
                _claim(
                    key,
                    text,
                    None,
                    f"only {complete} complete dual run(s), need {summary.params.min_seeds}; {ev}",
                    short=short,
                )
            )
        else:
            out.append(
                _claim(
                    key,
                    text,
                    True,
                    f"every complete dual run reached the threshold; {ev}",
                    short=short,
                )
            )
    return out


def _ddqn_claim(summary: Summary, c: Comparison) -> Claim:
    text = (
        "With the sparse reward, DDQN is slightly ahead of DQN: earlier onset and higher "
        "return (Fig. 17)" + (f" ({c.base.case.rest_label})" if c.base.case.rest else "")
    )
    fin = _test(summary, "final task return, DDQN - DQN", c.metrics["final_task"], +1)
    ons = _test(summary, "onset, DDQN - DQN", c.metrics["onset"], -1, step=True)
    tests = (fin, ons) if c.base.n_onsets + c.other.n_onsets else (fin,)
    ev = f"DDQN - DQN final task return {fin.cell()}, onset {ons.cell()} steps"
    if len(tests) == 1:
        ev += " (no run reached the threshold: onset not judged)"
    return _judged(summary, f"ddqn-ahead{_rest_key(c.base)}", text, tests, ev, (c.base, c.other))


def _similar_claim(summary: Summary, c: Comparison) -> Claim:
    text = "With the dual reward, DQN and DDQN give similar results (Fig. 17)" + (
        f" ({c.base.case.rest_label})" if c.base.case.rest else ""
    )
    est = c.metrics["final_task"]
    scale = 0.5 * (c.base.final_task.point + c.other.final_task.point)
    tol = summary.params.similar_tol * abs(scale)
    t = _test(summary, "final task return, DDQN - DQN", est, 0, tol=tol)
    ev = (
        f"DDQN - DQN final task return {t.cell()} against a tolerance of +-{tol:.3g} "
        f"({summary.params.similar_tol:.0%} of their mean {scale:.3g})"
    )
    key = f"similar{_rest_key(c.base)}"
    if few := _few(summary, c.base, c.other):
        return _claim(key, text, None, f"{few}; {ev}", (t,))
    if math.isnan(est.point) or scale < summary.threshold:
        return _claim(
            key,
            text,
            None,
            (
                f"the two cases' mean final task return, {scale:.3g}, is below the onset threshold "
                f"{summary.threshold:g}: too little is learnt at the end for a relative tolerance "
                f"to mean much ({c.base.label}: onset in {c.base.n_onsets}/{c.base.n}, "
                f"{c.other.label}: {c.other.n_onsets}/{c.other.n}); {ev}"
            ),
            (t,),
        )
    reason = {
        True: f"the interval lies inside +-{tol:.3g}",
        False: f"the interval lies wholly outside +-{tol:.3g}",
        None: f"the interval reaches beyond +-{tol:.3g}",
    }[t.verdict]
    return _claim(key, text, t.verdict, f"{reason}; {ev}", (t,))


def _early_claim(summary: Summary, c: Comparison) -> Claim:
    text = (
        f"{_prefix(c.base)}: the dual reward pays a small reward from the beginning of "
        "training, the sparse reward almost none (Fig. 18)"
    )
    t = _test(summary, "early shaped return, dual - sparse", c.metrics["early_shaped"], +1)
    ev = (
        f"mean shaped return per episode in the first {summary.params.early_frac:.0%} of "
        f"steps: sparse {fmt_ci(c.base.early_shaped)}, dual {fmt_ci(c.other.early_shaped)}; "
        f"difference {t.cell()}"
    )
    return _judged(
        summary,
        f"early:{c.base.case.algo_role}{_rest_key(c.base)}",
        text,
        (t,),
        ev,
        (c.base, c.other),
    )


def _steady_claim(summary: Summary, c: Comparison) -> Claim:
    text = (
        f"{_prefix(c.base)}: after the onset the dual reward's return rises steadily, with "
        "smaller setbacks than the sparse reward's (Fig. 20)"
    )
    t = _test(summary, "drawdown, dual - sparse", c.metrics["drawdown"], -1)
    ev = (
        f"largest relative drop below the running maximum after onset, dual - sparse: "
        f"{t.cell(2)}; sparse {fmt_ci(c.base.drawdown, digits=2)}, dual "
        f"{fmt_ci(c.other.drawdown, digits=2)}"
    )
    key = f"steady:{c.base.case.algo_role}{_rest_key(c.base)}"
    need = 2
    if min(c.base.n_onsets, c.other.n_onsets) < need:
        return _claim(
            key,
            text,
            None,
            f"fewer than {need} runs with an onset in a case "
            f"({c.base.n_onsets} and {c.other.n_onsets}); {ev}",
            (t,),
        )
    return _judged(summary, key, text, (t,), ev, (c.base, c.other))


def claims(summary: Summary) -> list[Claim]:
    """Every paper claim the sweep has the cases for, as ``Claim`` objects.

    The four headline claims come first (earlier onset, narrower band, no failures, DDQN ahead),
    then the paper's further remarks (DQN ~ DDQN with dual, early reward, steady increase).
    """
    pairs = _pairs(summary, SPARSE, DUAL, REWARD)
    out: list[Claim] = []
    out += [_onset_claim(summary, c) for c in pairs]
    out += [_band_claim(summary, c) for c in pairs]
    out += _failure_claims(summary)
    out += [_ddqn_claim(summary, c) for c in _pairs(summary, SPARSE, SPARSE, ALGO)]
    out += [_similar_claim(summary, c) for c in _pairs(summary, DUAL, DUAL, ALGO)]
    out += [_early_claim(summary, c) for c in pairs]
    out += [_steady_claim(summary, c) for c in pairs]
    return out
