"""`wmarl reproduce`: the paper's grid end to end: sweep -> scripted baseline -> figures -> report.

    wmarl reproduce              paper scale (conf/train/paper.yaml: 20 runs x 1M) -> results/paper
    wmarl reproduce --demo       the same pipeline at demo scale (a few minutes)  -> results/demo
    wmarl reproduce --plus       the same grid with the tuned presets (algo=dqn_plus,ddqn_plus,
                                 reward=sparse,dual; docs/learning.md) -> results/paper-plus
                                 (--demo: results/demo-plus), its report setting each claim's
                                 verdict beside the paper-faithful sweep's
    wmarl reproduce --from results/<grid>
                                 exactly the runs of a grid, from each run's config.yaml (every
                                 resolved value; keys added since read at their defaults), under
                                 their own names -> the grid itself (done runs skipped) or
                                 --results-dir / --name
    wmarl reproduce -- seed=5,6  extra Hydra overrides for the sweep
    wmarl reproduce ... --cfg job
                                 the planned runs ("N runs, N done before") and their configs;
                                 trains nothing

Re-running after an interruption resumes: finished runs are skipped, the others continue from their
last checkpoint, and the figures and report are rebuilt from all result files. Runs are packed as
`wmarl sweep` packs them (`sweep.pack_size`, `--jobs`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from warehouse_marl.train.record import (  # wmarl sweep's too
    done_runs,
    hardware,
    record_sweep,
    stop_reason,
)

TARGET_EPISODES = 20  # greedy episodes per run in targets.md (`wmarl plot --targets`'s default)
# what --plus sweeps instead of the paper's {dqn, ddqn} x {sparse, dual}
PLUS_AXES = ("algo=dqn_plus,ddqn_plus", "reward=sparse,dual")


# what `--from` accepts besides its runs' recorded values: keys that never change a run's numbers
FROM_KEYS = ("sweep.pack_size", "train.progress", "train.log_every_s", "train.tensorboard")
FROM_KEYS += ("train.torch_threads",)
_HYDRA = ("hydra/", "hydra.", "+hydra")


class ReproduceError(ValueError):
    """A `wmarl reproduce` invocation that cannot be carried out (one line, exit 2)."""


def from_planner(grid: Path):
    """`wmarl sweep`'s planning step for the runs recorded under ``grid``: each run's overrides
    compose its config.yaml (`sweep.recorded_overrides`) and keep its directory name (`run=`);
    the plan then goes to the packs as a sweep's does (`sweep.plan`). Refuses a run whose
    recorded config today's configs cannot compose."""

    def plan(argv: list[str]) -> tuple[list[str], list]:
        from hydra import initialize_config_module
        from hydra.core.global_hydra import GlobalHydra

        from warehouse_marl.config import compose_checked, config_diff
        from warehouse_marl.train.app import launch_argv, split_argv
        from warehouse_marl.train.build import check_run_config
        from warehouse_marl.train.sweep import GROUPS, plan_runs, recorded_overrides, recorded_runs

        flags, overrides = split_argv(argv)
        recorded = recorded_runs(grid)
        presets: dict[tuple[str, ...], object] = {}

        def preset(choices: list[str]):
            if tuple(choices) not in presets:
                presets[tuple(choices)] = compose_checked(choices)
            return presets[tuple(choices)]

        base = [o for o in overrides if not o.startswith(_HYDRA)]
        with initialize_config_module("warehouse_marl.conf", version_base="1.3"):
            loader = GlobalHydra.instance().config_loader()
            options = {g: loader.get_group_options(g) for g in GROUPS}
            runs = []
            for name, cfg in recorded:
                try:
                    runs.append([*recorded_overrides(cfg, options, preset), f"run={name}"])
                except ValueError as e:
                    raise ReproduceError(f"{grid / name / 'config.yaml'}: {e}") from None
            cfgs = plan_runs(base, runs, set(), compose_checked)
            size = int(compose_checked(base).sweep.pack_size)
        for (name, rec), cfg in zip(recorded, cfgs, strict=True):
            diff = config_diff(rec, cfg)
            if diff:  # a value the overrides could not give back
                raise ReproduceError(f"{grid / name}: not re-made exactly ({'; '.join(diff)})")
            check_run_config(cfg)
        return launch_argv(flags, overrides, runs, set(), cfgs, size)

    return plan


def _check_from(args: argparse.Namespace) -> None:
    if args.plus or args.demo:
        raise ReproduceError("--from re-makes a grid's recorded runs: drop --plus / --demo")
    for o in args.overrides:
        key = o.split("=", 1)[0].lstrip("+~")
        if not o.startswith(_HYDRA) and key not in FROM_KEYS:
            raise ReproduceError(
                f"--from re-makes the recorded configs: {o} would change them (only "
                f"{', '.join(FROM_KEYS)} and hydra options may be given)"
            )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="wmarl reproduce", description=__doc__.split("\n")[0])
    p.add_argument("--demo", action="store_true", help="demo scale (train=demo, results/demo)")
    p.add_argument(
        "--name", default=None, help="results/<name> (default: paper, demo, or the --from grid's)"
    )
    p.add_argument(
        "--results-dir",
        default=None,
        help="parent of <name> (default: results, or the --from grid's parent)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="packs trained in parallel with Hydra's joblib launcher (default 1)",
    )
    p.add_argument(
        "--plus",
        action="store_true",
        help=f"the tuned presets' grid ({' '.join(PLUS_AXES)}) -> results/<scale>-plus",
    )
    p.add_argument(
        "--from",
        dest="from_",
        metavar="GRID",
        type=Path,
        default=None,
        help="re-make exactly the runs under GRID (results/<grid>) from their config.yaml files",
    )
    p.add_argument(
        "--cfg",
        choices=("job", "hydra", "all"),
        default=None,
        help="print the planned runs and their configs; train nothing",
    )
    p.add_argument("overrides", nargs="*", help="extra Hydra overrides for the sweep")
    return p


