"""Per-run and per-case numbers behind the figures, the tables and the claims.

One ``summarise`` call groups the runs into cases (``cases.group_runs``) and computes every
smoothed curve, grid, onset and interval once; the figures, ``summary.csv`` / ``summary.md``
(``tables``) and the report all read from its result, so a number in the report is the number
in the table is the line in the figure.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from warehouse_marl.analysis import inference as inf
from warehouse_marl.analysis import stats
from warehouse_marl.analysis.cases import ALGO, DEFAULT_BY, REWARD, Case, Grouping, group_runs
from warehouse_marl.analysis.inference import Estimate
from warehouse_marl.analysis.load import AnalysisError, Run, Sweep, get_key

__all__ = [
    "CaseStats",
    "Comparison",
    "Params",
    "RunStats",
    "Summary",
    "summarise",
]

KINDS = ("task", "shaped")
SPARSE, DUAL = "sparse", "dual"
NAN = inf.NAN


@dataclass(frozen=True)
class Params:
    """Analysis settings; every one is printed with the results it produced."""

    # Episodes in the trailing mean; None: stats.auto_window (2.5% of the planned episodes,
    # 1 to 50: 50 episodes = 25k steps at paper scale).
    smooth: int | None = None
    # Onset threshold on the agent-summed, smoothed task return. None: threshold_frac x one
    # delivery's agent-summed task reward (= reward.max_reward under every relationship type).
    threshold: float | None = None
    threshold_frac: float = 0.5
    final_frac: float = 0.1  # "final" = the last 10% of each run's steps
    early_frac: float = 0.1  # "from the beginning" = the first 10% of the planned steps
    zoom_frac: float = 0.25  # early-training zoom of Figs. 18-19
    n_bins: int = 200  # about this many common-grid bins over the longest run
    n_boot: int = 2000  # bootstrap resamples
    level: float = 0.95  # interval level
    seed: int = 0  # bootstrap RNG seed
    min_seeds: int = 3  # fewer seeds in a case: its claims are "can't tell"
    similar_tol: float = 0.2  # "similar" = difference CI inside +-20% of the mean
    by: tuple[str, ...] = DEFAULT_BY  # config keys that define a case
    ignore: tuple[str, ...] = ()  # config keys whose differences are pooled over


@dataclass
class RunStats:
    """One run's curves and scalars."""

    run: Run
    summed: pd.DataFrame  # per episode: step, task/shaped/deliveries (raw and *_smooth)
    per_agent: dict[int, pd.DataFrame]  # agent -> step, task_smooth, shaped_smooth
    binned: dict[str, np.ndarray]  # "task" | "shaped" | "deliveries" -> [n_bins]
    evals: pd.DataFrame  # greedy evaluation per eval point, agent-summed
    onset: int | None
    final_task: float
    final_deliveries: float
    auc_task: float
    drawdown: float
    early_shaped: float
    greedy_deliveries: float  # mean greedy deliveries per episode, final eval points

    @property
    def onset_or_last(self) -> float:
        return float(self.onset) if self.onset is not None else float(self.run.last_step)

    @property
    def failed(self) -> bool:
        return self.onset is None and self.run.complete

    @property
    def pending(self) -> bool:
        return self.onset is None and not self.run.complete


