"""Per-run and per-case numbers behind the figures and the claims, and the summary files.

One ``summarise`` call computes every smoothed curve, grid, onset and interval once; the figures,
``summary.csv`` / ``summary.md`` and the report all read from its result, so a number in the
report is the number in the table is the line in the figure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from warehouse_marl.analysis import stats
from warehouse_marl.analysis.load import AnalysisError, Run, Sweep, case_label

__all__ = [
    "CaseStats",
    "Comparison",
    "Params",
    "RunStats",
    "Summary",
    "fmt_step",
    "summarise",
    "write_summary",
]

KINDS = ("task", "shaped")
SPARSE, DUAL = "sparse", "dual"
CI = tuple[float, float, float]


@dataclass(frozen=True)
class Params:
    """Analysis settings; every one is printed with the results it produced."""

    smooth: int = 50  # episodes in the trailing mean (50 x 500 steps = 25k steps at paper scale)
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

    def describe(self, threshold: float, bin_width: int) -> str:
        """One paragraph stating every choice, for summary.md and the report."""
        return (
            f"Curves: agent-summed returns per episode, trailing mean over {self.smooth} episodes "
            f"(fewer at the start), then averaged into {bin_width:,}-step bins of a grid shared by "
            "all runs (a bin holds the episodes that ended in it); min/max/mean bands only where "
            "every seed of the case has data. Onset: first episode-end step at which the smoothed "
            f"agent-summed task return reaches {threshold:g} (full windows only); a complete run "
            "without onset is a learning failure, an incomplete one is pending. Final return: mean "
            f"agent-summed task return of the episodes in the last {self.final_frac:.0%} of each "
            f"run's steps. AUC: trapezoid area under the binned task curve divided by the span it "
            f"covers (an average return over training). Band width: mean over bins of max-min over "
            f"seeds. Drawdown: largest relative drop of the binned task curve below its running "
            f"maximum after the onset. Early shaped return: mean agent-summed shaped return in the "
            f"first {self.early_frac:.0%} of the planned steps. Intervals: {self.level:.0%} "
            f"percentile bootstrap over seeds, {self.n_boot} resamples, RNG seed {self.seed}; "
            "differences resample each case's seeds independently (band-width differences over "
            "the bins both cases cover). Resampling seeds can only narrow a min-max band, so "
            "band-width intervals lean low. Onset differences count runs without onset at their "
            "last step (a lower bound on their onset)."
        )


@dataclass
class RunStats:
    """One run's curves and scalars."""

    run: Run
    summed: pd.DataFrame  # per episode: step, task/shaped/deliveries (raw and *_smooth)
    per_agent: dict[int, pd.DataFrame]  # agent -> step, task_smooth, shaped_smooth
    binned: dict[str, np.ndarray]  # "task" | "shaped" | "deliveries" -> [n_bins]
    onset: int | None
    final_task: float
    final_deliveries: float
    auc_task: float
    drawdown: float
    early_shaped: float
    eval_deliveries: float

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
    """One case (algo, reward) over its seeds."""

    case: tuple[str, str]
    runs: list[RunStats]
    matrix: dict[str, np.ndarray]  # kind -> [n_seeds, n_bins] binned smoothed curves
    bands: dict[str, dict[str, np.ndarray]]  # kind -> stats.band(matrix)
    final_task: CI
    final_deliveries: CI
    auc_task: CI
    band_width: dict[str, CI]  # kind -> (point, lo, hi)
    early_shaped: CI
    drawdown: CI  # over seeds with an onset

    @property
    def label(self) -> str:
        return case_label(self.case)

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
    def onset_median(self) -> float:
        vals = [o for o in self.onsets if o is not None]
        return float(np.median(vals)) if vals else float("nan")

    @property
    def eval_deliveries(self) -> float:
        vals = [r.eval_deliveries for r in self.runs if not math.isnan(r.eval_deliveries)]
        return float(np.mean(vals)) if vals else float("nan")


@dataclass
class Comparison:
    """``other - base`` for each metric, e.g. (DQN, dual) - (DQN, sparse)."""

    base: CaseStats
    other: CaseStats
    metrics: dict[str, CI]

    @property
    def label(self) -> str:
        return f"{self.other.label} - {self.base.label}"


