"""Figures 12-20 of the paper, deliveries and greedy evaluation, from a ``Summary``.

Matplotlib is used through ``Figure`` objects with the Agg canvas, never pyplot, so rendering
needs no display and does not change the process-wide backend of whoever imports this. Files
are byte-identical on re-plot (no creation dates in PDF/SVG, a fixed SVG hash salt) and
written atomically.

Which figure is which (the paper's captions, our reading of them):

- Fig. 12-15 (``fig12_<kind>`` ... ``fig15_<kind>``): DQN, DDQN, DQN+dual, DDQN+dual; one
  subplot per agent, one smoothed curve per seed. Other cases: ``agents_<case>_<kind>``.
- Fig. 16 (``fig16_<kind>``): per case, the agent-summed return's min-max band over seeds (gray)
  and mean (orange), on the common step grid.
- Fig. 17 (``fig17_<kind>``): every case's mean on one axis.
- Fig. 18 (``fig18_<kind>``), "reward from the beginning": Fig. 16 zoomed to the first
  ``zoom_frac`` of steps, panels DQN, DQN+dual, DDQN, DDQN+dual (the paper's panel order).
- Fig. 19 (``fig19_<kind>``), "when the reward starts to increase": DQN vs DQN+dual, each seed's
  agent-summed curve with the onset threshold (dashed) and each onset (a dot where the curve
  first reaches it, and a dotted line), zoomed to the onsets (the first ``zoom_frac`` of steps,
  widened to 1.25x the latest onset of the two cases).
- Fig. 20 (``fig20_<kind>``), "pattern of increase": DDQN vs DDQN+dual, as Fig. 19 over the whole
  run, since the point is what happens after the onset. Other pairs: ``onset_<case>_<kind>``.
- ``fig_deliveries``: training deliveries per episode (all robots), mean and band per case, on
  an axis scaled to the learners; a right axis in percent of the scripted planner
  (``baseline.json``), whose own level is a labelled reference line, or an arrow when it lies
  above the learners' scale.
- ``fig_eval``: greedy evaluation (``eval.csv``, epsilon 0) per case: deliveries per episode at
  each evaluation point, min-max over seeds and mean, with the training-time mean beside it.

``<kind>`` is ``task`` (what the sparse reward pays: comparable across reward models) or
``shaped`` (what the agents were trained on). Every caption states the smoothing window.
"""

from __future__ import annotations

import io
import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from warehouse_marl.analysis.cases import PAPER_ROLES
from warehouse_marl.analysis.files import write_bytes
from warehouse_marl.analysis.summary import (
    DUAL,
    KINDS,
    SPARSE,
    CaseStats,
    Comparison,
    RunStats,
    Summary,
)

__all__ = ["FigureInfo", "render_all"]

KIND_TITLE = {
    "task": "task return (sparse delivery reward, comparable across reward models)",
    "shaped": "shaped return (the reward the agents trained on)",
}
KIND_YLABEL = {"task": "task return / episode", "shaped": "shaped return / episode"}
ROLE_COLOURS = {
    ("DQN", SPARSE): "tab:blue",
    ("DDQN", SPARSE): "tab:green",
    ("DQN", DUAL): "tab:orange",
    ("DDQN", DUAL): "tab:red",
}
OTHER_COLOURS = ["tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray"]
SEED_COLOURS = [matplotlib.colormaps["tab10"](i) for i in range(10)]
# Sized for the report: PNGs are at most 1,000 px wide (10 in at 100 dpi), shown at about
# 900 px, so 11-point text stays about 14 px high.
RC = {
    "font.size": 11,
    "axes.titlesize": 11.5,
    "axes.labelsize": 11,
    "legend.fontsize": 9.5,
    "figure.titlesize": 12,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "svg.hashsalt": "wmarl",
    "path.simplify": True,
}
PNG_DPI = 100
WIDTH = 10.0  # inches
# No dates, so that a re-plot of the same data gives the same bytes.
METADATA = {
    "png": {"Software": None},
    "pdf": {"CreationDate": None, "Producer": None},
    "svg": {"Date": None},
}


@dataclass(frozen=True)
class FigureInfo:
    """One rendered figure: where its PNG is and what to say under it in the report."""

    stem: str
    png: Path
    caption: str
    kind: str | None  # "task" | "shaped" | None (deliveries, evaluation)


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


