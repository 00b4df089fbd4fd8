"""`wmarl`: one command, subcommands dispatching to Hydra (train, sweep) or argparse (the rest).

wmarl train algo=ddqn reward=dual seed=3     one run (any Hydra override; -m: a sweep of its axes)
wmarl sweep [seed=0,1 algo.lr=1e-3,1e-4]     the paper grid and any axes, packed; Hydra multirun
wmarl plot results/<sweep>                    figures, summary.csv/.md (and report.md)
wmarl bench env|train                         throughput against baselines, side by side
wmarl eval <run_dir> [--episodes N]           score a trained policy (from its policy.pt)
wmarl render <run_dir>                        GIF of the trained greedy policy
wmarl demo                                    a scripted robot team in the paper layout
wmarl reproduce [--demo]                      the paper grid, then plots and report.md
wmarl --version                               the installed version

`wmarl <command> --help` explains each command.
"""

from __future__ import annotations

import sys

USAGE = __doc__


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        print(USAGE, file=sys.stderr)
        return 2
    if argv[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0
    if argv[0] in ("-V", "--version"):
        from warehouse_marl import __version__

        print(f"wmarl {__version__}")
        return 0
    cmd, rest = argv[0], argv[1:]
    try:
        if cmd == "train":
            from warehouse_marl.train.app import train_main

            return train_main(rest)
        if cmd == "sweep":
            from warehouse_marl.train.app import sweep_main

            return sweep_main(rest)
        if cmd == "plot":
            from warehouse_marl.analysis.cli import main as plot_main

            return plot_main(rest)
        if cmd == "bench":
            from warehouse_marl.bench import main as bench_main

            return bench_main(rest)
        if cmd == "eval":
            from warehouse_marl.train.eval_cli import main as eval_main

            return eval_main(rest)
        if cmd == "render":
            from warehouse_marl.train.render import main as render_main

            return render_main(rest)
        if cmd == "demo":
            from warehouse_marl.demo import main as demo_main

            return demo_main(rest)
        if cmd == "reproduce":
            from warehouse_marl.reproduce import main as reproduce_main

            return reproduce_main(rest)
    except KeyboardInterrupt:
        print("interrupted: re-run the same command to resume", file=sys.stderr)
        return 130
    print(f"wmarl: unknown command {cmd!r}\n{USAGE}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
