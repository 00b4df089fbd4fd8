"""Greedy deliveries of a run's averaged weights (algo.eval_ema) against its online ones, paired.

    python scripts/eval_average.py results/tune/r44a/* [--episodes 20]

Per run, the same `--episodes` episodes (`wmarl eval`'s scoring, seed 0) played by policy.pt (the
weights evaluation acts with: the average) and by the online networks of checkpoints/last.pt.
Training acts with the online ones, so the two columns are one training run evaluated two ways.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from warehouse_marl.train.checkpoint import checkpoint_path, load_checkpoint
from warehouse_marl.train.eval_cli import episode_streams, score
from warehouse_marl.train.policy import load_policy


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--episodes", type=int, default=20)
    args = p.parse_args()
    seeds, _ = episode_streams(0, args.episodes)
    print("| run | average | online | average - online |")
    print("|---|---:|---:|---:|")
    totals = []
    for run in args.runs:
        if not checkpoint_path(run).exists():
            continue
        avg = load_policy(run)
        online = load_checkpoint(checkpoint_path(run))["learner"]["online"]
        plain = dataclasses.replace(avg, learner={**avg.learner, "online": online})
        a, o = (float(score(x, seeds).deliveries.sum(axis=-1).mean()) for x in (avg, plain))
        totals.append((a, o))
        print(f"| {run.name} | {a:.2f} | {o:.2f} | {a - o:+.2f} |")
    n = len(totals)
    if n:
        ma, mo = sum(a for a, _ in totals) / n, sum(o for _, o in totals) / n
        k_a, k_o = sum(a >= 15 for a, _ in totals), sum(o >= 15 for _, o in totals)
        print(
            f"| mean ({n} runs; >= 15: {k_a}/{n} vs {k_o}/{n}) | {ma:.2f} | {mo:.2f} |"
            f" {ma - mo:+.2f} |"
        )


if __name__ == "__main__":
    main()
