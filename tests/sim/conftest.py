"""Helpers for the simulator tests: build exact situations, step them, cross-check with RWARE."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from warehouse_marl.sim import VecWarehouse, get_layout
from warehouse_marl.sim.layout import Layout

# 5 x 5: shelf slots 0 (1,1), 1 (3,1), 2 (1,2), 3 (3,2); goal (2,4).
SMALL = """
.....
.x.x.
.x.x.
.....
..g..
"""


class World:
    """Builds one-env warehouses from agent tuples `(x, y, dir[, carrying])` on either path.

    Tests get it through the `world` fixture (pytest runs with `--import-mode=importlib`, so
    conftest is not importable).
    """

    def __init__(self, fast: bool) -> None:
        self.fast = fast

    def make(
        self,
        agents: list[tuple],
        requests: list[int] | None = None,
        layout: str | Layout = SMALL,
        **kwargs: Any,
    ) -> VecWarehouse:
        lay = get_layout(layout)
        requests = [0] if requests is None else requests
        env = VecWarehouse(lay, len(agents), 1, request_queue_size=len(requests), **kwargs)
        env._set_fast(self.fast)
        env.reset(seed=0)
        env.load_state_dict(self.state(agents, requests))
        return env

    @staticmethod
    def state(agents: list[tuple], requests: list[int]) -> dict:
        return {
            "agents": [
                {"x": a[0], "y": a[1], "dir": a[2], "carrying": a[3] if len(a) > 3 else None}
                for a in agents
            ],
            "requests": list(requests),
        }

    @staticmethod
    def step(env: VecWarehouse, actions: list[int]):
        return env.step(np.array([actions], dtype=np.int64))

    @staticmethod
    def rware_positions_after(env: VecWarehouse, actions: list[int]):
        return rware_positions_after(env, actions)

    @staticmethod
    def pos(env: VecWarehouse) -> list[tuple[int, int]]:
        return [(int(x), int(y)) for x, y in zip(env.agent_x[0], env.agent_y[0], strict=True)]


@pytest.fixture(params=[True, False], ids=["fast", "vector"])
def world(request: pytest.FixtureRequest) -> World:
    return World(request.param)


def rware_positions_after(env: VecWarehouse, actions: list[int]) -> list[tuple[int, int]] | None:
    """Positions RWARE reaches from `env`'s current state with `actions` (None without rware)."""
    try:
        from rware.warehouse import Direction, RewardType, Warehouse
    except ImportError:  # pragma: no cover
        return None
    st = env.state_dict(0)
    ref = Warehouse(
        3,
        8,
        1,
        env.n_agents,
        0,
        1,
        env.request_queue_size,
        None,
        None,
        RewardType.INDIVIDUAL,
        layout=env.layout.to_string(),
    )
    ref.reset(seed=0)
    for a, sa in zip(ref.agents, st["agents"], strict=True):
        a.x, a.y, a.dir = sa["x"], sa["y"], Direction(sa["dir"])
        a.carrying_shelf = None if sa["carrying"] is None else ref.shelfs[sa["carrying"]]
    for s, ss in zip(ref.shelfs, st["shelves"], strict=True):
        s.x, s.y = ss["x"], ss["y"]
    ref.request_queue = [ref.shelfs[i] for i in st["requests"]]
    ref._recalc_grid()
    ref.step(list(actions))
    return [(int(a.x), int(a.y)) for a in ref.agents]