def _colour(summary: Summary, cs: CaseStats) -> str:
    role = cs.case.paper_role
    if role and not cs.case.rest and _unique_role(summary, cs):
        return ROLE_COLOURS[role]
    others = [
        c
        for c in summary.cases.values()
        if c.case.paper_role is None or c.case.rest or not _unique_role(summary, c)
    ]
    return OTHER_COLOURS[others.index(cs) % len(OTHER_COLOURS)]


def _unique_role(summary: Summary, cs: CaseStats) -> bool:
    return sum(c.case.paper_role == cs.case.paper_role for c in summary.cases.values()) == 1


def _paper_number(summary: Summary, cs: CaseStats) -> int | None:
    """12-15 for the paper's four cases, when the sweep has each once and nothing else varies."""
    role = cs.case.paper_role
    if role is None or cs.case.rest or not _unique_role(summary, cs):
        return None
    return 12 + PAPER_ROLES.index(role)


def _letter(i: int) -> str:
    return f"({chr(ord('a') + i)})"


def _layout(n: int) -> tuple[int, int]:
    cols = 2 if n in (2, 4) else min(n, 3)
    return -(-n // cols), cols


def _grid_axes(fig: Figure, n: int, sharey: bool = True) -> list[Axes]:
    rows, cols = _layout(n)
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


def _smooth_short(summary: Summary) -> str:
    w = summary.window
    return f"trailing mean over {w} episode{'s' if w != 1 else ''}, full windows"


def _grid_text(summary: Summary) -> str:
    return f"{_smooth_short(summary)}, {summary.grid.width:,}-step bins"


def _suptitle(fig: Figure, text: str) -> None:
    """Figure title wrapped to the figure's width, so no line is cut at the edges."""
    width_chars = int(fig.get_figwidth() * 9.5)
    lines = [w for line in text.split("\n") for w in textwrap.wrap(line, width_chars) or [""]]
    fig.suptitle("\n".join(lines))


def _save(fig: Figure, out_dir: Path, stem: str, formats: Iterable[str]) -> Path:
    for i, fmt in enumerate(formats):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=PNG_DPI, metadata=METADATA.get(fmt))
        write_bytes(out_dir / f"{stem}.{fmt}", buf.getvalue())
        if i == 0:  # laid out once: every format gets the same layout
            fig.set_layout_engine("none")
    return out_dir / f"{stem}.png"


Made = tuple[Figure, str, str] | None


