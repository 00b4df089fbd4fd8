"""Headless rendering: picture size, colours of shelves / requests / goals / robots, GIF output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from warehouse_marl.sim import render as rd
from warehouse_marl.sim.core import DIR_DOWN, DIR_UP, VecWarehouse
from warehouse_marl.sim.planner import BFSPlanner

C = 20  # cell pixels


def _env(**kw) -> VecWarehouse:
    env = VecWarehouse("paper", 2, n_envs=2, autoreset=False, **kw)
    env.reset(seed=0)
    return env


def _state(env: VecWarehouse, agents: list[dict], requests: list[int]) -> None:
    env.load_state_dict({"agents": agents, "requests": requests}, env=0)


def _centre(img: np.ndarray, x: int, y: int) -> tuple[int, ...]:
    return tuple(int(v) for v in img[y * C + C // 2, x * C + C // 2])


def test_shape_dtype_and_core_delegates() -> None:
    env = _env()
    img = rd.render_rgb(env, 0, cell_px=C)
    assert img.dtype == np.uint8
    assert img.shape == (env.height * C + 1, env.width * C + 1, 3)
    np.testing.assert_array_equal(env.render(0), rd.render_rgb(env, 0))


def test_colours_mark_shelves_requests_goals_and_load() -> None:
    env = _env()
    slots = env.layout.shelf_slots
    # robot 0 unloaded on the highway, robot 1 carrying shelf 3 (requested) at its slot
    sx, sy = (int(v) for v in slots[3])
    agents = [
        {"x": 0, "y": 0, "dir": DIR_DOWN, "carrying": None},
        {"x": sx, "y": sy, "dir": DIR_UP, "carrying": 3},
    ]
    _state(env, agents, requests=[0, 3])
    img = rd.render_rgb(env, 0, cell_px=C)
    assert _centre(img, *slots[0]) == rd.REQUESTED
    assert _centre(img, *slots[1]) == rd.SHELF
    gx, gy = env.goals[0]
    assert _centre(img, gx, gy) == rd.GOAL
    assert _centre(img, 0, 0) == rd.ROBOT
    assert _centre(img, sx, sy) == rd.ROBOT_LOADED
    # the carried (requested) shelf shows around the loaded robot
    assert tuple(int(v) for v in img[sy * C + 3, sx * C + 3]) == rd.REQUESTED
    # grid lines
    assert tuple(int(v) for v in img[0, C // 2]) == rd.GRID


def test_heading_and_env_index_change_the_picture() -> None:
    env = _env()
    up = [{"x": 0, "y": 0, "dir": DIR_UP}, {"x": 4, "y": 8, "dir": DIR_UP}]
    down = [{"x": 0, "y": 0, "dir": DIR_DOWN}, {"x": 4, "y": 8, "dir": DIR_UP}]
    _state(env, up, [0, 1])
    a = rd.render_rgb(env, 0, cell_px=C)
    _state(env, down, [0, 1])
    b = rd.render_rgb(env, 0, cell_px=C)
    assert not np.array_equal(a, b)
    # heading wedge points down: dark pixels below the centre, none above
    col = b[:C, C // 2]
    assert (col[C // 2 + 3 : C - 2] == rd.HEADING).all(axis=1).any()
    assert not (col[2 : C // 2 - 3] == rd.HEADING).all(axis=1).any()
    assert not np.array_equal(rd.render_rgb(env, 0), rd.render_rgb(env, 1))


def test_write_gif_and_record_episode(tmp_path: Path) -> None:
    frames = [np.full((8, 8, 3), v, dtype=np.uint8) for v in (0, 120, 255)]
    path = rd.write_gif(frames, tmp_path / "sub" / "a.gif", fps=4)
    with Image.open(path) as im:
        assert im.n_frames == 3
        assert im.info["duration"] == 250

    env = VecWarehouse("tiny", 2, n_envs=1, autoreset=False, max_steps=30)
    planner = BFSPlanner(env, seed=0)
    out = tmp_path / "ep.gif"
    got = rd.record_episode(env, lambda obs: planner.act(obs), out, steps=50, seed=3, cell_px=8)
    assert len(got) == 31  # the first state and one frame per step until the episode ends
    assert got[0].shape == (env.height * 8 + 1, env.width * 8 + 1, 3)
    with Image.open(out) as im:
        # PIL merges identical consecutive frames (adding their durations)
        assert 2 <= im.n_frames <= 31
        assert im.size == (env.width * 8 + 1, env.height * 8 + 1)
