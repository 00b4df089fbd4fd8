"""Figures 12-20 of the paper (and a deliveries figure) from a ``Summary``.

Matplotlib is used through ``Figure`` objects with the Agg canvas, never pyplot, so rendering
needs no display and does not change the process-wide backend of whoever imports this.

Which figure is which (the paper's captions, our reading of them):

- Fig. 12-15 (``fig12_<kind>`` ... ``fig15_<kind>``): DQN, DDQN, DQN+dual, DDQN+dual; one
  subplot per agent, one smoothed curve per seed. Other cases: ``agents_<algo>-<reward>_<kind>``.
- Fig. 16 (``fig16_<kind>``): per case, the agent-summed return's min-max band over seeds (gray)
  and mean (orange), on the common step grid.
- Fig. 17 (``fig17_<kind>``): every case's mean on one axis.
- Fig. 18 (``fig18_<kind>``), "reward from the beginning": Fig. 16 zoomed to the first
  ``zoom_frac`` of steps, panels DQN, DQN+dual, DDQN, DDQN+dual (the paper's panel order).
- Fig. 19 (``fig19_<kind>``), "when the reward starts to increase": DQN vs DQN+dual, each seed's
  agent-summed curve with its onset marked, zoomed to the onsets (the first ``zoom_frac`` of
  steps, widened to 1.25x the latest onset of the two cases).
- Fig. 20 (``fig20_<kind>``), "pattern of increase": DDQN vs DDQN+dual, as Fig. 19 over the whole
  run, since the point is what happens after the onset. Other algorithms:
  ``onset_<algo>_<kind>``.
- ``fig_deliveries``: deliveries per episode (all robots), mean and band per case, with the
  scripted planner of ``baseline.json`` as a dashed reference line.

``<kind>`` is ``task`` (what the sparse reward pays: comparable across reward models) or
``shaped`` (what the agents were trained on).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from warehouse_marl.analysis.load import PAPER_CASES
from warehouse_marl.analysis.summary import DUAL, KINDS, SPARSE, CaseStats, RunStats, Summary

__all__ = ["FigureInfo", "render_all"]

KIND_TITLE = {
    "task": "task return (sparse delivery reward, comparable across reward models)",
    "shaped": "shaped return (the reward the agents trained on)",
}
KIND_YLABEL = {"task": "task return per episode", "shaped": "shaped return per episode"}
PER_AGENT_FIG = {case: 12 + i for i, case in enumerate(PAPER_CASES)}
ONSET_FIG = {"dqn": 19, "ddqn": 20}
CASE_COLOURS = {
    ("dqn", SPARSE): "tab:blue",
    ("ddqn", SPARSE): "tab:green",
    ("dqn", DUAL): "tab:orange",
    ("ddqn", DUAL): "tab:red",
}
OTHER_COLOURS = ["tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray"]
SEED_COLOURS = [matplotlib.colormaps["tab10"](i) for i in range(10)]
RC = {"font.size": 10, "axes.titlesize": 10.5, "axes.labelsize": 10, "legend.fontsize": 8.5,
      "figure.titlesize": 11.5, "xtick.labelsize": 9, "ytick.labelsize": 9}
PNG_DPI = 110


@dataclass(frozen=True)
class FigureInfo:
    """One rendered figure: where its PNG is and what to say under it in the report."""

    stem: str
    png: Path
    caption: str
    kind: str | None  # "task" | "shaped" | None (deliveries)


def _steps_text(x: float, _pos: int | None = None) -> str:
    if abs(x) >= 1e6:
        return f"{x / 1e6:g}M"
    if abs(x) >= 1e3:
        return f"{x / 1e3:g}k"
    return f"{x:g}"


def _steps_axis(ax: Axes) -> None:
    ax.set_xlabel("environment steps")
    ax.xaxis.set_major_formatter(FuncFormatter(_steps_text))
    ax.grid(True, alpha=0.3)


def _colour(summary: Summary, case: tuple[str, str]) -> str:
    if case in CASE_COLOURS:
        return CASE_COLOURS[case]
    others = [c for c in summary.cases if c not in CASE_COLOURS]
    return OTHER_COLOURS[others.index(case) % len(OTHER_COLOURS)]


def _letter(i: int) -> str:
    return f"({chr(ord('a') + i)})"


def _grid_axes(fig: Figure, n: int, sharey: bool = True) -> list[Axes]:
    cols = 2 if n in (2, 4) else min(n, 3)
    rows = -(-n // cols)
    axes = fig.subplots(rows, cols, squeeze=False, sharey=sharey)
    flat = list(axes.ravel())
    for ax in flat[n:]:
        ax.set_visible(False)
    return flat[:n]


def _run_label(r: RunStats) -> str:
    """'seed 3', or 'seed 3 (running, to 600k)' for a run that is not done."""
    if r.run.complete:
        return r.run.seed_label
    return f"{r.run.seed_label} ({r.run.status}, to {_steps_text(r.run.last_step)})"


def _case_title(i: int, cs: CaseStats) -> str:
    inc = cs.n - cs.n_complete
    return f"{_letter(i)} {cs.label}" + (f" ({inc} of {cs.n} runs incomplete)" if inc else "")


def _smooth_text(summary: Summary) -> str:
    return f"trailing mean over {summary.params.smooth} episodes"


def _grid_text(summary: Summary) -> str:
    return f"{_smooth_text(summary)}, {summary.grid.width:,}-step bins"


def _suptitle(fig: Figure, text: str) -> None:
    """Figure title wrapped to the figure's width, so no line is cut at the edges."""
    width_chars = int(fig.get_figwidth() * 11)
    lines = [w for line in text.split("\n") for w in textwrap.wrap(line, width_chars) or [""]]
    fig.suptitle("\n".join(lines))


