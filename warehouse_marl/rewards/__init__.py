"""Reward models of section 3: the partial-action FSM, relationship types and the dual model."""

from warehouse_marl.rewards.config import (
    DECAYS,
    MODELS,
    RELATIONSHIPS,
    SEGMENTS,
    SWITCHES,
    RewardConfig,
    RewardConfigError,
    coerce_config,
    register_configs,
    validate_config,
)
from warehouse_marl.rewards.models import RewardModel, RewardOut, make_reward_model

__all__ = [
    "DECAYS",
    "MODELS",
    "RELATIONSHIPS",
    "SEGMENTS",
    "SWITCHES",
    "RewardConfig",
    "RewardConfigError",
    "RewardModel",
    "RewardOut",
    "coerce_config",
    "make_reward_model",
    "register_configs",
    "validate_config",
]
