"""The learning targets (docs/learning.md) for every run of a sweep: greedy deliveries and collapse.

    python scripts/targets.py results/paper-plus-v2 [--episodes 20] [--out FILE.md]

Per run: greedy deliveries per episode (both robots) over `--episodes` episodes of its final
policy.pt (`wmarl eval`'s scoring, seed 0), the last point of its eval curve (eval.csv), the best
50-episode trailing mean of its training deliveries, the mean over its last 10% of training steps
and their ratio. Targets: greedy >= 15 (half the BFS planner's 30.4) in every run; last 10% >= 90%
of the best.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from warehouse_marl.train.eval_cli import episode_streams, score
from warehouse_marl.train.policy import load_policy
from warehouse_marl.train.results import atomic_write_text

GREEDY_TARGET, KEEP_TARGET, SMOOTH = 15.0, 0.9, 50


def run_row(run_dir: Path, episodes: int) -> dict:
    seeds, _ = episode_streams(0, episodes)
    scores = score(load_policy(run_dir), seeds)
    greedy = float(scores.deliveries.sum(axis=-1).mean())
    ep = pd.read_csv(run_dir / "episodes.csv")
    per = ep.groupby("episode").agg(step=("step", "max"), d=("deliveries", "sum"))
    best = float(per.d.rolling(SMOOTH, min_periods=SMOOTH).mean().max())
    last = float(per.d[per.step > 0.9 * per.step.max()].mean())
    ev = pd.read_csv(run_dir / "eval.csv").groupby("step").deliveries.sum()
    return {
        "run": run_dir.name,
        "greedy": greedy,
        "eval_last": float(ev.iloc[-1]),
        "eval_best": float(ev.max()),
        "train_best": best,
        "train_last10": last,
        "keep": last / best if best > 0 else float("nan"),
    }


def markdown(df: pd.DataFrame) -> list[str]:
    def cell(v) -> str:
        return f"{v:.2f}" if isinstance(v, float) else str(v)

    rows = [" | ".join(df.columns), " | ".join("---" for _ in df.columns)]
    rows += [" | ".join(cell(v) for v in r) for r in df.itertuples(index=False)]
    return [f"| {r} |" for r in rows]


def by_case(df: pd.DataFrame) -> pd.DataFrame:
    """Per case (the run name without its seed): the targets' counts on the targets' seeds 0-4
    and, where the sweep has more, on all its seeds."""
    parts = df.run.str.rsplit("-s", n=1)
    d = df.assign(case=parts.str[0], seed=parts.str[1].astype(int))
    rows = []
    for case, g in d.groupby("case", sort=True):
        sets = [("0-4", g[g.seed <= 4])]
        if (g.seed > 4).any():
            sets.append((f"all {len(g)}", g))
        for label, h in sets:
            rows.append(
                {
                    "case": case,
                    "seeds": label,
                    "greedy_mean": float(h.greedy.mean()),
                    "greedy_ok": f"{int(h.greedy_ok.sum())}/{len(h)}",
                    "keep_ok": f"{int(h.keep_ok.sum())}/{len(h)}",
                    "train_last10_mean": float(h.train_last10.mean()),
                }
            )
    return pd.DataFrame(rows)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("sweep", type=Path)
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    runs = sorted(d for d in args.sweep.iterdir() if (d / "policy.pt").exists())
    df = pd.DataFrame([run_row(d, args.episodes) for d in runs])
    df["greedy_ok"] = df.greedy >= GREEDY_TARGET
    df["keep_ok"] = df.keep >= KEEP_TARGET
    lines = [
        f"# Learning targets: {args.sweep.name}",
        "",
        f"`python scripts/targets.py {args.sweep} --episodes {args.episodes}`: greedy = mean "
        f"deliveries per episode (both robots) over {args.episodes} greedy episodes of the final "
        "policy.pt (seed 0); eval = eval.csv (5 greedy episodes per point); train best = best "
        f"{SMOOTH}-episode trailing mean of training deliveries; last 10% = mean over the last 10% "
        "of steps; keep = last 10% / best.",
        f"Targets: greedy >= {GREEDY_TARGET:g} in every run; keep >= {KEEP_TARGET:.0%}.",
        "",
        *markdown(df),
        "",
        f"greedy >= {GREEDY_TARGET:g}: {int(df.greedy_ok.sum())}/{len(df)} runs; "
        f"keep >= {KEEP_TARGET:.0%}: {int(df.keep_ok.sum())}/{len(df)} runs; median greedy "
        f"{df.greedy.median():.2f}, best {df.greedy.max():.2f}.",
        "",
        "By case (the targets are stated on seeds 0-4):",
        "",
        *markdown(by_case(df)),
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
