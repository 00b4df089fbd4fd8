"""Relationship types (section 3.2.2): how a delivery (completion) reward is shared among agents.

Only the delivery is shared: it is the goal achievement the paper's relationship types talk about.
The split never creates reward: the shares of one delivery add up to the delivery's value, so the
team's total for a full action stays within max_reward (eq. 10).
"""

from __future__ import annotations

import numpy as np

from warehouse_marl.rewards.config import RELATIONSHIPS, RewardConfigError, check_agents


def share_weights(relationship: str, w: float, n_agents: int) -> tuple[float, float]:
    """Fractions of one delivery's value paid to (the achiever, each other agent)."""
    if relationship == "individual":
        return 1.0, 0.0  # RWARE's default: the achiever alone
    if relationship == "cooperative":
        return 1.0 / n_agents, 1.0 / n_agents  # eq. 11: evenly divided (= eq. 2 team average)
    if relationship == "mixed":
        check_agents(relationship, n_agents)
        return w, (1.0 - w) / (n_agents - 1)  # eq. 12 (achiever) and eq. 13 (each other agent)
    raise RewardConfigError(
        f"reward.relationship = {relationship!r}: must be one of {list(RELATIONSHIPS)}"
    )


def split_delivery(pot: np.ndarray, self_share: float, other_share: float) -> np.ndarray:
    """Share each agent's delivery value `pot` [B, N] among its env's agents -> [B, N].

    Agent j receives `self_share * pot[j] + other_share * sum_{i != j} pot[i]`; with two
    deliveries in one step (different agents) the shares add.
    """
    total = pot.sum(axis=1, keepdims=True)
    return self_share * pot + other_share * (total - pot)
