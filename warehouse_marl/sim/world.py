"""The state of B envs: the arrays `VecWarehouse` shows, and the occupancy grids derived from them.

Public state (one row per env): `agent_x, agent_y, agent_dir, carried` `[B, N]` (carried: shelf
index or -1), `has_delivered` `[B, N]`, `shelf_x, shelf_y` `[B, S]`, `requests` `[B, Rq]`,
`steps, inactive_steps` `[B]`. Derived (rebuilt by `rebuild`, kept up to date by the array
kernel): `agent_at` / `shelf_at`, flat `[B * stride]` grids holding robot / shelf id + 1 per padded
cell (0: none), `requested` `[B, S + 1]` by shelf id + 1 (column 0, "no shelf", stays False), and
`cell` `[B, N]`, each robot's padded cell. Every array is allocated once and written in place.
"""

from __future__ import annotations

import numpy as np

from .grid import Grid, spawn


class World:
    def __init__(self, grid: Grid, n_envs: int, n_agents: int, n_shelves: int, n_requests: int):
        B, N, S = n_envs, n_agents, n_shelves
        self.grid, self.n_envs, self.n_agents, self.n_shelves = grid, B, N, S
        self.agent_x = np.zeros((B, N), dtype=np.int64)
        self.agent_y = np.zeros((B, N), dtype=np.int64)
        self.agent_dir = np.zeros((B, N), dtype=np.int64)
        self.carried = np.full((B, N), -1, dtype=np.int64)
        self.has_delivered = np.zeros((B, N), dtype=bool)
        self.shelf_x = np.broadcast_to(grid.slot_x, (B, S)).copy()
        self.shelf_y = np.broadcast_to(grid.slot_y, (B, S)).copy()
        self.requests = np.broadcast_to(
            np.arange(n_requests, dtype=np.int64), (B, n_requests)
        ).copy()
        self.steps = np.zeros(B, dtype=np.int64)
        self.inactive_steps = np.zeros(B, dtype=np.int64)

        self.agent_at = np.zeros(B * grid.stride, dtype=np.int64)
        self.shelf_at = np.zeros(B * grid.stride, dtype=np.int64)
        self.requested = np.zeros((B, S + 1), dtype=bool)
        self.cell = np.zeros((B, N), dtype=np.int64)
        # row offsets into the flattened per-env arrays
        self.env_base = (np.arange(B, dtype=np.int64) * grid.stride)[:, None]  # grids
        self.agent_base = (np.arange(B, dtype=np.int64) * (N + 1))[:, None]  # [B, N + 1]
        self.shelf_base = (np.arange(B, dtype=np.int64) * (S + 1))[:, None]  # [B, S + 1]
        self.robot_base = (np.arange(B, dtype=np.int64) * N)[:, None]  # [B, N]
        self.ids = np.broadcast_to(np.arange(1, N + 1, dtype=np.int64), (B, N))
        self.envs = np.arange(B, dtype=np.int64)
        # a placeholder spawn (robots on the first cells) until the first reset
        self.agent_x[:] = np.arange(N) % grid.width
        self.agent_y[:] = np.arange(N) // grid.width
        self.rebuild(self.envs)

    def respawn(self, envs: np.ndarray, u: np.ndarray) -> None:
        """New episodes in `envs` from their spawn uniforms `u` (see `grid.spawn`)."""
        g = self.grid
        cells, dirs, req = spawn(u, g.height * g.width, self.n_agents, self.requests.shape[1])
        self.agent_x[envs] = cells % g.width
        self.agent_y[envs] = cells // g.width
        self.agent_dir[envs] = dirs
        self.carried[envs] = -1
        self.has_delivered[envs] = False
        self.shelf_x[envs] = g.slot_x
        self.shelf_y[envs] = g.slot_y
        self.requests[envs] = req
        self.steps[envs] = 0
        self.inactive_steps[envs] = 0
        self.rebuild(envs)

    def rebuild(self, envs: np.ndarray) -> None:
        """The derived grids, cells and request mask of `envs` from the public state."""
        g = self.grid
        base = (envs * g.stride)[:, None]
        a = self.agent_at.reshape(self.n_envs, g.stride)
        s = self.shelf_at.reshape(self.n_envs, g.stride)
        a[envs] = 0
        s[envs] = 0
        ap = g.cell(self.agent_x[envs], self.agent_y[envs])
        self.cell[envs] = ap
        self.agent_at[base + ap] = np.arange(1, self.n_agents + 1)
        sp = g.cell(self.shelf_x[envs], self.shelf_y[envs])
        self.shelf_at[base + sp] = np.arange(1, self.n_shelves + 1)
        self.requested[envs] = False
        self.requested[envs[:, None], self.requests[envs] + 1] = True
