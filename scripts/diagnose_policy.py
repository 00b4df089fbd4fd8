"""What does a trained greedy policy do? Loads a run's checkpoint and plays greedy episodes.

    python scripts/diagnose_policy.py results/tune/r1a/plus-s100 [--episodes 5] [--epsilon 0]

Prints per robot: the action histogram, the share of steps on which nothing about the robot changed
(a fixed point: NOOP, a TOGGLE with no effect, FORWARD into a wall or a blocked cell), the longest
run of such steps, how often it carried a shelf and how often a shelf that is not requested (one
it has delivered, or picked by mistake: only putting it down on a free slot leads to another
delivery), its deliveries, and the Q-value gap between the best and the second-best action (small
gaps: the greedy choice is a near tie).

`--loops` instead plays greedy episodes one by one and reports, per episode, its deliveries and
whether it fell into an exact loop: the joint state (robots, shelves, requests and the whole
observation, so with `env.obs_time` never) seen before in the episode, after which a deterministic
policy in a deterministic simulator repeats the same cycle to the episode's end; with the step
it closed, its period, and how many episodes end 100 or more steps after their last delivery
(stalled: comparable with and without the step count).

    python scripts/diagnose_policy.py RUN_DIR [RUN_DIR ...] --loops --episodes 10

`--mean-of K` (with `--loops`) plays, for each run i, the argmax of the mean Q of runs i, i+1, ...,
i+K-1 (cyclically in the order given): a post-hoc ensemble of runs trained apart, the test of
whether averaging independent learners' Q-values breaks their loops (docs/learning.md 1.1).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

ACTIONS = ("NOOP", "FORWARD", "LEFT", "RIGHT", "TOGGLE")


def load(run_dir: Path, online: bool = False):
    """The run's policy.pt (or, for runs written before policy files, checkpoints/last.pt).
    `online`: the online weights of last.pt in place of policy.pt's (which, with algo.eval_ema,
    are their average)."""
    from warehouse_marl.train.checkpoint import online_policy
    from warehouse_marl.train.policy import load_policy, policy_path

    if policy_path(run_dir).exists():
        pol = online_policy(run_dir) if online else load_policy(run_dir)
        return pol.cfg, pol.make_sim(1), pol.make_learner(1), pol.step
    from warehouse_marl.config import load_run_config
    from warehouse_marl.train.build import make_learner, make_sim

    cfg = load_run_config(run_dir / "config.yaml")  # with the keys added since, at their defaults
    ckpt = torch.load(run_dir / "checkpoints" / "last.pt", map_location="cpu", weights_only=False)
    env = make_sim(cfg.env, 1)
    learner = make_learner([cfg], env, torch.device("cpu"))
    learner.load_state_dict(ckpt["learner"])
    return cfg, env, learner, int(ckpt["step"])


STALL = 100  # an episode "stalled": its last this many steps delivered nothing


def loops(
    run_dirs: list[Path], episodes: int, seed: int, online: bool = False
) -> list[tuple[int, int | None, int | None, int]]:
    """Per greedy episode of the argmax of the runs' mean Q (one run: its own greedy policy):
    (deliveries, step the loop closed, its period, steps since the last delivery at the end);
    loop step and period None where no state repeated."""
    loaded = [load(r, online) for r in run_dirs]
    env, learners = loaded[0][1], [x[2] for x in loaded]
    obs = env.reset(seed=[seed])
    out: list[tuple[int, int | None, int | None, int]] = []
    seen: dict[str, int] = {}
    t = d = since = 0
    closed: tuple[int, int] | None = None
    while len(out) < episodes:
        w = env.state_dict(0)
        key = json.dumps([w["agents"], w["shelves"], w["requests"], obs.tolist()], default=str)
        if closed is None and key in seen:
            closed = (t, t - seen[key])
        seen.setdefault(key, t)
        q = [learner.q_values(obs)[0].numpy() for learner in learners]
        act = np.mean(q, axis=0).argmax(-1)[None]  # the mean of one run's Q is that Q, exactly
        obs, _, _, _, info = env.step(act)
        got = int(info["deliveries"][0].sum())
        d, since, t = d + got, 0 if got else since + 1, t + 1
        if info["done"][0]:
            for learner in learners:
                learner.end_episodes(info["done"])
            out.append((d, *(closed or (None, None)), since))
            seen, t, d, since, closed = {}, 0, 0, 0, None
    return out


def print_loops(
    run_dirs: list[Path], episodes: int, seed: int, mean_of: int = 1, online: bool = False
) -> None:
    looped, free, stalled = [], [], []
    for i in range(len(run_dirs)):
        group = [run_dirs[(i + j) % len(run_dirs)] for j in range(mean_of)]
        eps = loops(group, episodes, seed, online)
        name = " + ".join(map(str, group))
        print(f"{name}: {', '.join(str(e[0]) + ('L' if e[1] is not None else '') for e in eps)}")
        for d, at, period, since in eps:
            (looped if at is not None else free).append((d, at, period))
            stalled.append(since >= STALL)
    n = len(looped) + len(free)

    def mean(xs: list) -> float:
        return sum(xs) / len(xs)

    line = f"{n} greedy episodes (L: an exact loop): {len(looped)} loop ({len(looped) / n:.0%})"
    if looped:
        line += (
            f", delivering {mean([x[0] for x in looped]):.2f} per episode (the loop closed at "
            f"step {mean([x[1] for x in looped]):.0f} on average; period 1 in "
            f"{sum(x[2] == 1 for x in looped)})"
        )
    if free:
        line += f"; the other {len(free)} deliver {mean([x[0] for x in free]):.2f}"
    print(
        f"{line}; all {mean([x[0] for x in looped + free]):.2f}; {sum(stalled)} "
        f"({sum(stalled) / n:.0%}) end {STALL}+ steps after their last delivery"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run_dir", type=Path, nargs="+")
    p.add_argument("--loops", action="store_true", help="per-episode loops (module docstring)")
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--epsilon", type=float, default=0.0)
    p.add_argument("--temperature", type=float, default=0.0, help="Boltzmann in place of argmax")
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--mean-of", type=int, default=1, help="--loops: argmax of K runs' mean Q")
    p.add_argument("--online", action="store_true", help="last.pt's online weights (eval_ema)")
    args = p.parse_args()
    if not 1 <= args.mean_of <= len(args.run_dir):
        p.error(f"--mean-of must be in 1..{len(args.run_dir)} (the runs given)")
    if args.loops:
        return print_loops(args.run_dir, args.episodes, args.seed, args.mean_of, args.online)
    if args.mean_of > 1:
        p.error("--mean-of needs --loops")
    if len(args.run_dir) > 1:
        p.error("one run_dir without --loops")
    args.run_dir = args.run_dir[0]
    from warehouse_marl.agents import select_actions

    cfg, env, learner, step = load(args.run_dir, args.online)
    N = env.n_agents
    rng = [np.random.default_rng(args.seed)]
    obs = env.reset(seed=[args.seed])
    counts = np.zeros((N, len(ACTIONS)), np.int64)
    still = np.zeros(N, np.int64)
    run_still = np.zeros(N, np.int64)
    longest = np.zeros(N, np.int64)
    carrying = np.zeros(N, np.int64)
    unrequested = np.zeros(N, np.int64)
    deliv = np.zeros(N, np.int64)
    gaps: list[np.ndarray] = []
    steps = done_eps = 0
    while done_eps < args.episodes:
        q = learner.q_values(obs)[0].numpy()  # [N, A]
        top2 = np.sort(q, -1)[:, -2:]
        gaps.append(top2[:, 1] - top2[:, 0])
        # from the same Q (a recurrent learner's q_values moves its state on: call it once)
        explore = args.epsilon > 0 or args.temperature > 0
        act = (
            select_actions(q[None], args.epsilon, rng, args.temperature)
            if explore
            else q.argmax(-1)[None]
        )
        before = obs.copy()
        world = env.state_dict(0)
        unrequested += [
            a["carrying"] is not None and a["carrying"] not in world["requests"]
            for a in world["agents"]
        ]
        obs, _, _, _, info = env.step(act)
        if info["done"].any():
            learner.end_episodes(info["done"])
        same = np.all(info["final_obs"][0, :, :8] == before[0, :, :8], axis=-1)  # own state
        counts[np.arange(N), act[0]] += 1
        still += same
        run_still = np.where(same, run_still + 1, 0)
        longest = np.maximum(longest, run_still)
        carrying += before[0, :, 2] > 0
        deliv += info["deliveries"][0]
        steps += 1
        if info["done"][0]:
            done_eps += 1
            run_still[:] = 0
    g = np.concatenate(gaps).reshape(-1, N)
    print(
        f"{args.run_dir} at step {step}: {args.episodes} episodes, epsilon {args.epsilon}, "
        f"temperature {args.temperature}"
    )
    for n in range(N):
        hist = ", ".join(f"{a} {c / steps:.0%}" for a, c in zip(ACTIONS, counts[n], strict=True))
        print(f"  robot {n}: {hist}")
        print(
            f"    own state unchanged on {still[n] / steps:.0%} of steps (longest run "
            f"{longest[n]}), carrying {carrying[n] / steps:.0%} (a shelf not requested "
            f"{unrequested[n] / steps:.0%}), deliveries/episode "
            f"{deliv[n] / args.episodes:.2f}, Q gap best-second median {np.median(g[:, n]):.4f}"
            f" (10% {np.quantile(g[:, n], 0.1):.4f})"
        )


if __name__ == "__main__":
    main()
