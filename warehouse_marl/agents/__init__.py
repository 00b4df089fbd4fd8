"""Batched independent Q-learning (DQN / Double DQN) for packed runs: all Q-networks of a pack in
stacked tensors, with results independent of what a run is packed with."""

from .dqn import (
    BatchedAdam,
    BatchedDQN,
    UpdateStats,
    advantage_gap,
    clip_rows_,
    n_step_return,
    row_norm,
    td_loss,
    td_target,
)
from .explore import linear_epsilon, select_actions
from .qnet import BatchedQNet, network_seeds
from .replay import BatchedReplay

__all__ = [
    "BatchedAdam",
    "advantage_gap",
    "BatchedDQN",
    "BatchedQNet",
    "BatchedReplay",
    "UpdateStats",
    "clip_rows_",
    "n_step_return",
    "linear_epsilon",
    "network_seeds",
    "row_norm",
    "select_actions",
    "td_loss",
    "td_target",
]
