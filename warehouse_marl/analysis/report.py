"""The whole analysis as one call (``analyse``) and the reproduction report (``write_report``).

The report is Markdown with relative links, so ``results/paper/`` can be committed and read on
GitHub as is: ``report.md`` beside ``summary.*`` and a ``figures/`` folder.
"""

from __future__ import annotations

import math
import os
import platform
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from warehouse_marl.analysis.claims import claims
from warehouse_marl.analysis.figures import FigureInfo, render_all
from warehouse_marl.analysis.load import load_sweep
from warehouse_marl.analysis.summary import (
    Params,
    Summary,
    baseline_lines,
    case_table,
    comparison_table,
    incomplete_lines,
    summarise,
    write_summary,
)

__all__ = ["Analysis", "analyse", "describe_hardware", "write_report"]

VERDICT = {True: "Supported", False: "Not supported", None: "Can't tell"}
PAPER = ('"MARL-Based Dual Reward Model on Segmented Actions for Multiple Mobile Robots in '
         'Automated Warehouse Environment" (Appl. Sci. 2022), section 4.5')


@dataclass
class Analysis:
    """What ``analyse`` produced: the numbers, the figures and the files written."""

    summary: Summary
    figures: list[FigureInfo]
    files: list[Path]
    out_dir: Path


def analyse(sweep_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str] | None = None,
            params: Params | None = None, formats: Iterable[str] = ("png", "pdf"),
            progress: Callable[[str], None] | None = None) -> Analysis:
    """Load, summarise, write summary.{csv,md} into ``out_dir`` and figures into its figures/.

    ``out_dir`` defaults to the sweep directory itself.
    """
    say = progress or (lambda _msg: None)
    sweep = load_sweep(sweep_dir)
    cases = sweep.cases
    say(f"read {len(sweep.runs)} run(s) in {len(cases)} case(s) from {sweep.path} "
        f"({len(sweep.incomplete) + len(sweep.empty)} incomplete)")
    for w in sweep.warnings:
        say(f"  note: {w}")
    summary = summarise(sweep, params)
    out = Path(out_dir) if out_dir is not None else sweep.path
    files = write_summary(summary, out)
    for f in files:
        say(f"  wrote {f}")
    figures = render_all(summary, out / "figures", formats=formats, progress=progress)
    return Analysis(summary=summary, figures=figures, files=files, out_dir=out)


def describe_hardware() -> str:
    """CPU model, core count and OS, from the standard library only (analysis imports no torch)."""
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu or 'unknown CPU'}, {os.cpu_count()} logical cores, {platform.platform()}"


def _duration(s: float | None) -> str:
    if s is None or (isinstance(s, float) and math.isnan(s)):
        return "not recorded"
    h, rem = divmod(float(s), 3600)
    m, sec = divmod(rem, 60)
    return f"{s:,.0f} s ({int(h)} h {int(m):02d} min {sec:02.0f} s)"


def _rel(path: Path, start: Path) -> str:
    return Path(os.path.relpath(path, start)).as_posix()


def _setup_lines(summary: Summary, hardware: str, wall_time_s: float | None,
                 extra: dict[str, Any]) -> list[str]:
    sw = summary.sweep
    envs = sorted({str(r.config.get("env", {}).get("name", "?")) if isinstance(
        r.config.get("env"), dict) else "?" for r in sw.runs})
    totals = sorted({r.total_steps for r in sw.runs if r.total_steps})
    walls = [float(r.summary["wall_s"]) for r in sw.runs
             if isinstance(r.summary.get("wall_s"), int | float)]
    out = [
        f"- Sweep: `{sw.path}`: {len(sw.runs)} run(s) in {len(summary.cases)} case(s): "
        + "; ".join(f"{cs.label} x {cs.n}" for cs in summary.cases.values()) + ".",
        f"- Environment(s): {', '.join(envs)}; planned steps per run: "
        f"{', '.join(f'{t:,}' for t in totals) or 'not in config'}.",
        f"- Hardware: {hardware}.",
        f"- Wall time: {_duration(wall_time_s)}.",
    ]
    if walls:
        out.append(f"- Runs' own wall time (`summary.json` wall_s): total {_duration(sum(walls))}"
                   f", longest run {_duration(max(walls))} (packed runs overlap in time).")
    for k, v in extra.items():
        out.append(f"- {k}: {v}")
    return out + [""]


