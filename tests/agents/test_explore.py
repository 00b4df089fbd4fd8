"""Epsilon schedule and per-run epsilon-greedy draws."""

import numpy as np
import pytest

from warehouse_marl.agents import linear_epsilon, select_actions


def test_linear_epsilon_like_cleanrl() -> None:
    def cleanrl(start: float, end: float, duration: float, t: int) -> float:
        slope = (end - start) / duration
        return max(slope * t + start, end)

    for t in (0, 1, 250, 499, 500, 10_000):
        assert linear_epsilon(t, 1.0, 0.05, 500) == pytest.approx(cleanrl(1.0, 0.05, 500, t))
    assert linear_epsilon(5, 1.0, 0.05, 0) == 0.05


def test_select_actions_greedy_random_and_fixed_draws() -> None:
    R, N, A = 3, 4, 5
    q = np.zeros((R, N, A))
    q[..., 2] = 1.0
    rngs = [np.random.default_rng(r) for r in range(R)]
    assert np.all(select_actions(q, 0.0, rngs) == 2)
    acts = np.concatenate([select_actions(q, 1.0, rngs) for _ in range(200)])
    assert set(np.unique(acts)) == set(range(A))
    # one draw per run per call, whatever epsilon is: streams stay aligned
    a = [np.random.default_rng(7) for _ in range(R)]
    b = [np.random.default_rng(7) for _ in range(R)]
    select_actions(q, [0.0, 1.0, 0.5], a)
    select_actions(q, 0.2, b)
    assert all(x.random() == y.random() for x, y in zip(a, b, strict=True))


def test_select_actions_per_run_independent() -> None:
    R, N, A = 4, 2, 5
    q = np.random.default_rng(0).normal(size=(R, N, A))
    eps = np.array([0.1, 0.5, 0.9, 0.3])
    packed_rngs = [np.random.default_rng(10 + r) for r in range(R)]
    alone_rngs = [np.random.default_rng(10 + r) for r in range(R)]
    for _ in range(50):
        packed = select_actions(q, eps, packed_rngs)
        for r in range(R):
            alone = select_actions(q[r : r + 1], eps[r], alone_rngs[r : r + 1])
            assert np.array_equal(packed[r], alone[0])
    with pytest.raises(ValueError):
        select_actions(q, 0.1, packed_rngs[:2])
