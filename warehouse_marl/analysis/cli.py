"""`wmarl plot <sweep_dir>`: figures, summary tables and (with --report) report.md.

Outputs (``--out`` defaults to the sweep directory):
``<out>/summary.csv`` (per case), ``comparisons.csv``, ``runs.csv``, ``summary.md``,
``<out>/figures/*.png|pdf``, with ``--report`` ``<out>/report.md`` (with ``--versus``, the
claims of other sweeps beside this one's) and with ``--targets`` ``<out>/targets.md`` (the
learning targets, `analysis.targets`).

A directory of sweeps (``wmarl plot results/``; a sweep is a directory whose children are run
directories) gets all of that per sweep (in the sweep, or ``--out``/<its path under the
directory>) and ``index.md`` with each sweep's headline figures (`analysis.index`).

User mistakes (no such directory, no runs, malformed files, bad options) end with a one-line
message on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

# the parser needs only these (standard library); the analysis loads pandas and matplotlib, so
# it is imported where it is used, after the arguments are parsed
from warehouse_marl.analysis.params import (
    AUTO_WINDOW_FRAC,
    AUTO_WINDOW_MAX,
    AUTO_WINDOW_MIN,
    DEFAULT_BY,
    Params,
)

if TYPE_CHECKING:
    from warehouse_marl.analysis.summary import Summary

__all__ = ["build_parser", "main"]

_DEFAULTS = Params()


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 < v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 1], got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="wmarl plot",
        description="Figures 12-20 of the paper, summary tables and the reproduction report "
        "from a sweep's result files.",
    )
    _add_input_args(p)
    _add_analysis_args(p)
    _add_output_args(p)
    _add_report_args(p)
    return p


def _add_input_args(p: argparse.ArgumentParser) -> None:
    """What to read and where to write."""
    p.add_argument(
        "sweep_dir",
        help="results/<sweep>: searched recursively for run directories; a directory of sweeps "
        "(results/): one report per sweep and OUT/index.md (give it before the options that "
        "take several values)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="output directory (default: the sweep directory); figures go to OUT/figures",
    )


def _add_analysis_args(p: argparse.ArgumentParser) -> None:
    """The analysis settings: one option per ``Params`` field that the command sets."""
    p.add_argument(
        "--smooth",
        type=_positive_int,
        default=_DEFAULTS.smooth,
        help=f"trailing-mean window in episodes (default: {AUTO_WINDOW_FRAC:.1%}% of a "
        f"run's planned episodes, {AUTO_WINDOW_MIN} to {AUTO_WINDOW_MAX})",
    )
    p.add_argument(
        "--by",
        nargs="+",
        metavar="KEY",
        default=list(DEFAULT_BY),
        help="config keys that define a case (default: algo reward); a group name "
        "(algo) stands for its choice (algo.name), e.g. --by algo reward algo.lr",
    )
    p.add_argument(
        "--ignore",
        nargs="+",
        metavar="KEY",
        default=[],
        help="config keys whose differences may be pooled into one case (by default "
        "runs differing in any key outside --by are refused)",
    )
    p.add_argument(
        "--threshold",
        type=float,
        default=None,
        help="onset threshold on the agent-summed smoothed task return (default "
        f"{_DEFAULTS.threshold_frac:g} x reward.max_reward, i.e. half a "
        "delivery per episode)",
    )
    p.add_argument(
        "--final-frac",
        type=_fraction,
        default=_DEFAULTS.final_frac,
        help="final return = mean over this last fraction of each run's steps "
        f"(default {_DEFAULTS.final_frac:g})",
    )
    p.add_argument(
        "--zoom",
        type=_fraction,
        default=_DEFAULTS.zoom_frac,
        help=f"early-training zoom of Figs. 18-19 (default {_DEFAULTS.zoom_frac:g})",
    )
    p.add_argument(
        "--bins",
        type=_positive_int,
        default=_DEFAULTS.n_bins,
        help=f"about this many step bins on the common grid (default {_DEFAULTS.n_bins})",
    )
    p.add_argument(
        "--bootstrap",
        type=_positive_int,
        default=_DEFAULTS.n_boot,
        help=f"bootstrap resamples (default {_DEFAULTS.n_boot})",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=_DEFAULTS.seed,
        help=f"bootstrap RNG seed (default {_DEFAULTS.seed})",
    )


def _add_output_args(p: argparse.ArgumentParser) -> None:
    """Which files to write besides the summary tables: figure formats, report, targets."""
    p.add_argument(
        "--formats", default="png,pdf", help="comma-separated figure formats (default png,pdf)"
    )
    p.add_argument("--report", action="store_true", help="also write OUT/report.md")
    p.add_argument(
        "--targets",
        action="store_true",
        help="also write OUT/targets.md: the learning targets per run and per case, scoring "
        "each run's policy.pt in greedy episodes (as wmarl eval does)",
    )
    p.add_argument(
        "--episodes",
        type=_positive_int,
        default=20,
        help="with --targets: greedy episodes per run (default 20)",
    )


def _add_report_args(p: argparse.ArgumentParser) -> None:
    """What the report sets beside this sweep and states about it (hardware, wall time)."""
    p.add_argument(
        "--versus",
        nargs="+",
        metavar="SWEEP_DIR",
        default=[],
        help="with --report: judge the same claims on these sweeps too and set the "
        "verdicts side by side (e.g. results/paper-plus --versus results/paper)",
    )
    p.add_argument(
        "--hardware",
        default=None,
        help="hardware line for the report (default: from the sweep's sweep.json)",
    )
    p.add_argument(
        "--wall-time",
        type=float,
        default=None,
        help="the sweep's wall time in seconds (default: from its sweep.json)",
    )


def _fail(msg: str) -> int:
    print(f"wmarl plot: error: {msg}", file=sys.stderr)
    return 2


def _params(args: argparse.Namespace) -> Params:
    return Params(
        smooth=args.smooth,
        threshold=args.threshold,
        final_frac=args.final_frac,
        zoom_frac=args.zoom,
        n_bins=args.bins,
        n_boot=args.bootstrap,
        seed=args.seed,
        by=tuple(args.by),
        ignore=tuple(args.ignore),
    )


def greedy_scorer(episodes: int):
    """Run directory -> mean greedy deliveries per episode (both robots) of its policy.pt over
    `episodes` episodes from seed 0: `wmarl eval`'s scoring (public functions of train)."""
    from warehouse_marl.train.eval_cli import episode_streams, score
    from warehouse_marl.train.policy import load_policy

    seeds, _ = episode_streams(0, episodes)

    def greedy(run_dir: Path) -> float:
        return float(score(load_policy(run_dir), seeds).deliveries.sum(axis=-1).mean())

    return greedy


