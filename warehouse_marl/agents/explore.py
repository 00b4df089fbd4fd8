"""Epsilon-greedy (optionally Boltzmann) exploration for a pack, each run's randomness from its own
Generator."""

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
    q: ArrayLike,
    eps: ArrayLike | float,
    rngs: Sequence[np.random.Generator],
    temperature: ArrayLike | float = 0.0,
) -> np.ndarray:
    """Independent epsilon-greedy per agent (IQL): ``q [R, N, A]``, ``eps`` scalar or ``[R]`` ->
    actions int64 ``[R, N]``.

    Run ``r`` makes exactly one draw, ``rngs[r].random((2, N))``, every call whatever ``eps`` is
    (row 0: explore coin per agent, row 1: the random action), so its stream, and hence its actions,
    never depend on the other runs or on epsilon. Greedy ties go to the lowest action (argmax).

    ``temperature`` (scalar or ``[R]``): where it is > 0, the action taken when the coin says
    "exploit" is drawn from ``softmax(Q / temperature)`` (Boltzmann exploration) instead of the
    argmax, by inverse CDF from the same row-1 draw (unused on that branch): a near tie in Q is
    explored, a clear best action is taken. 0 keeps the argmax, with the same draws.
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
    tau = np.broadcast_to(np.asarray(temperature, dtype=np.float64), (R,))
    if np.any(tau > 0):
        greedy = np.where(tau[:, None] > 0, _boltzmann(q, tau, u[:, 1]), greedy)
    return np.where(u[:, 0] < eps[:, None], random_actions, greedy)


def _boltzmann(q: np.ndarray, tau: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Actions ``[R, N]`` drawn from ``p(a) = exp(Q(a) / tau) / sum_b exp(Q(b) / tau)`` per run's
    ``tau [R]`` (rows with tau = 0 are computed with tau = 1 and discarded), with ``u [R, N]``
    uniform in [0, 1): the first action whose cumulative probability exceeds u."""
    t = np.where(tau > 0, tau, 1.0)[:, None, None]
    z = (q.astype(np.float64) - q.max(-1, keepdims=True)) / t
    p = np.exp(z)
    cdf = np.cumsum(p, -1) / p.sum(-1, keepdims=True)
    return np.minimum((cdf <= u[..., None]).sum(-1), q.shape[-1] - 1)
