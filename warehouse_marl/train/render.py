"""`wmarl render <run_dir>`: a GIF of a run's trained greedy policy in its own layout."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from warehouse_marl.config import load_run_config
from warehouse_marl.sim.render import record_episode
from warehouse_marl.train.build import make_learner, make_sim
from warehouse_marl.train.checkpoint import checkpoint_path, load_checkpoint
from warehouse_marl.train.results import ResultsError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="wmarl render", description=__doc__.split("\n")[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("--out", type=Path, default=None, help="GIF path (default <run_dir>/policy.gif)")
    p.add_argument("--steps", type=int, default=None, help="steps (default: one episode)")
    p.add_argument("--seed", type=int, default=0, help="seed of the rendered episode")
    p.add_argument("--fps", type=float, default=8.0)
    args = p.parse_args(argv)
    cfg_path = args.run_dir / "config.yaml"
    ckpt_path = checkpoint_path(args.run_dir)
    if not cfg_path.exists() or not ckpt_path.exists():
        print(
            f"wmarl render: error: {args.run_dir} is not a run directory with a checkpoint "
            "(config.yaml and checkpoints/last.pt)",
            file=sys.stderr,
        )
        return 2
    cfg = load_run_config(cfg_path)
    try:
        ckpt = load_checkpoint(ckpt_path)
    except ResultsError as e:
        print(f"wmarl render: error: {e}", file=sys.stderr)
        return 2
    env = make_sim(cfg.env, 1, autoreset=False)
    learner = make_learner([cfg], env)
    learner.load_state_dict(ckpt["learner"])
    out = args.out or args.run_dir / "policy.gif"
    steps = args.steps or int(cfg.env.max_steps)

    def policy(obs: np.ndarray) -> np.ndarray:
        return learner.act(obs)

    frames = record_episode(env, policy, out, steps=steps, seed=args.seed, fps=args.fps)
    print(f"wrote {out} ({len(frames)} frames, step {ckpt['step']} of {cfg.run})")
    return 0