def write_targets(s: Summary, out_dir: Path, episodes: int) -> Path:
    """targets.md of one sweep into ``out_dir``."""
    from warehouse_marl.analysis.load import AnalysisError
    from warehouse_marl.analysis.targets import targets_frame, targets_markdown
    from warehouse_marl.atomic import write_text
    from warehouse_marl.train.results import ResultsError

    command = f"wmarl plot {s.sweep.path} --targets --episodes {episodes}"
    try:
        df = targets_frame(s, greedy_scorer(episodes))
    except ResultsError as e:  # an unreadable policy.pt: one line naming it
        raise AnalysisError(str(e)) from None
    out = out_dir / "targets.md"
    write_text(out, targets_markdown(s, df, episodes, command))
    print(f"  wrote {out}")
    return out


def _check(args: argparse.Namespace) -> tuple[str, ...] | str:
    """The figure formats, or what is wrong with the options."""
    formats = tuple(f.strip().lower() for f in args.formats.split(",") if f.strip())
    bad = [f for f in formats if f not in ("png", "pdf", "svg")]
    if bad or not formats:
        return f"unsupported figure format(s) {bad or args.formats!r} (use png, pdf, svg)"
    if args.versus and not args.report:
        return "--versus only changes the report: add --report"
    return formats


def _plot_many(args: argparse.Namespace, root: Path, sweeps: list[Path], formats) -> int:
    from warehouse_marl.analysis.index import plot_all

    if args.versus:
        return _fail(f"--versus compares one sweep with others; {root} holds {len(sweeps)} sweeps")
    t0 = time.perf_counter()
    out = Path(args.out) if args.out is not None else None
    results, index = plot_all(root, sweeps, out, _params(args), formats, args.report, print)
    if args.targets:
        for a in results:
            write_targets(a.summary, a.out_dir, args.episodes)
    print(f"done in {time.perf_counter() - t0:.1f} s: {len(results)} sweeps, index in {index}")
    return 0


def _plot_one(args: argparse.Namespace, formats) -> int:
    from warehouse_marl.analysis.report import analyse, write_report

    t0 = time.perf_counter()
    result = analyse(
        args.sweep_dir,
        args.out,
        params=_params(args),
        formats=formats,
        progress=print,
        versus=args.versus,
    )
    if args.report:
        write_report(
            args.sweep_dir,
            result.out_dir / "report.md",
            hardware=args.hardware,
            wall_time_s=args.wall_time,
            analysis=result,
            progress=print,
        )
    if args.targets:
        write_targets(result.summary, result.out_dir, args.episodes)
    print(
        f"done in {time.perf_counter() - t0:.1f} s: {len(result.figures)} figures, "
        f"summary in {result.out_dir / 'summary.md'}"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of `wmarl plot` (``argv`` = the arguments after ``plot``); returns exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse already printed the usage line and the message
        return int(e.code or 0)
    formats = _check(args)
    if isinstance(formats, str):
        return _fail(formats)
    root = Path(args.sweep_dir)
    if not root.is_dir():  # before the analysis loads (pandas, matplotlib: seconds)
        return _fail(f"{root}: {'not a directory' if root.exists() else 'no such directory'}")
    from warehouse_marl.analysis.index import find_sweeps
    from warehouse_marl.analysis.load import AnalysisError

    sweeps = find_sweeps(root)
    try:
        if sweeps and sweeps != [root]:
            return _plot_many(args, root, sweeps, formats)
        return _plot_one(args, formats)
    except AnalysisError as e:
        return _fail(str(e))
    except OSError as e:  # e.g. an --out that cannot be written
        return _fail(f"{e.filename or ''}: {e.strerror or e}")


if __name__ == "__main__":
    raise SystemExit(main())
