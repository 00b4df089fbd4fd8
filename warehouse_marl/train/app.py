"""`wmarl train` and `wmarl sweep`: command-line checks, sweep planning and the Hydra application.

`wmarl train ...` composes and checks the run's config (one line naming the key and exit 2 on bad
input, before anything is created), then runs the Hydra app: one run, a pack of one, named by
`sweep.run_name`. `wmarl train -m ...` is a sweep over the given axes only.
`wmarl sweep ...` plans the sweep (axes, names, packs: `train/sweep.py`), checks every run, leaves
out the runs already done (`run_status`: a finished run is never retrained, nor packed), then
becomes a Hydra multirun over `pack=0..P-1` of the runs left: every launcher job decodes the same
plan (`sweep.plan`, the runs left) and trains pack number `pack`. Nothing left: no launch.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from warehouse_marl.config import (
    compose_checked,
    compose_config,
    config_warnings,
    register_configs,
)
from warehouse_marl.train.build import check_run_config
from warehouse_marl.train.checkpoint import run_status
from warehouse_marl.train.results import check_writable
from warehouse_marl.train.sweep import (
    cut_packs,
    decode_plan,
    encode_plan,
    name_run,
    plan_packs,
    plan_runs,
    split_cli_overrides,
    sweep_runs,
)

register_configs()

USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, RuntimeError, OSError)
# Hydra flags that take a value (`--cfg job`, `-cn other`)
_VALUE_FLAGS = ("--cfg", "-c", "--package", "-p", "--config-path", "-cp", "--config-name", "-cn")
_VALUE_FLAGS += ("--config-dir", "-cd", "--experimental-rerun")
_INFO_TOPICS = ("all", "config", "defaults", "defaults-tree", "plugins", "searchpath")
_HELP = ("-h", "--help", "--hydra-help", "--info", "-i", "--version")


def run_hydra(argv: list[str]) -> int:
    """Run the Hydra app with `argv` as its command line (train and sweep share it)."""
    old = sys.argv
    sys.argv = ["wmarl", *argv]
    try:
        hydra_app()
    except SystemExit as e:  # hydra exits on --help and on config errors
        return int(e.code or 0)
    finally:
        sys.argv = old
    return 0


def _run_dir(cfg: DictConfig) -> Path:
    """Where a composed, named run writes: ``results_dir/name/run``."""
    return Path(cfg.results_dir) / cfg.name / cfg.run


def _job_overrides() -> list[str]:
    from hydra.core.hydra_config import HydraConfig

    job = ("pack=", "sweep.plan=")
    return [o for o in HydraConfig.get().overrides.task if not o.startswith(job)]


def _job_pack(cfg: DictConfig) -> list[DictConfig]:
    """The runs of this launcher job: pack `cfg.pack` of the plan `wmarl sweep` made."""
    if cfg.sweep.plan is None:
        raise ValueError("pack= is set by wmarl sweep for its launcher jobs; use wmarl sweep")
    runs, swept = decode_plan(cfg.sweep.plan)
    packs = plan_packs(_job_overrides(), runs, swept, int(cfg.sweep.pack_size), compose_checked)
    if not 0 <= cfg.pack < len(packs):
        raise ValueError(f"pack={cfg.pack} does not exist: this sweep has {len(packs)} packs")
    return packs[cfg.pack]


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def hydra_app(cfg: DictConfig) -> None:
    from warehouse_marl.train.loop import RunSpec, train_pack

    try:
        if cfg.pack is None:
            name_run(cfg, _job_overrides(), set(), compose_checked)
            cfgs = [cfg]
        else:
            cfgs = _job_pack(cfg)
        for c in cfgs:
            check_run_config(c)
        train_pack([RunSpec(c, _run_dir(c)) for c in cfgs])
    except USER_ERRORS as e:
        print(f"wmarl: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None


# ---- the command line ---------------------------------------------------------------------------


def split_argv(argv: list[str]) -> tuple[list[str], list[str]]:
    """Hydra flags (with their values) and overrides."""
    flags, overrides, i = [], [], 0
    while i < len(argv):
        a = argv[i]
        if a in _VALUE_FLAGS and i + 1 < len(argv):
            flags += [a, argv[i + 1]]
            i += 2
            continue
        if a in ("--info", "-i") and i + 1 < len(argv) and argv[i + 1] in _INFO_TOPICS:
            flags += [a, argv[i + 1]]
            i += 2
            continue
        (flags if a.startswith("-") else overrides).append(a)
        i += 1
    return flags, overrides


def error_line(e: BaseException) -> str:
    """One line for a composition or config error (Hydra's messages span several lines)."""
    text = str(e)
    if e.__cause__ is not None and str(e.__cause__) not in text:
        text += "\n" + str(e.__cause__)
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    keep = [
        ln
        for ln in lines
        if not ln.startswith(("full_key:", "object_type", "reference_type", "Config search path"))
        and not ln.startswith("provider=")
        and not ln.startswith("To append to your config")
    ]
    if any(ln.startswith("Available options") for ln in keep):
        i = next(i for i, ln in enumerate(keep) if ln.startswith("Available options"))
        keep = [*keep[:i], f"{keep[i].rstrip(':')}: {', '.join(keep[i + 1 :])}"]
    return (
        " ".join(ln if ln[-1] in ".:" else f"{ln}:" for ln in keep).rstrip(":") or type(e).__name__
    )


def _config_errors() -> tuple[type[BaseException], ...]:
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    return (*USER_ERRORS, HydraException, OmegaConfBaseException)


def _checked(overrides: list[str]) -> DictConfig:
    """The composed, checked config of one run (raises one of `_config_errors`)."""
    cfg = compose_config(overrides)
    check_run_config(cfg)
    for w in config_warnings(cfg):
        print(f"wmarl: warning: {w}", file=sys.stderr)
    return cfg


def train_main(argv: list[str]) -> int:
    """`wmarl train [flags] [overrides]`."""
    flags, overrides = split_argv(argv)
    if "-m" in flags or "--multirun" in flags:
        rest = [a for a in argv if a not in ("-m", "--multirun")]
        return sweep_main(rest, default_grid=False)
    if not any(f in _HELP for f in flags):
        try:
            _checked(overrides)
        except _config_errors() as e:
            print(f"wmarl: error: {error_line(e)}", file=sys.stderr)
            return 2
    return run_hydra(argv)


def sweep_main(argv: list[str], default_grid: bool = True) -> int:
    """`wmarl sweep [flags] [overrides]` (`default_grid=False`: `wmarl train -m`)."""
    flags, _ = split_argv(argv)
    if any(f in _HELP for f in flags):
        return run_hydra(argv)
    show = next((i for i, a in enumerate(argv) if a in ("--cfg", "-c")), None)
    if show is not None:  # `--cfg job` (or hydra, all): every planned run's config
        argv = argv[:show] + argv[show + 2 :]
    try:
        hydra_argv, packs = sweep_argv(argv, default_grid)
    except _config_errors() as e:
        print(f"wmarl: error: {error_line(e)}", file=sys.stderr)
        return 2
    if show is not None:
        for p, pack in enumerate(packs):
            for cfg in pack:
                print(f"# pack {p}: {cfg.run}\n{OmegaConf.to_yaml(cfg)}")
        return 0
    if not packs:
        print("wmarl sweep: every run is done: nothing to train")
        return 0
    return run_hydra(hydra_argv)


def sweep_argv(argv: list[str], default_grid: bool = True) -> tuple[list[str], list]:
    """Plan a sweep from `wmarl sweep` arguments, check every run, and give the Hydra multirun
    command line over its packs (and the packs). Raises on bad input; creates nothing."""
    flags, overrides = split_argv(argv)
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    with initialize_config_module("warehouse_marl.conf", version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        plain = [o for o in overrides if not o.startswith(("hydra/", "hydra.", "+hydra"))]
        probe = split_cli_overrides(plain, {}, loader)[0]  # the overrides that are not axes
        cfg = compose_checked(probe)
        grid = OmegaConf.to_container(cfg.sweep.grid, resolve=True) if default_grid else {}
        rest, grid = split_cli_overrides(overrides, grid, loader)
        base = [o for o in rest if not o.startswith(("hydra/", "hydra.", "+hydra", "-"))]
        runs, swept = sweep_runs(grid)
        cfgs = plan_runs(base, runs, swept, compose_checked)
        for c in cfgs:
            check_run_config(c)
    for w in {w for c in cfgs for w in config_warnings(c)}:
        print(f"wmarl: warning: {w}", file=sys.stderr)
    # refuses a directory holding another config before anything is launched
    done = [run_status(c, _run_dir(c)) == "done" for c in cfgs]
    left = [c for c, d in zip(cfgs, done, strict=True) if not d]
    for c in left:
        check_writable(_run_dir(c))
    runs = [r for r, d in zip(runs, done, strict=True) if not d]
    packs = cut_packs(left, int(cfg.sweep.pack_size))
    n_done, size = sum(done), cfg.sweep.pack_size
    if not n_done:
        print(f"wmarl sweep: {len(cfgs)} runs in {len(packs)} pack(s) of <= {size}")
    else:
        print(
            f"wmarl sweep: {len(cfgs)} runs, {n_done} done before (not retrained): "
            f"{len(left)} to train in {len(packs)} pack(s) of <= {size}"
        )
        print(f"  done: {', '.join(c.run for c, d in zip(cfgs, done, strict=True) if d)}")
    for i, pack in enumerate(packs):
        print(f"  pack {i}: {', '.join(c.run for c in pack)}")
    return [
        *flags,
        "--multirun",
        f"pack={','.join(str(i) for i in range(len(packs)))}",
        f"sweep.plan={encode_plan(runs, swept)}",
        *rest,
    ], packs
