"""Vectorised, RWARE-compatible warehouse simulator: B independent envs advanced by one `step`.

Why our own simulator: RWARE (robotic-warehouse 2.0.0, the paper's simulator) steps one env with
Python objects and a networkx graph per step; training packs many runs, so we keep the state of B
envs in numpy arrays and advance them together. The dynamics, observations and rewards reproduce
RWARE exactly (the differential test in `tests/sim/test_differential.py` is the judge), including
the order-dependent tie-breaks of its networkx conflict resolution.

Deliberate differences from RWARE, each switchable or unobservable:
- the step limit (and the inactivity limit) is reported as `truncated`; `time_limit="done"` reports
  it as `terminated` like RWARE;
- `has_delivered` is maintained for every reward type (RWARE only sets it under TWO_STAGE, where it
  is the only place it matters), because the `RETURNED` event needs it;
- random draws come from one numpy Generator per env (RWARE has one `np_random` per env too, but
  the streams differ, so episodes are not bit-identical to RWARE's for the same seed);
- if every shelf is requested (`request_queue_size == n_shelves`) a delivered request stays in the
  queue (RWARE would crash drawing from an empty candidate list).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import events as ev
from .layout import Layout, LayoutError, get_layout

__all__ = [
    "NOOP",
    "FORWARD",
    "LEFT",
    "RIGHT",
    "TOGGLE_LOAD",
    "N_ACTIONS",
    "DIR_UP",
    "DIR_DOWN",
    "DIR_LEFT",
    "DIR_RIGHT",
    "REWARD_TYPES",
    "VecWarehouse",
    "obs_dim_for",
]

NOOP, FORWARD, LEFT, RIGHT, TOGGLE_LOAD = 0, 1, 2, 3, 4
N_ACTIONS = 5
DIR_UP, DIR_DOWN, DIR_LEFT, DIR_RIGHT = 0, 1, 2, 3
REWARD_TYPES = ("individual", "global", "two_stage")

_DX = np.array([0, 0, -1, 1], dtype=np.int64)
_DY = np.array([-1, 1, 0, 0], dtype=np.int64)
# _TURN[action, dir] -> new dir. RWARE's wraplist UP, RIGHT, DOWN, LEFT: RIGHT turns clockwise.
_TURN = np.array(
    [
        [0, 1, 2, 3],  # NOOP
        [0, 1, 2, 3],  # FORWARD
        [2, 3, 1, 0],  # LEFT: UP->LEFT, DOWN->RIGHT, LEFT->DOWN, RIGHT->UP
        [3, 2, 0, 1],  # RIGHT: UP->RIGHT, DOWN->LEFT, LEFT->UP, RIGHT->DOWN
        [0, 1, 2, 3],  # TOGGLE_LOAD
    ],
    dtype=np.int64,
)
_TURN_FLAT = _TURN.reshape(-1)


def _build_cell_table() -> np.ndarray:
    """Window-cell features by code `acode * 4 + scode` (acode 0 empty / 1 + dir, scode 0/2/3).

    RWARE writes an empty cell's direction one-hot as [1, 0, 0, 0]; we keep that quirk.
    """
    table = np.zeros((20, 7), dtype=np.float32)
    for acode in range(5):
        for scode in range(4):
            row = table[acode * 4 + scode]
            row[0] = 1.0 if acode else 0.0
            row[1 + (acode - 1 if acode else 0)] = 1.0
            row[5] = 1.0 if scode >= 2 else 0.0
            row[6] = 1.0 if scode == 3 else 0.0
    return table


def _build_self_table() -> np.ndarray:
    """Own features after (x, y) by code `(carrying * 4 + dir) * 2 + on_highway`."""
    table = np.zeros((16, 6), dtype=np.float32)
    for carrying in range(2):
        for d in range(4):
            for hw in range(2):
                row = table[(carrying * 4 + d) * 2 + hw]
                row[0] = carrying
                row[1 + d] = 1.0
                row[5] = hw
    return table


_CELL_TABLE = _build_cell_table()
_SELF_TABLE = _build_self_table()


def obs_dim_for(sensor_range: int) -> int:
    """RWARE's flattened observation length with `msg_bits=0`."""
    return 8 + 7 * (2 * sensor_range + 1) ** 2


def _nx_commit(cells: list[tuple[int, int]], targets: list[tuple[int, int]]) -> list[bool]:
    """Which agents RWARE's networkx conflict resolution commits, emulated exactly for one env.

    RWARE builds `DiGraph` edges cell -> target (agent order), splits weakly connected components
    and commits the cycle (unless it is a swap) or `dag_longest_path`. Its tie-break among equal
    chains is "first predecessor in the component copy's node order", and networkx iterates a
    subgraph's nodes in the parent graph's order, except when the component has fewer than half the
    graph's nodes: then in the order of a Python `set` of `(x, y)` tuples. We rebuild the same dicts
    and sets here, so the hash-dependent order is the same as RWARE's (written against networkx
    3.6.1's `FilterAdjacency`/`_plain_bfs`; the differential test catches a change). Used by the
    fast path on every conflict and by the array path where it sees such a tie.
    """
    succ: dict[tuple[int, int], dict] = {}
    pred: dict[tuple[int, int], dict] = {}
    for s, t in zip(cells, targets, strict=True):
        for node in (s, t):
            if node not in succ:
                succ[node] = {}
                pred[node] = {}
        succ[s][t] = None
        pred[t][s] = None
    agent_at = {c: i for i, c in enumerate(cells)}
    committed = [False] * len(cells)
    seen: set = set()
    n_total = len(succ)
    for v0 in succ:
        if v0 in seen:
            continue
        # networkx _plain_bfs, same insertion order into the same kind of set
        comp = {v0}
        nextlevel = [v0]
        n_left = n_total - len(seen)
        done = False
        while nextlevel and not done:
            thislevel = nextlevel
            nextlevel = []
            for v in thislevel:
                for w in succ[v]:
                    if w not in comp:
                        comp.add(w)
                        nextlevel.append(w)
                for w in pred[v]:
                    if w not in comp:
                        comp.add(w)
                        nextlevel.append(w)
                if len(comp) == n_left:
                    done = True
                    break
        seen.update(comp)
        nodes = set(n for n in comp if n in succ)  # as networkx builds it: same set order
        if 2 * len(nodes) < n_total:
            order = [n for n in nodes if n in succ]
        else:
            order = [n for n in succ if n in nodes]
        # cycle? every node has out-degree <= 1, so follow successors from any node
        cycle: list[tuple[int, int]] | None = None
        for start in order:
            path: dict[tuple[int, int], int] = {}
            node = start
            while node not in path and succ[node]:
                path[node] = len(path)
                node = next(iter(succ[node]))
            if node in path:  # closed a cycle
                k = path[node]
                cycle = list(path)[k:]
            break
        if cycle is not None:
            if len(cycle) != 2:
                for node in cycle:
                    committed[agent_at[node]] = True
            continue
        # tree: predecessor lists in the copy's order (= order of u), dist as dag_longest_path
        cpred: dict[tuple[int, int], list] = {n: [] for n in order}
        for u in order:
            for w in succ[u]:
                cpred[w].append(u)
        dist: dict[tuple[int, int], tuple[int, Any]] = {}

        def longest(v: tuple[int, int], dist: dict = dist, cpred: dict = cpred) -> int:
            if v not in dist:
                best = (0, v)
                if cpred[v]:
                    best = max(((longest(u) + 1, u) for u in cpred[v]), key=lambda z: z[0])
                dist[v] = best
            return dist[v][0]

        root = next(n for n in order if not succ[n])
        longest(root)
        v = root
        while True:
            u = dist[v][1]
            if u == v:
                break
            committed[agent_at[u]] = True
            v = u
    return committed


