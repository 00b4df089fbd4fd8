"""One step of RWARE's dynamics, by two kernels that take every decision from `rules.py`.

A step, in RWARE's order: FORWARD targets (clamped at walls); loaded robots refused entry into
shelf cells (`rules.blocks_entry`); conflicts (`conflicts.nx_commit`); moves (a carried shelf
moves with its robot); turns (`rules.TURN`); TOGGLE_LOAD (`rules.toggle_load`, paying
`Payout.returned`); deliveries goal by goal (`deliver`: pay, replace the request); REACHED
(`rules.reaches`); the clock and time limits (`rules.episode_over`).

`ArrayKernel` steps B envs with array operations on the `World`'s grids. `ListKernel` steps one
env on Python lists mirroring the `World` (numpy's per-call overhead would dominate one env; the
public arrays stay the truth and are written back in every step, the derived grids are rebuilt
when the array kernel takes over). Deliveries are rare, so both run the same per-env `deliver`.
`tests/sim/test_properties.py` checks that the two kernels agree step for step, and
`tests/sim/test_differential.py` that both agree with RWARE.
"""

from __future__ import annotations

from collections.abc import Callable, MutableSequence
from typing import Any

import numpy as np

from .conflicts import nx_commit
from .events import DELIVERED, REACHED, RETURNED
from .observe import EMPTY, observe_arrays, observe_lists, shelf_code
from .rng import EnvStreams
from .rules import (
    FORWARD,
    LEFT,
    N_ACTIONS,
    RIGHT,
    TOGGLE_DELIVERED,
    TOGGLE_EVENTS,
    TOGGLE_LOAD,
    TOGGLE_LOADED,
    TURN,
    TURN_TABLE,
    Payout,
    blocks_entry,
    episode_over,
    next_request,
    pack,
    reaches,
    toggle_load,
)
from .world import World

# rewards [B, N], events [B, N], deliveries [B, N], episode over [B], whether any env's is
StepOut = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]


def check_actions(actions: Any, n_envs: int, n_agents: int) -> np.ndarray:
    """`actions` as int64 `[B, N]` (`[N]` accepted when B == 1), or ValueError."""
    act = np.asarray(actions)
    if act.shape != (n_envs, n_agents):
        if n_envs == 1 and act.shape == (n_agents,):
            act = act[None]
        else:
            raise ValueError(
                f"actions must have shape (n_envs, n_agents) = {(n_envs, n_agents)}, "
                f"got {act.shape}"
            )
    if act.dtype != np.int64:
        if act.dtype.kind in "iu" or (act.dtype.kind == "f" and bool(np.all(act == np.round(act)))):
            act = act.astype(np.int64)
        else:
            raise ValueError(f"actions must be integers, got dtype {act.dtype}")
    if act.min() < 0 or act.max() >= N_ACTIONS:
        raise ValueError(f"actions must be in 0..{N_ACTIONS - 1}, got {act.tolist()}")
    return act


def deliver(
    shelf: int,
    agent: int,
    requests: MutableSequence,
    requested: MutableSequence,
    payout: Payout,
    rewards: MutableSequence,
    has_delivered: MutableSequence,
    deliveries: MutableSequence,
    events: MutableSequence,
    uniform: Callable[[], float],
) -> None:
    """RWARE's delivery of requested `shelf` by `agent` on a goal, in one env (lists or array rows).

    The request is replaced by a shelf drawn uniformly among the unrequested ones (one uniform;
    none drawn when every shelf is requested: then the request stays, where RWARE would crash).
    """
    n_free = len(requested) - 1 - len(requests)
    if n_free > 0:
        new = next_request(requested, int(uniform() * n_free))
        requests[list(requests).index(shelf)] = new
        requested[shelf + 1] = False
        requested[new + 1] = True
    if payout.everyone:
        for i in range(len(rewards)):
            rewards[i] += payout.everyone
    if payout.deliverer:
        rewards[agent] += payout.deliverer
    has_delivered[agent] = True
    deliveries[agent] += 1
    events[agent] |= DELIVERED


