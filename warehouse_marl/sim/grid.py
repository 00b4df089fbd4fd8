"""A layout in the simulator's flat padded coordinates, and RWARE's spawn.

The map is padded by the sensor range on every side, so an observation window never leaves the
grid: cell `(x, y)` is index `(y + r) * (W + 2r) + x + r`, padding cells hold nothing. One extra
index past the grid (`dummy`) absorbs writes the array kernel wants to skip. Every per-cell fact
the dynamics read (the FORWARD target, coordinates, highway) is a lookup table over these indices,
built here once, as numpy arrays for the array kernel and as lists for the one-env kernel.
"""

from __future__ import annotations

import numpy as np

from .layout import Layout
from .rules import DX, DY


class Grid:
    """Padded geometry of `layout` for sensor range `r` (see the module docstring)."""

    def __init__(self, layout: Layout, sensor_range: int) -> None:
        H, W, r = layout.height, layout.width, sensor_range
        self.height, self.width, self.r = H, W, r
        self.wp = W + 2 * r  # padded width
        self.cells = (H + 2 * r) * self.wp
        self.dummy = self.cells  # write-only cell past the grid
        self.stride = self.cells + 1  # cells per env in the flat per-env grids
        dy, dx = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
        self.window = (dy * self.wp + dx).reshape(-1).astype(np.int64)  # row-major: y, then x
        hw = np.zeros((H + 2 * r, self.wp), dtype=bool)
        hw[r : r + H, r : r + W] = layout.highway
        self.highway = np.concatenate([hw.reshape(-1), [False]])
        slots = layout.shelf_slots
        self.slot_x = slots[:, 0].copy()
        self.slot_y = slots[:, 1].copy()
        self.goals = tuple(self.cell(x, y) for x, y in layout.goals)  # in RWARE's order
        # per padded cell: coordinates (-1 off the map) and the FORWARD target per direction,
        # clamped at the walls (a robot facing a wall stays)
        self.x = np.full(self.stride, -1, dtype=np.int64)
        self.y = np.full(self.stride, -1, dtype=np.int64)
        self.forward = np.tile(np.arange(self.stride, dtype=np.int64), 4)  # by dir * stride + cell
        for yy in range(H):
            for xx in range(W):
                c = self.cell(xx, yy)
                self.x[c], self.y[c] = xx, yy
                for d in range(4):
                    nx = min(max(xx + DX[d], 0), W - 1)
                    ny = min(max(yy + DY[d], 0), H - 1)
                    self.forward[d * self.stride + c] = self.cell(nx, ny)
        self.lists = _GridLists(self)

    def cell(self, x, y):
        """Padded index of `(x, y)` (ints or int arrays)."""
        return (y + self.r) * self.wp + x + self.r


class _GridLists:
    """The same tables as Python lists: indexing a list is what the one-env kernel can afford."""

    def __init__(self, g: Grid) -> None:
        self.forward = g.forward.tolist()
        self.x = g.x.tolist()
        self.y = g.y.tolist()
        self.highway = g.highway.tolist()
        self.window = g.window.tolist()
        self.goals = list(g.goals)


def spawn_draws(layout: Layout, n_agents: int) -> int:
    """Uniforms one spawn consumes: a key per cell, a direction per robot, a key per shelf."""
    return layout.height * layout.width + n_agents + layout.n_shelves


def spawn(
    u: np.ndarray, n_cells: int, n_agents: int, n_requests: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RWARE's spawn from uniforms `u [E, spawn_draws]` -> (cells, dirs, requests), each `[E, .]`.

    Robots on distinct uniformly drawn cells (any cell, row-major index), uniform directions,
    requests drawn without replacement; shelves start on their slots.
    """
    cells = np.argsort(u[:, :n_cells], axis=1, kind="stable")[:, :n_agents]
    dirs = (u[:, n_cells : n_cells + n_agents] * 4).astype(np.int64)
    req = np.argsort(u[:, n_cells + n_agents :], axis=1, kind="stable")[:, :n_requests]
    return cells, dirs, req
