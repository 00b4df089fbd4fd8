"""`wmarl reproduce`: the paper's grid end to end: sweep -> scripted baseline -> figures -> report.

    wmarl reproduce              paper scale (conf/train/paper.yaml: 20 runs x 1M) -> results/paper
    wmarl reproduce --demo       the same pipeline at demo scale (a few minutes)  -> results/demo
    wmarl reproduce --plus       the same grid with the tuned learners (algo=dqn_plus,ddqn_plus,
                                 docs/learning.md) and the dual tables re-chosen for them
                                 (reward=sparse,dual) -> results/paper-plus-v11, its report
                                 setting each claim's verdict beside the paper-faithful sweep's
    wmarl reproduce -- seed=5,6  extra Hydra overrides for the sweep

Re-running after an interruption resumes: finished runs are skipped, the others continue from their
last checkpoint, and the figures and report are rebuilt from all result files.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

# the tuned grid's directory suffix, which counts grids, not preset versions: results/paper-plus
# holds v1 of the presets (eps_end 0.05, no lr annealing), results/paper-plus-v2 v2 (no Boltzmann
# exploration; the runs' config.yaml record every value), results/paper-plus-v3 v3 (an update every
# 4 steps, not 2), results/paper-plus-v4 v4 with the shipped dual tables (reward=dual),
# results/paper-plus-v5 v4 with the dual tables re-chosen for it (reward=dual_plus),
# results/paper-plus-v6 v5 (v4 + a 128x128 network + the target copied every 500 steps) with the
# same dual_plus, results/paper-plus-v7 v6 (v5 + a replay memory of the last 50k steps),
# results/paper-plus-v8 v7 (v6 with an update every 4 steps and the target copied every 250) with
# dual_plus, results/paper-plus-v9 v7 with the shipped dual tables, re-chosen for v7 in round 38
# (docs/learning.md 3.4), results/paper-plus-v10 the same on seeds 0-9, results/paper-plus-v11 v8
# (conf/algo/dqn_plus.yaml now: v7 + greedy evaluation with averaged weights, round 44) and
# results/paper-plus-v12 v8 on seeds 0-9
PLUS_NAME = "plus-v11"
# what --plus sweeps instead of the paper's {dqn, ddqn} x {sparse, dual}
PLUS_AXES = ("algo=dqn_plus,ddqn_plus", "reward=sparse,dual")


def hardware() -> str:
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=5).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                cpu = line.split(":", 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return (
        f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, torch {torch.__version__} "
        f"({torch.get_num_threads()} threads available)"
    )


def write_baseline(sweep_dir: Path, layout: str, n_agents: int, max_steps: int) -> dict:
    """The scripted BFS planner's deliveries per episode, the reference line of the figures."""
    from warehouse_marl.sim.planner import planner_deliveries
    from warehouse_marl.train.results import atomic_write_json

    episodes = 20
    value = planner_deliveries(layout, n_agents, episodes=episodes, seed=20221, max_steps=max_steps)
    out = {
        "layout": layout,
        "policy": "bfs",
        "deliveries_per_episode": value,
        "episodes": episodes,
        "episode_length": max_steps,
        "n_agents": n_agents,
    }
    atomic_write_json(sweep_dir / "baseline.json", out)
    return out


def done_runs(sweep_dir: Path) -> set[str]:
    """The run directories under ``sweep_dir`` whose summary.json says done."""
    from warehouse_marl.train.checkpoint import read_summary

    if not sweep_dir.is_dir():
        return set()
    return {d.name for d in sweep_dir.iterdir() if read_summary(d).get("status") == "done"}


def record_sweep(
    sweep_dir: Path,
    command: str,
    wall_s: float,
    hw: str,
    jobs: int,
    trained: int | None = None,
    done_before: int | None = None,
) -> dict:
    """Append this invocation to ``sweep.json`` (what `wmarl plot --report` reports): with
    ``trained`` (runs it finished) and ``done_before`` (runs done when it started), so that a
    wall time of an invocation that trained part of the sweep says so."""
    from warehouse_marl.train.results import atomic_write_json

    path = sweep_dir / "sweep.json"
    rec = json.loads(path.read_text()) if path.is_file() else {}
    inv: dict = {"command": command, "wall_s": round(wall_s, 1), "hardware": hw, "jobs": jobs}
    if trained is not None:
        inv |= {"runs_trained": trained, "runs_done_before": done_before or 0}
    rec.setdefault("invocations", []).append(inv)
    atomic_write_json(path, rec)
    return rec


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="wmarl reproduce", description=__doc__.split("\n")[0])
    p.add_argument("--demo", action="store_true", help="demo scale (train=demo, results/demo)")
    p.add_argument("--name", default=None, help="results/<name> (default: paper or demo)")
    p.add_argument("--results-dir", default="results", help="parent of <name> (default results)")
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="packs trained in parallel with Hydra's joblib launcher (default 1)",
    )
    p.add_argument(
        "--plus",
        action="store_true",
        help=f"the tuned learners' grid ({' '.join(PLUS_AXES)}) -> results/<scale>-{PLUS_NAME}",
    )
    p.add_argument("overrides", nargs="*", help="extra Hydra overrides for the sweep")
    args = p.parse_args(argv)
    scale = "demo" if args.demo else "paper"
    name = args.name or (f"{scale}-{PLUS_NAME}" if args.plus else scale)
    # the --plus report compares with the paper-faithful sweep of the same scale, if it is there
    versus = [Path(args.results_dir) / scale] if args.plus else []
    versus = [v for v in versus if v.is_dir() and v.name != name]
    from warehouse_marl.config import load_run_config
    from warehouse_marl.train.app import sweep_main

    overrides = [
        f"train={scale}",
        f"name={name}",
        f"results_dir={args.results_dir}",
        *(PLUS_AXES if args.plus else ()),
        *args.overrides,
    ]
    if args.jobs > 1:
        overrides += ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}"]
    sweep_dir = Path(args.results_dir) / name
    before = done_runs(sweep_dir)
    t0 = time.perf_counter()
    code = sweep_main(overrides)
    if code:
        return code
    wall = time.perf_counter() - t0
    runs = sorted(d for d in sweep_dir.iterdir() if (d / "config.yaml").exists())
    if not runs:
        print(f"wmarl reproduce: no runs found under {sweep_dir}", file=sys.stderr)
        return 2
    cfg = load_run_config(runs[0] / "config.yaml")
    base = write_baseline(sweep_dir, cfg.env.layout, int(cfg.env.n_agents), int(cfg.env.max_steps))
    print(f"baseline: BFS planner delivers {base['deliveries_per_episode']:.2f} pods per episode")
    command = "wmarl reproduce " + " ".join(argv if argv is not None else sys.argv[2:])
    trained = len(done_runs(sweep_dir) - before)
    record_sweep(sweep_dir, command.strip(), wall, hardware(), args.jobs, trained, len(before))
    from warehouse_marl.analysis import AnalysisError
    from warehouse_marl.analysis.report import analyse, write_report

    try:  # the report reads command, wall time and hardware from sweep.json
        result = analyse(sweep_dir, progress=print, versus=versus)
        out = write_report(sweep_dir, sweep_dir / "report.md", analysis=result, progress=print)
    except AnalysisError as e:
        print(f"wmarl reproduce: error: {e}", file=sys.stderr)
        return 2
    print(f"report: {out}")
    print(
        f"next: wmarl plot {sweep_dir} (figures again) | wmarl render {runs[0]} (a GIF) | "
        f"wmarl train train={scale} seed=5 (one more run)"
    )
    return 0
