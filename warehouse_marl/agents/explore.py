"""Epsilon-greedy exploration for a pack, with each run's randomness from its own Generator."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike


def linear_epsilon(step: int, start: float, end: float, duration: float) -> float:
    """CleanRL's ``linear_schedule``: ``start`` -> ``end`` linearly over ``duration`` steps, then
    ``end``."""
    if duration <= 0:
        return float(end)
    frac = min(max(step, 0) / duration, 1.0)
    return float(start + frac * (end - start))


def select_actions(
    q: ArrayLike, eps: ArrayLike | float, rngs: Sequence[np.random.Generator]
) -> np.ndarray:
    """Independent epsilon-greedy per agent (IQL): ``q [R, N, A]``, ``eps`` scalar or ``[R]`` ->
    actions int64 ``[R, N]``.

    Run ``r`` makes exactly one draw, ``rngs[r].random((2, N))``, every call whatever ``eps`` is
    (row 0: explore coin per agent, row 1: the random action), so its stream, and hence its actions,
    never depend on the other runs or on epsilon. Greedy ties go to the lowest action (argmax).
    """
    q = np.asarray(q)
    R, N, A = q.shape
    if len(rngs) != R:
        raise ValueError(f"need one Generator per run: R={R}, got {len(rngs)}")
    eps = np.broadcast_to(np.asarray(eps, dtype=np.float64), (R,))
    u = np.empty((R, 2, N))
    for r, rng in enumerate(rngs):
        rng.random(out=u[r])
    random_actions = np.minimum((u[:, 1] * A).astype(np.int64), A - 1)
    greedy = q.argmax(-1)
    return np.where(u[:, 0] < eps[:, None], random_actions, greedy)