def _per_agent(summary: Summary, cs: CaseStats, kind: str) -> Made:
    num = _paper_number(summary, cs)
    agents = sorted({a for r in cs.runs for a in r.per_agent})
    n = len(agents)
    rows, cols = (1, n) if n <= 3 else _layout(n)
    fig = Figure(figsize=(WIDTH, 3.8 * rows + 1.0), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    for i, (ax, agent) in enumerate(zip(axes, agents, strict=False)):
        for j, r in enumerate(cs.runs):
            df = r.per_agent.get(agent)
            if df is None:
                continue
            ax.plot(
                df["step"],
                df[f"{kind}_smooth"],
                lw=1.1,
                color=SEED_COLOURS[j % 10],
                label=_run_label(r),
            )
        ax.set_title(f"{_letter(i)} Agent {agent + 1}")
        ax.set_xlim(0, summary.grid.end)
        _steps_axis(ax)
        if i % cols == 0:
            ax.set_ylabel(KIND_YLABEL[kind])
    axes[0].legend(loc="upper left", title=f"{cs.n} seeds")
    prefix = f"Fig. {num}" if num else "Per-agent curves"
    _suptitle(
        fig,
        f"{prefix}: {cs.label}, {KIND_TITLE[kind]}\n"
        f"per agent, one line per seed ({_smooth_short(summary)})",
    )
    stem = f"fig{num}_{kind}" if num else f"agents_{cs.case.key}_{kind}"
    caption = (
        f"{prefix}: {cs.label}, {kind} return of each agent, each seed ({summary.smoothing_text})."
    )
    return fig, stem, caption


def _band_axes(ax: Axes, summary: Summary, cs: CaseStats, kind: str, xmax: float | None) -> None:
    b = cs.bands[kind]
    x = summary.grid.centres
    keep = b["full"] & ((x <= xmax) if xmax is not None else True)
    ax.fill_between(
        x,
        np.where(keep, b["min"], np.nan),
        np.where(keep, b["max"], np.nan),
        color="0.6",
        alpha=0.55,
        lw=0,
        label=f"min-max over {cs.n} seeds",
    )
    ax.plot(
        x,
        np.where(keep, b["mean"], np.nan),
        color="tab:orange",
        lw=1.6,
        label=f"mean over {cs.n} seeds",
    )
    ax.set_xlim(0, xmax if xmax is not None else summary.grid.end)


def _bands(
    summary: Summary, kind: str, cases: list[CaseStats], xmax: float | None, title: str
) -> Figure:
    rows, cols = _layout(len(cases))
    fig = Figure(figsize=(WIDTH, 3.3 * rows + 1.2), layout="constrained")
    axes = _grid_axes(fig, len(cases))
    for i, (ax, cs) in enumerate(zip(axes, cases, strict=True)):
        _band_axes(ax, summary, cs, kind, xmax)
        ax.set_title(_case_title(i, cs))
        _steps_axis(ax)
        if i % cols == 0:
            ax.set_ylabel(f"agent-summed {KIND_YLABEL[kind]}")
        if i == 0:
            ax.legend(loc="upper left")
    _suptitle(fig, title)
    return fig


def _fig16(summary: Summary, kind: str) -> Made:
    cases = list(summary.cases.values())
    fig = _bands(
        summary,
        kind,
        cases,
        None,
        f"Fig. 16: agent-summed {KIND_TITLE[kind]}\nmin-max over seeds (gray) and "
        f"mean (orange), only where every seed has data; {_grid_text(summary)}",
    )
    return (
        fig,
        f"fig16_{kind}",
        (
            f"Fig. 16: min-max band over seeds (gray) and mean (orange) of the agent-summed "
            f"{kind} return per case ({summary.smoothing_text}; {summary.grid.width:,}-step bins)."
        ),
    )


def _fig17(summary: Summary, kind: str) -> Made:
    fig = Figure(figsize=(WIDTH * 0.85, 5.4), layout="constrained")
    ax = fig.subplots()
    for cs in summary.cases.values():
        ax.plot(
            summary.grid.centres,
            cs.bands[kind]["mean"],
            color=_colour(summary, cs),
            lw=1.8,
            label=f"{cs.label} (mean of {cs.n} seeds)",
        )
    _steps_axis(ax)
    ax.set_xlim(0, summary.grid.end)
    ax.set_ylabel(f"agent-summed {KIND_YLABEL[kind]}")
    fig.legend(loc="outside lower center", ncols=2)
    _suptitle(
        fig, f"Fig. 17: mean over seeds by test case\n{KIND_TITLE[kind]}\n{_grid_text(summary)}"
    )
    return (
        fig,
        f"fig17_{kind}",
        (
            f"Fig. 17: each case's mean agent-summed {kind} return over seeds "
            f"({summary.smoothing_text}; {summary.grid.width:,}-step bins)."
        ),
    )


def _paper_panel_order(summary: Summary) -> list[CaseStats]:
    """Fig. 18's order: DQN, DQN+dual, DDQN, DDQN+dual, then the other cases."""
    order = [("DQN", SPARSE), ("DQN", DUAL), ("DDQN", SPARSE), ("DDQN", DUAL)]
    cases = list(summary.cases.values())
    return sorted(
        cases,
        key=lambda cs: (
            order.index(cs.case.paper_role) if cs.case.paper_role in order else len(order),
            cases.index(cs),
        ),
    )


def _fig18(summary: Summary, kind: str) -> Made:
    xmax = summary.params.zoom_frac * summary.grid.end
    fig = _bands(
        summary,
        kind,
        _paper_panel_order(summary),
        xmax,
        f"Fig. 18: the first {summary.params.zoom_frac:.0%} of training, agent-summed "
        f"{KIND_TITLE[kind]}\nmin-max over seeds (gray) and mean (orange); "
        f"{_grid_text(summary)}",
    )
    return (
        fig,
        f"fig18_{kind}",
        (
            f"Fig. 18: early training (first {summary.params.zoom_frac:.0%} of steps): band "
            f"and mean of the agent-summed {kind} return per case; shows whether any reward "
            f"arrives early ({summary.smoothing_text})."
        ),
    )


def _onset_pairs(summary: Summary) -> list[Comparison]:
    return [
        c
        for c in summary.comparisons
        if (c.base.case.reward_role, c.other.case.reward_role) == (SPARSE, DUAL)
    ]


def _onset_window(summary: Summary, cases: list[CaseStats]) -> float:
    onsets = [o for cs in cases for o in cs.onsets if o is not None]
    zoom = summary.params.zoom_frac * summary.grid.end
    return float(min(summary.grid.end, max([zoom] + [1.25 * o for o in onsets])))


def _onset_fig(summary: Summary, pair: Comparison, kind: str) -> Made:
    cases = [pair.base, pair.other]
    role = pair.base.case.algo_role
    numbered = (
        not pair.base.case.rest
        and _unique_role(summary, pair.base)
        and _unique_role(summary, pair.other)
    )
    num = {"DQN": 19, "DDQN": 20}[role] if numbered else None
    full = num == 20 or (num is None and role == "DDQN")
    xmax = float(summary.grid.end) if full else _onset_window(summary, cases)
    fig = Figure(figsize=(WIDTH, 5.9), layout="constrained")  # legends below the axes
    axes = fig.subplots(1, 2, sharey=True)
    col = f"{kind}_return_smooth"
    for i, (ax, cs) in enumerate(zip(axes, cases, strict=True)):
        for j, r in enumerate(cs.runs):
            df = r.summed[r.summed["step"] <= xmax]
            colour = SEED_COLOURS[j % 10]
            ons = (
                f"onset {_steps_text(r.onset)}"
                if r.onset is not None
                else ("no onset" if r.run.complete else "no onset yet")
            )
            ax.plot(df["step"], df[col], lw=1.1, color=colour, label=f"{_run_label(r)}: {ons}")
            if r.onset is not None and r.onset <= xmax:
                ax.axvline(r.onset, color=colour, ls=":", lw=1.2)
                y = r.summed.loc[r.summed["step"] == r.onset, col]
                ax.plot([r.onset], [float(y.iloc[0])], "o", color=colour, ms=5)
        if kind == "task":
            ax.axhline(
                summary.threshold,
                color="k",
                ls="--",
                lw=1.0,
                label=f"onset threshold {summary.threshold:g}",
            )
        ax.set_xlim(0, xmax)
        ax.set_title(_case_title(i, cs))
        _steps_axis(ax)
        if i == 0:
            ax.set_ylabel(f"agent-summed {KIND_YLABEL[kind]}")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=2, fontsize=9)
    what = "over the whole run" if full else "zoomed to the onsets"
    prefix = f"Fig. {num}" if num else f"Onsets, {pair.base.label} vs {pair.other.label}"
    onset_def = (
        f"onset = first step where the curve reaches the dashed threshold "
        f"{summary.threshold:g} (dot, dotted line)"
        if kind == "task"
        else "dotted: onset, read from the task return"
    )
    _suptitle(
        fig,
        f"{prefix}: sparse vs dual, each seed, {KIND_TITLE[kind]}\n"
        f"{what}; {onset_def}; {_smooth_short(summary)}",
    )
    stem = f"fig{num}_{kind}" if num else f"onset_{pair.base.case.key}_{kind}"
    caption = (
        f"{prefix}: {pair.base.label} vs {pair.other.label}, each seed's agent-summed "
        f"{kind} return {what}; {onset_def} ({summary.smoothing_text})."
    )
    return fig, stem, caption


