"""Scripted event sequences (flags as the sim raises them) for tests and debugging of rewards."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from warehouse_marl.rewards import RewardOut
from warehouse_marl.rewards.models import RewardModel
from warehouse_marl.sim.events import DELIVERED, DROPPED_UNDELIVERED, PICKED, REACHED, RETURNED

R, P, D, T, X = REACHED, PICKED, DELIVERED, RETURNED, DROPPED_UNDELIVERED
CYCLE = (R, P, D, T)  # one full action: reach, pick, deliver, return


def one(n_agents: int, agent: int, flag: int, n_envs: int = 1) -> np.ndarray:
    """Events [B, N] with `flag` for `agent` in every env, nothing for the others."""
    e = np.zeros((n_envs, n_agents), dtype=np.uint8)
    e[:, agent] = flag
    return e


def run(model: RewardModel, steps: Iterable[np.ndarray]) -> list[RewardOut]:
    """Feed steps of events; returns every step's output."""
    return [model(e, np.zeros(e.shape, np.float32)) for e in steps]


def run_agent(model: RewardModel, agent: int, flags: Sequence[int]) -> np.ndarray:
    """Feed one agent's flags (others idle, env 0..B-1 alike); returns shaped [steps, B, N]."""
    outs = run(model, [one(model.n_agents, agent, f, model.n_envs) for f in flags])
    return np.stack([o.shaped for o in outs])


def total(outs: list[RewardOut], field: str = "shaped") -> np.ndarray:
    return np.sum([getattr(o, field) for o in outs], axis=0, dtype=np.float64)
