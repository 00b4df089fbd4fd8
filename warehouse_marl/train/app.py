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

import contextlib
import logging
import re
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from warehouse_marl.config import (
    ConfigError,
    compose_checked,
    compose_config,
    config_warnings,
    register_configs,
)
from warehouse_marl.train import record as sweep_record
from warehouse_marl.train.overrides import check_keys, check_overrides, check_repeated
from warehouse_marl.train.scale import scale_warnings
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
# torch loads with the modules that need it (train.build, train.checkpoint, train.results), inside
# the functions below, so that `wmarl train --help` and refused arguments answer without it

USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, RuntimeError, OSError)
# Hydra flags that take a value (`--cfg job`, `-cn other`)
_VALUE_FLAGS = ("--cfg", "-c", "--package", "-p", "--config-path", "-cp", "--config-name", "-cn")
_VALUE_FLAGS += ("--config-dir", "-cd", "--experimental-rerun")
_INFO_TOPICS = ("all", "config", "defaults", "defaults-tree", "plugins", "searchpath")
_HELP = ("-h", "--help", "--hydra-help", "--info", "-i", "--version")
_PLAN = re.compile(r"sweep\.plan=plan[A-Za-z0-9_-]*")
# argv -> (the Hydra multirun command line, the packs): `sweep_argv` or another way to plan
Planner = Callable[[list[str]], tuple[list[str], list]]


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
    from warehouse_marl.train.build import check_run_config
    from warehouse_marl.train.loop import RunSpec, train_pack
    from warehouse_marl.train.results import RunBusyError

    try:
        if cfg.pack is None:
            name_run(cfg, _job_overrides(), set(), compose_checked)
            cfgs = [cfg]
        else:
            cfgs = _job_pack(cfg)
            for c in cfgs:  # the end line's `wmarl plot --by` reads the swept keys from it
                c.sweep.plan = cfg.sweep.plan
        for c in cfgs:
            check_run_config(c)
        # `wmarl train`: the run-length warnings once the run directory has passed its checks, so
        # that a damaged one is refused in one line (a sweep warns before it launches its packs)
        warn = (lambda: print_warnings(run_warnings(cfg))) if cfg.pack is None else None
        train_pack([RunSpec(c, _run_dir(c)) for c in cfgs], on_start=warn)
    except RunBusyError as e:  # the pack's other runs trained; this one is another process's
        print(f"wmarl: error: {e}", file=sys.stderr)
        if cfg.pack is None:
            raise SystemExit(2) from None
        # a sweep's job returns, so the sweep's other packs train: sweep_main names it at the end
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
    from warehouse_marl.train.build import check_run_config

    cfg = compose_config(overrides)
    check_run_config(cfg)
    return cfg


def run_warnings(cfg: DictConfig) -> list[str]:
    """Valid settings that probably keep the run from learning (config.py, train/scale.py)."""
    return [*config_warnings(cfg), *scale_warnings(cfg)]


def print_warnings(warnings: Iterable[str]) -> None:
    for w in warnings:
        print(f"wmarl: warning: {w}", file=sys.stderr)


def fast_help(overrides: list[str]) -> int:
    """`wmarl train --help` / `wmarl sweep --help`: the config groups (read off conf/) and the
    composed config, as Hydra's help prints them, without Hydra's help (which copies the config
    repository once per group: seconds). `--hydra-help` and `--info` still go to Hydra."""
    conf = Path(__file__).resolve().parent.parent / "conf"
    lines = [
        "wmarl train [overrides]: one run.  wmarl sweep [overrides]: sweep.grid, packed.",
        "Examples: wmarl train algo=ddqn reward=dual seed=3 name=mine | wmarl sweep seed=0,1 "
        "train=demo name=mine",
        "",
        "== Configuration groups ==",
        "Compose your configuration from those groups (group=option)",
        "",
    ]
    for group in ("algo", "env", "reward", "train"):
        options = sorted(p.stem for p in (conf / group).glob("*.yaml"))
        lines.append(f"{group}: {', '.join(options)}")
    try:
        cfg = compose_config(overrides)
    except _config_errors() as e:
        print(f"wmarl: error: {error_line(e)}", file=sys.stderr)
        return 2
    lines += ["", "== Config ==", "Override anything in the config (foo.bar=value)", ""]
    lines += [
        OmegaConf.to_yaml(cfg).rstrip(),
        "",
        "Flags: -m (a sweep of the axes given), "
        "--cfg job (print the config, train nothing), --hydra-help (Hydra's own help)",
    ]
    print("\n".join(lines))
    return 0


def train_main(argv: list[str]) -> int:
    """`wmarl train [flags] [overrides]`."""
    flags, overrides = split_argv(argv)
    if "-h" in flags or "--help" in flags:
        return fast_help(overrides)
    if not any(f in _HELP for f in flags):
        try:  # a key given twice or mistyped: one line (Hydra: the last one / no suggestion)
            check_overrides(overrides)
        except ConfigError as e:
            print(f"wmarl: error: {e}", file=sys.stderr)
            return 2
    if "-m" in flags or "--multirun" in flags:
        rest = [a for a in argv if a not in ("-m", "--multirun")]
        return sweep_main(rest, default_grid=False, record="wmarl train -m")
    if not any(f in _HELP for f in flags):
        try:
            cfg = _checked(overrides)
        except _config_errors() as e:
            print(f"wmarl: error: {error_line(e)}", file=sys.stderr)
            return 2
        if "--cfg" in flags or "-c" in flags:  # prints the config and trains nothing: warn here
            print_warnings(run_warnings(cfg))
    return run_hydra(argv)


