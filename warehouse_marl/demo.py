"""`wmarl demo`: the warehouse in a minute, no training: scripted robots against random robots.

Shows the simulator, the paper layout and how sparse its reward is: a random team almost never
delivers a pod in 500 steps, while the BFS path planner (the classical baseline learned policies are
compared with) delivers steadily.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from warehouse_marl.sim import VecWarehouse, get_layout
from warehouse_marl.sim.planner import BFSPlanner


def _episodes(env: VecWarehouse, policy, steps: int) -> np.ndarray:
    """Deliveries per env over one episode of `steps` steps (all robots summed)."""
    total = np.zeros(env.n_envs, dtype=np.int64)
    for _ in range(steps):
        _, _, _, _, info = env.step(policy())
        total += info["deliveries"].sum(axis=1)
    return total


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="wmarl demo", description=__doc__.split("\n")[0])
    p.add_argument("--layout", default="paper", help="paper, paper-compact, tiny, small, ...")
    p.add_argument("--agents", type=int, default=2)
    p.add_argument("--episodes", type=int, default=8, help="episodes per policy (run side by side)")
    p.add_argument("--steps", type=int, default=500, help="episode length")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--gif", default=None, help="also write the planner's first episode as a GIF")
    args = p.parse_args(argv)
    try:
        layout = get_layout(args.layout)
        kw = dict(n_envs=args.episodes, max_steps=args.steps, autoreset=False)
        env = VecWarehouse(layout, args.agents, **kw)
    except ValueError as e:
        print(f"wmarl demo: error: {e}")
        return 2
    print(
        f"layout {args.layout!r}: {layout.width} x {layout.height}, {layout.n_shelves} pods, "
        f"{len(layout.goals)} goal(s), {args.agents} robots, {args.steps} steps per episode\n"
    )
    rng = np.random.default_rng(args.seed)
    env.reset(seed=args.seed)
    t0 = time.perf_counter()
    rand = _episodes(env, lambda: rng.integers(0, 5, size=(env.n_envs, env.n_agents)), args.steps)
    env.reset(seed=args.seed)
    planner = BFSPlanner(env, seed=args.seed)
    bfs = _episodes(env, planner.act, args.steps)
    dt = time.perf_counter() - t0
    print("| policy | deliveries per episode (mean) | per episode |")
    print("|---|---:|---|")
    print(f"| random | {rand.mean():.2f} | {' '.join(map(str, rand))} |")
    print(f"| BFS planner | {bfs.mean():.2f} | {' '.join(map(str, bfs))} |")
    print(f"\n{2 * args.episodes * args.steps} env steps in {dt:.1f} s")
    if args.gif:
        from warehouse_marl.sim.render import record_episode

        one = VecWarehouse(layout, args.agents, n_envs=1, max_steps=args.steps, autoreset=False)
        pl = BFSPlanner(one, seed=args.seed)
        record_episode(one, lambda obs: pl.act(), args.gif, steps=args.steps, seed=args.seed)
        print(f"wrote {args.gif}")
    print("\nnext: `wmarl train train=demo seed=5` trains IQL here; `make test` runs the tests")
    return 0