def _record(
    sweep_dir: Path, command: str, wall: float, jobs: int, before, stopped: str | None = None
) -> None:
    """This invocation into sweep.json: the runs it finished, and why it stopped if it did."""
    trained = len(done_runs(sweep_dir) - before)
    record_sweep(sweep_dir, command, wall, hardware(), jobs, trained, len(before), stopped)


def _finish(
    sweep_dir: Path, scale: str, versus: list[Path], command: str, wall: float, jobs: int, before
) -> int:
    """After the sweep: the planner baseline, sweep.json, then figures and report.md."""
    from warehouse_marl.analysis.baseline import write_baseline  # wmarl plot's too
    from warehouse_marl.config import load_run_config

    runs = sorted(d for d in sweep_dir.iterdir() if (d / "config.yaml").exists())
    if not runs:
        print(f"wmarl reproduce: no runs found under {sweep_dir}", file=sys.stderr)
        return 2
    cfg = load_run_config(runs[0] / "config.yaml")
    env = cfg.env
    base = write_baseline(
        sweep_dir, env.layout, int(env.n_agents), int(env.max_steps), env.request_queue_size
    )
    print(f"baseline: BFS planner delivers {base['deliveries_per_episode']:.2f} pods per episode")
    _record(sweep_dir, command, wall, jobs, before)
    from warehouse_marl.analysis import AnalysisError
    from warehouse_marl.analysis.cli import write_targets
    from warehouse_marl.analysis.report import analyse, write_report

    versus = [v for v in versus if v.is_dir() and v.resolve() != sweep_dir.resolve()]
    try:  # the report reads command, wall time and hardware from sweep.json
        result = analyse(sweep_dir, progress=print, versus=versus)
        out = write_report(sweep_dir, sweep_dir / "report.md", analysis=result, progress=print)
        print(f"targets: {write_targets(result.summary, sweep_dir, TARGET_EPISODES)}")
    except AnalysisError as e:
        print(f"wmarl reproduce: error: {e}", file=sys.stderr)
        return 2
    print(f"report: {out}")
    print(
        f"next: wmarl plot {sweep_dir} (figures again) | wmarl render {runs[0]} (a GIF) | "
        f"wmarl train train={scale} seed=5 (one more run)"
    )
    return 0


def _from_scale(grid: Path) -> tuple[str, bool]:
    """The train preset of a grid's first run and whether it used a tuned (`*_plus`) preset."""
    from warehouse_marl.train.sweep import recorded_runs

    recorded = recorded_runs(grid)
    plus = any(str(c.algo.name).endswith("_plus") for _, c in recorded)
    return str(recorded[0][1].train.name), plus


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.from_ is not None:
            _check_from(args)
            scale, plus = _from_scale(args.from_)
            results_dir = Path(args.results_dir or args.from_.parent)
            name = args.name or args.from_.name
            overrides = [f"name={name}", f"results_dir={results_dir}", *args.overrides]
            planner = from_planner(args.from_)
        else:
            scale, plus = ("demo" if args.demo else "paper"), args.plus
            results_dir = Path(args.results_dir or "results")
            name = args.name or (f"{scale}-plus" if plus else scale)
            overrides = [f"train={scale}", f"name={name}", f"results_dir={results_dir}"]
            overrides += [*(PLUS_AXES if plus else ()), *args.overrides]
            planner = None
    except ValueError as e:
        print(f"wmarl reproduce: error: {e}", file=sys.stderr)
        return 2
    if args.jobs > 1:
        overrides += ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}"]
    from warehouse_marl.train.app import sweep_main

    if args.cfg:
        return sweep_main([*overrides, "--cfg", args.cfg], planner=planner)
    sweep_dir = results_dir / name
    before = done_runs(sweep_dir)
    t0 = time.perf_counter()
    command = "wmarl reproduce " + " ".join(argv if argv is not None else sys.argv[2:])
    try:
        code = sweep_main(overrides, planner=planner, record=None)  # recorded in _finish
    except KeyboardInterrupt as e:  # stopped by a signal: recorded, so its time is counted
        if sweep_dir.is_dir():
            wall = time.perf_counter() - t0
            _record(sweep_dir, command.strip(), wall, args.jobs, before, stop_reason(e))
        raise
    if code:
        return code
    wall = time.perf_counter() - t0
    # the --plus report compares with the paper-faithful sweep of the same scale, if it is there
    versus = [results_dir / scale] if plus else []
    return _finish(sweep_dir, scale, versus, command.strip(), wall, args.jobs, before)
