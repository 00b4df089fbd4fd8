"""Epsilon-greedy exploration for a pack, with each run's randomness from its own Generator."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike


def linear_epsilon(step: int, start, end, duration):
    """CleanRL's ``linear_schedule``: ``start`` -> ``end`` linearly over ``duration`` steps, then
    ``end``. Scalars give a float; arrays (one schedule per run) give an array."""
    start, end, duration = np.asarray(start, float), np.asarray(end, float), np.asarray(duration)
    frac = np.minimum(max(step, 0) / np.maximum(duration, 1e-300), 1.0)
    eps = np.where(duration <= 0, end, start + frac * (end - start))
    return float(eps) if eps.ndim == 0 else eps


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
