"""Vectorised RWARE-compatible warehouse simulator (numpy only: no torch, no Hydra)."""

from .core import VecWarehouse
from .events import DELIVERED, DROPPED_UNDELIVERED, PICKED, REACHED, RETURNED
from .layout import Layout, LayoutError, generate_layout, get_layout, parse_layout
from .observe import obs_dim_for
from .rules import (
    DIR_DOWN,
    DIR_LEFT,
    DIR_RIGHT,
    DIR_UP,
    FORWARD,
    LEFT,
    N_ACTIONS,
    NOOP,
    REWARD_TYPES,
    RIGHT,
    TOGGLE_LOAD,
)

__all__ = [
    "VecWarehouse",
    "Layout",
    "LayoutError",
    "get_layout",
    "parse_layout",
    "generate_layout",
    "obs_dim_for",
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
    "REACHED",
    "PICKED",
    "DELIVERED",
    "RETURNED",
    "DROPPED_UNDELIVERED",
]
