"""RWARE's flattened observation (`msg_bits=0`, absolute coordinates), float32 `[B, N, D]`.

One robot's row: its `(x, y)`, then 6 own features (loaded, one-hot direction, on highway), then
7 per cell of its `(2r + 1)^2` window, row-major (a robot there, that robot's one-hot direction,
a shelf there, that shelf requested). Features are looked up in two tables by small integer codes;
the codes are defined once here (`agent_code`, `shelf_code`, `self_code`: each works on ints and
on arrays alike) and both gatherers, `observe_arrays` (B envs) and `observe_lists` (one env, on
the one-env kernel's lists), build the rows with them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .grid import Grid
from .world import World

EMPTY = 0  # code of "no robot" / "no shelf" in a window cell


def obs_dim_for(sensor_range: int) -> int:
    """RWARE's flattened observation length with `msg_bits=0`."""
    return 8 + 7 * (2 * sensor_range + 1) ** 2


def agent_code(direction):
    """Cell code part of a robot facing `direction`; a cell's code is agent + shelf code."""
    return 4 * (direction + 1)


def shelf_code(requested):
    """Cell code part of a shelf: 2, or 3 when requested (`EMPTY` where there is no shelf)."""
    return 2 + requested


def self_code(loaded, direction, on_highway):
    """Code of a robot's own features."""
    return (loaded * 4 + direction) * 2 + on_highway


def _cell_table() -> np.ndarray:
    """Window-cell features by code; RWARE writes an empty cell's direction as [1, 0, 0, 0]."""
    table = np.zeros((20, 7), dtype=np.float32)
    for robot in (None, 0, 1, 2, 3):
        for shelf in (None, False, True):
            row = table[
                (EMPTY if robot is None else agent_code(robot))
                + (EMPTY if shelf is None else shelf_code(shelf))
            ]
            row[0] = robot is not None
            row[1 + (robot or 0)] = 1.0
            row[5] = shelf is not None
            row[6] = bool(shelf)
    return table


def _self_table() -> np.ndarray:
    table = np.zeros((16, 6), dtype=np.float32)
    for loaded in (False, True):
        for d in range(4):
            for hw in (False, True):
                table[self_code(loaded, d, hw)] = [loaded, *np.eye(4)[d], hw]
    return table


CELL_TABLE = _cell_table()
SELF_TABLE = _self_table()


def _assemble(self_codes, cell_codes, shape: tuple[int, int, int]) -> np.ndarray:
    """Rows from the codes (`[B, N, ...]` arrays, or lists for one env), `(x, y)` left to fill."""
    obs = np.empty(shape, dtype=np.float32)
    obs[..., 2:8] = SELF_TABLE.take(self_codes, axis=0)
    obs[..., 8:] = CELL_TABLE.take(cell_codes, axis=0).reshape(shape[0], shape[1], -1)
    return obs


def observe_arrays(w: World) -> np.ndarray:
    """The observation of all B envs of `w` (its derived grids must be current)."""
    g, B, N = w.grid, w.n_envs, w.n_agents
    win = ((w.cell + w.env_base)[:, :, None] + g.window).reshape(B, -1)  # [B, N * cells]
    acode = np.zeros((B, N + 1), dtype=np.int64)
    acode[:, 1:] = agent_code(w.agent_dir)
    scode = shelf_code(w.requested)
    scode[:, 0] = EMPTY
    code = acode.take(w.agent_at.take(win) + w.agent_base)
    code += scode.take(w.shelf_at.take(win) + w.shelf_base)
    own = self_code(w.carried >= 0, w.agent_dir, g.highway.take(w.cell))
    obs = _assemble(own, code, (B, N, obs_dim_for(g.r)))
    obs[..., 0] = w.agent_x
    obs[..., 1] = w.agent_y
    return obs


def observe_lists(
    grid: Grid,
    cells: Sequence[int],
    dirs: Sequence[int],
    carried: Sequence[int],
    agent_at: Sequence[int],
    shelf_at: Sequence[int],
    shelf_codes: Sequence[int],
) -> np.ndarray:
    """The observation of one env from the one-env kernel's lists (`agent_at` / `shelf_at`: its
    grids; `shelf_codes[id]`: the code of shelf `id - 1`, `EMPTY` at 0)."""
    lists = grid.lists
    acode = [EMPTY]
    acode.extend([agent_code(d) for d in dirs])
    window = lists.window
    code = [acode[agent_at[c + o]] + shelf_codes[shelf_at[c + o]] for c in cells for o in window]
    hw = lists.highway
    own = [self_code(carried[i] >= 0, dirs[i], hw[c]) for i, c in enumerate(cells)]
    obs = _assemble(own, code, (1, len(cells), obs_dim_for(grid.r)))
    x, y = lists.x, lists.y
    obs[0, :, :2] = [(x[c], y[c]) for c in cells]
    return obs
