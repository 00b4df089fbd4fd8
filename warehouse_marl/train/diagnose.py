"""`wmarl diagnose RUN [RUN ...]`: what does a trained greedy policy do? Plays its policy.pt.

    wmarl diagnose results/paper-plus/dqn_plus-sparse-s0 [--episodes 5] [--epsilon 0]

Prints per robot: the action histogram, the share of steps on which nothing about the robot
changed (a fixed point: NOOP, a TOGGLE with no effect, FORWARD into a wall or a blocked cell),
the longest run of such steps, how often it carried a shelf and how often a shelf that is not
requested (one it has delivered, or picked by mistake: only putting it down on a free slot leads
to another delivery), its deliveries, and the Q-value gap between the best and the second-best
action (small gaps: the greedy choice is a near tie).

`--loops` instead plays greedy episodes one by one and reports, per episode, its deliveries and
whether it fell into an exact loop: the joint state (robots, shelves, requests and the whole
observation) seen before in the episode, after which a deterministic policy in a deterministic
simulator repeats the same cycle to the episode's end; with the step it closed, its period, and
how many episodes end 100 or more steps after their last delivery (stalled).

    wmarl diagnose RUN [RUN ...] --loops --episodes 10

`--mean-of K` (with `--loops`) plays, for each run i, the argmax of the mean Q of runs i, i+1,
..., i+K-1 (cyclically in the order given): a post-hoc ensemble of runs trained apart.
`--online` plays the online weights of checkpoints/last.pt in place of policy.pt's (which, with
`algo.eval_ema`, are their average). Reads only policy.pt (and, with --online, last.pt).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ACTIONS = ("NOOP", "FORWARD", "LEFT", "RIGHT", "TOGGLE")
STALL = 100  # an episode "stalled": its last this many steps delivered nothing


def load(run_dir: Path, online: bool = False):
    """(policy file, a simulator of one env, a learner of one run) of a run's policy.pt, or with
    `online` of the online weights of its last.pt."""
    from warehouse_marl.train.checkpoint import online_policy
    from warehouse_marl.train.policy import load_policy

    pol = online_policy(run_dir) if online else load_policy(run_dir)
    return pol, pol.make_sim(1), pol.make_learner(1)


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


def _mean(xs: list) -> float:
    return sum(xs) / len(xs)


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
    line = f"{n} greedy episodes (L: an exact loop): {len(looped)} loop ({len(looped) / n:.0%})"
    if looped:
        line += (
            f", delivering {_mean([x[0] for x in looped]):.2f} per episode (the loop closed at "
            f"step {_mean([x[1] for x in looped]):.0f} on average; period 1 in "
            f"{sum(x[2] == 1 for x in looped)})"
        )
    if free:
        line += f"; the other {len(free)} deliver {_mean([x[0] for x in free]):.2f}"
    print(
        f"{line}; all {_mean([x[0] for x in looped + free]):.2f}; {sum(stalled)} "
        f"({sum(stalled) / n:.0%}) end {STALL}+ steps after their last delivery"
    )


class Tally:
    """Per-robot counts over the played steps (the module docstring's first list)."""

    def __init__(self, n: int):
        self.n, self.steps = n, 0
        self.counts = np.zeros((n, len(ACTIONS)), np.int64)
        self.still, self.run_still, self.longest = (np.zeros(n, np.int64) for _ in range(3))
        self.carrying, self.unrequested, self.deliv = (np.zeros(n, np.int64) for _ in range(3))
        self.gaps: list[np.ndarray] = []

    def before(self, q: np.ndarray, world: dict) -> None:
        top2 = np.sort(q, -1)[:, -2:]
        self.gaps.append(top2[:, 1] - top2[:, 0])
        self.unrequested += [
            a["carrying"] is not None and a["carrying"] not in world["requests"]
            for a in world["agents"]
        ]

    def after(self, act: np.ndarray, before: np.ndarray, info: dict) -> None:
        same = np.all(info["final_obs"][0, :, :8] == before[0, :, :8], axis=-1)  # own state
        self.counts[np.arange(self.n), act[0]] += 1
        self.still += same
        self.run_still = np.where(same, self.run_still + 1, 0)
        self.longest = np.maximum(self.longest, self.run_still)
        self.carrying += before[0, :, 2] > 0
        self.deliv += info["deliveries"][0]
        self.steps += 1
        if info["done"][0]:
            self.run_still[:] = 0

    def lines(self, episodes: int) -> list[str]:
        g, steps, out = np.concatenate(self.gaps).reshape(-1, self.n), self.steps, []
        for n in range(self.n):
            shares = zip(ACTIONS, self.counts[n] / steps, strict=True)
            hist = ", ".join(f"{a} {c:.0%}" for a, c in shares)
            out.append(f"  robot {n}: {hist}")
            out.append(
                f"    own state unchanged on {self.still[n] / steps:.0%} of steps (longest run "
                f"{self.longest[n]}), carrying {self.carrying[n] / steps:.0%} (a shelf not "
                f"requested {self.unrequested[n] / steps:.0%}), deliveries/episode "
                f"{self.deliv[n] / episodes:.2f}, Q gap best-second median "
                f"{np.median(g[:, n]):.4f} (10% {np.quantile(g[:, n], 0.1):.4f})"
            )
        return out


def behaviour(run_dir: Path, args: argparse.Namespace) -> list[str]:
    """Play `args.episodes` episodes (greedy, or with `args.epsilon` / `args.temperature`) and
    describe each robot's behaviour."""
    from warehouse_marl.agents import select_actions

    pol, env, learner = load(run_dir, args.online)
    rng = [np.random.default_rng(args.seed)]
    obs = env.reset(seed=[args.seed])
    tally, done_eps = Tally(env.n_agents), 0
    while done_eps < args.episodes:
        q = learner.q_values(obs)[0].numpy()  # [N, A]
        tally.before(q, env.state_dict(0))
        explore = args.epsilon > 0 or args.temperature > 0
        if explore:  # from the same Q (q_values is called once per step)
            act = select_actions(q[None], args.epsilon, rng, args.temperature)
        else:
            act = q.argmax(-1)[None]
        before = obs.copy()
        obs, _, _, _, info = env.step(act)
        if info["done"].any():
            learner.end_episodes(info["done"])
        tally.after(act, before, info)
        done_eps += int(info["done"][0])
    head = (
        f"{run_dir} at step {pol.step}: {args.episodes} episodes, epsilon {args.epsilon}, "
        f"temperature {args.temperature}"
    )
    return [head, *tally.lines(args.episodes)]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        print(f"wmarl diagnose: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="wmarl diagnose", description=__doc__.split("\n")[0])
    p.add_argument("run_dir", type=Path, nargs="+", help="run directories holding policy.pt")
    p.add_argument("--loops", action="store_true", help="per-episode loops (see above)")
    p.add_argument("--episodes", type=int, default=5, help="episodes per run (default 5)")
    p.add_argument("--epsilon", type=float, default=0.0, help="exploration rate (default 0)")
    p.add_argument("--temperature", type=float, default=0.0, help="Boltzmann in place of argmax")
    p.add_argument("--seed", type=int, default=12345, help="simulator seed (default 12345)")
    p.add_argument("--mean-of", type=int, default=1, help="--loops: argmax of K runs' mean Q")
    p.add_argument("--online", action="store_true", help="last.pt's online weights (eval_ema)")
    p.epilog = "Options and output: see the module docstring of warehouse_marl/train/diagnose.py."
    return p


def _check(p: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    if args.episodes < 1:
        p.error(f"--episodes must be >= 1, got {args.episodes}")
    if not 0 <= args.epsilon <= 1 or args.temperature < 0:
        p.error("--epsilon must be in [0, 1] and --temperature >= 0")
    if not 1 <= args.mean_of <= len(args.run_dir):
        p.error(f"--mean-of must be in 1..{len(args.run_dir)} (the runs given)")
    if args.loops and (args.epsilon > 0 or args.temperature > 0):  # a loop needs the argmax
        p.error(
            "--loops plays greedy episodes (an exact loop needs the argmax): --epsilon and "
            "--temperature are for the behaviour report, without --loops"
        )
    if not args.loops and args.mean_of > 1:
        p.error("--mean-of needs --loops")
    if not args.loops and len(args.run_dir) > 1:
        p.error("one run directory without --loops")


def main(argv: list[str] | None = None) -> int:
    p = build_parser()
    try:
        args = p.parse_args(argv)
        _check(p, args)
    except SystemExit as e:
        return int(e.code or 0)
    from warehouse_marl.train.results import ResultsError

    try:
        if args.loops:
            print_loops(args.run_dir, args.episodes, args.seed, args.mean_of, args.online)
        else:
            print("\n".join(behaviour(args.run_dir[0], args)))
    except (ResultsError, OSError) as e:
        print(f"wmarl diagnose: error: {e}", file=sys.stderr)
        return 2
    return 0