def _figure_lines(figures: list[FigureInfo], base: Path) -> list[str]:
    out: list[str] = []
    sections = (("task", "Task return (what the sparse reward pays; comparable across reward "
                         "models)"),
                ("shaped", "Shaped return (what the agents trained on)"),
                (None, "Deliveries"))
    for kind, title in sections:
        figs = [f for f in figures if f.kind == kind]
        if not figs:
            continue
        out += [f"### {title}", ""]
        for f in figs:
            out += [f"![{f.stem}]({_rel(f.png, base)})", "", f"*{f.caption}* "
                    f"([PDF]({_rel(f.png.with_suffix('.pdf'), base)}))"
                    if f.png.with_suffix(".pdf").exists() else f"*{f.caption}*", ""]
    return out


def write_report(sweep_dir: str | os.PathLike[str], out_md: str | os.PathLike[str],
                 hardware: str, wall_time_s: float | None, extra: dict[str, Any] | None = None,
                 *, params: Params | None = None, analysis: Analysis | None = None,
                 formats: Iterable[str] = ("png", "pdf"),
                 progress: Callable[[str], None] | None = None) -> Path:
    """Write ``out_md``: setup, claims in plain words, tables, figures, method notes.

    Unless ``analysis`` (from ``analyse``) is passed, the analysis is run first with its outputs
    beside ``out_md`` (summary files, and figures in a ``figures/`` folder next to it).
    """
    out_md = Path(out_md)
    if analysis is None:
        analysis = analyse(sweep_dir, out_md.parent, params=params, formats=formats,
                           progress=progress)
    s = analysis.summary
    verdicts = claims(s)
    lines = [f"# Reproduction report: `{s.sweep.path.name}`", "",
             f"Reproduces the experiment of {PAPER}: IQL with DQN and Double DQN, with the sparse "
             "reward (the paper's 'algorithm itself') and with the Dual Segmented Reward Model, "
             "several seeds per case.", "", "## Setup", ""]
    lines += _setup_lines(s, hardware, wall_time_s, extra or {})
    lines += ["## The paper's claims against these runs", ""]
    if verdicts:
        for text, ok, ev in verdicts:
            lines.append(f"- **{VERDICT[ok]}.** {text}. Evidence: {ev}.")
    else:
        lines.append("- No claim can be checked: the sweep lacks the sparse/dual pairs.")
    lines += [
        "",
        "How the verdicts are reached: a claim is *supported* when the 95% bootstrap interval "
        "of the difference over seeds lies wholly on the side the paper claims, *not "
        "supported* when the estimate points the other way (or a count contradicts it), and "
        "*can't tell* when the interval still includes no difference, a case has fewer than "
        f"{s.params.min_seeds} seeds, or nothing reached the onset threshold. With few seeds "
        "(the paper used five) the intervals are wide: read them with the numbers.",
        "",
        "## Summary", "",
    ]
    lines += baseline_lines(s) + case_table(s) + comparison_table(s) + incomplete_lines(s)
    lines += ["## Figures", "",
              "Figures 12-15: per-agent curves per seed; 16: min-max band and mean over seeds; "
              "17: case means; 18: the first "
              f"{s.params.zoom_frac:.0%} of training (does any reward arrive early?); 19: DQN "
              "sparse vs dual per seed, zoomed to the onsets; 20: DDQN sparse vs dual per seed "
              "over the whole run (the pattern of increase after the onset).", ""]
    lines += _figure_lines(analysis.figures, out_md.parent)
    lines += ["## Method", "", s.describe(), "",
              "Task return is what the sparse (mixed, w = 0.6) delivery reward pays, logged for "
              "every run whatever it trained on, so it is the one comparable across reward "
              "models; shaped return is what the agents learned from (equal to the task return "
              "for the sparse reward). The paper's warehouse layout (its Figure 10) and segment "
              "reward values (its Figure 11) are not in its text: ours are reconstructions "
              "(see DESIGN.md), so the absolute steps and returns are not the paper's.", ""]
    out_md.parent.mkdir(parents=True, exist_ok=True)
    out_md.write_text("\n".join(lines))
    if progress:
        progress(f"  wrote {out_md}")
    return out_md
