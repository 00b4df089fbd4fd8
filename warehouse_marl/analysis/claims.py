"""The paper's claims (section 4.5) checked against a sweep's numbers.

Each claim is judged from a bootstrap interval over seeds, never from a point estimate alone:

- ``True``: the interval lies wholly on the side the paper claims;
- ``False``: the point estimate is on the other side (or exactly at no difference), or for a
  count ("no failed runs") the count contradicts it;
- ``None``: can't tell: too few seeds, nothing to compare (a case is missing, no run ever
  reached the onset threshold), or the estimate leans the claimed way but the interval
  still includes no difference.

The evidence string always carries the numbers, so a reader can disagree with the rule.
"""

from __future__ import annotations

import math

from warehouse_marl.analysis.summary import (
    CI,
    DUAL,
    SPARSE,
    CaseStats,
    Comparison,
    Summary,
    fmt_ci,
    fmt_step,
)

__all__ = ["Claim", "claims", "judge"]

Claim = tuple[str, bool | None, str]


def judge(ci: CI, sign: int) -> bool | None:
    """Rule above for a difference whose claimed sign is ``sign`` (+1 or -1)."""
    p, lo, hi = ci
    if any(math.isnan(x) for x in ci):
        return None
    if sign < 0:
        return True if hi < 0 else (False if p >= 0 else None)
    return True if lo > 0 else (False if p <= 0 else None)


def _few(summary: Summary, *cases: CaseStats) -> str | None:
    small = [f"{c.label}: {c.n}" for c in cases if c.n < summary.params.min_seeds]
    if small:
        return (f"too few seeds to tell ({', '.join(small)}; need "
                f"{summary.params.min_seeds} per case)")
    return None


def _onset_desc(cs: CaseStats) -> str:
    got = [o for o in cs.onsets if o is not None]
    parts = [f"{cs.label}: onset in {len(got)}/{cs.n} runs"]
    if got:
        parts.append(f"range {fmt_step(min(got))}-{fmt_step(max(got))}, "
                     f"median {fmt_step(cs.onset_median)}")
    if cs.n_failures:
        parts.append(f"{cs.n_failures} failed")
    if cs.n_pending:
        parts.append(f"{cs.n_pending} pending")
    return ", ".join(parts)


def _pairs(summary: Summary) -> list[Comparison]:
    """(algo, sparse) -> (algo, dual) comparisons, DQN first."""
    out = []
    for c in summary.comparisons:
        if c.base.case[1] == SPARSE and c.other.case[1] == DUAL and \
                c.base.case[0] == c.other.case[0]:
            out.append(c)
    return out


def _onset_claim(summary: Summary, c: Comparison) -> Claim:
    algo = c.base.case[0].upper()
    text = (f"{algo}: the dual reward starts learning earlier than the sparse reward "
            "(paper: dual 100k-200k steps, sparse 100k-700k)")
    ci = c.metrics["onset"]
    ev = (f"onset dual - sparse: {fmt_ci(ci, step=True)} steps "
          f"({summary.threshold:g} threshold; runs without onset counted at their last step); "
          f"{_onset_desc(c.base)}; {_onset_desc(c.other)}")
    if (few := _few(summary, c.base, c.other)):
        return text, None, f"{few}; {ev}"
    if all(o is None for o in c.base.onsets + c.other.onsets):
        return text, None, f"no run reached the threshold in either case; {ev}"
    return text, judge(ci, -1), ev


def _band_claim(summary: Summary, c: Comparison) -> Claim:
    algo = c.base.case[0].upper()
    text = f"{algo}: the dual reward narrows the min-max band over seeds (Fig. 16)"
    ci = c.metrics["band_width"]
    ev = (f"mean band width (task return) dual - sparse: {fmt_ci(ci)}; sparse "
          f"{fmt_ci(c.base.band_width['task'])}, dual {fmt_ci(c.other.band_width['task'])}")
    if (few := _few(summary, c.base, c.other)):
        return text, None, f"{few}; {ev}"
    return text, judge(ci, -1), ev


def _failure_claim(summary: Summary) -> Claim | None:
    duals = [cs for cs in summary.cases.values() if cs.case[1] == DUAL]
    if not duals:
        return None
    text = ("No learning failures with the dual reward (the paper saw occasional failures "
            "with the sparse reward)")
    parts = []
    for cs in summary.cases.values():
        if cs.case[1] in (DUAL, SPARSE):
            pend = f", {cs.n_pending} still pending" if cs.n_pending else ""
            parts.append(f"{cs.label}: {cs.n_failures} of {cs.n_complete} complete runs "
                         f"without onset{pend}")
    ev = "; ".join(parts)
    fails = sum(cs.n_failures for cs in duals)
    complete = sum(cs.n_complete for cs in duals)
    if fails:
        return text, False, ev
    if complete < summary.params.min_seeds:
        return text, None, (f"only {complete} complete dual run(s), need "
                            f"{summary.params.min_seeds}; {ev}")
    return text, True, ev


