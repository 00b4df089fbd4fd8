"""`wmarl bench env`: simulator throughput, ours (B envs per step) against `rware` (one env).

Everything is measured in this process, interleaved repeat by repeat so that a machine busy with
other work slows both sides alike; the table reports medians. Throughput is env-steps per second
summed over the B envs, random actions, observations included (as an agent needs them), episodes of
500 steps with auto-reset. Run it on one core (`OMP_NUM_THREADS=1`; numpy's elementwise kernels are
single-threaded anyway).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from warehouse_marl.sim import VecWarehouse, get_layout
from warehouse_marl.sim.layout import NAMED_COLUMN_HEIGHT, NAMED_SIZES, Layout


def make_rware(layout: Layout, name: str, n_agents: int, max_steps: int = 500):
    """RWARE's env on the same map: its own generator for the named sizes, else a layout string."""
    from rware.warehouse import RewardType, Warehouse

    args = (n_agents, 0, 1, n_agents, None, max_steps, RewardType.INDIVIDUAL)
    if name in NAMED_SIZES:
        rows, cols = NAMED_SIZES[name]
        return Warehouse(cols, NAMED_COLUMN_HEIGHT, rows, *args)
    return Warehouse(3, 8, 1, *args, layout=layout.to_string())


def time_rware(env, n_agents: int, steps: int, seed: int) -> float:
    env.reset(seed=seed)
    acts = np.random.default_rng(seed).integers(0, 5, size=(steps, n_agents)).tolist()
    t0 = time.perf_counter()
    for a in acts:
        _, _, done, trunc, _ = env.step(a)
        if done or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def time_ours(env: VecWarehouse, steps: int, seed: int) -> float:
    env.reset(seed=seed)
    acts = np.random.default_rng(seed).integers(0, 5, size=(steps, env.n_envs, env.n_agents))
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    return steps * env.n_envs / (time.perf_counter() - t0)


def run(
    layouts: list[str],
    n_agents: int,
    env_steps: int,
    batch_sizes: list[int],
    seed: int,
    repeats: int,
    with_rware: bool = True,
) -> list[dict]:
    rows = []
    for name in layouts:
        layout = get_layout(name)
        ref = make_rware(layout, name, n_agents) if with_rware else None
        ours = {b: VecWarehouse(layout, n_agents, b) for b in batch_sizes}
        samples: dict[str, list[float]] = {"rware": []} | {f"B={b}": [] for b in batch_sizes}
        rware_steps = max(200, env_steps // 10)
        for r in range(repeats):
            if ref is not None:
                samples["rware"].append(time_rware(ref, n_agents, rware_steps, seed + r))
            for b in batch_sizes:
                steps = max(20, env_steps // b)
                samples[f"B={b}"].append(time_ours(ours[b], steps, seed + r))
        base = statistics.median(samples["rware"]) if ref is not None else None
        if base is not None:
            rows.append(dict(layout=name, agents=n_agents, impl="rware 2.0.0", B=1, sps=base))
        for b in batch_sizes:
            rows.append(
                dict(
                    layout=name,
                    agents=n_agents,
                    impl="wmarl VecWarehouse",
                    B=b,
                    sps=statistics.median(samples[f"B={b}"]),
                )
            )
        for row in rows:
            if row["layout"] == name:
                row["ratio"] = None if base is None else row["sps"] / base
    return rows


def markdown(rows: list[dict]) -> str:
    out = [
        "| layout | agents | simulator | B | env-steps/s | x rware |",
        "|---|---:|---|---:|---:|---:|",
    ]
    for r in rows:
        ratio = "-" if r.get("ratio") is None else f"{r['ratio']:.1f}x"
        out.append(
            f"| {r['layout']} | {r['agents']} | {r['impl']} | {r['B']} "
            f"| {r['sps']:,.0f} | {ratio} |"
        )
    return "\n".join(out)


def _ints(text: str) -> list[int]:
    return [int(v) for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="wmarl bench env", description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", default="tiny,paper", help="comma-separated layout names")
    ap.add_argument("--agents", type=int, default=2)
    ap.add_argument(
        "--steps",
        type=int,
        default=20000,
        help="env-steps per measurement of ours (divided by B; rware runs a tenth of it)",
    )
    ap.add_argument("--batch-sizes", default="1,16,256", help="comma-separated B values")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3, help="measurements per row (median)")
    ap.add_argument("--no-rware", action="store_true", help="skip the rware baseline")
    args = ap.parse_args(argv)
    with_rware = not args.no_rware
    if with_rware:
        try:
            import rware.warehouse  # noqa: F401
        except ImportError:
            print("rware is not installed (pip install rware==2.0.0): no baseline column")
            with_rware = False
    rows = run(
        [s.strip() for s in args.layouts.split(",") if s.strip()],
        args.agents,
        args.steps,
        _ints(args.batch_sizes),
        args.seed,
        max(1, args.repeats),
        with_rware,
    )
    print(
        f"# wmarl bench env (python {platform.python_version()}, numpy {np.__version__}, "
        f"{platform.machine()}; medians of {max(1, args.repeats)})\n"
    )
    print(markdown(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
