"""`wmarl plot <sweep_dir>`: figures, summary tables and (with --report) report.md.

Outputs (``--out`` defaults to the sweep directory):
``<out>/summary.csv`` (per case), ``comparisons.csv``, ``runs.csv``, ``summary.md``,
``<out>/figures/*.png|pdf`` and, with ``--report``, ``<out>/report.md`` (with ``--versus``,
the claims of other sweeps beside this one's).

User mistakes (no such directory, no runs, malformed files, bad options) end with a one-line
message on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time

from warehouse_marl.analysis.cases import DEFAULT_BY
from warehouse_marl.analysis.load import AnalysisError
from warehouse_marl.analysis.report import analyse, write_report
from warehouse_marl.analysis.stats import AUTO_WINDOW_FRAC, AUTO_WINDOW_MAX
from warehouse_marl.analysis.summary import Params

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
    p.add_argument(
        "sweep_dir",
        help="results/<sweep>: searched recursively for run directories "
        "(give it before the options that take several values)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="output directory (default: the sweep directory); figures go to OUT/figures",
    )
    p.add_argument(
        "--smooth",
        type=_positive_int,
        default=_DEFAULTS.smooth,
        help=f"trailing-mean window in episodes (default: {AUTO_WINDOW_FRAC:.1%}% of a "
        f"run's planned episodes, 1 to {AUTO_WINDOW_MAX})",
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
    p.add_argument(
        "--formats", default="png,pdf", help="comma-separated figure formats (default png,pdf)"
    )
    p.add_argument("--report", action="store_true", help="also write OUT/report.md")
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
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of `wmarl plot` (``argv`` = the arguments after ``plot``); returns exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse already printed the usage line and the message
        return int(e.code or 0)
    formats = tuple(f.strip().lower() for f in args.formats.split(",") if f.strip())
    bad = [f for f in formats if f not in ("png", "pdf", "svg")]
    if bad or not formats:
        print(
            f"wmarl plot: error: unsupported figure format(s) {bad or args.formats!r} "
            "(use png, pdf, svg)",
            file=sys.stderr,
        )
        return 2
    if args.versus and not args.report:
        print("wmarl plot: error: --versus only changes the report: add --report", file=sys.stderr)
        return 2
    params = Params(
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
    t0 = time.perf_counter()
    try:
        result = analyse(
            args.sweep_dir,
            args.out,
            params=params,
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
    except AnalysisError as e:
        print(f"wmarl plot: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # e.g. an --out that cannot be written
        print(f"wmarl plot: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2
    print(
        f"done in {time.perf_counter() - t0:.1f} s: {len(result.figures)} figures, "
        f"summary in {result.out_dir / 'summary.md'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