class VecWarehouse:
    """B independent RWARE warehouses with N robots each, stepped together.

    State (numpy, one row per env): `agent_x, agent_y, agent_dir, carried` (`[B, N]`, carried =
    shelf index or -1), `has_delivered` (`[B, N]`), `shelf_x, shelf_y` (`[B, S]`), `requests`
    (`[B, Rq]`, distinct shelf indices), `steps` and `inactive_steps` (`[B]`, the latter counting
    steps since the last delivery). Treat them as read-only: change state through
    `load_state_dict`, which also rebuilds the occupancy grids the step and observations use.

    Auto-reset (`autoreset=True`, the default): an env whose episode ends in `step` (terminated or
    truncated) is reset inside that same `step`. The returned `obs` row is then the first
    observation of its new episode, `info["final_obs"]` holds the last observation of the episode
    that ended (it equals `obs` for the other envs, and is the same array as `obs` when no env
    ended), and rewards, events, `terminated` and `truncated` belong to the step that ended it.
    With `autoreset=False` ended envs keep stepping until `reset()`.

    Time limits: reaching `max_steps` (or `max_inactivity_steps` steps without a delivery, as
    RWARE) is reported as `truncated` by default; `time_limit="done"` reports it as `terminated`.

    RNG: env `i` draws from its own `numpy.random.Generator` (see `reset`), through a buffer of
    uniforms so that draws for many envs are one gather; `get_rng_state`/`set_rng_state`
    checkpoint it. One env (`n_envs == 1`) steps on Python lists (numpy's per-call overhead would
    dominate); the array path and that fast path are tested to agree step for step.
    """

    n_actions = N_ACTIONS

    def __init__(
        self,
        layout: Layout | str,
        n_agents: int | None = None,
        n_envs: int = 1,
        *,
        request_queue_size: int | None = None,
        max_steps: int | None = 500,
        sensor_range: int = 1,
        reward_type: str = "individual",
        time_limit: str = "truncate",
        max_inactivity_steps: int | None = None,
        autoreset: bool = True,
    ) -> None:
        self.layout = get_layout(layout)
        lay = self.layout
        if n_agents is None:
            if lay.default_agents is None:
                raise ValueError(f"layout {lay.name!r} has no default agent count: pass n_agents")
            n_agents = lay.default_agents
        n_agents, n_envs = _as_int(n_agents, "n_agents"), _as_int(n_envs, "n_envs")
        if n_agents < 1:
            raise ValueError(f"n_agents must be >= 1, got {n_agents}")
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        if n_agents > lay.n_cells:
            raise LayoutError(
                f"{n_agents} agents do not fit layout {lay.name!r}: it has {lay.n_cells} cells"
            )
        rq = (
            n_agents
            if request_queue_size is None
            else _as_int(request_queue_size, "request_queue_size")
        )
        if rq < 1:
            raise ValueError(f"request_queue_size must be >= 1, got {rq}")
        if rq > lay.n_shelves:
            raise LayoutError(
                f"request_queue_size {rq} exceeds the {lay.n_shelves} shelves "
                f"of layout {lay.name!r}"
            )
        sensor_range = _as_int(sensor_range, "sensor_range")
        if sensor_range < 0:
            raise ValueError(f"sensor_range must be >= 0, got {sensor_range}")
        rt = getattr(reward_type, "name", reward_type)
        rt = str(rt).lower()
        if rt not in REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {REWARD_TYPES}, got {reward_type!r}")
        if time_limit not in ("truncate", "done"):
            raise ValueError(f"time_limit must be 'truncate' or 'done', got {time_limit!r}")
        if max_steps is not None:
            max_steps = _as_int(max_steps, "max_steps")
            if max_steps < 1:
                raise ValueError(f"max_steps must be >= 1 or None, got {max_steps}")
        if max_inactivity_steps is not None:
            max_inactivity_steps = _as_int(max_inactivity_steps, "max_inactivity_steps")
            if max_inactivity_steps < 0:
                raise ValueError(
                    f"max_inactivity_steps must be >= 0 or None, got {max_inactivity_steps}"
                )

        self.n_envs = n_envs
        self.n_agents = n_agents
        self.n_shelves = lay.n_shelves
        self.request_queue_size = rq
        self.max_steps = max_steps
        self.max_inactivity_steps = max_inactivity_steps or None  # RWARE: falsy means none
        self.sensor_range = sensor_range
        self.reward_type = rt
        self.time_limit = time_limit
        self.autoreset = bool(autoreset)
        self.height, self.width = lay.height, lay.width
        self.goals = lay.goals
        self.obs_dim = obs_dim_for(sensor_range)

        B, N, S, H, W, r = n_envs, n_agents, self.n_shelves, lay.height, lay.width, sensor_range
        self._wp = W + 2 * r
        hp = H + 2 * r
        self._g = hp * self._wp  # padded cells per env; index self._g is a write-only dummy
        self._gs = self._g + 1  # stride between envs in the flat grids
        self._dummy = self._g
        self._boff = (np.arange(B, dtype=np.int64) * self._gs)[:, None]  # [B, 1]
        self._aoff = (np.arange(B, dtype=np.int64) * (N + 1))[:, None]  # rows of [B, N + 1]
        self._ar = np.arange(N, dtype=np.int64)
        self._roff = (np.arange(B, dtype=np.int64) * N)[:, None]  # rows of [B, N]
        self._ids = np.broadcast_to(self._ar + 1, (B, N))
        dy, dx = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
        self._woff = (dy * self._wp + dx).reshape(-1).astype(np.int64)  # row-major: y then x
        hw = np.zeros((hp, self._wp), dtype=bool)
        hw[r : r + H, r : r + W] = lay.highway
        self._hw = np.concatenate([hw.reshape(-1), [False]])
        slots = lay.shelf_slots
        self._slot_x = slots[:, 0].copy()
        self._slot_y = slots[:, 1].copy()
        sgrid0 = np.zeros(self._gs, dtype=np.int64)
        sgrid0[(self._slot_y + r) * self._wp + self._slot_x + r] = np.arange(1, S + 1)
        self._goal_p = np.array([(y + r) * self._wp + x + r for x, y in lay.goals], dtype=np.int64)
        # per padded cell: forward target by direction (clamped at walls), x and y
        px = np.full(self._gs, -1, dtype=np.int64)
        py = np.full(self._gs, -1, dtype=np.int64)
        fwd = np.tile(np.arange(self._gs, dtype=np.int64), 4)
        for yy in range(H):
            for xx in range(W):
                c = (yy + r) * self._wp + xx + r
                px[c], py[c] = xx, yy
                for dd in range(4):
                    nx = min(max(xx + int(_DX[dd]), 0), W - 1)
                    ny = min(max(yy + int(_DY[dd]), 0), H - 1)
                    fwd[dd * self._gs + c] = (ny + r) * self._wp + nx + r
        self._px, self._py, self._fwd = px, py, fwd
        self._soff = (np.arange(B, dtype=np.int64) * (S + 1))[:, None]  # rows of [B, S + 1]
        self._goal_g = [self._boff[:, 0] + g for g in self._goal_p]  # [B] global cell per goal
        self._envs = np.arange(B, dtype=np.int64)

        # state
        self.agent_x = np.zeros((B, N), dtype=np.int64)
        self.agent_y = np.zeros((B, N), dtype=np.int64)
        self.agent_dir = np.zeros((B, N), dtype=np.int64)
        self.carried = np.full((B, N), -1, dtype=np.int64)
        self.has_delivered = np.zeros((B, N), dtype=bool)
        self.shelf_x = np.broadcast_to(self._slot_x, (B, S)).copy()
        self.shelf_y = np.broadcast_to(self._slot_y, (B, S)).copy()
        self.requests = np.broadcast_to(np.arange(rq, dtype=np.int64), (B, rq)).copy()
        self.steps = np.zeros(B, dtype=np.int64)
        self.inactive_steps = np.zeros(B, dtype=np.int64)
        # derived: occupancy grids (flat, padded, id + 1) and request mask by shelf id (0 = none)
        self._agrid = np.zeros(B * self._gs, dtype=np.int64)
        self._sgrid = np.tile(sgrid0, B)
        self._reqmask = np.zeros((B, S + 1), dtype=bool)

        # RNG: one Generator per env, consumed through a buffer of uniforms
        self._reset_draws = H * W + N + S
        self._rcap = max(1024, 4 * self._reset_draws)
        self._rngs: list[np.random.Generator] | None = None
        self._rsnap: list[dict] = []
        self._rbuf = np.zeros((B, self._rcap), dtype=np.float64)
        self._rpos = np.zeros(B, dtype=np.int64)
        self._started = False
        self._p = np.zeros((B, N), dtype=np.int64)  # padded cell of each robot
        self._fast = B == 1  # one env: step on Python lists (numpy overhead dominates there)
        self.agent_x[:] = self._ar % W  # placeholder spawn until reset()
        self.agent_y[:] = self._ar // W
        self._rebuild_derived(np.arange(B))

    # ------------------------------------------------------------------ RNG

    def _seed(self, seed: int | Sequence[int] | None) -> None:
        B = self.n_envs
        if seed is None or isinstance(seed, int | np.integer):
            seqs = np.random.SeedSequence(None if seed is None else int(seed)).spawn(B)
            self._rngs = [np.random.default_rng(s) for s in seqs]
        else:
            seeds = list(seed)
            if len(seeds) != B:
                raise ValueError(f"seed sequence has {len(seeds)} entries, expected n_envs = {B}")
            self._rngs = [np.random.default_rng(int(s)) for s in seeds]
        self._rsnap = [{} for _ in range(B)]
        for e in range(B):
            self._refill(e)

    def _refill(self, e: int) -> None:
        assert self._rngs is not None
        rng = self._rngs[e]
        self._rsnap[e] = rng.bit_generator.state
        self._rbuf[e] = rng.random(self._rcap)
        self._rpos[e] = 0

    def _draw(self, envs: np.ndarray, count: int) -> np.ndarray:
        """`count` uniforms in [0, 1) for each env in `envs` (int array), from its own stream."""
        pos = self._rpos[envs]
        low = pos + count > self._rcap
        if low.any():
            for e in envs[low]:
                self._refill(int(e))
            pos = self._rpos[envs]
        out = self._rbuf[envs[:, None], pos[:, None] + np.arange(count)]
        self._rpos[envs] = pos + count
        return out

    def get_rng_state(self) -> list[dict]:
        """Per env `{"bit_generator": state at the last buffer refill, "pos": draws used since}`."""
        if self._rngs is None:
            raise RuntimeError("get_rng_state() before the first reset()")
        return [
            {"bit_generator": self._rsnap[e], "pos": int(self._rpos[e])} for e in range(self.n_envs)
        ]

    def set_rng_state(self, states: Sequence[dict]) -> None:
        """Restore what `get_rng_state` returned (same n_envs): later draws repeat exactly."""
        states = list(states)
        if len(states) != self.n_envs:
            raise ValueError(f"got {len(states)} RNG states, expected n_envs = {self.n_envs}")
        if self._rngs is None:
            self._rngs = [np.random.default_rng(0) for _ in range(self.n_envs)]
            self._rsnap = [{} for _ in range(self.n_envs)]
        for e, st in enumerate(states):
            if "bit_generator" not in st or "pos" not in st:
                raise ValueError(f"RNG state {e} must have keys 'bit_generator' and 'pos'")
            rng = self._rngs[e]
            rng.bit_generator.state = st["bit_generator"]
            self._refill(e)
            pos = int(st["pos"])
            if not 0 <= pos <= self._rcap:
                raise ValueError(f"RNG state {e}: pos {pos} outside [0, {self._rcap}]")
            self._rpos[e] = pos
        self._started = True

    # ------------------------------------------------------------------ reset

    def reset(self, seed: int | Sequence[int] | None = None) -> np.ndarray:
        """Start new episodes in all envs; returns obs float32 `[B, N, D]`.

        `seed` int: env `i` gets `default_rng(SeedSequence(seed).spawn(B)[i])`; a sequence of B
        ints: env `i` gets `default_rng(seed[i])` (so a run's env does not depend on its pack);
        None keeps the current streams (fresh entropy on the first reset).
        """
        if seed is not None or self._rngs is None:
            self._seed(seed)
        self._reset_envs(np.arange(self.n_envs))
        self._started = True
        return self.observe()

    def _reset_envs(self, envs: np.ndarray) -> None:
        """RWARE's spawn for the given envs: shelves on their slots, agents on distinct cells."""
        N, HW = self.n_agents, self.height * self.width
        u = self._draw(envs, self._reset_draws)
        cells = np.argsort(u[:, :HW], axis=1, kind="stable")[:, :N]
        dirs = (u[:, HW : HW + N] * 4).astype(np.int64)
        req = np.argsort(u[:, HW + N :], axis=1, kind="stable")[:, : self.request_queue_size]
        self.agent_x[envs] = cells % self.width
        self.agent_y[envs] = cells // self.width
        self.agent_dir[envs] = dirs
        self.carried[envs] = -1
        self.has_delivered[envs] = False
        self.shelf_x[envs] = self._slot_x
        self.shelf_y[envs] = self._slot_y
        self.requests[envs] = req
        self.steps[envs] = 0
        self.inactive_steps[envs] = 0
        self._rebuild_derived(envs)

    def _rebuild_derived(self, envs: np.ndarray) -> None:
        """Occupancy grids, padded positions and request mask of `envs` from the state arrays."""
        gs, r, wp = self._gs, self.sensor_range, self._wp
        base = (envs * gs)[:, None]
        a = self._agrid.reshape(self.n_envs, gs)
        s = self._sgrid.reshape(self.n_envs, gs)
        a[envs] = 0
        s[envs] = 0
        ap = (self.agent_y[envs] + r) * wp + self.agent_x[envs] + r
        self._p[envs] = ap
        self._agrid[base + ap] = self._ar + 1
        sp = (self.shelf_y[envs] + r) * wp + self.shelf_x[envs] + r
        self._sgrid[base + sp] = np.arange(1, self.n_shelves + 1)
        self._reqmask[envs] = False
        self._reqmask[envs[:, None], self.requests[envs] + 1] = True
        if self._fast:
            self._sync_lists()

    # ------------------------------------------------------------------ observation

    def observe(self) -> np.ndarray:
        """RWARE's flattened observation (`msg_bits=0`, absolute coordinates), float32 [B, N, D]."""
        if self._fast:
            return self._observe_fast()
        B, N = self.n_envs, self.n_agents
        p = self._p
        win = ((p + self._boff)[:, :, None] + self._woff).reshape(B, -1)  # [B, N * W2]
        aid = self._agrid.take(win)
        sid = self._sgrid.take(win)
        acode = np.zeros((B, N + 1), dtype=np.int64)
        acode[:, 1:] = self.agent_dir
        acode[:, 1:] += 1
        code = acode.take(aid + self._aoff) * 4
        code += self._reqmask.take(sid + self._soff)
        code += (sid > 0) * 2
        obs = np.empty((B, N, self.obs_dim), dtype=np.float32)
        obs[..., 0] = self.agent_x
        obs[..., 1] = self.agent_y
        scode = ((self.carried >= 0) * 4 + self.agent_dir) * 2 + self._hw.take(p)
        obs[..., 2:8] = _SELF_TABLE.take(scode, axis=0)
        obs[..., 8:] = _CELL_TABLE.take(code, axis=0).reshape(B, N, -1)
        return obs

    # ------------------------------------------------------------------ step

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every env by one step with `actions` int `[B, N]` (see the class docstring)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if self._fast:
            return self._step_fast(actions)
        act = self._check_actions(actions)
        B, N = self.n_envs, self.n_agents
        d, carried, boff = self.agent_dir, self.carried, self._boff
        loaded = carried >= 0
        p = self._p
        gp = p + boff  # global padded cells before the move
        fwd = act == FORWARD
        t = np.where(fwd, self._fwd.take(d * self._gs + p), p)  # clamped at walls
        mov = t != p
        moved = None
        if mov.any():
            occ = self._agrid.take(t + boff) - 1  # agent at the target (-1: free)
            lm = mov & loaded
            if lm.any():
                # RWARE: a loaded robot cannot enter a cell holding a shelf, unless a loaded
                # robot stands there (its shelf may leave with it); the forward becomes a NOOP.
                occ_loaded = (occ >= 0) & loaded.take(np.maximum(occ, 0) + self._roff)
                cancel = lm & (self._sgrid.take(t + boff) > 0) & ~occ_loaded
                if cancel.any():
                    mov &= ~cancel
                    t = np.where(cancel, p, t)
            if mov.any():
                moved = self._resolve(p, t, mov, occ)

        rewards = np.zeros((B, N), dtype=np.float32)
        events = np.zeros((B, N), dtype=np.uint8)
        deliveries = np.zeros((B, N), dtype=np.int64)

        # move robots (and the shelves they carry)
        ngp = gp
        if moved is not None:
            newp = np.where(moved, t, p)
            ngp = newp + boff
            self._agrid[gp] = 0
            self._agrid[ngp] = self._ids
            lmv = moved & loaded
            if lmv.any():
                self._sgrid[np.where(lmv, gp, self._dummy)] = 0
                self._sgrid[np.where(lmv, ngp, self._dummy)] = carried + 1
                bi, ai = np.nonzero(lmv)
                sh = carried[bi, ai]
                self.shelf_x[bi, sh] = self._px[t[bi, ai]]
                self.shelf_y[bi, sh] = self._py[t[bi, ai]]
            self._p = newp
            self.agent_x[...] = self._px.take(newp)
            self.agent_y[...] = self._py.take(newp)

        # turns
        if (act >= LEFT).any():
            self.agent_dir[...] = _TURN_FLAT.take(act * 4 + d)

        # load / unload (toggling robots never move, so their cell is unchanged)
        tog = act == TOGGLE_LOAD
        if tog.any():
            here = self._sgrid.take(gp)  # shelf id + 1
            pick = tog & ~loaded & (here > 0)
            drop = tog & loaded & ~self._hw.take(p)
            if pick.any():
                req_here = self._reqmask.take(here + self._soff)
                events |= (pick & req_here).astype(np.uint8) * np.uint8(ev.PICKED)
                carried[pick] = here[pick] - 1
            if drop.any():
                req_c = self._reqmask.take(carried + 1 + self._soff)
                hd = self.has_delivered
                events |= (drop & hd).astype(np.uint8) * np.uint8(ev.RETURNED)
                events |= (drop & ~hd & req_c).astype(np.uint8) * np.uint8(ev.DROPPED_UNDELIVERED)
                if self.reward_type == "two_stage":
                    rewards += (drop & hd) * np.float32(0.5)
                hd &= ~drop
                carried[drop] = -1

        # deliveries, goal by goal in RWARE's order
        delivered = None
        for g, gg in zip(self._goal_p, self._goal_g, strict=True):
            sid = self._sgrid.take(gg)  # [B] shelf id + 1 on this goal
            if not sid.any():
                continue
            hit = self._reqmask.take(sid + self._soff[:, 0])
            if not hit.any():
                continue
            envs = np.nonzero(hit)[0]
            self._deliver(envs, sid[envs] - 1, int(g), rewards, deliveries, events)
            if delivered is None:
                delivered = hit
            else:
                delivered = delivered | hit

        # REACHED: an unloaded robot arrives on a cell holding a (now) requested shelf
        if moved is not None:
            here = self._sgrid.take(ngp)
            reach = moved & (here > 0) & (carried < 0)
            if reach.any():
                reach &= self._reqmask.take(here + self._soff)
                events |= reach.astype(np.uint8) * np.uint8(ev.REACHED)

        self.inactive_steps += 1
        if delivered is not None:
            self.inactive_steps[delivered] = 0
        self.steps += 1
        limit = self.steps >= self.max_steps if self.max_steps else np.zeros(B, dtype=bool)
        if self.max_inactivity_steps:
            limit = limit | (self.inactive_steps >= self.max_inactivity_steps)
        if self.time_limit == "done":
            terminated, truncated = limit, np.zeros(B, dtype=bool)
        else:
            terminated, truncated = np.zeros(B, dtype=bool), limit

        obs = self.observe()
        final_obs = obs
        if self.autoreset and limit.any():
            self._reset_envs(np.nonzero(limit)[0])
            obs = self.observe()
        info = {
            "events": events,
            "deliveries": deliveries,
            "final_obs": final_obs,
            "done": limit.copy(),
        }
        return obs, rewards, terminated, truncated, info

    def _check_actions(self, actions: Any) -> np.ndarray:
        B, N = self.n_envs, self.n_agents
        act = np.asarray(actions)
        if act.shape != (B, N):
            if B == 1 and act.shape == (N,):
                act = act[None]
            else:
                raise ValueError(
                    f"actions must have shape (n_envs, n_agents) = {(B, N)}, got {act.shape}"
                )
        if act.dtype != np.int64:
            if act.dtype.kind in "iu" or (
                act.dtype.kind == "f" and bool(np.all(act == np.round(act)))
            ):
                act = act.astype(np.int64)
            else:
                raise ValueError(f"actions must be integers, got dtype {act.dtype}")
        if act.min() < 0 or act.max() >= N_ACTIONS:
            raise ValueError(f"actions must be in 0..{N_ACTIONS - 1}, got {act.tolist()}")
        return act

    def _deliver(
        self,
        envs: np.ndarray,
        sid: np.ndarray,
        g: int,
        rewards: np.ndarray,
        deliveries: np.ndarray,
        events: np.ndarray,
    ) -> None:
        """Replace delivered requests by uniformly drawn unrequested shelves; pay RWARE's reward."""
        S, Rq = self.n_shelves, self.request_queue_size
        aid = self._agrid[envs * self._gs + g] - 1
        slot = np.argmax(self.requests[envs] == sid[:, None], axis=1)
        if S > Rq:
            u = self._draw(envs, 1)[:, 0]
            k = (u * (S - Rq)).astype(np.int64)
            free = ~self._reqmask[envs, 1:]
            new = np.argmax(np.cumsum(free, axis=1) > k[:, None], axis=1)
            self.requests[envs, slot] = new
            self._reqmask[envs, sid + 1] = False
            self._reqmask[envs, new + 1] = True
        if self.reward_type == "global":
            rewards[envs] += 1.0
        elif self.reward_type == "individual":
            rewards[envs, aid] += 1.0
        else:
            rewards[envs, aid] += 0.5
        self.has_delivered[envs, aid] = True
        deliveries[envs, aid] += 1
        events[envs, aid] |= ev.DELIVERED

    # ------------------------------------------------------------------ conflicts

    def _resolve(
        self, p: np.ndarray, t: np.ndarray, mov: np.ndarray, occ: np.ndarray
    ) -> np.ndarray:
        """The movers RWARE commits, bool `[B, N]`; envs without a conflict are decided at once."""
        N = self.n_agents
        blocked = mov & (occ >= 0)
        conflict = blocked.any(axis=1)
        if N > 1:
            tm = np.where(mov, t, -1 - self._ar)
            conflict |= (tm[:, :, None] == tm[:, None, :]).sum(axis=(1, 2)) > N
        if not conflict.any():
            return mov  # every mover heads for its own free cell
        envs = np.nonzero(conflict)[0]
        moved = mov.copy()
        moved[envs] = mov[envs] & self._resolve_conflicts(p[envs], t[envs], mov[envs], occ[envs])
        return moved

    def _resolve_conflicts(
        self, p: np.ndarray, t: np.ndarray, mov: np.ndarray, occ: np.ndarray
    ) -> np.ndarray:
        """RWARE's networkx resolution on `[K, N]` envs, as array operations over agents.

        Each robot's cell has one out-edge (to its target), so a weak component holds at most one
        cycle: robots on a cycle of length 1 (standing) or >= 3 (rotation) move, a swap blocks the
        whole component. A component without a cycle is a tree rooted at a free cell; the longest
        chain moves, ties broken by the first predecessor in networkx's node order (`_nx_commit`).
        """
        K, N = p.shape
        ar = self._ar
        nxt = np.where(mov, np.where(occ >= 0, occ, N), ar)  # N: the free target cell
        nxt_ext = np.concatenate([nxt, np.full((K, 1), N, dtype=np.int64)], axis=1).reshape(-1)
        aoff = (np.arange(K, dtype=np.int64) * (N + 1))[:, None]
        cur = nxt
        path = np.broadcast_to(np.eye(N, dtype=bool), (K, N, N)).copy()  # [k, j, i]: i on j's path
        clen = np.zeros((K, N), dtype=np.int64)
        for k in range(1, N + 1):
            hit = (cur == ar) & (clen == 0)
            clen[hit] = k
            path |= cur[:, :, None] == ar
            cur = nxt_ext.take(cur + aoff)
        tree = cur == N
        commit = (clen >= 3) & ~tree
        if not tree.any():
            return commit
        path &= tree[:, :, None]
        depth = path.sum(axis=2)  # robots from j to the free cell, j included
        m = np.where(path, depth[:, :, None], 0).max(axis=1)  # deepest robot queued behind i
        child = mov[:, :, None] & (nxt[:, :, None] == ar) & (ar[:, None] != ar)  # [k, j, i]
        minchild = np.where(child, ar[:, None], N).min(axis=1)
        # position of a robot's cell in networkx's node order: its first mention in the edge list
        key = np.minimum(2 * ar, 2 * minchild + 1)
        score = m * (4 * N + 4) - key
        sib = tree[:, :, None] & tree[:, None, :] & (t[:, :, None] == t[:, None, :])
        best = np.where(sib, score[:, None, :], -(1 << 40)).max(axis=2)
        chosen = tree & (score >= best)
        commit |= tree & ~(path & ~chosen[:, None, :]).any(axis=2)
        # a tie in a component with fewer than half the graph's nodes follows a set's order
        mmax = np.where(sib, m[:, None, :], -1).max(axis=2)
        tie = tree & ((sib & (m[:, None, :] == mmax[:, :, None])).sum(axis=2) >= 2)
        if tie.any():
            front = tree & (nxt == N)
            root = np.where(path & front[:, None, :], t[:, None, :], 0).sum(axis=2)
            same_root = tree[:, :, None] & tree[:, None, :] & (root[:, :, None] == root[:, None, :])
            comp = same_root.sum(axis=2) + 1
            first = front & ~(
                front[:, None, :] & (t[:, :, None] == t[:, None, :]) & (ar[None, :] < ar[:, None])
            ).any(axis=2)
            gsize = N + first.sum(axis=1)
            need = (tie & (2 * comp < gsize[:, None])).any(axis=1)
            for b in np.nonzero(need)[0]:
                px, py = self._px, self._py
                cells = [(int(px[c]), int(py[c])) for c in p[b]]
                targets = [(int(px[c]), int(py[c])) for c in t[b]]
                commit[b] = _nx_commit(cells, targets)
        return commit

    # ------------------------------------------------------------------ B = 1 fast path

    def _set_fast(self, fast: bool) -> None:
        """Switch the single-env pure-Python path on or off (tests compare both paths)."""
        if fast and self.n_envs != 1:
            raise ValueError("the fast path needs n_envs == 1")
        self._fast = bool(fast)
        self._rebuild_derived(self._envs)

    def _sync_lists(self) -> None:
        """Python-list mirrors of env 0 for the fast path (numpy arrays stay the public truth)."""
        self._l_p = self._p[0].tolist()
        self._l_d = self.agent_dir[0].tolist()
        self._l_c = self.carried[0].tolist()
        self._l_hd = self.has_delivered[0].tolist()
        self._l_ag = self._agrid[: self._gs].tolist()
        self._l_sg = self._sgrid[: self._gs].tolist()
        self._l_req = self.requests[0].tolist()
        self._l_rm = self._reqmask[0].tolist()
        self._l_steps = int(self.steps[0])
        self._l_inact = int(self.inactive_steps[0])
        if not hasattr(self, "_t_fwd"):
            self._t_fwd = self._fwd.tolist()
            self._t_px = self._px.tolist()
            self._t_py = self._py.tolist()
            self._t_hw = self._hw.tolist()
            self._t_woff = self._woff.tolist()
            self._t_turn = _TURN.tolist()
            self._t_goals = [int(g) for g in self._goal_p]

    def _observe_fast(self) -> np.ndarray:
        N = self.n_agents
        ag, sg, rm, p, d = self._l_ag, self._l_sg, self._l_rm, self._l_p, self._l_d
        acode = [0]
        acode.extend(x + 1 for x in d)
        woff = self._t_woff
        codes = []
        for c in p:
            for o in woff:
                s = sg[c + o]
                codes.append(acode[ag[c + o]] * 4 + ((3 if rm[s] else 2) if s else 0))
        hw, car = self._t_hw, self._l_c
        scode = [((car[i] >= 0) * 4 + d[i]) * 2 + hw[p[i]] for i in range(N)]
        obs = np.empty((1, N, self.obs_dim), dtype=np.float32)
        obs[0, :, 0] = [self._t_px[c] for c in p]
        obs[0, :, 1] = [self._t_py[c] for c in p]
        obs[0, :, 2:8] = _SELF_TABLE.take(scode, axis=0)
        obs[0, :, 8:] = _CELL_TABLE.take(codes, axis=0).reshape(N, -1)
        return obs

    def _step_fast(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """`step` for one env on Python lists: RWARE's rules agent by agent, no array overhead."""
        N = self.n_agents
        if isinstance(actions, np.ndarray) and actions.dtype == np.int64 and actions.size == N:
            acts = actions.reshape(-1).tolist()
            if min(acts) < 0 or max(acts) >= N_ACTIONS:
                self._check_actions(actions)  # raises with the message
        else:
            acts = self._check_actions(actions)[0].tolist()
        p, d, car, hd = self._l_p, self._l_d, self._l_c, self._l_hd
        ag, sg, rm = self._l_ag, self._l_sg, self._l_rm
        gs, fwd = self._gs, self._t_fwd
        t = [fwd[d[i] * gs + p[i]] if acts[i] == FORWARD else p[i] for i in range(N)]
        movers = [i for i in range(N) if t[i] != p[i]]
        rew = [0.0] * N
        evs = [0] * N
        dlv = [0] * N
        moved: list[int] = []
        if movers:
            for i in movers:
                if car[i] >= 0 and sg[t[i]]:
                    o = ag[t[i]]
                    if not (o and car[o - 1] >= 0):
                        t[i] = p[i]  # loaded robot into a standing shelf: NOOP
            movers = [i for i in movers if t[i] != p[i]]
            if movers:
                targets = [t[i] for i in movers]
                if len(set(targets)) == len(targets) and not any(ag[c] for c in targets):
                    moved = movers
                else:
                    px, py = self._t_px, self._t_py
                    commit = _nx_commit([(px[c], py[c]) for c in p], [(px[c], py[c]) for c in t])
                    moved = [i for i in movers if commit[i]]
        if moved:
            px, py = self._t_px, self._t_py
            for i in moved:
                ag[p[i]] = 0
                if car[i] >= 0:
                    sg[p[i]] = 0
            for i in moved:
                c = p[i] = t[i]
                ag[c] = i + 1
                if car[i] >= 0:
                    sg[c] = car[i] + 1
                    self.shelf_x[0, car[i]] = px[c]
                    self.shelf_y[0, car[i]] = py[c]
            self._p[0] = p
            self.agent_x[0] = [px[c] for c in p]
            self.agent_y[0] = [py[c] for c in p]
        turned = toggled = False
        hw = self._t_hw
        for i in range(N):
            a = acts[i]
            if a == LEFT or a == RIGHT:
                d[i] = self._t_turn[a][d[i]]
                turned = True
            elif a == TOGGLE_LOAD:
                c = p[i]
                if car[i] < 0:
                    s = sg[c]
                    if s:
                        car[i] = s - 1
                        toggled = True
                        if rm[s]:
                            evs[i] |= ev.PICKED
                elif not hw[c]:
                    if hd[i]:
                        evs[i] |= ev.RETURNED
                        if self.reward_type == "two_stage":
                            rew[i] += 0.5
                    elif rm[car[i] + 1]:
                        evs[i] |= ev.DROPPED_UNDELIVERED
                    hd[i] = False
                    car[i] = -1
                    toggled = True
        if turned:
            self.agent_dir[0] = d
        if toggled:
            self.carried[0] = car
        delivered = False
        for g in self._t_goals:
            s = sg[g]
            if not s or not rm[s]:
                continue
            delivered = True
            sid, aid = s - 1, ag[g] - 1
            S, Rq = self.n_shelves, self.request_queue_size
            if S > Rq:
                k = int(self._draw(self._envs, 1)[0, 0] * (S - Rq))
                for new in range(S):
                    if not rm[new + 1]:
                        if k == 0:
                            break
                        k -= 1
                slot = self._l_req.index(sid)
                self._l_req[slot] = new
                self.requests[0, slot] = new
                rm[s] = False
                rm[new + 1] = True
                self._reqmask[0, s] = False
                self._reqmask[0, new + 1] = True
            if self.reward_type == "global":
                for i in range(N):
                    rew[i] += 1.0
            elif self.reward_type == "individual":
                rew[aid] += 1.0
            else:
                rew[aid] += 0.5
            hd[aid] = True
            dlv[aid] += 1
            evs[aid] |= ev.DELIVERED
        if toggled or delivered:
            self.has_delivered[0] = hd
        for i in moved:
            s = sg[p[i]]
            if s and car[i] < 0 and rm[s]:
                evs[i] |= ev.REACHED
        self._l_inact = 0 if delivered else self._l_inact + 1
        self._l_steps += 1
        self.steps[0] = self._l_steps
        self.inactive_steps[0] = self._l_inact
        limit = bool(
            (self.max_steps and self._l_steps >= self.max_steps)
            or (self.max_inactivity_steps and self._l_inact >= self.max_inactivity_steps)
        )
        done = np.array([limit])
        if self.time_limit == "done":
            terminated, truncated = done, np.zeros(1, dtype=bool)
        else:
            terminated, truncated = np.zeros(1, dtype=bool), done
        obs = self._observe_fast()
        final_obs = obs
        if limit and self.autoreset:
            self._reset_envs(self._envs)
            obs = self._observe_fast()
        info = {
            "events": np.array([evs], dtype=np.uint8),
            "deliveries": np.array([dlv], dtype=np.int64),
            "final_obs": final_obs,
            "done": done,
        }
        return obs, np.array([rew], dtype=np.float32), terminated, truncated, info

    # ------------------------------------------------------------------ state in / out

    def state_dict(self, env: int = 0) -> dict[str, Any]:
        """Env `env`'s world as plain JSON-able values (RNG excluded: see `get_rng_state`)."""
        e = self._env_index(env)
        return {
            "height": int(self.height),
            "width": int(self.width),
            "goals": [[int(gx), int(gy)] for gx, gy in self.goals],
            "agents": [
                {
                    "x": int(self.agent_x[e, i]),
                    "y": int(self.agent_y[e, i]),
                    "dir": int(self.agent_dir[e, i]),
                    "carrying": None if self.carried[e, i] < 0 else int(self.carried[e, i]),
                    "has_delivered": bool(self.has_delivered[e, i]),
                }
                for i in range(self.n_agents)
            ],
            "shelves": [
                {"x": int(self.shelf_x[e, s]), "y": int(self.shelf_y[e, s])}
                for s in range(self.n_shelves)
            ],
            "requests": [int(q) for q in self.requests[e]],
            "steps": int(self.steps[e]),
            "inactive_steps": int(self.inactive_steps[e]),
        }

    def load_state_dict(self, state: dict[str, Any], env: int = 0) -> None:
        """Set env `env` to `state` (as from `state_dict`), validating it first.

        `shelves` may be omitted (shelves on their slots, carried ones under their robots),
        `has_delivered`, `steps` and `inactive_steps` default to False / 0.
        """
        e = self._env_index(env)
        N, S, H, W = self.n_agents, self.n_shelves, self.height, self.width
        if not isinstance(state, dict):
            raise ValueError(f"state must be a dict, got {type(state).__name__}")
        if "height" in state and (state["height"], state["width"]) != (H, W):
            raise ValueError(
                f"state is for a {state['height']}x{state['width']} grid (HxW), this env is {H}x{W}"
            )
        if "goals" in state and [tuple(g) for g in state["goals"]] != list(self.goals):
            raise ValueError(
                f"state goals {state['goals']} differ from the layout's {list(self.goals)}"
            )
        agents = state.get("agents")
        if not isinstance(agents, list | tuple) or len(agents) != N:
            raise ValueError(f"state['agents'] must be a list of {N} agents, got {agents!r}")
        ax, ay, ad = np.zeros(N, np.int64), np.zeros(N, np.int64), np.zeros(N, np.int64)
        car, hd = np.full(N, -1, np.int64), np.zeros(N, bool)
        for i, a in enumerate(agents):
            try:
                ax[i], ay[i], ad[i] = (
                    _as_int(a["x"], "x"),
                    _as_int(a["y"], "y"),
                    _as_int(a["dir"], "dir"),
                )
            except (KeyError, TypeError) as exc:
                raise ValueError(f"agent {i}: needs integer keys x, y, dir ({exc})") from exc
            if not (0 <= ax[i] < W and 0 <= ay[i] < H):
                raise ValueError(f"agent {i}: position ({ax[i]}, {ay[i]}) outside the {W}x{H} map")
            if not 0 <= ad[i] < 4:
                raise ValueError(f"agent {i}: dir {ad[i]} not in 0..3 (UP, DOWN, LEFT, RIGHT)")
            c = a.get("carrying")
            if c is not None:
                c = _as_int(c, "carrying")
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
        shelves = state.get("shelves")
        if shelves is None:
            sx, sy = self._slot_x.copy(), self._slot_y.copy()
            for i in np.nonzero(car >= 0)[0]:
                sx[car[i]], sy[car[i]] = ax[i], ay[i]
        else:
            if not isinstance(shelves, list | tuple) or len(shelves) != S:
                raise ValueError(f"state['shelves'] must list {S} shelves, got {len(shelves)}")
            sx = np.array([_as_int(s["x"], "shelf x") for s in shelves], dtype=np.int64)
            sy = np.array([_as_int(s["y"], "shelf y") for s in shelves], dtype=np.int64)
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
        carried_set = set(held.tolist())
        for s in range(S):
            if s not in carried_set and self.layout.highway[sy[s], sx[s]]:
                raise ValueError(
                    f"shelf {s} rests on highway cell ({sx[s]}, {sy[s]}): only carried shelves may"
                )
        req = state.get("requests")
        if not isinstance(req, list | tuple | np.ndarray) or len(req) != self.request_queue_size:
            raise ValueError(
                f"state['requests'] must list {self.request_queue_size} shelf indices, got {req!r}"
            )
        req_arr = np.array([_as_int(q, "request") for q in req], dtype=np.int64)
        if (req_arr < 0).any() or (req_arr >= S).any():
            raise ValueError(f"requests {req_arr.tolist()} must be shelf indices in 0..{S - 1}")
        if len(set(req_arr.tolist())) != len(req_arr):
            raise ValueError(f"requests {req_arr.tolist()} must be distinct")
        steps = _as_int(state.get("steps", 0), "steps")
        inactive = _as_int(state.get("inactive_steps", 0), "inactive_steps")
        if steps < 0 or inactive < 0:
            raise ValueError("steps and inactive_steps must be >= 0")

        self.agent_x[e], self.agent_y[e], self.agent_dir[e] = ax, ay, ad
        self.carried[e], self.has_delivered[e] = car, hd
        self.shelf_x[e], self.shelf_y[e] = sx, sy
        self.requests[e] = req_arr
        self.steps[e], self.inactive_steps[e] = steps, inactive
        self._rebuild_derived(np.array([e]))
        if self._rngs is None:
            self._seed(None)
        self._started = True

    def _env_index(self, env: int) -> int:
        e = _as_int(env, "env")
        if not 0 <= e < self.n_envs:
            raise IndexError(f"env {env} out of range for n_envs = {self.n_envs}")
        return e

    # ------------------------------------------------------------------ misc

    def render(self, env: int = 0) -> np.ndarray:
        """RGB picture of env `env`, uint8 `[H_px, W_px, 3]` (see `render.py`)."""
        from .render import render_rgb

        return render_rgb(self, self._env_index(env))

    def __repr__(self) -> str:
        return (
            f"VecWarehouse(layout={self.layout.name!r}, n_agents={self.n_agents}, "
            f"n_envs={self.n_envs}, reward_type={self.reward_type!r})"
        )


def _as_int(v: Any, name: str) -> int:
    """An exact integer (numpy ints accepted; bools and fractional floats refused)."""
    if isinstance(v, bool | np.bool_):
        raise ValueError(f"{name} must be an integer, got {v!r}")
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating) and float(v).is_integer():
        return int(v)
    raise ValueError(f"{name} must be an integer, got {v!r}")