def _planner_axis(
    ax: Axes, summary: Summary, top: float, label_axis: bool = True, note: bool = True
) -> str:
    """Scale the y axis to the learners (``top``), add a % of planner right axis, and draw the
    planner's level as a line or, when it lies above, as a labelled box. Returns a caption note.
    """
    base = summary.baseline_deliveries
    ax.set_ylim(0, top)
    if not base:
        return "no baseline.json: no planner reference"
    sec = ax.secondary_yaxis(
        "right", functions=(lambda d: 100.0 * d / base, lambda p: p * base / 100.0)
    )
    if label_axis:
        sec.set_ylabel("% of the scripted planner")
    bl = summary.sweep.baseline or {}
    label = f"scripted {bl.get('policy', 'planner')} planner: {base:.3g} / episode"
    if base <= top:
        ax.axhline(base, color="k", ls="--", lw=1.2, label=label)
        return f"the {label} is the dashed line"
    if note:
        ax.annotate(
            f"{label}\n(= 100%, {base / top:.0f}x this axis; off scale)",
            xy=(0.99, 0.99),
            xycoords="axes fraction",
            ha="right",
            va="top",
            fontsize=9,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.5"},
        )
    return f"the {label} lies off this scale: the right axis gives percent of it"


def _top(values: Iterable[np.ndarray]) -> float:
    arrays = [np.asarray(v, float) for v in values]
    finite = [a[np.isfinite(a)] for a in arrays]
    m = max((float(a.max()) for a in finite if a.size), default=0.0)
    return 1.15 * m if m > 0 else 1.0


