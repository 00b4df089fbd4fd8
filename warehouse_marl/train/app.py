"""The Hydra application behind `wmarl train` and `wmarl sweep`.

`wmarl train ...` is a plain Hydra run: one run, a pack of one.
`wmarl sweep ...` becomes a Hydra multirun over `pack=0..P-1`: every launcher job recomputes the
same grid from its config (`sweep.grid`, `sweep.pack_size`), takes pack number `pack`, composes each
member's config (the job's overrides plus the member's) and trains them together.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from warehouse_marl.config import compose_config, register_configs
from warehouse_marl.train.results import ResultsError, check_writable
from warehouse_marl.train.sweep import SweepError, expand_grid, make_packs, split_cli_overrides

register_configs()

USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, RuntimeError, OSError)


def _compose(overrides: list[str]) -> DictConfig:
    from hydra import compose

    return compose(config_name="config", overrides=overrides)


def _job_overrides() -> list[str]:
    from hydra.core.hydra_config import HydraConfig

    return [o for o in HydraConfig.get().overrides.task if not o.startswith("pack=")]


def _pack_members(cfg: DictConfig) -> list[list[str]]:
    grid = OmegaConf.to_container(cfg.sweep.grid, resolve=True)
    packs = make_packs(expand_grid(grid), int(cfg.sweep.pack_size))
    if not 0 <= cfg.pack < len(packs):
        raise SweepError(f"pack={cfg.pack} does not exist: this sweep has {len(packs)} packs")
    return packs[cfg.pack]


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def hydra_app(cfg: DictConfig) -> None:
    from warehouse_marl.train.loop import RunSpec, train_pack

    try:
        if cfg.pack is None:
            cfgs = [cfg]
        else:
            base = _job_overrides()
            cfgs = [_compose([*base, *m]) for m in _pack_members(cfg)]
        specs = [RunSpec(c, Path(c.results_dir) / c.name / c.run) for c in cfgs]
        train_pack(specs)
    except USER_ERRORS as e:
        print(f"wmarl: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None


def sweep_argv(argv: list[str]) -> list[str]:
    """Turn `wmarl sweep` arguments into the Hydra multirun command line over packs."""
    flags = [a for a in argv if a.startswith("-")]
    overrides = [a for a in argv if not a.startswith("-")]
    if any(f in ("-h", "--help", "--hydra-help") for f in flags):
        return flags
    plain = [o for o in overrides if not o.startswith(("hydra/", "hydra.", "+hydra"))]
    cfg = compose_config([o for o in plain if "," not in o])
    grid = OmegaConf.to_container(cfg.sweep.grid, resolve=True)
    rest, grid = split_cli_overrides(overrides, grid)
    try:
        packs = make_packs(expand_grid(grid), int(cfg.sweep.pack_size))
        check_writable(Path(cfg.results_dir) / cfg.name)
    except (SweepError, ResultsError) as e:
        print(f"wmarl: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    axes = ",".join(f"{k}:[{','.join(str(v) for v in vals)}]" for k, vals in grid.items())
    n_runs = sum(len(p) for p in packs)
    print(f"wmarl sweep: {n_runs} runs in {len(packs)} pack(s) of <= {cfg.sweep.pack_size}")
    return [
        *flags,
        "--multirun",
        f"pack={','.join(str(i) for i in range(len(packs)))}",
        f"sweep.grid={{{axes}}}",
        *rest,
    ]