@dataclass
class CaseStats:
    """One case over its seeds."""

    case: Case
    runs: list[RunStats]
    matrix: dict[str, np.ndarray]  # kind -> [n_seeds, n_bins] binned smoothed curves
    bands: dict[str, dict[str, np.ndarray]]  # kind -> stats.band(matrix)
    eval_steps: np.ndarray  # greedy-evaluation steps (union over seeds)
    eval_band: dict[str, np.ndarray]  # stats.band of greedy deliveries at eval_steps
    final_task: Estimate
    final_task_iqm: Estimate
    final_deliveries: Estimate
    greedy_deliveries: Estimate
    auc_task: Estimate
    band_width: dict[str, Estimate]  # kind -> estimate
    early_shaped: Estimate
    drawdown: Estimate  # over seeds with an onset

    @property
    def label(self) -> str:
        return self.case.label

    @property
    def n(self) -> int:
        return len(self.runs)

    @property
    def n_complete(self) -> int:
        return sum(r.run.complete for r in self.runs)

    @property
    def n_failures(self) -> int:
        return sum(r.failed for r in self.runs)

    @property
    def n_pending(self) -> int:
        return sum(r.pending for r in self.runs)

    @property
    def onsets(self) -> list[int | None]:
        return [r.onset for r in self.runs]

    @property
    def n_onsets(self) -> int:
        return sum(o is not None for o in self.onsets)

    @property
    def onset_median(self) -> float:
        vals = [o for o in self.onsets if o is not None]
        return float(np.median(vals)) if vals else float("nan")

    @property
    def has_eval(self) -> bool:
        return any(len(r.evals) for r in self.runs)


@dataclass
class Comparison:
    """``other - base`` for each metric, e.g. (DQN, dual) - (DQN, sparse)."""

    base: CaseStats
    other: CaseStats
    metrics: dict[str, Estimate]

    @property
    def label(self) -> str:
        return f"{self.other.label} - {self.base.label}"


@dataclass
class Summary:
    """Everything the figures, tables and claims need."""

    sweep: Sweep
    params: Params
    grouping: Grouping
    threshold: float
    window: int  # smoothing window in episodes
    planned_episodes: float  # the shortest run's planned episodes (what the auto window used)
    grid: stats.Grid
    cases: dict[Case, CaseStats]
    comparisons: list[Comparison] = field(default_factory=list)
    deliveries_match_task: bool = False  # every episode's task return = deliveries x max_reward

    def case(self, key: str) -> CaseStats:
        """The case labelled ``key`` ('dqn-sparse'); KeyError when the sweep has none."""
        for c, cs in self.cases.items():
            if c.key == key:
                return cs
        raise KeyError(f"no case {key!r} (cases: {', '.join(c.key for c in self.cases)})")

    def comparison(self, base: Case, other: Case) -> Comparison | None:
        for c in self.comparisons:
            if c.base.case == base and c.other.case == other:
                return c
        return None

    @property
    def baseline_deliveries(self) -> float | None:
        b = self.sweep.baseline
        return float(b["deliveries_per_episode"]) if b else None

    def share(self, deliveries: float) -> float:
        """Deliveries as a fraction of the scripted planner's (NaN without baseline.json)."""
        base = self.baseline_deliveries
        return deliveries / base if base else float("nan")

    @property
    def smoothing_text(self) -> str:
        """The window and how it was chosen, for every caption and the method paragraph."""
        how = (
            "set with --smooth"
            if self.params.smooth is not None
            else f"auto: {stats.AUTO_WINDOW_FRAC:.1%} of the {self.planned_episodes:,.0f} planned "
            f"episodes per run, at most {stats.AUTO_WINDOW_MAX}"
        )
        unit = "episode" if self.window == 1 else "episodes"
        return f"trailing mean over {self.window} {unit} ({how}; full windows only)"

    def describe(self) -> str:
        """One paragraph stating every choice, for summary.md and the report."""
        p = self.params
        return (
            f"Cases: runs grouped by {' '.join(p.by)} (from each run's config.yaml); runs that "
            "differ in any other key"
            + (f" (except the ignored {' '.join(p.ignore)})" if p.ignore else "")
            + " are not pooled. "
            f"Curves: agent-summed returns per episode, {self.smoothing_text}: a curve starts "
            "once its first window is full, so the drawn curve is the one the onset is read "
            f"from. Then averaged into {self.grid.width:,}-step bins of a grid shared by all "
            "runs (a bin holds the episodes that ended in it); min/max/mean bands only where "
            "every seed of the case has data. Onset: first episode-end step at which the smoothed "
            f"agent-summed task return reaches {self.threshold:g}; a complete run without onset "
            "is a learning failure, an incomplete one is pending. Final return: mean "
            f"agent-summed task return of the episodes in the last {p.final_frac:.0%} of each "
            "run's steps; IQM: interquartile mean over seeds. Greedy deliveries: eval.csv "
            f"(epsilon 0), agent-summed, mean of the evaluation points in the last "
            f"{p.final_frac:.0%} of the run (at least the last one). AUC: trapezoid area under "
            "the binned task curve divided by the span it covers (an average return over "
            "training). Band width: mean over bins of max-min over seeds. Drawdown: largest "
            "relative drop of the binned task curve below its running maximum after the onset. "
            f"Early shaped return: mean agent-summed shaped return in the first "
            f"{p.early_frac:.0%} of the planned steps. Intervals: {p.level:.0%} percentile "
            f"bootstrap over seeds (scipy.stats.bootstrap), {p.n_boot} resamples, RNG seed "
            f"{p.seed}; differences and P(improvement) resample each case's seeds on their own "
            "(stratified by case; band-width differences over the bins both cases cover). "
            "Resampling seeds can only narrow a min-max band, so band-width intervals lean low. "
            "Onset differences count runs without onset at their last step (a lower bound on "
            f"their onset). Detectable difference: (z at {p.level:.0%} two-sided + z at "
            f"{inf.POWER:.0%} power) x the bootstrap standard error of the difference; seeds "
            "needed: per case, for the observed difference to reach it (standard error "
            "shrinking as 1/sqrt(seeds))."
        )


