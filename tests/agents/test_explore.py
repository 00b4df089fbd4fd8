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


def test_boltzmann_draws_by_hand() -> None:
    # Q = [0, log 3, -inf-ish] at temperature 1: p = [1/4, 3/4, ~0]; the exploit branch takes the
    # action whose cumulative probability first exceeds the row-1 draw (inverse CDF)
    q = np.array([[[0.0, np.log(3.0), -50.0]]])
    rng = np.random.default_rng(5)
    u = np.random.default_rng(5).random((200, 2, 1))
    got = np.array([select_actions(q, 0.0, [rng], temperature=1.0)[0, 0] for _ in range(200)])
    want = np.where(u[:, 1, 0] < 0.25, 0, 1)
    assert np.array_equal(got, want)
    assert 0 < got.mean() < 1  # both actions drawn
    # the temperature scales Q: at 0.5 the same Q gives p = [1/10, 9/10]
    rng = np.random.default_rng(5)
    got = np.array([select_actions(q, 0.0, [rng], temperature=0.5)[0, 0] for _ in range(200)])
    assert np.array_equal(got, np.where(u[:, 1, 0] < 0.1, 0, 1))


def test_boltzmann_per_run_and_zero_temperature_is_argmax() -> None:
    R, N, A = 3, 2, 5
    q = np.random.default_rng(1).normal(size=(R, N, A))
    eps, tau = np.array([0.2, 0.0, 0.5]), np.array([0.0, 0.3, 2.0])
    a = [np.random.default_rng(20 + r) for r in range(R)]
    b = [np.random.default_rng(20 + r) for r in range(R)]
    c = [np.random.default_rng(20 + r) for r in range(R)]
    for _ in range(100):
        packed = select_actions(q, eps, a, tau)
        plain = select_actions(q, eps, b)  # no temperature: the argmax branch
        assert np.array_equal(packed[0], plain[0])  # run 0 has temperature 0
        for r in range(R):
            alone = select_actions(q[r : r + 1], eps[r], c[r : r + 1], tau[r])
            assert np.array_equal(packed[r], alone[0])
    # the streams stay aligned with or without a temperature
    assert all(x.random() == y.random() for x, y in zip(a, b, strict=True))
    # a hot run explores: with eps 0 and a large temperature every action appears
    rng = [np.random.default_rng(3)]
    acts = np.concatenate([select_actions(q[1:2], 0.0, rng, 100.0) for _ in range(300)])
    assert set(np.unique(acts)) == set(range(A))
    # a cold run is greedy where one action is clearly best
    acts = np.concatenate([select_actions(q[1:2], 0.0, rng, 1e-4) for _ in range(50)])
    assert np.all(acts == q[1].argmax(-1))