def _deliveries(summary: Summary) -> Made:
    fig = Figure(figsize=(WIDTH * 0.85, 5.6), layout="constrained")
    ax = fig.subplots()
    x = summary.grid.centres
    for cs in summary.cases.values():
        b = cs.bands["deliveries"]
        colour = _colour(summary, cs)
        ax.fill_between(
            x,
            np.where(b["full"], b["min"], np.nan),
            np.where(b["full"], b["max"], np.nan),
            color=colour,
            alpha=0.15,
            lw=0,
        )
        ax.plot(x, b["mean"], color=colour, lw=1.8, label=f"{cs.label} (mean, min-max band)")
    top = _top(cs.bands["deliveries"]["max"] for cs in summary.cases.values())
    note = _planner_axis(ax, summary, top)
    _steps_axis(ax)
    ax.set_xlim(0, summary.grid.end)
    ax.set_ylabel("training deliveries / episode (all robots)")
    fig.legend(loc="outside lower center", ncols=2)
    _suptitle(
        fig,
        "Training deliveries per episode (with exploration): mean and min-max over "
        f"seeds\n{_grid_text(summary)}",
    )
    return (
        fig,
        "fig_deliveries",
        (
            "Deliveries per episode during training (all robots, behaviour policy) per case, "
            f"mean and min-max over seeds, on a scale that shows the learners; {note} "
            f"({summary.smoothing_text})."
        ),
    )


def _eval_fig(summary: Summary) -> Made:
    cases = [cs for cs in summary.cases.values() if cs.has_eval]
    if not cases:
        return None
    rows, cols = _layout(len(cases))
    fig = Figure(figsize=(WIDTH, 3.3 * rows + 1.4), layout="constrained")
    axes = _grid_axes(fig, len(cases))
    tops = [cs.eval_band["max"] for cs in cases] + [cs.bands["deliveries"]["max"] for cs in cases]
    top = _top(tops)
    note = ""
    x = summary.grid.centres
    for i, (ax, cs) in enumerate(zip(axes, cases, strict=True)):
        b, steps = cs.eval_band, cs.eval_steps
        full = b["full"]
        ax.fill_between(
            steps,
            np.where(full, b["min"], np.nan),
            np.where(full, b["max"], np.nan),
            color="tab:blue",
            alpha=0.25,
            lw=0,
            label=f"greedy: min-max, {cs.n} seeds",
        )
        ax.plot(
            steps,
            np.where(full, b["mean"], np.nan),
            "o-",
            color="tab:blue",
            lw=1.6,
            ms=3,
            label="greedy: mean",
        )
        ax.plot(
            x,
            cs.bands["deliveries"]["mean"],
            color="0.35",
            ls=":",
            lw=1.4,
            label="training (behaviour policy): mean",
        )
        last_col = i % cols == cols - 1 or i == len(cases) - 1
        note = _planner_axis(
            ax, summary, top, label_axis=last_col, note=i == min(cols, len(cases)) - 1
        )
        ax.set_xlim(0, summary.grid.end)
        ax.set_title(_case_title(i, cs))
        _steps_axis(ax)
        if i % cols == 0:
            ax.set_ylabel("deliveries / episode (all robots)")
        if i == 0:
            ax.legend(loc="upper left", fontsize=8.5)
    _suptitle(
        fig,
        "Greedy evaluation (eval.csv, epsilon 0): deliveries per episode at each "
        f"evaluation point\nmin-max over seeds and mean; dotted: training-time mean "
        f"({_smooth_short(summary)})",
    )
    return (
        fig,
        "fig_eval",
        (
            "Greedy evaluation per case: deliveries per episode (all robots) of the epsilon-0 "
            "policy at each evaluation point (eval.csv; min-max over seeds where every seed was "
            f"evaluated, and mean), beside the training-time mean (dotted, "
            f"{summary.smoothing_text}); {note}."
        ),
    )


def render_all(
    summary: Summary,
    out_dir: str | Path,
    formats: Iterable[str] = ("png", "pdf"),
    progress: Callable[[str], None] | None = None,
) -> list[FigureInfo]:
    """Write every figure into ``out_dir`` (created); return them in report order."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    formats = tuple(formats)
    done: list[FigureInfo] = []

    def emit(made: Made, kind: str | None) -> None:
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
            pairs = sorted(_onset_pairs(summary), key=lambda c: c.base.case.algo_role != "DQN")
            for pair in pairs:
                emit(_onset_fig(summary, pair, kind), kind)
        emit(_deliveries(summary), None)
        emit(_eval_fig(summary), None)
    return done
