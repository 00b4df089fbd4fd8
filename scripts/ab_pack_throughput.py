"""Interleaved A/B of training throughput: `wmarl bench train`'s pack (`pack_throughput`: a pack
of R runs, updates from the first timed step, no evaluation) for each config in turn, N rounds,
medians. Run two at once (one per core, e.g. with --rotate 0 and 1) to time configs as a grid's
two packs run; interleaving keeps a drifting host out of the ratios.

    python scripts/ab_pack_throughput.py "algo=ddqn_plus" "algo=ddqn_plus algo.hidden=[128,64]"
"""

from __future__ import annotations

import argparse
import statistics

import torch

from warehouse_marl.bench.train import pack_throughput


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("configs", nargs="+", help="one quoted, space-separated override list each")
    p.add_argument("--pack", type=int, default=10)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--warmup", type=int, default=400)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--rotate", type=int, default=0, help="start the rounds at this config")
    args = p.parse_args()
    torch.set_num_threads(1)
    order = args.configs[args.rotate :] + args.configs[: args.rotate]
    rates: dict[str, list[float]] = {c: [] for c in args.configs}
    for i in range(args.rounds):
        for c in order:
            rates[c].append(pack_throughput(c.split(), args.pack, args.steps, args.warmup))
            print(f"round {i}: {c}: {rates[c][-1]:,.0f} env-steps/s", flush=True)
    base = statistics.median(rates[args.configs[0]])
    for c in args.configs:
        m = statistics.median(rates[c])
        print(f"median {m:,.0f} env-steps/s ({m / base:.2f}x the first, time {base / m:.2f}x): {c}")


if __name__ == "__main__":
    main()
