"""Agents tests run torch on one thread (tests that need more set it themselves): on a shared
2-core machine, OpenMP threads competing with other processes make small ops ~10x slower."""

from collections.abc import Callable, Iterator

import numpy as np
import pytest
import torch

from warehouse_marl.agents import BatchedDQN, BatchedReplay


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Iterator[None]:
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


@pytest.fixture
def filled_replay() -> Callable[[BatchedDQN], BatchedReplay]:
    """`filled_replay(learner)`: a replay of 16 random transitions per run shaped for `learner`
    (actions < 4, observations in 0..4, terminations at 20%), the same numbers every call."""

    def make(learner: BatchedDQN) -> BatchedReplay:
        R, N, D = learner.R, learner.N, learner.obs_dim
        rep = BatchedReplay(R, 16, N, D)
        g = np.random.default_rng(0)
        for _ in range(16):
            rep.add(
                g.integers(0, 5, (R, N, D)),
                g.integers(0, 4, (R, N)),
                g.normal(size=(R, N)),
                g.integers(0, 5, (R, N, D)),
                g.random(R) < 0.2,
            )
        return rep

    return make