def _threshold(sweep: Sweep, params: Params) -> float:
    if params.threshold is not None:
        return float(params.threshold)
    vals = {_max_reward(r) for r in sweep.runs}
    max_reward = vals.pop() if len(vals) == 1 else 1.0
    return params.threshold_frac * max_reward


def _max_reward(run: Run) -> float:
    try:
        return float(get_key(run.config, "reward.max_reward") or 1.0)
    except (TypeError, ValueError):
        return 1.0


def _final_mask(steps: np.ndarray, last: int, frac: float) -> np.ndarray:
    """The last ``frac`` of a run's steps; at least its last point."""
    mask = steps > last * (1.0 - frac)
    if len(steps) and not mask.any():
        mask = steps == steps.max()
    return mask


def _run_stats(
    run: Run, grid: stats.Grid, params: Params, threshold: float, window: int
) -> RunStats:
    summed = run.summed()
    for col in ("task_return", "shaped_return", "deliveries"):
        summed[f"{col}_smooth"] = stats.rolling_mean(
            summed[col].to_numpy(), window, min_periods=window
        )
    steps = summed["step"].to_numpy()
    onset = stats.onset_step(steps, summed["task_return_smooth"].to_numpy(), threshold)
    binned = {
        kind: stats.bin_to_grid(steps, summed[f"{col}_smooth"].to_numpy(), grid)
        for kind, col in (
            ("task", "task_return"),
            ("shaped", "shaped_return"),
            ("deliveries", "deliveries"),
        )
    }
    per_agent = {}
    for agent, df in run.episodes.groupby("agent", sort=True):
        per_agent[int(agent)] = pd.DataFrame(
            {
                "step": df["step"].to_numpy(),
                "task_smooth": stats.rolling_mean(df["task_return"].to_numpy(), window, window),
                "shaped_smooth": stats.rolling_mean(df["shaped_return"].to_numpy(), window, window),
            }
        )
    last = run.last_step
    tail = summed[_final_mask(steps, last, params.final_frac)]
    planned = run.total_steps or last
    head = summed[summed["step"] <= max(planned * params.early_frac, steps[0])]
    drawdown = float("nan")
    if onset is not None:
        drawdown = stats.max_drawdown(binned["task"][grid.edges[1:] >= onset])
    evals = run.eval_summed()
    greedy = float("nan")
    if len(evals):
        es = evals["step"].to_numpy()
        greedy = float(
            evals["deliveries"][_final_mask(es, max(last, int(es.max())), params.final_frac)].mean()
        )
    return RunStats(
        run=run,
        summed=summed,
        per_agent=per_agent,
        binned=binned,
        evals=evals,
        onset=onset,
        final_task=float(tail["task_return"].mean()),
        final_deliveries=float(tail["deliveries"].mean()),
        auc_task=stats.auc(grid.centres, binned["task"]),
        drawdown=drawdown,
        early_shaped=float(head["shaped_return"].mean()),
        greedy_deliveries=greedy,
    )