METRIC_NAMES = {
    "final_task": "final task return",
    "onset": "onset step",
    "auc_task": "task-return AUC",
    "band_width": "band width (task)",
    "drawdown": "drawdown after onset",
    "early_shaped": "early shaped return",
    "final_deliveries": "final deliveries / episode",
}


@dataclass
class Summary:
    """Everything the figures, tables and claims need."""

    sweep: Sweep
    params: Params
    threshold: float
    grid: stats.Grid
    cases: dict[tuple[str, str], CaseStats]
    comparisons: list[Comparison] = field(default_factory=list)

    def describe(self) -> str:
        return self.params.describe(self.threshold, self.grid.width)

    def comparison(self, base: tuple[str, str], other: tuple[str, str]) -> Comparison | None:
        for c in self.comparisons:
            if c.base.case == base and c.other.case == other:
                return c
        return None

    @property
    def baseline_deliveries(self) -> float | None:
        b = self.sweep.baseline
        return float(b["deliveries_per_episode"]) if b else None

    def cases_frame(self) -> pd.DataFrame:
        """summary.csv: one row per case, parameters repeated so the file stands alone."""
        rows = []
        for cs in self.cases.values():
            incomplete = [f"{r.run.name} ({r.run.status})" for r in cs.runs if not r.run.complete]
            row = {
                "case": f"{cs.case[0]}-{cs.case[1]}",
                "algo": cs.case[0],
                "reward": cs.case[1],
                "n_runs": cs.n,
                "n_complete": cs.n_complete,
                "incomplete_runs": "; ".join(incomplete),
                "onsets": "; ".join(
                    f"{r.run.seed_label}: {r.onset if r.onset is not None else 'none'}"
                    for r in cs.runs
                ),
                "onset_median": cs.onset_median,
                "n_failures": cs.n_failures,
                "n_pending": cs.n_pending,
            }
            for key, ci in (
                ("final_task", cs.final_task),
                ("auc_task", cs.auc_task),
                ("band_width_task", cs.band_width["task"]),
                ("band_width_shaped", cs.band_width["shaped"]),
                ("drawdown", cs.drawdown),
                ("early_shaped", cs.early_shaped),
                ("final_deliveries", cs.final_deliveries),
            ):
                row[f"{key}_mean"], row[f"{key}_lo"], row[f"{key}_hi"] = ci
            row["eval_deliveries_mean"] = cs.eval_deliveries
            row["baseline_deliveries"] = self.baseline_deliveries
            row.update(self._param_columns())
            rows.append(row)
        return pd.DataFrame(rows)

    def comparisons_frame(self) -> pd.DataFrame:
        rows = []
        for c in self.comparisons:
            for m, (d, lo, hi) in c.metrics.items():
                rows.append({
                    "base": f"{c.base.case[0]}-{c.base.case[1]}",
                    "other": f"{c.other.case[0]}-{c.other.case[1]}",
                    "metric": m, "diff": d, "lo": lo, "hi": hi,
                    "n_base": c.base.n, "n_other": c.other.n,
                })
        return pd.DataFrame(rows, columns=["base", "other", "metric", "diff", "lo", "hi",
                                           "n_base", "n_other"])

    def runs_frame(self) -> pd.DataFrame:
        rows = []
        for cs in self.cases.values():
            for r in cs.runs:
                rows.append({
                    "run": r.run.name, "algo": r.run.algo, "reward": r.run.reward,
                    "seed": r.run.seed, "status": r.run.status, "last_step": r.run.last_step,
                    "total_steps": r.run.total_steps,
                    "episodes": int(r.summed.shape[0]), "onset": r.onset,
                    "final_task": r.final_task, "auc_task": r.auc_task,
                    "drawdown": r.drawdown, "early_shaped": r.early_shaped,
                    "final_deliveries": r.final_deliveries,
                    "eval_deliveries": r.eval_deliveries,
                    "wall_s": r.run.summary.get("wall_s"),
                })
        for run in self.sweep.empty:
            rows.append({"run": run.name, "algo": run.algo, "reward": run.reward,
                         "seed": run.seed, "status": run.status, "last_step": 0, "episodes": 0})
        return pd.DataFrame(rows)

    def _param_columns(self) -> dict[str, float | int]:
        p = self.params
        return {"threshold": self.threshold, "smooth_episodes": p.smooth,
                "final_frac": p.final_frac, "early_frac": p.early_frac,
                "bin_width": self.grid.width, "n_boot": p.n_boot, "ci_level": p.level,
                "boot_seed": p.seed}

    def markdown(self) -> str:
        """summary.md: parameters, case table, comparisons, incomplete runs."""
        return "\n".join(_markdown(self))


