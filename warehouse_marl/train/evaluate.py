"""Greedy evaluation: a policy's episodes on their own simulator, priced by copies of the reward
models, so evaluating never moves training's simulator, RNG streams or reward-model state.

Usable outside training: give any policy with `act(obs [R, N, D]) -> actions [R, N]` (a learner
acts greedily when called without epsilon), a simulator of R envs, the R runs' reward models and a
seed per env. A policy with memory (a recurrent learner) also has `end_episodes(done [R])`, called
when episodes end.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from warehouse_marl.sim import VecWarehouse
from warehouse_marl.train.build import RewardGroups


class Policy(Protocol):
    def act(self, obs: np.ndarray) -> np.ndarray: ...


class EvalResult(NamedTuple):
    """Per-agent means over `episodes` episodes, each [R, N]."""

    task: np.ndarray  # what the sparse task reward pays (comparable across reward models)
    shaped: np.ndarray  # what the run's own reward model pays
    deliveries: np.ndarray
    episodes: int


def evaluate(
    policy: Policy,
    sim: VecWarehouse,
    rewards: RewardGroups,
    episodes: int,
    seeds: Sequence[int],
) -> EvalResult:
    """`episodes` greedy episodes per env of `sim` (reset with `seeds`, one per env).

    Every episode is priced with the reward models' current episode count m (eq. 14's lambda^m
    of training at this point): the copies never count their own episodes.
    """
    if episodes < 1:
        raise ValueError(f"episodes = {episodes}: must be >= 1")
    R, N = sim.n_envs, sim.n_agents
    obs = sim.reset(seed=list(seeds))
    models = rewards.copy()
    models.reset(np.ones(R, dtype=bool), count_episode=False)
    task = np.zeros((R, N))
    shaped = np.zeros((R, N))
    deliv = np.zeros((R, N))
    finished = np.zeros(R, dtype=np.int64)
    while (finished < episodes).any():
        obs, sim_r, _, _, info = sim.step(policy.act(obs))
        live = (finished < episodes)[:, None]
        step_shaped, step_task, _ = models(info["events"], sim_r)
        shaped += step_shaped * live
        task += step_task * live
        deliv += info["deliveries"] * live
        if info["done"].any():
            models.reset(info["done"], count_episode=False)
            if hasattr(policy, "end_episodes"):
                policy.end_episodes(info["done"])
            finished += info["done"]
    return EvalResult(task / episodes, shaped / episodes, deliv / episodes, episodes)
