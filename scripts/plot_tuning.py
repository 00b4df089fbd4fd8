"""Figures for docs/learning.md from the tuning runs under results/tune (seeds >= 100 only).

    python scripts/plot_tuning.py OUT.png SWEEP/VARIANT [SWEEP/VARIANT ...] [--title T]

SWEEP may join several rounds with "+" (r10+r13a/r10_v2_sparse: one variant's seeds from both).

Left: training deliveries per episode (both robots, 50-episode trailing mean), one line per seed,
one colour per variant. Right: greedy evaluation deliveries per episode (eval.csv) at each
evaluation point, mean over the variant's seeds with the seeds as dots.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

ROOT = Path("results/tune")


def runs(spec: str) -> list[Path]:
    sweeps, variant = spec.split("/")
    return sorted(
        (
            p
            for s in sweeps.split("+")
            for p in (ROOT / s).glob(f"{variant}-s*")
            if (p / "episodes.csv").exists()
        ),
        key=lambda p: p.name,
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out", type=Path)
    p.add_argument("specs", nargs="+")
    p.add_argument("--title", default="")
    args = p.parse_args()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
    for c, spec in enumerate(args.specs):
        colour = f"C{c}"
        evals = []
        for i, d in enumerate(runs(spec)):
            ep = pd.read_csv(d / "episodes.csv")
            per = ep.groupby("episode").agg(step=("step", "max"), d=("deliveries", "sum"))
            ax.plot(
                per.step,
                per.d.rolling(50, min_periods=50).mean(),
                color=colour,
                lw=1,
                label=spec.split("/")[1] if i == 0 else None,
            )
            ev = pd.read_csv(d / "eval.csv").groupby("step").deliveries.sum()
            bx.plot(ev.index, ev.values, "o", color=colour, ms=2.5, alpha=0.5)
            evals.append(ev)
        if evals:
            mean = pd.concat(evals, axis=1).mean(axis=1)
            bx.plot(mean.index, mean.values, color=colour, lw=1.5, label=spec.split("/")[1])
    ax.set(
        xlabel="env steps",
        ylabel="deliveries / episode (training)",
        title="training (behaviour policy), 50-episode mean",
    )
    bx.set(
        xlabel="env steps",
        ylabel="deliveries / episode (greedy)",
        title="greedy evaluation (5 episodes / point)",
    )
    for a in (ax, bx):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    if args.title:
        fig.suptitle(args.title, fontsize=10)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110, metadata={"Software": None})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