def fmt_step(v: float | int | None) -> str:
    """Steps as '125k' / '1.2M' (table cells stay short); None/NaN as '-'."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    v = float(v)
    if abs(v) >= 1e6:
        return f"{v / 1e6:.2f}M"
    if abs(v) >= 1e4:
        return f"{v / 1e3:.0f}k"
    if abs(v) >= 1e3:
        return f"{v / 1e3:.1f}k"
    return f"{v:.0f}"


def fmt_ci(ci: CI, step: bool = False, digits: int = 3) -> str:
    p, lo, hi = ci
    if math.isnan(p):
        return "-"
    f = fmt_step if step else (lambda x: f"{x:.{digits}g}")
    if lo == hi == p:
        return f"{f(p)}"
    return f"{f(p)} [{f(lo)}, {f(hi)}]"


def _markdown(s: Summary) -> list[str]:
    out = [f"# Summary: {s.sweep.path}", "", f"Settings. {s.describe()}", ""]
    out += baseline_lines(s) + case_table(s) + comparison_table(s) + incomplete_lines(s)
    return out


def baseline_lines(s: Summary) -> list[str]:
    if s.baseline_deliveries is None:
        return ["No `baseline.json` in the sweep: no scripted-planner reference.", ""]
    b = s.sweep.baseline or {}
    return [f"Scripted baseline (`baseline.json`, policy {b.get('policy', '?')}, layout "
            f"{b.get('layout', '?')}): {s.baseline_deliveries:.3g} deliveries per episode (all "
            f"agents) over {b.get('episodes', '?')} episodes of {b.get('episode_length', '?')} "
            "steps.", ""]


def case_table(s: Summary) -> list[str]:
    """The per-case Markdown table (summary.md and the report)."""
    lvl = f"{s.params.level:.0%} CI"
    out = [
        f"| case | runs (complete) | onset per seed | failures (pending) | final task return "
        f"[{lvl}] | task AUC [{lvl}] | band width, task [{lvl}] | drawdown after onset | "
        f"early shaped return | final deliveries / episode [{lvl}] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cs in s.cases.values():
        onsets = ", ".join(fmt_step(o) if o is not None else "none" for o in cs.onsets)
        out.append(
            f"| {cs.label} | {cs.n} ({cs.n_complete}) | {onsets} | {cs.n_failures} "
            f"({cs.n_pending}) | {fmt_ci(cs.final_task)} | {fmt_ci(cs.auc_task)} | "
            f"{fmt_ci(cs.band_width['task'])} | {fmt_ci(cs.drawdown, digits=2)} | "
            f"{fmt_ci(cs.early_shaped)} | {fmt_ci(cs.final_deliveries)} |"
        )
    return out + [""]


def comparison_table(s: Summary) -> list[str]:
    """Differences between cases (second minus first) with their intervals."""
    if not s.comparisons:
        return []
    lvl = f"{s.params.level:.0%} CI"
    out = [f"Differences (second case minus first, {lvl}; onset in steps):", "",
           "| comparison | " + " | ".join(METRIC_NAMES.values()) + " |",
           "|---|" + "---|" * len(METRIC_NAMES)]
    for c in s.comparisons:
        cells = [fmt_ci(c.metrics[m], step=(m == "onset")) for m in METRIC_NAMES]
        out.append(f"| {c.label} | " + " | ".join(cells) + " |")
    return out + [""]


def incomplete_lines(s: Summary) -> list[str]:
    """Runs not marked done (running, crashed, no summary.json), and sweep warnings."""
    inc = [r for cs in s.cases.values() for r in cs.runs if not r.run.complete]
    out: list[str] = []
    if inc or s.sweep.empty:
        out += ["Incomplete runs (included up to their last row):", ""]
        for r in inc:
            total = r.run.total_steps
            of = f" of {total:,}" if total else ""
            out.append(f"- `{r.run.name}`: status {r.run.status}, last step "
                       f"{r.run.last_step:,}{of}")
        for run in s.sweep.empty:
            out.append(f"- `{run.name}`: status {run.status}, no episode yet (left out)")
        out.append("")
    else:
        out += ["All runs complete.", ""]
    for w in s.sweep.warnings:
        out.append(f"Note: {w}")
    return out


def _threshold(sweep: Sweep, params: Params) -> float:
    if params.threshold is not None:
        return float(params.threshold)
    vals = set()
    for r in sweep.runs:
        rew = r.config.get("reward")
        mr = rew.get("max_reward") if isinstance(rew, dict) else None
        try:
            vals.add(float(mr) if mr is not None else 1.0)
        except (TypeError, ValueError):
            vals.add(1.0)
    max_reward = vals.pop() if len(vals) == 1 else 1.0
    return params.threshold_frac * max_reward


def _run_stats(run: Run, grid: stats.Grid, params: Params, threshold: float) -> RunStats:
    summed = run.summed()
    for col in ("task_return", "shaped_return", "deliveries"):
        summed[f"{col}_smooth"] = stats.rolling_mean(summed[col].to_numpy(), params.smooth)
    steps = summed["step"].to_numpy()
    full = stats.rolling_mean(summed["task_return"].to_numpy(), params.smooth,
                              min_periods=params.smooth)
    onset = stats.onset_step(steps, full, threshold)
    binned = {
        "task": stats.bin_to_grid(steps, summed["task_return_smooth"].to_numpy(), grid),
        "shaped": stats.bin_to_grid(steps, summed["shaped_return_smooth"].to_numpy(), grid),
        "deliveries": stats.bin_to_grid(steps, summed["deliveries_smooth"].to_numpy(), grid),
    }
    per_agent = {}
    for agent, df in run.episodes.groupby("agent", sort=True):
        per_agent[int(agent)] = pd.DataFrame({
            "step": df["step"].to_numpy(),
            "task_smooth": stats.rolling_mean(df["task_return"].to_numpy(), params.smooth),
            "shaped_smooth": stats.rolling_mean(df["shaped_return"].to_numpy(), params.smooth),
        })
    last = run.last_step
    tail = summed[summed["step"] > last * (1.0 - params.final_frac)]
    planned = run.total_steps or last
    head = summed[summed["step"] <= max(planned * params.early_frac, steps[0])]
    drawdown = float("nan")
    if onset is not None:
        after = binned["task"][grid.edges[1:] >= onset]
        drawdown = stats.max_drawdown(after)
    ev = float("nan")
    if run.eval is not None and len(run.eval):
        last_eval = run.eval[run.eval["step"] == run.eval["step"].max()]
        ev = float(last_eval["deliveries"].sum())
    return RunStats(
        run=run, summed=summed, per_agent=per_agent, binned=binned, onset=onset,
        final_task=float(tail["task_return"].mean()),
        final_deliveries=float(tail["deliveries"].mean()),
        auc_task=stats.auc(grid.centres, binned["task"]), drawdown=drawdown,
        early_shaped=float(head["shaped_return"].mean()), eval_deliveries=ev,
    )


def _band_width_stat(a: np.ndarray) -> np.ndarray:
    """Bootstrap statistic: mean over bins of (max - min over resampled seeds); a: [B, n, bins]."""
    return (a.max(axis=1) - a.min(axis=1)).mean(axis=-1)


def _full_columns(m: np.ndarray) -> np.ndarray:
    return m[:, ~np.isnan(m).any(axis=0)]


def _case_stats(case: tuple[str, str], runs: list[RunStats], params: Params) -> CaseStats:
    kw = {"n_boot": params.n_boot, "level": params.level, "seed": params.seed}
    matrix = {k: np.vstack([r.binned[k] for r in runs]) for k in ("task", "shaped", "deliveries")}
    bands = {k: stats.band(m) for k, m in matrix.items()}
    bw = {}
    for k in KINDS:
        full = _full_columns(matrix[k])
        bw[k] = (stats.bootstrap_ci(full, stat=_band_width_stat, **kw) if full.shape[1]
                 else (float("nan"),) * 3)
    dd = np.array([r.drawdown for r in runs])
    return CaseStats(
        case=case, runs=runs, matrix=matrix, bands=bands,
        final_task=stats.bootstrap_ci(np.array([r.final_task for r in runs]), **kw),
        final_deliveries=stats.bootstrap_ci(np.array([r.final_deliveries for r in runs]), **kw),
        auc_task=stats.bootstrap_ci(np.array([r.auc_task for r in runs]), **kw),
        band_width=bw,
        early_shaped=stats.bootstrap_ci(np.array([r.early_shaped for r in runs]), **kw),
        drawdown=stats.bootstrap_ci(dd[~np.isnan(dd)], **kw),
    )


def _compare(base: CaseStats, other: CaseStats, params: Params) -> Comparison:
    kw = {"n_boot": params.n_boot, "level": params.level, "seed": params.seed}

    def diff(attr: str) -> CI:
        a = np.array([getattr(r, attr) for r in base.runs], dtype=float)
        b = np.array([getattr(r, attr) for r in other.runs], dtype=float)
        return stats.bootstrap_diff_ci(a[~np.isnan(a)], b[~np.isnan(b)], **kw)

    # Band widths are compared over the bins where both cases have every seed, so that a case
    # whose runs are still going is not compared on a different stretch of training.
    ma, mb = base.matrix["task"], other.matrix["task"]
    both = ~np.isnan(ma).any(axis=0) & ~np.isnan(mb).any(axis=0)
    bw = (stats.bootstrap_diff_ci(ma[:, both], mb[:, both], stat=_band_width_stat, **kw)
          if both.any() else (float("nan"),) * 3)
    return Comparison(base=base, other=other, metrics={
        "final_task": diff("final_task"),
        "onset": diff("onset_or_last"),
        "auc_task": diff("auc_task"),
        "band_width": bw,
        "drawdown": diff("drawdown"),
        "early_shaped": diff("early_shaped"),
        "final_deliveries": diff("final_deliveries"),
    })


def summarise(sweep: Sweep, params: Params | None = None) -> Summary:
    """Compute every curve and number of the analysis from a loaded sweep."""
    params = params or Params()
    if params.smooth < 1:
        raise AnalysisError(f"smoothing window must be >= 1 episode, got {params.smooth}")
    threshold = _threshold(sweep, params)
    max_step = max(r.last_step for r in sweep.runs)
    if max_step <= 0:
        raise AnalysisError(f"{sweep.path}: every episode row has step <= 0; nothing to plot")
    max_len = 1
    for r in sweep.runs:
        if "length" in r.episodes.columns:
            lengths = pd.to_numeric(r.episodes["length"], errors="coerce").dropna()
            if len(lengths):
                max_len = max(max_len, int(lengths.max()))
    grid = stats.make_grid(max_step, params.n_bins, min_width=max_len)
    cases = {}
    for case, runs in sweep.cases.items():
        rs = [_run_stats(r, grid, params, threshold) for r in runs]
        cases[case] = _case_stats(case, rs, params)
    comps = []
    # Every non-sparse reward against sparse with the same algorithm (the paper's main question),
    # then DDQN against DQN with the same reward (its side remark).
    for (algo, reward), cs in cases.items():
        if reward != SPARSE and (algo, SPARSE) in cases:
            comps.append(_compare(cases[(algo, SPARSE)], cs, params))
    for (algo, reward), cs in cases.items():
        if algo == "ddqn" and ("dqn", reward) in cases:
            comps.append(_compare(cases[("dqn", reward)], cs, params))
    return Summary(sweep=sweep, params=params, threshold=threshold, grid=grid, cases=cases,
                   comparisons=comps)


def write_summary(summary: Summary, out_dir: str | Path) -> list[Path]:
    """summary.csv (cases), comparisons.csv, runs.csv and summary.md into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "summary.csv", out / "comparisons.csv", out / "runs.csv", out / "summary.md"]
    summary.cases_frame().to_csv(paths[0], index=False)
    summary.comparisons_frame().to_csv(paths[1], index=False)
    summary.runs_frame().to_csv(paths[2], index=False)
    paths[3].write_text(summary.markdown() + "\n")
    return paths