def _ddqn_claim(summary: Summary) -> Claim | None:
    c = summary.comparison(("dqn", SPARSE), ("ddqn", SPARSE))
    if c is None:
        return None
    text = ("With the sparse reward, DDQN is slightly ahead of DQN: earlier onset and higher "
            "return (Fig. 17)")
    fin, ons = c.metrics["final_task"], c.metrics["onset"]
    ev = (f"DDQN - DQN final task return {fmt_ci(fin)}, onset {fmt_ci(ons, step=True)} steps")
    if (few := _few(summary, c.base, c.other)):
        return text, None, f"{few}; {ev}"
    verdicts = [judge(fin, +1)]
    if not all(o is None for o in c.base.onsets + c.other.onsets):
        verdicts.append(judge(ons, -1))
    if False in verdicts:
        return text, False, ev
    return text, (True if all(v is True for v in verdicts) else None), ev


def _similar_claim(summary: Summary) -> Claim | None:
    c = summary.comparison(("dqn", DUAL), ("ddqn", DUAL))
    if c is None:
        return None
    text = "With the dual reward, DQN and DDQN give similar results (Fig. 17)"
    p, lo, hi = c.metrics["final_task"]
    scale = 0.5 * (c.base.final_task[0] + c.other.final_task[0])
    tol = summary.params.similar_tol * abs(scale)
    ev = (f"DDQN - DQN final task return {fmt_ci((p, lo, hi))} against a tolerance of "
          f"+-{tol:.3g} ({summary.params.similar_tol:.0%} of their mean {scale:.3g})")
    if (few := _few(summary, c.base, c.other)):
        return text, None, f"{few}; {ev}"
    if math.isnan(p) or scale < summary.threshold:
        return text, None, f"neither case learned enough to compare; {ev}"
    if -tol <= lo and hi <= tol:
        return text, True, ev
    if abs(p) > tol and (lo > 0 or hi < 0):
        return text, False, ev
    return text, None, ev


def _early_claim(summary: Summary, c: Comparison) -> Claim:
    algo = c.base.case[0].upper()
    text = (f"{algo}: the dual reward pays a small reward from the beginning of training, "
            "the sparse reward almost none (Fig. 18)")
    ci = c.metrics["early_shaped"]
    ev = (f"mean shaped return per episode in the first {summary.params.early_frac:.0%} of "
          f"steps: sparse {fmt_ci(c.base.early_shaped)}, dual {fmt_ci(c.other.early_shaped)}; "
          f"difference {fmt_ci(ci)}")
    if (few := _few(summary, c.base, c.other)):
        return text, None, f"{few}; {ev}"
    return text, judge(ci, +1), ev


def _steady_claim(summary: Summary, c: Comparison) -> Claim:
    algo = c.base.case[0].upper()
    text = (f"{algo}: after the onset the dual reward's return rises steadily, with smaller "
            "setbacks than the sparse reward's (Fig. 20)")
    ci = c.metrics["drawdown"]
    ev = (f"largest relative drop below the running maximum after onset, dual - sparse: "
          f"{fmt_ci(ci, digits=2)}; sparse {fmt_ci(c.base.drawdown, digits=2)}, dual "
          f"{fmt_ci(c.other.drawdown, digits=2)}")
    need = 2
    with_onset = [sum(o is not None for o in cs.onsets) for cs in (c.base, c.other)]
    if min(with_onset) < need:
        return text, None, f"fewer than {need} runs with an onset in a case; {ev}"
    if (few := _few(summary, c.base, c.other)):
        return text, None, f"{few}; {ev}"
    return text, judge(ci, -1), ev


def claims(summary: Summary) -> list[Claim]:
    """(claim, supported, evidence) for every paper claim the sweep has the cases for.

    The four headline claims come first (earlier onset, narrower band, no failures, DDQN ahead),
    then the paper's further remarks (DQN ~ DDQN with dual, early reward, steady increase).
    """
    pairs = _pairs(summary)
    out: list[Claim] = []
    out += [_onset_claim(summary, c) for c in pairs]
    out += [_band_claim(summary, c) for c in pairs]
    for extra in (_failure_claim(summary), _ddqn_claim(summary), _similar_claim(summary)):
        if extra is not None:
            out.append(extra)
    out += [_early_claim(summary, c) for c in pairs]
    out += [_steady_claim(summary, c) for c in pairs]
    return out
