"""Where a pack's training step spends its time: wall time per phase of `rl_loop`, and the torch
operators of the learner's updates (docs/learning.md 5.0, the grid-time target).

    python scripts/profile_train.py [--pack 10] [--steps 2000] [--warmup 400] [overrides ...]

The pack is `wmarl bench train`'s (`bench.train.pack_throughput`: seeds 0..R-1, updates from the
first timed step, no evaluation), `algo=ddqn_plus` unless overridden. Phases are timed by wrapping
the pack's methods (learner.update includes its forward and backward passes and the Adam step;
replay.sample is apart); the operator table (torch.profiler, self CPU time; a second pass) covers
updates 200-500 and the acting steps between them. One torch thread, as a pack trains.
"""

from __future__ import annotations

import argparse
import collections
import time

import torch
from torch.profiler import ProfilerActivity, profile

import warehouse_marl.train.loop as loop
from warehouse_marl.bench.train import pack_throughput

PHASES = [
    ("learner", "update"),
    ("learner", "act"),
    ("sim", "step"),
    ("replay", "sample"),
    ("replay", "add"),
    ("rewards", "__call__"),
]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--pack", type=int, default=10)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--warmup", type=int, default=400)
    p.add_argument("overrides", nargs="*", default=["algo=ddqn_plus"])
    args = p.parse_args()
    torch.set_num_threads(1)
    spent: collections.Counter[str] = collections.Counter()
    prof = profile(activities=[ProfilerActivity.CPU])
    n_updates = [0]
    plain_loop = loop.rl_loop

    def timed(name: str, fn):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            out = fn(*a, **k)
            spent[name] += time.perf_counter() - t0
            return out

        return wrapper

    def profiled_update(fn):
        def wrapper(*a, **k):
            n_updates[0] += 1
            if n_updates[0] == 200:
                prof.__enter__()
            out = fn(*a, **k)
            if n_updates[0] == 500:
                prof.__exit__(None, None, None)
            return out

        return wrapper

    def timed_loop(pack, *a, **k):
        parts = {"learner": pack.learner, "sim": pack.sim, "replay": pack.replay}  # instances
        for obj, meth in PHASES:
            if obj == "rewards":  # a callable object: time its class's __call__
                cls = type(pack.rewards)
                cls.__call__ = timed("rewards", cls.__call__)
                continue
            target = parts[obj]
            setattr(target, meth, timed(f"{obj}.{meth}", getattr(target, meth)))
        t0 = time.perf_counter()
        plain_loop(pack, *a, **k)
        spent["rl_loop"] += time.perf_counter() - t0

    def profiled_loop(pack, *a, **k):
        pack.learner.update = profiled_update(pack.learner.update)
        plain_loop(pack, *a, **k)

    overrides = [*args.overrides, "train.eval_episodes=0"]
    loop.rl_loop = timed_loop  # first pass: phases (no profiler)
    rate = pack_throughput(overrides, args.pack, args.steps, args.warmup)
    loop.rl_loop = profiled_loop  # second pass: operators
    pack_throughput(overrides, args.pack, max(args.steps, 1200), args.warmup)
    T = args.steps + args.warmup
    total = spent.pop("rl_loop")
    print(f"pack of {args.pack}, {args.overrides}: {rate:,.0f} env-steps/s (timed part)\n")
    print(f"| phase ({T} steps, updates after {args.warmup}) | s | share | ms / step |")
    print("|---|---:|---:|---:|")
    for name, s in [*spent.most_common(), ("rest of rl_loop", total - sum(spent.values()))]:
        print(f"| {name} | {s:.2f} | {s / total:.0%} | {1e3 * s / T:.2f} |")
    print(f"| rl_loop | {total:.2f} | 100% | {1e3 * total / T:.2f} |\n")
    ops = sorted(prof.key_averages(), key=lambda e: -e.self_cpu_time_total)
    whole = sum(e.self_cpu_time_total for e in ops)
    print("| operator (updates 200-500 and acting between) | self CPU ms | share | calls |")
    print("|---|---:|---:|---:|")
    for e in ops[:10]:
        share = e.self_cpu_time_total / whole
        print(f"| {e.key} | {e.self_cpu_time_total / 1e3:.0f} | {share:.0%} | {e.count} |")
    mm = sum(e.self_cpu_time_total for e in ops if e.key in ("aten::baddbmm", "aten::bmm"))
    print(f"\nmatrix products (aten::baddbmm forward, aten::bmm backward): {mm / whole:.0%}")


if __name__ == "__main__":
    main()
