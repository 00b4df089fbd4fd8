"""The whole analysis as one call (``analyse``) and the reproduction report (``write_report``).

The report is Markdown with relative links, so ``results/paper/`` can be committed and read on
GitHub as is: ``report.md`` beside ``summary.*`` and a ``figures/`` folder. Its setup section
comes from the sweep's own records: ``sweep.json`` (command, wall time, hardware, written by
``wmarl reproduce``), ``baseline.json`` and each run's ``summary.json``, so re-plotting a sweep
anywhere gives the same report. With ``versus`` it also sets the claims of other sweeps (e.g.
the same grid with a stronger learner) beside this one's, claim by claim.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from warehouse_marl.analysis import about, tables
from warehouse_marl.analysis.baseline import ensure_baseline
from warehouse_marl.analysis.compute import summarise
from warehouse_marl.analysis.figures import FigureInfo, render_all
from warehouse_marl.analysis.load import AnalysisError, load_sweep
from warehouse_marl.analysis.paper_claims import VERDICT, Claim, claims
from warehouse_marl.analysis.published import published_lines
from warehouse_marl.analysis.summary import Params, Summary
from warehouse_marl.analysis.verdicts import rule_text
from warehouse_marl.atomic import write_text

__all__ = ["Analysis", "analyse", "write_report"]

PAPER = (
    '"MARL-Based Dual Reward Model on Segmented Actions for Multiple Mobile Robots in '
    'Automated Warehouse Environment" (Appl. Sci. 2022), section 4.5'
)


@dataclass
class Analysis:
    """What ``analyse`` produced: the numbers, the figures and the files written."""

    summary: Summary
    figures: list[FigureInfo]
    files: list[Path]
    out_dir: Path
    versus: list[Summary] = field(default_factory=list)


def analyse(
    sweep_dir: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    params: Params | None = None,
    formats: Iterable[str] = ("png", "pdf"),
    progress: Callable[[str], None] | None = None,
    versus: Sequence[str | os.PathLike[str]] = (),
) -> Analysis:
    """Load, summarise, write summary files into ``out_dir`` and figures into its figures/.

    ``out_dir`` defaults to the sweep directory itself. Every sweep (``versus`` included) is
    read and checked before the first file is written, so a bad input leaves nothing behind.
    """
    say = progress or (lambda _msg: None)
    sweep = load_sweep(sweep_dir)
    summary = summarise(sweep, params)
    say(
        f"read {len(sweep.runs)} run(s) in {len(summary.cases)} case(s) from {sweep.path} "
        f"({len(sweep.incomplete) + len(sweep.empty)} incomplete)"
    )
    for w in sweep.warnings + summary.grouping.warnings:
        say(f"  note: {w}")
    others = []
    for v in versus:
        if Path(v).resolve() == sweep.path.resolve():
            raise AnalysisError(f"--versus {v}: that is the sweep itself")
        other = summarise(load_sweep(v), params)
        say(f"read {len(other.sweep.runs)} run(s) from {other.sweep.path} (for --versus)")
        others.append(other)
    out = Path(out_dir) if out_dir is not None else sweep.path
    sweep.baseline = ensure_baseline(sweep, out, say)  # computed and cached when missing
    files = tables.write_summary(summary, out, progress=progress)
    figures = render_all(summary, out / "figures", formats=formats, progress=progress)
    return Analysis(summary=summary, figures=figures, files=files, out_dir=out, versus=others)


def _duration(s: float | None) -> str:
    if s is None or (isinstance(s, float) and math.isnan(s)):
        return "not recorded"
    h, rem = divmod(float(s), 3600)
    m, sec = divmod(rem, 60)
    return f"{s:,.0f} s ({int(h)} h {int(m):02d} min {sec:02.0f} s)"


def _rel(path: Path, start: Path) -> str:
    return Path(os.path.relpath(path, start)).as_posix()


def _record_lines(
    record: dict[str, Any] | None, hardware: str | None, wall_time_s: float | None
) -> list[str]:
    """Command, hardware and wall time from sweep.json (arguments override, e.g. by hand)."""
    rec = record or {}
    inv = [i for i in rec.get("invocations", []) if isinstance(i, dict)]
    commands = [str(i["command"]) for i in inv if i.get("command")]
    hws = sorted({str(i["hardware"]) for i in inv if i.get("hardware")})
    walls = [float(i["wall_s"]) for i in inv if isinstance(i.get("wall_s"), int | float)]
    jobs = sorted({int(i["jobs"]) for i in inv if isinstance(i.get("jobs"), int)})
    out = []
    if commands:
        out.append("- Command: " + "; then ".join(f"`{c}`" for c in commands) + ".")
    hw = hardware or ("; ".join(hws) if hws else None)
    out.append(f"- Hardware: {hw or 'not recorded (no sweep.json)'}.")
    wall = wall_time_s if wall_time_s is not None else (sum(walls) if walls else None)
    times = f" over {len(walls)} invocations" if wall_time_s is None and len(walls) > 1 else ""
    out.append(f"- Wall time: {_duration(wall)}{times}.")
    if wall_time_s is None:  # what each invocation trained, where sweep.json records it
        parts = [
            f"`{i.get('command', '?')}` trained {i['runs_trained']} run(s) in "
            f"{_duration(float(i['wall_s']))}, {i.get('runs_done_before', 0)} done before it"
            + (f", stopped by {i['stopped']}" if isinstance(i.get("stopped"), str) else "")
            for i in inv
            if isinstance(i.get("runs_trained"), int) and isinstance(i.get("wall_s"), int | float)
        ]
        if parts:
            out.append("- Runs trained per invocation: " + "; ".join(parts) + ".")
    if jobs:
        out.append(f"- Packs trained in parallel: {', '.join(map(str, jobs))}.")
    if rec.get("source"):
        out.append(f"- Record (`sweep.json`): {rec['source']}.")
    return out


def _setup_lines(
    s: Summary, hardware: str | None, wall_time_s: float | None, extra: dict[str, Any]
) -> list[str]:
    sw = s.sweep
    totals = sorted({r.total_steps for r in sw.runs if r.total_steps})
    walls = [
        float(r.summary["wall_s"])
        for r in sw.runs
        if isinstance(r.summary.get("wall_s"), int | float)
    ]
    out = [
        f"- Sweep: `{sw.path.name}`: {len(sw.runs)} run(s) in {len(s.cases)} case(s): "
        + "; ".join(f"{cs.label} x {cs.n}" for cs in s.cases.values())
        + ".",
        f"- {tables.grouping_lines(s)[0]}",
        f"- Environment(s): {about.environments(s)}; planned steps per run: "
        f"{', '.join(f'{t:,}' for t in totals) or 'not in config'}.",
    ]
    out += _record_lines(sw.record, hardware, wall_time_s)
    if walls:
        out.append(
            f"- Runs' own wall time (`summary.json` wall_s): total {_duration(sum(walls))}"
            f", longest run {_duration(max(walls))} (packed runs overlap in time)."
        )
    if s.baseline_deliveries is not None:
        b = sw.baseline or {}
        rand = b.get("random_deliveries_per_episode")
        out.append(
            f"- Scripted {b.get('policy', 'planner')} planner baseline (`baseline.json`): "
            f"{s.baseline_deliveries:.4g} deliveries / episode"
            + (f"; a random team (uniform actions): {rand:.3g}." if rand is not None else ".")
        )
    for k, v in extra.items():
        out.append(f"- {k}: {v}")
    return out + [""]


def _claim_lines(s: Summary, verdicts: list[Claim]) -> list[str]:
    out = ["## The paper's claims against these runs", ""]
    if not verdicts:
        return out + ["- No claim can be checked: the sweep lacks the sparse/dual pairs.", ""]
    for c in verdicts:
        out.append(f"- **{c.verdict_text}.** {c.text}. Evidence: {c.evidence}.")
    lvl = f"{s.params.level:.0%}"
    out += [
        "",
        rule_text(s.params.level, s.params.min_seeds, s.params.similar_tol),
        "",
        "### How decisive the comparisons are",
        "",
        f"Detectable difference: the smallest true difference a {lvl} two-sided test would find "
        f"with 80% power at these seed counts, from the bootstrap standard error; seeds needed: "
        "per case, for the observed difference to be that large relative to its spread (for "
        '"similar": for the interval to fit inside the tolerance). Planning figures, not '
        "guarantees.",
        "",
        "| claim (its verdict) | test | difference [CI] | seeds | detectable difference | "
        "seeds needed | this test |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in verdicts:
        for t in c.tests:
            out.append(
                f"| {c.text} (**{c.verdict_text}**) | {t.what} | {t.cell()} | "
                f"{' and '.join(map(str, t.est.n)) or '-'} | {t.fmt(t.min_detectable)} | "
                f"{tables.fmt_count(t.seeds_needed)} | {VERDICT[t.verdict]} |"
            )
    return out + [""]


def _regime(s: Summary) -> str:
    algos = sorted({cs.case.algo for cs in s.cases.values()})
    seeds = sorted({cs.n for cs in s.cases.values()})
    return f"`{s.sweep.path.name}` ({', '.join(algos)}; {'/'.join(map(str, seeds))} seeds per case)"


def versus_lines(s: Summary, others: list[Summary]) -> list[str]:
    """The claims of this sweep and of ``others`` side by side, matched by claim."""
    if not others:
        return []
    sets = [claims(x) for x in [s, *others]]
    keys: list[str] = []
    text: dict[str, str] = {}
    for cl in sets:
        for c in cl:
            if c.key not in text:
                keys.append(c.key)
                text[c.key] = c.text
    by_key = [{c.key: c for c in cl} for cl in sets]
    names = [_regime(x) for x in [s, *others]]
    out = [
        "### Side by side with " + ", ".join(f"`{o.sweep.path.name}`" for o in others),
        "",
        "The same claims judged by the same rule on each sweep (same analysis settings); a "
        "cell gives the verdict and the deciding numbers.",
        "",
        "| claim | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for k in keys:
        cells = []
        for m in by_key:
            c = m.get(k)
            cells.append(f"**{c.verdict_text}**: {c.short}" if c else "not checked (no such cases)")
        out.append(f"| {text[k]} | " + " | ".join(cells) + " |")
    return out + [""]


def _figure_lines(figures: list[FigureInfo], base: Path) -> list[str]:
    out: list[str] = []
    sections = (
        ("task", "Task return (what the sparse reward pays; comparable across reward models)"),
        ("shaped", "Shaped return (what the agents trained on)"),
        (None, "Deliveries and greedy evaluation"),
    )
    for kind, title in sections:
        figs = [f for f in figures if f.kind == kind]
        if not figs:
            continue
        out += [f"### {title}", ""]
        for f in figs:
            pdf = f.png.with_suffix(".pdf")
            link = f" ([PDF]({_rel(pdf, base)}))" if pdf.exists() else ""
            out += [f"![{f.stem}]({_rel(f.png, base)})", "", f"*{f.caption}*{link}", ""]
    return out


def write_report(
    sweep_dir: str | os.PathLike[str],
    out_md: str | os.PathLike[str],
    *,
    hardware: str | None = None,
    wall_time_s: float | None = None,
    extra: dict[str, Any] | None = None,
    params: Params | None = None,
    analysis: Analysis | None = None,
    formats: Iterable[str] = ("png", "pdf"),
    versus: Sequence[str | os.PathLike[str]] = (),
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Write ``out_md``: setup, claims in plain words, tables, figures, method notes.

    Unless ``analysis`` (from ``analyse``) is passed, the analysis is run first with its outputs
    beside ``out_md`` (summary files, and figures in a ``figures/`` folder next to it).
    ``hardware`` and ``wall_time_s`` override what the sweep's ``sweep.json`` says.
    """
    out_md = Path(out_md)
    if analysis is None:
        analysis = analyse(
            sweep_dir,
            out_md.parent,
            params=params,
            formats=formats,
            progress=progress,
            versus=versus,
        )
    s = analysis.summary
    lines = [
        about.title(s),
        "",
        about.intro(s, PAPER),
        "",
        "## Setup",
        "",
    ]
    lines += _setup_lines(s, hardware, wall_time_s, extra or {})
    totals = sorted({r.total_steps for r in s.sweep.runs if r.total_steps})
    lines += published_lines(about.task_name(s), " / ".join(f"{t:,} env steps" for t in totals))
    lines += _claim_lines(s, claims(s))
    lines += versus_lines(s, analysis.versus)
    lines += ["## Summary", ""]
    lines += tables.baseline_lines(s) + tables.case_tables(s) + tables.comparison_table(s)
    lines += tables.incomplete_lines(s)
    lines += [
        "## Figures",
        "",
        "Figures 12-15: per-agent curves per seed; 16: min-max band and mean over seeds; "
        "17: case means; 18: the first "
        f"{s.params.zoom_frac:.0%} of training (does any reward arrive early?); 19: DQN "
        "sparse vs dual per seed, zoomed to the onsets; 20: DDQN sparse vs dual per seed "
        "over the whole run (the pattern of increase after the onset); then training "
        "deliveries against the scripted planner, and greedy evaluation. Every curve (and "
        f"each onset) is read from a {s.smoothing_text}.",
        "",
    ]
    lines += _figure_lines(analysis.figures, out_md.parent)
    lines += [
        "## Method",
        "",
        s.describe(),
        "",
        "Task return is what the sparse (mixed, w = 0.6) delivery reward pays, logged for "
        "every run whatever it trained on, so it is the one comparable across reward "
        "models; shaped return is what the agents learned from (equal to the task return "
        "for the sparse reward). The paper's warehouse layout (its Figure 10) and segment "
        "reward values (its Figure 11) are not in its text: ours are reconstructions, so "
        "the absolute steps and returns are not the paper's.",
        "",
    ]
    write_text(out_md, "\n".join(lines))
    if progress:
        progress(f"  wrote {out_md}")
    return out_md
