"""One env's world as plain JSON-able values, and back, validated (`VecWarehouse.state_dict`).

Keys: `height, width, goals, agents: [{x, y, dir, carrying (shelf index or None),
has_delivered}], shelves: [{x, y}], requests: [shelf indices], steps, inactive_steps`. The RNG
streams are not part of it (`VecWarehouse.get_rng_state`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .layout import Layout
from .world import World


def as_int(v: Any, name: str) -> int:
    """An exact integer (numpy ints accepted; bools and fractional floats refused)."""
    if isinstance(v, bool | np.bool_):
        raise ValueError(f"{name} must be an integer, got {v!r}")
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating) and float(v).is_integer():
        return int(v)
    raise ValueError(f"{name} must be an integer, got {v!r}")


def env_state(w: World, layout: Layout, e: int) -> dict[str, Any]:
    """Env `e` of `w` as plain values."""
    return {
        "height": int(layout.height),
        "width": int(layout.width),
        "goals": [[int(gx), int(gy)] for gx, gy in layout.goals],
        "agents": [
            {
                "x": int(w.agent_x[e, i]),
                "y": int(w.agent_y[e, i]),
                "dir": int(w.agent_dir[e, i]),
                "carrying": None if w.carried[e, i] < 0 else int(w.carried[e, i]),
                "has_delivered": bool(w.has_delivered[e, i]),
            }
            for i in range(w.n_agents)
        ],
        "shelves": [
            {"x": int(w.shelf_x[e, s]), "y": int(w.shelf_y[e, s])} for s in range(w.n_shelves)
        ],
        "requests": [int(q) for q in w.requests[e]],
        "steps": int(w.steps[e]),
        "inactive_steps": int(w.inactive_steps[e]),
    }


def load_env_state(w: World, layout: Layout, e: int, state: dict[str, Any]) -> None:
    """Set env `e` of `w` to `state` after validating all of it (nothing is written on error).

    `shelves` may be omitted (shelves on their slots, carried ones under their robots);
    `has_delivered`, `steps` and `inactive_steps` default to False / 0. The caller rebuilds the
    derived grids.
    """
    H, W = layout.height, layout.width
    if not isinstance(state, dict):
        raise ValueError(f"state must be a dict, got {type(state).__name__}")
    if "height" in state and (state["height"], state["width"]) != (H, W):
        raise ValueError(
            f"state is for a {state['height']}x{state['width']} grid (HxW), this env is {H}x{W}"
        )
    if "goals" in state and [tuple(g) for g in state["goals"]] != list(layout.goals):
        raise ValueError(
            f"state goals {state['goals']} differ from the layout's {list(layout.goals)}"
        )
    ax, ay, ad, car, hd = _agents(state.get("agents"), w.n_agents, w.n_shelves, H, W)
    sx, sy = _shelves(state.get("shelves"), w, layout, ax, ay, car)
    req = _requests(state.get("requests"), w.requests.shape[1], w.n_shelves)
    steps = as_int(state.get("steps", 0), "steps")
    inactive = as_int(state.get("inactive_steps", 0), "inactive_steps")
    if steps < 0 or inactive < 0:
        raise ValueError("steps and inactive_steps must be >= 0")

    w.agent_x[e], w.agent_y[e], w.agent_dir[e] = ax, ay, ad
    w.carried[e], w.has_delivered[e] = car, hd
    w.shelf_x[e], w.shelf_y[e] = sx, sy
    w.requests[e] = req
    w.steps[e], w.inactive_steps[e] = steps, inactive


def _agents(agents: Any, N: int, S: int, H: int, W: int) -> tuple[np.ndarray, ...]:
    """`(x, y, dir, carried, has_delivered)` of the robots, checked."""
    if not isinstance(agents, list | tuple) or len(agents) != N:
        raise ValueError(f"state['agents'] must be a list of {N} agents, got {agents!r}")
    ax, ay, ad = np.zeros(N, np.int64), np.zeros(N, np.int64), np.zeros(N, np.int64)
    car, hd = np.full(N, -1, np.int64), np.zeros(N, bool)
    for i, a in enumerate(agents):
        try:
            ax[i], ay[i], ad[i] = as_int(a["x"], "x"), as_int(a["y"], "y"), as_int(a["dir"], "dir")
        except (KeyError, TypeError) as exc:
            raise ValueError(f"agent {i}: needs integer keys x, y, dir ({exc})") from exc
        if not (0 <= ax[i] < W and 0 <= ay[i] < H):
            raise ValueError(f"agent {i}: position ({ax[i]}, {ay[i]}) outside the {W}x{H} map")
        if not 0 <= ad[i] < 4:
            raise ValueError(f"agent {i}: dir {ad[i]} not in 0..3 (UP, DOWN, LEFT, RIGHT)")
        c = a.get("carrying")
        if c is not None:
            c = as_int(c, "carrying")
            if not 0 <= c < S:
                raise ValueError(f"agent {i}: carrying shelf {c} not in 0..{S - 1}")
            car[i] = c
        hd[i] = bool(a.get("has_delivered", False))
    cells = ay * W + ax
    if len(set(cells.tolist())) != N:
        dup = [i for i in range(N) if (cells == cells[i]).sum() > 1]
        raise ValueError(f"agents {dup} share a cell: robots must be on distinct cells")
    held = car[car >= 0]
    if len(set(held.tolist())) != len(held):
        raise ValueError(f"two agents carry the same shelf: {car.tolist()}")
    return ax, ay, ad, car, hd


def _shelves(
    shelves: Any, w: World, layout: Layout, ax: np.ndarray, ay: np.ndarray, car: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Shelf positions (default: slots, carried ones under their robots), checked."""
    S, H, W = w.n_shelves, layout.height, layout.width
    if shelves is None:
        sx, sy = w.grid.slot_x.copy(), w.grid.slot_y.copy()
        for i in np.nonzero(car >= 0)[0]:
            sx[car[i]], sy[car[i]] = ax[i], ay[i]
    else:
        if not isinstance(shelves, list | tuple) or len(shelves) != S:
            raise ValueError(f"state['shelves'] must list {S} shelves, got {len(shelves)}")
        sx = np.array([as_int(s["x"], "shelf x") for s in shelves], dtype=np.int64)
        sy = np.array([as_int(s["y"], "shelf y") for s in shelves], dtype=np.int64)
    for s in range(S):
        if not (0 <= sx[s] < W and 0 <= sy[s] < H):
            raise ValueError(f"shelf {s}: position ({sx[s]}, {sy[s]}) outside the map")
    scells = sy * W + sx
    if len(set(scells.tolist())) != S:
        dup = [s for s in range(S) if (scells == scells[s]).sum() > 1]
        raise ValueError(f"shelves {dup} share a cell: at most one shelf per cell")
    for i in np.nonzero(car >= 0)[0]:
        if (sx[car[i]], sy[car[i]]) != (ax[i], ay[i]):
            raise ValueError(
                f"agent {i} carries shelf {car[i]} at ({sx[car[i]]}, {sy[car[i]]}), "
                f"but stands at ({ax[i]}, {ay[i]})"
            )
    carried_set = set(car[car >= 0].tolist())
    for s in range(S):
        if s not in carried_set and layout.highway[sy[s], sx[s]]:
            raise ValueError(
                f"shelf {s} rests on highway cell ({sx[s]}, {sy[s]}): only carried shelves may"
            )
    return sx, sy


def _requests(req: Any, n_requests: int, S: int) -> np.ndarray:
    """The request queue, checked: `n_requests` distinct shelf indices."""
    if not isinstance(req, list | tuple | np.ndarray) or len(req) != n_requests:
        raise ValueError(f"state['requests'] must list {n_requests} shelf indices, got {req!r}")
    req_arr = np.array([as_int(q, "request") for q in req], dtype=np.int64)
    if (req_arr < 0).any() or (req_arr >= S).any():
        raise ValueError(f"requests {req_arr.tolist()} must be shelf indices in 0..{S - 1}")
    if len(set(req_arr.tolist())) != len(req_arr):
        raise ValueError(f"requests {req_arr.tolist()} must be distinct")
    return req_arr