def _save(fig: Figure, out_dir: Path, stem: str, formats: Iterable[str]) -> Path:
    png = out_dir / f"{stem}.png"
    for fmt in formats:
        fig.savefig(out_dir / f"{stem}.{fmt}", dpi=PNG_DPI if fmt == "png" else None)
    return png


def _per_agent(summary: Summary, cs: CaseStats, kind: str) -> tuple[Figure, str, str]:
    num = PER_AGENT_FIG.get(cs.case)
    agents = sorted({a for r in cs.runs for a in r.per_agent})
    n = len(agents)
    cols = min(n, 3)
    fig = Figure(figsize=(max(5.2 * cols, 7.5), 3.9 * -(-n // cols) + 0.6), layout="constrained")
    axes = fig.subplots(-(-n // cols), cols, squeeze=False, sharey=True).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    for i, (ax, agent) in enumerate(zip(axes, agents, strict=False)):
        for j, r in enumerate(cs.runs):
            df = r.per_agent.get(agent)
            if df is None:
                continue
            ax.plot(df["step"], df[f"{kind}_smooth"], lw=1.1, color=SEED_COLOURS[j % 10],
                    label=_run_label(r))
        ax.set_title(f"{_letter(i)} Agent {agent + 1}")
        ax.set_xlim(0, summary.grid.end)
        _steps_axis(ax)
        if i % cols == 0:
            ax.set_ylabel(KIND_YLABEL[kind])
    axes[0].legend(loc="upper left", title=f"{cs.n} seeds")
    prefix = f"Fig. {num}" if num else "Per-agent curves"
    _suptitle(fig, f"{prefix}: {cs.label}, {KIND_TITLE[kind]}\n"
                 f"per agent, one line per seed ({_smooth_text(summary)})")
    stem = f"fig{num}_{kind}" if num else f"agents_{cs.case[0]}-{cs.case[1]}_{kind}"
    caption = (f"{prefix}: {cs.label}, {kind} return of each agent, each seed "
               f"({_smooth_text(summary)}).")
    return fig, stem, caption


def _band_axes(ax: Axes, summary: Summary, cs: CaseStats, kind: str, xmax: float | None) -> None:
    b = cs.bands[kind]
    x = summary.grid.centres
    keep = b["full"] & ((x <= xmax) if xmax is not None else True)
    xs = np.where(keep, x, np.nan)
    ax.fill_between(x[keep], b["min"][keep], b["max"][keep], color="0.6", alpha=0.55, lw=0,
                    label=f"min-max over {cs.n} seeds")
    ax.plot(xs, np.where(keep, b["mean"], np.nan), color="tab:orange", lw=1.6,
            label=f"mean over {cs.n} seeds")
    ax.set_xlim(0, xmax if xmax is not None else summary.grid.end)


def _bands(summary: Summary, kind: str, cases: list[CaseStats], xmax: float | None,
           title: str) -> Figure:
    n = len(cases)
    cols = 2 if n in (2, 4) else min(n, 3)
    rows = -(-n // cols)
    fig = Figure(figsize=(max(5.2 * cols, 7.5), 3.6 * rows + 0.8), layout="constrained")
    axes = _grid_axes(fig, n)
    for i, (ax, cs) in enumerate(zip(axes, cases, strict=True)):
        _band_axes(ax, summary, cs, kind, xmax)
        ax.set_title(_case_title(i, cs))
        _steps_axis(ax)
        if i % cols == 0:
            ax.set_ylabel(f"agent-summed {KIND_YLABEL[kind]}")
        ax.legend(loc="upper left")
    _suptitle(fig, title)
    return fig


def _fig16(summary: Summary, kind: str) -> tuple[Figure, str, str]:
    cases = list(summary.cases.values())
    fig = _bands(summary, kind, cases, None,
                 f"Fig. 16: agent-summed {KIND_TITLE[kind]}\nmin-max over seeds (gray) and "
                 f"mean (orange), band only where every seed has data\n{_grid_text(summary)}")
    return fig, f"fig16_{kind}", (
        f"Fig. 16: min-max band over seeds (gray) and mean (orange) of the agent-summed "
        f"{kind} return per case ({_grid_text(summary)}).")


def _fig17(summary: Summary, kind: str) -> tuple[Figure, str, str]:
    fig = Figure(figsize=(8.5, 5.4), layout="constrained")
    ax = fig.subplots()
    for cs in summary.cases.values():
        b = cs.bands[kind]
        ax.plot(summary.grid.centres, b["mean"], color=_colour(summary, cs.case), lw=1.6,
                label=f"{cs.label} (mean of {cs.n} seeds)")
    _steps_axis(ax)
    ax.set_xlim(0, summary.grid.end)
    ax.set_ylabel(f"agent-summed {KIND_YLABEL[kind]}")
    fig.legend(loc="outside lower center", ncols=2)
    _suptitle(fig, f"Fig. 17: mean over seeds by test case\n{KIND_TITLE[kind]}\n"
                 f"{_grid_text(summary)}")
    return fig, f"fig17_{kind}", (
        f"Fig. 17: each case's mean agent-summed {kind} return over seeds "
        f"({_grid_text(summary)}).")


def _paper_panel_order(summary: Summary) -> list[CaseStats]:
    """Fig. 18's order: DQN, DQN+dual, DDQN, DDQN+dual, then the other cases."""
    order = [("dqn", SPARSE), ("dqn", DUAL), ("ddqn", SPARSE), ("ddqn", DUAL)]
    first = [summary.cases[c] for c in order if c in summary.cases]
    return first + [cs for c, cs in summary.cases.items() if c not in order]


def _fig18(summary: Summary, kind: str) -> tuple[Figure, str, str]:
    xmax = summary.params.zoom_frac * summary.grid.end
    cases = _paper_panel_order(summary)
    fig = _bands(summary, kind, cases, xmax,
                 f"Fig. 18: the first {summary.params.zoom_frac:.0%} of training, agent-summed "
                 f"{KIND_TITLE[kind]}\nmin-max over seeds (gray) and mean (orange); "
                 f"{_grid_text(summary)}")
    return fig, f"fig18_{kind}", (
        f"Fig. 18: early training (first {summary.params.zoom_frac:.0%} of steps): band and mean "
        f"of the agent-summed {kind} return per case; shows whether any reward arrives early.")


def _onset_window(summary: Summary, cases: list[CaseStats]) -> float:
    onsets = [o for cs in cases for o in cs.onsets if o is not None]
    zoom = summary.params.zoom_frac * summary.grid.end
    return float(min(summary.grid.end, max([zoom] + [1.25 * o for o in onsets])))


def _onset_fig(summary: Summary, algo: str, kind: str, full: bool
               ) -> tuple[Figure, str, str] | None:
    cases = [summary.cases[c] for c in ((algo, SPARSE), (algo, DUAL)) if c in summary.cases]
    if len(cases) < 2:
        return None
    num = ONSET_FIG.get(algo)
    xmax = float(summary.grid.end) if full else _onset_window(summary, cases)
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for i, (ax, cs) in enumerate(zip(axes, cases, strict=True)):
        for j, r in enumerate(cs.runs):
            df = r.summed[r.summed["step"] <= xmax]
            col = SEED_COLOURS[j % 10]
            ons = f"onset {_steps_text(r.onset)}" if r.onset is not None else (
                "no onset" if r.run.complete else "no onset yet")
            ax.plot(df["step"], df[f"{kind}_return_smooth"], lw=1.1, color=col,
                    label=f"{_run_label(r)}: {ons}")
            if r.onset is not None and r.onset <= xmax:
                ax.axvline(r.onset, color=col, ls=":", lw=1.2)
        if kind == "task":
            ax.axhline(summary.threshold, color="k", ls="--", lw=0.9,
                       label=f"onset threshold {summary.threshold:g}")
        ax.set_xlim(0, xmax)
        ax.set_title(_case_title(i, cs))
        _steps_axis(ax)
        if i == 0:
            ax.set_ylabel(f"agent-summed {KIND_YLABEL[kind]}")
        ax.legend(loc="upper left")
    what = "over the whole run" if full else "zoomed to the onsets"
    prefix = f"Fig. {num}" if num else f"Onsets, {algo.upper()}"
    _suptitle(fig, f"{prefix}: {algo.upper()} sparse vs dual, each seed, {KIND_TITLE[kind]}\n"
                 f"{what}; dotted: onset (task return reaches {summary.threshold:g}); "
                 f"{_smooth_text(summary)}")
    stem = f"fig{num}_{kind}" if num else f"onset_{algo}_{kind}"
    caption = (f"{prefix}: {algo.upper()} with the sparse vs the dual reward, each seed's "
               f"agent-summed {kind} return {what}, onsets dotted.")
    return fig, stem, caption


def _deliveries(summary: Summary) -> tuple[Figure, str, str]:
    fig = Figure(figsize=(8.5, 5.4), layout="constrained")
    ax = fig.subplots()
    x = summary.grid.centres
    for cs in summary.cases.values():
        b = cs.bands["deliveries"]
        colour = _colour(summary, cs.case)
        ax.fill_between(x[b["full"]], b["min"][b["full"]], b["max"][b["full"]], color=colour,
                        alpha=0.15, lw=0)
        ax.plot(x, b["mean"], color=colour, lw=1.6, label=f"{cs.label} (mean, min-max band)")
    base = summary.baseline_deliveries
    if base is not None:
        bl = summary.sweep.baseline or {}
        ax.axhline(base, color="k", ls="--", lw=1.2,
                   label=f"scripted {bl.get('policy', 'planner')} baseline: {base:.3g}"
                         f" / episode of {bl.get('episode_length', '?')} steps")
    _steps_axis(ax)
    ax.set_xlim(0, summary.grid.end)
    ax.set_ylabel("deliveries per episode (all robots)")
    fig.legend(loc="outside lower center", ncols=2)
    note = "" if base is not None else " (no baseline.json in the sweep)"
    _suptitle(fig, f"Deliveries per episode by case, mean over seeds{note}\n"
                   f"{_grid_text(summary)}")
    return fig, "fig_deliveries", (
        "Deliveries per episode (all robots) per case, mean and min-max over seeds"
        + (", against the scripted path-planning baseline (dashed)." if base is not None
           else "; no baseline.json was found."))


def render_all(summary: Summary, out_dir: str | Path, formats: Iterable[str] = ("png", "pdf"),
               progress: Callable[[str], None] | None = None) -> list[FigureInfo]:
    """Write every figure into ``out_dir`` (created); return them in report order."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    formats = tuple(formats)
    done: list[FigureInfo] = []

    def emit(made: tuple[Figure, str, str] | None, kind: str | None) -> None:
        if made is None:
            return
        fig, stem, caption = made
        png = _save(fig, out, stem, formats)
        done.append(FigureInfo(stem=stem, png=png, caption=caption, kind=kind))
        if progress:
            progress(f"  wrote {out / stem}.{{{','.join(formats)}}}")

    with matplotlib.rc_context(RC):
        for kind in KINDS:
            for cs in summary.cases.values():
                emit(_per_agent(summary, cs, kind), kind)
            emit(_fig16(summary, kind), kind)
            emit(_fig17(summary, kind), kind)
            emit(_fig18(summary, kind), kind)
            algos = sorted({c[0] for c in summary.cases}, key=lambda a: (ONSET_FIG.get(a, 99), a))
            for algo in algos:
                emit(_onset_fig(summary, algo, kind, full=ONSET_FIG.get(algo) == 20), kind)
        emit(_deliveries(summary), None)
    return done
