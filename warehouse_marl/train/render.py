"""`wmarl render <run_dir>`: a GIF of a run's trained greedy policy in its own layout.

Reads only `<run_dir>/policy.pt` (train/policy.py), so it works on a copied or cloned run
directory without its checkpoints.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from warehouse_marl.sim.render import record_episode
from warehouse_marl.train.policy import PolicyError, load_policy


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="wmarl render", description=__doc__.split("\n")[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=Path, default=None, help="GIF path (default <run_dir>/policy.gif)")
    p.add_argument("--steps", type=int, default=None, help="steps (default: one episode)")
    p.add_argument("--seed", type=int, default=0, help="seed of the rendered episode")
    p.add_argument("--fps", type=float, default=8.0)
    args = p.parse_args(argv)
    try:
        policy = load_policy(args.run_dir)
        learner = policy.make_learner()
    except PolicyError as e:
        print(f"wmarl render: error: {e}", file=sys.stderr)
        return 2
    env = policy.make_sim(1, autoreset=False)
    out = args.out or policy.path.parent / "policy.gif"
    steps = args.steps or int(policy.cfg.env.max_steps)

    def act(obs: np.ndarray) -> np.ndarray:
        return learner.act(obs)

    frames = record_episode(env, act, out, steps=steps, seed=args.seed, fps=args.fps)
    print(f"wrote {out} ({len(frames)} frames, step {policy.step} of {policy.run})")
    return 0