def sweep_command(argv: list[str]) -> int:
    """`wmarl sweep ...` as typed: no key given twice (`wmarl reproduce` adds its own axes to the
    user's overrides, so only the command line is checked), then `sweep_main`."""
    try:
        check_repeated(split_argv(argv)[1])
    except ConfigError as e:
        print(f"wmarl: error: {e}", file=sys.stderr)
        return 2
    return sweep_main(argv)


def sweep_main(
    argv: list[str],
    default_grid: bool = True,
    planner: Planner | None = None,
    record: str | None = "wmarl sweep",
) -> int:
    """`wmarl sweep [flags] [overrides]` (`default_grid=False`: `wmarl train -m`); `planner`
    in place of `sweep_argv` plans the runs another way (`wmarl reproduce --from`). After a
    launch, the invocation (`record` and `argv`) is appended to each sweep directory's
    sweep.json (`train.record`); `record=None`: the caller records it (`wmarl reproduce`)."""
    flags, overrides = split_argv(argv)
    if "-h" in flags or "--help" in flags:
        return fast_help(overrides)
    if any(f in _HELP for f in flags):
        return run_hydra(argv)
    show = next((i for i, a in enumerate(argv) if a in ("--cfg", "-c")), None)
    if show is not None:  # `--cfg job` (or hydra, all): every planned run's config
        argv = argv[:show] + argv[show + 2 :]
    try:
        hydra_argv, packs = planner(argv) if planner else sweep_argv(argv, default_grid)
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
    dirs = {_run_dir(c).parent for pack in packs for c in pack}
    before = sweep_record.begin(dirs) if record else {}
    t0 = time.perf_counter()
    try:
        with short_plan_in_logs():
            code = run_hydra(hydra_argv)
    except KeyboardInterrupt as e:  # stopped by a signal: its time is the grid's too
        if record:
            stopped = sweep_record.stop_reason(e)
            sweep_record.finish(record, argv, before, time.perf_counter() - t0, stopped)
        raise
    if record and not code:
        sweep_record.finish(record, argv, before, time.perf_counter() - t0)
    return code or _not_done(packs)


@contextlib.contextmanager
def short_plan_in_logs() -> Iterator[None]:
    """Log records that would print `sweep.plan=<base64 of every run>` (the launchers' `#0 :
    pack=0 sweep.plan=...` lines) print `sweep.plan=<plan>` instead: the runs are listed above."""
    old = logging.getLogRecordFactory()

    def factory(*args: Any, **kwargs: Any) -> logging.LogRecord:
        rec = old(*args, **kwargs)
        if "sweep.plan=plan" in f"{rec.msg}{rec.args}":
            rec.msg, rec.args = _PLAN.sub("sweep.plan=<plan>", rec.getMessage()), None
        return rec

    logging.setLogRecordFactory(factory)
    try:
        yield
    finally:
        logging.setLogRecordFactory(old)


def _not_done(packs: list) -> int:
    """After a launch that exited 0: exit status 2 and one line naming the planned runs that are
    not done (trained by another process at the same time: their jobs said so), else 0."""
    from warehouse_marl.train.checkpoint import run_status

    left = []
    for cfg in (c for pack in packs for c in pack):
        try:
            if run_status(cfg, _run_dir(cfg)) != "done":
                left.append(cfg.run)
        except USER_ERRORS:
            left.append(cfg.run)
    if not left:
        return 0
    n = sum(len(pack) for pack in packs)
    print(
        f"wmarl sweep: error: {len(left)} of the {n} runs launched are not done: {', '.join(left)}"
        " (another process trains them, see above); run the sweep again when it has finished",
        file=sys.stderr,
    )
    return 2


def sweep_argv(argv: list[str], default_grid: bool = True) -> tuple[list[str], list]:
    """Plan a sweep from `wmarl sweep` arguments, check every run, and give the Hydra multirun
    command line over its packs (and the packs). Raises on bad input; creates nothing."""
    from warehouse_marl.train.build import check_run_config

    flags, overrides = split_argv(argv)
    check_keys(overrides)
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
    return launch_argv(flags, rest, runs, swept, cfgs, int(cfg.sweep.pack_size))


def launch_argv(
    flags: list[str],
    rest: list[str],
    runs: list[list[str]],
    swept: set[str],
    cfgs: list[DictConfig],
    size: int,
) -> tuple[list[str], list]:
    """The Hydra multirun command line over the packs of the planned runs (`runs`, composed and
    named as `cfgs`) that are not done, and those packs; prints the plan. `rest`: the overrides
    every launcher job composes its runs on (`sweep.plan` holds the runs' own)."""
    from warehouse_marl.train.checkpoint import run_status
    from warehouse_marl.train.results import check_writable

    # refuses a directory holding another config before anything is launched
    done = [run_status(c, _run_dir(c)) == "done" for c in cfgs]
    left = [c for c, d in zip(cfgs, done, strict=True) if not d]
    for c in left:
        check_writable(_run_dir(c))
    # then the run-length warnings of the runs to train, each once, in order
    print_warnings(dict.fromkeys(w for c in left for w in run_warnings(c)))
    runs = [r for r, d in zip(runs, done, strict=True) if not d]
    packs = cut_packs(left, size)
    n_done = sum(done)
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
