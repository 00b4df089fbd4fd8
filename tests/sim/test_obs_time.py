"""`obs_time`: RWARE's observation with the env's step count appended, nothing else changed."""

import numpy as np
import pytest

from warehouse_marl.config import compose_config
from warehouse_marl.sim import VecWarehouse
from warehouse_marl.sim.gym import observation_bounds
from warehouse_marl.train.build import make_replay, make_sim, obs_scale


def _play(obs_time: bool, steps: int = 130):
    env = VecWarehouse("paper", 2, 3, max_steps=50, obs_time=obs_time)
    rng = np.random.default_rng(0)
    rows = [env.reset(seed=4)]
    finals = []
    for _ in range(steps):
        obs, *_, info = env.step(rng.integers(0, 5, (3, 2)))
        rows.append(obs)
        finals.append(info["final_obs"])
    return env, np.stack(rows), np.stack(finals)


def test_the_row_ends_with_the_step_count_and_the_rest_is_rwares():
    plain_env, plain, plain_final = _play(False)
    env, timed, timed_final = _play(True)
    assert env.obs_dim == plain_env.obs_dim + 1
    np.testing.assert_array_equal(timed[..., :-1], plain)  # same episodes, same RWARE rows
    np.testing.assert_array_equal(timed_final[..., :-1], plain_final)
    t = np.arange(131) % 50  # autoreset every 50 steps: the new episode starts at 0
    np.testing.assert_array_equal(timed[..., -1], np.broadcast_to(t[:, None, None], (131, 3, 2)))
    # the last observation of an episode carries the limit itself
    np.testing.assert_array_equal(timed_final[49, ..., -1], 50)
    lo, hi = observation_bounds(env)
    assert hi[-1] == 50 and np.all((timed >= lo) & (timed <= hi))


def test_obs_time_needs_a_step_limit():
    with pytest.raises(ValueError, match="obs_time needs a step limit"):
        VecWarehouse("paper", 2, 1, max_steps=None, obs_time=True)


def test_the_replay_holds_step_counts_above_255_exactly():
    cfg = compose_config(["env.obs_time=true", "algo.buffer_size=8"])
    env = make_sim(cfg.env, 1)
    assert env.max_steps == 500
    replay = make_replay([cfg], env)
    assert replay.obs.dtype == np.uint16
    obs = env.reset(seed=0)
    obs[..., -1] = 499
    replay.add(obs, np.zeros((1, 2), int), np.zeros((1, 2)), obs, np.zeros(1, bool))
    assert replay.obs[0, 0, 0, -1] == 499
    assert obs_scale(env)[-1] == pytest.approx(1 / 500)
    # off (RWARE's observation): uint8 as before
    plain = compose_config(["algo.buffer_size=8"])
    assert make_replay([plain], make_sim(plain.env, 1)).obs.dtype == np.uint8