class ArrayKernel:
    """B envs at once, on the `World`'s arrays."""

    def __init__(self, world: World, streams: EnvStreams, payout: Payout, limits: tuple) -> None:
        self.w, self.streams, self.payout, self.limits = world, streams, payout, limits
        g = world.grid
        self.goal_cells = [world.env_base[:, 0] + c for c in g.goals]  # [B] flat index per goal
        self.ar = np.arange(world.n_agents, dtype=np.int64)

    def sync(self) -> None:
        """Nothing to mirror: this kernel works on the `World` itself."""

    def observe(self) -> np.ndarray:
        return observe_arrays(self.w)

    def step(self, actions: Any) -> StepOut:
        w, B, N = self.w, self.w.n_envs, self.w.n_agents
        act = check_actions(actions, B, N)
        rewards = np.zeros((B, N), dtype=np.float32)
        events = np.zeros((B, N), dtype=np.uint8)
        deliveries = np.zeros((B, N), dtype=np.int64)
        loaded = w.carried >= 0
        moved = self._move(act, loaded)
        if (act >= LEFT).any():
            w.agent_dir[...] = TURN_TABLE.take(act * 4 + w.agent_dir)
        tog = act == TOGGLE_LOAD
        if tog.any():
            self._toggle(tog, loaded, rewards, events)
        delivered = self._deliver(rewards, deliveries, events)
        if moved is not None:
            here = w.shelf_at.take(w.cell + w.env_base)
            req_here = w.requested.take(here + w.shelf_base)
            events |= reaches(moved, w.carried < 0, req_here).astype(np.uint8) * np.uint8(REACHED)
        w.inactive_steps += 1
        if delivered is not None:
            w.inactive_steps[delivered] = 0
        w.steps += 1
        over = episode_over(w.steps, w.inactive_steps, *self.limits)
        return rewards, events, deliveries, over, bool(over.any())

    def _move(self, act: np.ndarray, loaded: np.ndarray) -> np.ndarray | None:
        """FORWARD: targets, refused entries, conflicts, the move -> who moved (None: nobody)."""
        w = self.w
        g, boff, carried = w.grid, w.env_base, w.carried
        p = w.cell.copy()
        t = np.where(act == FORWARD, g.forward.take(w.agent_dir * g.stride + p), p)
        mov = t != p
        if not mov.any():
            return None
        occ = w.agent_at.take(t + boff) - 1  # robot at the target (-1: none)
        if (mov & loaded).any():
            # a shelf at the target stands unless the robot there (if any) carries it
            unloaded_there = (occ < 0) | (carried.take(np.maximum(occ, 0) + w.robot_base) < 0)
            standing = (w.shelf_at.take(t + boff) > 0) & unloaded_there
            cancel = mov & blocks_entry(loaded, standing)
            if cancel.any():
                mov &= ~cancel
                t = np.where(cancel, p, t)
            if not mov.any():
                return None
        moved = self._commit(p, t, mov, occ)
        newp = np.where(moved, t, p)
        gp, ngp = p + boff, newp + boff
        w.agent_at[gp] = 0
        w.agent_at[ngp] = w.ids
        lmv = moved & loaded
        if lmv.any():  # carried shelves move with their robots
            w.shelf_at[np.where(lmv, gp, g.dummy)] = 0
            w.shelf_at[np.where(lmv, ngp, g.dummy)] = carried + 1
            bi, ai = np.nonzero(lmv)
            sh = carried[bi, ai]
            w.shelf_x[bi, sh] = g.x[t[bi, ai]]
            w.shelf_y[bi, sh] = g.y[t[bi, ai]]
        w.cell[...] = newp
        w.agent_x[...] = g.x.take(newp)
        w.agent_y[...] = g.y.take(newp)
        return moved

    def _toggle(
        self, tog: np.ndarray, loaded: np.ndarray, rewards: np.ndarray, events: np.ndarray
    ) -> None:
        """TOGGLE_LOAD for the robots in `tog` (they did not move), through `rules.toggle_load`."""
        w = self.w
        cell = w.cell + w.env_base
        here = w.shelf_at.take(cell)  # shelf id + 1
        hd = w.has_delivered
        requested = w.requested.take(here + w.shelf_base)
        code = pack(loaded, here > 0, w.grid.highway.take(w.cell), hd, requested)
        w.carried[...] = np.where(tog, np.where(TOGGLE_LOADED.take(code), here - 1, -1), w.carried)
        hd[...] = np.where(tog, TOGGLE_DELIVERED.take(code), hd)
        events |= np.where(tog, TOGGLE_EVENTS.take(code), 0)
        if self.payout.returned:
            rewards += ((events & RETURNED) > 0) * np.float32(self.payout.returned)

    def _deliver(
        self, rewards: np.ndarray, deliveries: np.ndarray, events: np.ndarray
    ) -> np.ndarray | None:
        """Requested shelves on goals, goal by goal in RWARE's order -> envs that delivered."""
        w = self.w
        g, delivered = w.grid, None
        for gi, gc in enumerate(g.goals):
            sid = w.shelf_at.take(self.goal_cells[gi])  # [B] shelf id + 1 on this goal
            if not sid.any():
                continue
            hit = w.requested.take(sid + w.shelf_base[:, 0])
            if not hit.any():
                continue
            for e in np.nonzero(hit)[0].tolist():
                deliver(
                    int(sid[e]) - 1,
                    int(w.agent_at[e * g.stride + gc]) - 1,
                    w.requests[e],
                    w.requested[e],
                    self.payout,
                    rewards[e],
                    w.has_delivered[e],
                    deliveries[e],
                    events[e],
                    lambda e=e: self.streams.uniform(e),
                )
            delivered = hit if delivered is None else delivered | hit
        return delivered

    def _commit(self, p: np.ndarray, t: np.ndarray, mov: np.ndarray, occ: np.ndarray) -> np.ndarray:
        """The movers RWARE commits, bool `[B, N]`: all of them where no two robots contend."""
        N = self.w.n_agents
        conflict = (mov & (occ >= 0)).any(axis=1)
        if N > 1:
            tm = np.where(mov, t, -1 - self.ar)
            conflict |= (tm[:, :, None] == tm[:, None, :]).sum(axis=(1, 2)) > N
        if not conflict.any():
            return mov
        moved = mov.copy()
        x, y = self.w.grid.lists.x, self.w.grid.lists.y
        for e in np.nonzero(conflict)[0].tolist():
            cells = [(x[c], y[c]) for c in p[e].tolist()]
            targets = [(x[c], y[c]) for c in t[e].tolist()]
            moved[e] &= nx_commit(cells, targets)
        return moved


