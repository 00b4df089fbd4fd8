"""Greedy evaluation as a function: priced with training's m in every episode, state untouched."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from warehouse_marl.sim import VecWarehouse
from warehouse_marl.sim.planner import BFSPlanner
from warehouse_marl.train.build import RewardGroups
from warehouse_marl.train.evaluate import evaluate

# one table, every segment decayed by eq. 14 (lam**m), or not decayed at all
DECAYED = {
    "name": "t",
    "model": "segmented",
    "relationship": "individual",
    "segments": {"reach": 0.1, "pick": 0.2, "deliver": 0.3, "return": 0.4},
    "decay": "rm1",
    "exempt": [],
    "lam": 0.5,
}
UNDECAYED = {**DECAYED, "decay": "none"}


def _groups(R: int, N: int, m: int, cfg: dict = DECAYED) -> RewardGroups:
    groups = RewardGroups([OmegaConf.create(cfg)] * R, N, total_episodes=100)
    quiet = np.zeros((R, N), np.uint8)
    for _ in range(m):  # m training episodes
        groups(quiet, np.zeros((R, N), np.float32))
        groups.reset(np.ones(R, dtype=bool))
    return groups


@pytest.mark.parametrize("m", [0, 2])
def test_every_evaluation_episode_is_priced_with_trainings_m(m):
    R, N = 2, 2
    sim = VecWarehouse("paper-compact", N, n_envs=R, max_steps=120)

    def run(groups, episodes):  # the planner and the seeds fix the trajectories
        return evaluate(BFSPlanner(sim, seed=0), sim, groups, episodes=episodes, seeds=[5, 6])

    groups = _groups(R, N, m)
    decayed, flat = run(groups, 3), run(_groups(R, N, m, UNDECAYED), 3)
    assert decayed.episodes == 3
    # the later episodes pay too (otherwise this test could not tell)
    assert 3 * flat.shaped.sum() > run(_groups(R, N, m, UNDECAYED), 1).shaped.sum() > 0
    # a copy that counted its own episodes would price episodes 2 and 3 with lam**(m+1), lam**(m+2)
    np.testing.assert_allclose(decayed.shaped, 0.5**m * flat.shaped, rtol=1e-6)
    for _, model in groups.groups:  # training's reward models are untouched
        assert (model.m == m).all()


def test_evaluation_is_a_function_of_its_seeds():
    sim = VecWarehouse("paper-compact", 2, n_envs=2, max_steps=60)
    groups = _groups(2, 2, 0)
    a = evaluate(BFSPlanner(sim, seed=0), sim, groups, episodes=2, seeds=[1, 2])
    b = evaluate(BFSPlanner(sim, seed=0), sim, groups, episodes=2, seeds=[1, 2])
    c = evaluate(BFSPlanner(sim, seed=0), sim, groups, episodes=2, seeds=[3, 4])
    assert all(np.array_equal(x, y) for x, y in zip(a[:3], b[:3], strict=True))
    assert not np.array_equal(a.deliveries, c.deliveries)


class _Memory:
    """A policy with memory: NOOP always, recording when it is told that episodes ended."""

    def __init__(self, R: int, N: int):
        self.R, self.N, self.steps_in_episode, self.ended = R, N, np.zeros(R, int), []

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.steps_in_episode += 1
        return np.zeros((self.R, self.N), np.int64)

    def end_episodes(self, done: np.ndarray) -> None:
        self.ended.append((done.copy(), self.steps_in_episode.copy()))
        self.steps_in_episode[done] = 0


def test_a_policy_with_memory_is_told_when_each_episode_ends():
    sim = VecWarehouse("paper-compact", 2, n_envs=2, max_steps=30)
    policy = _Memory(2, 2)
    evaluate(policy, sim, _groups(2, 2, 0), episodes=3, seeds=[1, 2])
    assert len(policy.ended) == 3
    for done, steps in policy.ended:  # after every 30 steps, for both envs
        assert done.all() and (steps == 30).all()