def _band_width_stat(a: np.ndarray, axis: int = -1) -> np.ndarray:
    """Mean over bins of (max - min over seeds); seeds on ``axis``, bins on axis 0."""
    return (a.max(axis=axis) - a.min(axis=axis)).mean(axis=0)


def _band_width_diff(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    return _band_width_stat(b, axis) - _band_width_stat(a, axis)


def _full_columns(m: np.ndarray) -> np.ndarray:
    return m[:, ~np.isnan(m).any(axis=0)]


def _finite(values: list[float]) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[~np.isnan(a)]


def _eval_band(runs: list[RunStats]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    steps = np.unique(np.concatenate([r.evals["step"].to_numpy(float) for r in runs]))
    m = np.full((len(runs), len(steps)), np.nan)
    for i, r in enumerate(runs):
        idx = np.searchsorted(steps, r.evals["step"].to_numpy(float))
        m[i, idx] = r.evals["deliveries"].to_numpy(float)
    return steps, stats.band(m)


def _case_stats(case: Case, runs: list[RunStats], params: Params) -> CaseStats:
    kw = {"n_boot": params.n_boot, "level": params.level, "seed": params.seed}
    matrix = {k: np.vstack([r.binned[k] for r in runs]) for k in ("task", "shaped", "deliveries")}
    bands = {k: stats.band(m) for k, m in matrix.items()}
    bw = {}
    for k in KINDS:
        full = _full_columns(matrix[k])
        bw[k] = inf.estimate(full, _band_width_stat, **kw) if full.shape[1] else NAN
    final = _finite([r.final_task for r in runs])
    eval_steps, eval_band = _eval_band(runs)
    return CaseStats(
        case=case,
        runs=runs,
        matrix=matrix,
        bands=bands,
        eval_steps=eval_steps,
        eval_band=eval_band,
        final_task=inf.estimate(final, **kw),
        final_task_iqm=inf.estimate(final, inf.iqm, **kw),
        final_deliveries=inf.estimate(_finite([r.final_deliveries for r in runs]), **kw),
        greedy_deliveries=inf.estimate(_finite([r.greedy_deliveries for r in runs]), **kw),
        auc_task=inf.estimate(_finite([r.auc_task for r in runs]), **kw),
        band_width=bw,
        early_shaped=inf.estimate(_finite([r.early_shaped for r in runs]), **kw),
        drawdown=inf.estimate(_finite([r.drawdown for r in runs]), **kw),
    )


# Comparison metrics: name -> the RunStats attribute whose seeds are compared (None: special).
METRICS = {
    "final_task": "final_task",
    "final_task_iqm": "final_task",
    "p_improvement": "final_task",
    "greedy_deliveries": "greedy_deliveries",
    "final_deliveries": "final_deliveries",
    "onset": "onset_or_last",
    "auc_task": "auc_task",
    "band_width": None,
    "drawdown": "drawdown",
    "early_shaped": "early_shaped",
}


def _compare(base: CaseStats, other: CaseStats, params: Params) -> Comparison:
    kw = {"n_boot": params.n_boot, "level": params.level, "seed": params.seed}

    def seeds(cs: CaseStats, attr: str) -> np.ndarray:
        return _finite([getattr(r, attr) for r in cs.runs])

    metrics: dict[str, Estimate] = {}
    for name, attr in METRICS.items():
        if attr is None:
            continue
        a, b = seeds(base, attr), seeds(other, attr)
        if name == "final_task_iqm":
            metrics[name] = inf.diff_estimate(a, b, inf.iqm, **kw)
        elif name == "p_improvement":
            metrics[name] = inf.diff_estimate(
                a, b, paired_stat=inf.probability_of_improvement, **kw
            )
        else:
            metrics[name] = inf.diff_estimate(a, b, **kw)
    # Band widths are compared over the bins where both cases have every seed, so that a case
    # whose runs are still going is not compared on a different stretch of training.
    ma, mb = base.matrix["task"], other.matrix["task"]
    both = ~np.isnan(ma).any(axis=0) & ~np.isnan(mb).any(axis=0)
    metrics["band_width"] = (
        inf.diff_estimate(ma[:, both], mb[:, both], paired_stat=_band_width_diff, **kw)
        if both.any()
        else NAN
    )
    return Comparison(base=base, other=other, metrics={m: metrics[m] for m in METRICS})


def _deliveries_match_task(runs: list[Run]) -> bool:
    """Each episode's agent-summed task return equals its deliveries x max_reward (mixed rule)."""
    for r in runs:
        s = r.summed()
        if not np.allclose(
            s["task_return"].to_numpy(float),
            s["deliveries"].to_numpy(float) * _max_reward(r),
            atol=1e-4,
        ):
            return False
    return True


def _comparisons(cases: dict[Case, CaseStats], params: Params) -> list[Comparison]:
    """Each non-sparse reward against sparse with the same other keys (the paper's question),
    then DDQN against DQN with the same other keys (its side remark)."""
    comps = []
    keys = list(cases)
    for c in keys:
        if c.reward_role == SPARSE:
            continue
        for b in keys:
            if b.reward_role == SPARSE and b.differs_only_in(c, REWARD):
                comps.append(_compare(cases[b], cases[c], params))
    for c in keys:
        if not c.double:
            continue
        for b in keys:
            if not b.double and b.differs_only_in(c, ALGO):
                comps.append(_compare(cases[b], cases[c], params))
    return comps


def summarise(sweep: Sweep, params: Params | None = None) -> Summary:
    """Group the runs into cases and compute every curve and number of the analysis."""
    params = params or Params()
    if params.smooth is not None and params.smooth < 1:
        raise AnalysisError(f"--smooth: the window must be >= 1 episode, got {params.smooth}")
    grouping = group_runs(sweep.runs, params.by, params.ignore)
    threshold = _threshold(sweep, params)
    max_step = max(r.last_step for r in sweep.runs)
    if max_step <= 0:
        raise AnalysisError(f"{sweep.path}: every episode row has step <= 0; nothing to plot")
    planned = min(r.planned_episodes for r in sweep.runs)
    window = params.smooth if params.smooth is not None else stats.auto_window(planned)
    max_len = 1
    for r in sweep.runs:
        if "length" in r.episodes.columns:
            lengths = r.episodes["length"].dropna()
            if len(lengths):
                max_len = max(max_len, int(lengths.max()))
    grid = stats.make_grid(max_step, params.n_bins, min_width=max_len)
    cases = {}
    for case, runs in grouping.cases.items():
        rs = [_run_stats(r, grid, params, threshold, window) for r in runs]
        cases[case] = _case_stats(case, rs, params)
    return Summary(
        sweep=sweep,
        params=params,
        grouping=grouping,
        threshold=threshold,
        window=window,
        planned_episodes=planned,
        grid=grid,
        cases=cases,
        comparisons=_comparisons(cases, params),
        deliveries_match_task=_deliveries_match_task(sweep.runs),
    )