class ListKernel:
    """One env on Python lists mirroring env 0 of the `World` (`sync` copies them in)."""

    def __init__(self, world: World, streams: EnvStreams, payout: Payout, limits: tuple) -> None:
        if world.n_envs != 1:
            raise ValueError("the one-env kernel needs n_envs == 1")
        self.w, self.streams, self.payout = world, streams, payout
        self.max_steps, self.max_inactivity = limits
        self.n, self.stride, self.lists = world.n_agents, world.grid.stride, world.grid.lists
        self.sync()

    def sync(self) -> None:
        w, stride = self.w, self.w.grid.stride
        self.p = w.cell[0].tolist()
        self.d = w.agent_dir[0].tolist()
        self.car = w.carried[0].tolist()
        self.hd = w.has_delivered[0].tolist()
        self.ag = w.agent_at[:stride].tolist()
        self.sg = w.shelf_at[:stride].tolist()
        self.req = w.requests[0].tolist()
        self.rm = w.requested[0].tolist()
        self.steps = int(w.steps[0])
        self.inactive = int(w.inactive_steps[0])
        self._shelf_codes()

    def _shelf_codes(self) -> None:
        self.sc = [EMPTY]
        self.sc.extend([shelf_code(r) for r in self.rm[1:]])

    def observe(self) -> np.ndarray:
        return observe_lists(self.w.grid, self.p, self.d, self.car, self.ag, self.sg, self.sc)

    def _uniform(self) -> float:
        return self.streams.uniform(0)

    def step(self, actions: Any) -> StepOut:
        w, N = self.w, self.n
        if isinstance(actions, np.ndarray) and actions.dtype == np.int64 and actions.size == N:
            acts = actions.reshape(-1).tolist()
            if min(acts) < 0 or max(acts) >= N_ACTIONS:
                check_actions(actions, 1, N)  # raises with the message
        else:
            acts = check_actions(actions, 1, N)[0].tolist()
        rew, evs, dlv = [0.0] * N, [0] * N, [0] * N
        moved = self._move(acts)
        p, d, car, hd, sg, rm = self.p, self.d, self.car, self.hd, self.sg, self.rm
        turned = toggled = False
        hw = self.lists.highway
        for i in range(N):
            a = acts[i]
            if a == LEFT or a == RIGHT:
                d[i] = TURN[a][d[i]]
                turned = True
            elif a == TOGGLE_LOAD:
                c = p[i]
                s = sg[c]
                loaded, hd[i], e = toggle_load(car[i] >= 0, s > 0, hw[c], hd[i], rm[s])
                car[i] = s - 1 if loaded else -1
                evs[i] |= e
                if e & RETURNED:
                    rew[i] += self.payout.returned
                toggled = True
        if turned:
            w.agent_dir[0] = d
        if toggled:
            w.carried[0] = car
        delivered = self._deliver(rew, dlv, evs)
        if toggled or delivered:
            w.has_delivered[0] = hd
        for i in moved:
            if reaches(True, car[i] < 0, rm[sg[p[i]]]):
                evs[i] |= REACHED
        self.inactive = 0 if delivered else self.inactive + 1
        self.steps += 1
        w.steps[0] = self.steps
        w.inactive_steps[0] = self.inactive
        over = episode_over(self.steps, self.inactive, self.max_steps, self.max_inactivity)
        return (
            np.array([rew], dtype=np.float32),
            np.array([evs], dtype=np.uint8),
            np.array([dlv], dtype=np.int64),
            np.array([over]),
            over,
        )

    def _move(self, acts: list[int]) -> list[int]:
        """FORWARD: targets, refused entries, conflicts, the move -> the robots that moved."""
        if FORWARD not in acts:
            return []
        w, N, L = self.w, self.n, self.lists
        p, d, car, ag, sg = self.p, self.d, self.car, self.ag, self.sg
        stride, fwd = self.stride, L.forward
        t = [fwd[d[i] * stride + p[i]] if acts[i] == FORWARD else p[i] for i in range(N)]
        movers = [i for i in range(N) if t[i] != p[i]]
        if not movers:
            return movers
        for i in movers:
            o = ag[t[i]]  # a shelf there stands unless the robot there carries it
            if blocks_entry(car[i] >= 0, sg[t[i]] > 0 and (o == 0 or car[o - 1] < 0)):
                t[i] = p[i]
        movers = [i for i in movers if t[i] != p[i]]
        if not movers:
            return movers
        x, y = L.x, L.y
        targets = [t[i] for i in movers]
        if len(set(targets)) == len(targets) and not any(ag[c] for c in targets):
            moved = movers  # every mover heads for its own free cell
        else:
            commit = nx_commit([(x[c], y[c]) for c in p], [(x[c], y[c]) for c in t])
            moved = [i for i in movers if commit[i]]
        for i in moved:
            ag[p[i]] = 0
            if car[i] >= 0:
                sg[p[i]] = 0
        for i in moved:
            c = p[i] = t[i]
            ag[c] = i + 1
            if car[i] >= 0:  # the carried shelf moves with its robot
                sg[c] = car[i] + 1
                w.shelf_x[0, car[i]] = x[c]
                w.shelf_y[0, car[i]] = y[c]
        w.cell[0] = p
        w.agent_x[0] = [x[c] for c in p]
        w.agent_y[0] = [y[c] for c in p]
        return moved

    def _deliver(self, rew: list, dlv: list, evs: list) -> bool:
        """Requested shelves on goals, goal by goal in RWARE's order -> whether any was."""
        sg, rm, ag, delivered = self.sg, self.rm, self.ag, False
        for gc in self.lists.goals:
            s = sg[gc]
            if s and rm[s]:
                delivered = True
                args = (self.req, rm, self.payout, rew, self.hd, dlv, evs, self._uniform)
                deliver(s - 1, ag[gc] - 1, *args)
        if delivered:
            self.w.requests[0] = self.req
            self._shelf_codes()
        return delivered
