"""RWARE's rules, each written once: actions, turns, payouts, entering, loading, events, limits.

Both step kernels (`dynamics.py`: one env on Python lists, B envs on arrays) take every decision
from here. A rule that is a conjunction of facts (`blocks_entry`, `reaches`, `episode_over`) is
written with `&` / `|`, so the one-env kernel calls it with bools and the array kernel with bool
arrays. The branching TOGGLE_LOAD rule is a plain function the one-env kernel calls and the array
kernel reads through the table `tabulate` builds from it. Either way a rule changes in one place.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .events import DROPPED_UNDELIVERED, PICKED, RETURNED

# what `warehouse_marl.sim.core` re-exports, as it always has
__all__ = ["NOOP", "FORWARD", "LEFT", "RIGHT", "TOGGLE_LOAD", "N_ACTIONS"]
__all__ += ["DIR_UP", "DIR_DOWN", "DIR_LEFT", "DIR_RIGHT", "REWARD_TYPES"]

NOOP, FORWARD, LEFT, RIGHT, TOGGLE_LOAD = 0, 1, 2, 3, 4
N_ACTIONS = 5
DIR_UP, DIR_DOWN, DIR_LEFT, DIR_RIGHT = 0, 1, 2, 3  # RWARE's Direction values
DX = (0, 0, -1, 1)  # per direction; y grows downwards, as in RWARE
DY = (-1, 1, 0, 0)
# TURN[action][dir] -> new dir. RWARE turns along [UP, RIGHT, DOWN, LEFT]: RIGHT is clockwise.
TURN = (
    (0, 1, 2, 3),  # NOOP
    (0, 1, 2, 3),  # FORWARD
    (2, 3, 1, 0),  # LEFT: UP->LEFT, DOWN->RIGHT, LEFT->DOWN, RIGHT->UP
    (3, 2, 0, 1),  # RIGHT: UP->RIGHT, DOWN->LEFT, LEFT->UP, RIGHT->DOWN
    (0, 1, 2, 3),  # TOGGLE_LOAD
)
TURN_TABLE = np.array(TURN, dtype=np.int64).reshape(-1)  # by action * 4 + dir

REWARD_TYPES = ("individual", "global", "two_stage")


class Payout(NamedTuple):
    """What RWARE pays: per delivery to the deliverer and to every robot, per return (TWO_STAGE)."""

    deliverer: float
    everyone: float
    returned: float


PAYOUTS = {
    "individual": Payout(deliverer=1.0, everyone=0.0, returned=0.0),
    "global": Payout(deliverer=0.0, everyone=1.0, returned=0.0),
    "two_stage": Payout(deliverer=0.5, everyone=0.0, returned=0.5),
}

NEVER = 1 << 62  # a step count no episode reaches: `max_steps=None`


def blocks_entry(loaded, standing_shelf_at_target):
    """A loaded robot cannot drive into a cell holding a standing shelf (one no robot carries: a
    carried shelf may leave with its robot); RWARE turns that FORWARD into a NOOP before the
    conflicts are resolved. Bools or bool arrays."""
    return loaded & standing_shelf_at_target


def toggle_load(
    loaded: bool, shelf_here: bool, on_highway: bool, has_delivered: bool, requested: bool
) -> tuple[bool, bool, int]:
    """TOGGLE_LOAD for one robot -> (loaded after, has_delivered after, event bits).

    An unloaded robot picks the shelf in its cell; a loaded one drops its shelf, but only off the
    highway. `requested`: the shelf in the robot's cell (its own, when loaded) is requested now.
    Events: PICKED (a requested shelf), RETURNED (a shelf it delivered since its last drop),
    DROPPED_UNDELIVERED (a requested shelf it had not delivered); a drop clears `has_delivered`.
    """
    if not loaded:
        if not shelf_here:
            return False, has_delivered, 0
        return True, has_delivered, PICKED if requested else 0
    if on_highway:
        return True, has_delivered, 0
    if has_delivered:
        return False, False, RETURNED
    return False, False, DROPPED_UNDELIVERED if requested else 0


def reaches(moved, unloaded, requested_here):
    """REACHED: a robot moves and ends the step unloaded on a cell holding a requested shelf.
    Bools or bool arrays."""
    return moved & unloaded & requested_here


def episode_over(steps, inactive, max_steps: int | None, max_inactivity: int | None):
    """RWARE's time limits: `max_steps` steps, or `max_inactivity` steps without a delivery.

    `steps`, `inactive`: ints (one env) or int arrays (B envs); the answer has the same kind.
    """
    over = steps >= (max_steps or NEVER)
    if max_inactivity:
        over = over | (inactive >= max_inactivity)
    return over


def next_request(requested, k: int) -> int:
    """The `k`-th (from 0) shelf not requested now: RWARE's uniform draw of a new request.

    `requested`: the request mask by shelf id + 1 (entry 0 stands for "no shelf"), list or array.
    """
    for shelf in range(len(requested) - 1):
        if not requested[shelf + 1]:
            if k == 0:
                return shelf
            k -= 1
    raise ValueError("no unrequested shelf left")


def tabulate(rule: Callable[..., object], n_flags: int) -> tuple[np.ndarray, ...]:
    """The answers of `rule(flag_0, ..., flag_n-1)` for every combination, one array per output,
    indexed by `pack(flag_0, ..., flag_n-1)`."""
    rows = []
    for code in range(1 << n_flags):
        flags = [bool((code >> (n_flags - 1 - k)) & 1) for k in range(n_flags)]
        out = rule(*flags)
        rows.append(out if isinstance(out, tuple) else (out,))
    return tuple(np.array(col) for col in zip(*rows, strict=True))


def pack(*flags: np.ndarray) -> np.ndarray:
    """The `tabulate` index (uint8) of each combination of `flags`: bool arrays of one shape, the
    first flag the highest bit (bit operations on uint8 views: no casts, few numpy calls)."""
    n = len(flags)
    code = flags[0].view(np.uint8) << (n - 1)
    for k in range(1, n - 1):
        code |= flags[k].view(np.uint8) << (n - 1 - k)
    code |= flags[-1].view(np.uint8)
    return code


TOGGLE_LOADED, TOGGLE_DELIVERED, TOGGLE_EVENTS = tabulate(toggle_load, 5)
TOGGLE_EVENTS = TOGGLE_EVENTS.astype(np.uint8)
