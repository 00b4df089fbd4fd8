"""Expanding `sweep.grid` into runs and cutting the runs into packs.

A sweep is the cartesian product of the grid's axes (each axis a Hydra override key: a config group
such as `algo`, or a value such as `seed` or `reward.lam`). Runs are ordered by the grid's key
order, then cut into packs of `pack_size` that never mix layouts (a pack shares one vectorised
simulator).
Each pack is one job of Hydra's launcher, so any launcher (basic, joblib, submitit, ray) runs it.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

# keys that change what a pack must share; runs differing in these never go in one pack
_ENV_KEYS = ("env", "env.layout", "env.n_agents", "env.max_steps", "env.sensor_range")


class SweepError(ValueError):
    """A sweep grid that cannot be expanded (empty axis, bad pack size)."""


def _override_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list | tuple):
        return "[" + ",".join(_override_value(x) for x in v) + "]"
    return str(v)


def expand_grid(grid: Mapping[str, Sequence[Any]]) -> list[list[str]]:
    """The runs of a grid, each as its list of Hydra overrides, in a fixed order."""
    if not grid:
        raise SweepError("sweep.grid is empty: give at least one axis, e.g. sweep.grid.seed=[0]")
    keys = list(grid)
    axes = []
    for k in keys:
        vals = grid[k]
        if isinstance(vals, str) or not isinstance(vals, Sequence):
            vals = [vals]
        if len(vals) == 0:
            raise SweepError(f"sweep.grid.{k} is empty: give at least one value")
        axes.append(list(vals))
    return [
        [f"{k}={_override_value(v)}" for k, v in zip(keys, combo, strict=True)]
        for combo in itertools.product(*axes)
    ]


def make_packs(runs: list[list[str]], pack_size: int) -> list[list[list[str]]]:
    """Cut runs into packs of at most `pack_size`, keeping runs of one env setting together."""
    if pack_size < 1:
        raise SweepError(f"sweep.pack_size must be >= 1, got {pack_size}")

    def env_key(run: list[str]) -> tuple[str, ...]:
        return tuple(o for o in run if o.split("=", 1)[0] in _ENV_KEYS)

    groups: dict[tuple[str, ...], list[list[str]]] = {}
    for run in runs:
        groups.setdefault(env_key(run), []).append(run)
    packs = []
    for members in groups.values():
        packs += [members[i : i + pack_size] for i in range(0, len(members), pack_size)]
    return packs


def split_cli_overrides(
    overrides: list[str], grid: Mapping[str, Sequence[Any]]
) -> tuple[list[str], dict[str, list[Any]]]:
    """Move `key=a,b,c` and `key=v` overrides of grid axes into the grid.

    `wmarl sweep seed=0,1,2 algo=ddqn` then means: the default grid with the seed axis replaced by
    [0, 1, 2] and the algo axis by [ddqn]. Other comma lists also become axes. Everything else
    (including `hydra/...` options) is passed through unchanged to every run.
    """
    grid = {k: list(v) for k, v in grid.items()}
    rest = []
    for o in overrides:
        key, sep, val = o.partition("=")
        if not sep or key.startswith(("hydra", "+hydra", "~", "sweep.")) or "(" in val:
            rest.append(o)
            continue
        plain = key.lstrip("+")
        is_list_literal = val.startswith("[")
        if plain in grid or ("," in val and not is_list_literal):
            grid[plain] = [v for v in val.split(",")] if not is_list_literal else [val]
        else:
            rest.append(o)
    return rest, grid
