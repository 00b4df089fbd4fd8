"""`obs_requests`: RWARE's observation with the requested shelves' (x, y) appended, nothing else
changed (and before the step count of `obs_time`)."""

import numpy as np
import pytest

from warehouse_marl.config import compose_config
from warehouse_marl.sim import VecWarehouse
from warehouse_marl.sim.gym import WarehouseEnv, observation_bounds
from warehouse_marl.train.build import make_sim, obs_scale


def _play(n_envs: int, steps: int = 300, **options):
    """Random play (seeded) that picks shelves up: rows, final rows and the state at each step."""
    env = VecWarehouse("paper", 2, n_envs, max_steps=60, **options)
    rng = np.random.default_rng(1)
    rows, finals, states = [env.reset(seed=list(range(n_envs)))], [], []
    for _ in range(steps):
        # TOGGLE often, so that robots load shelves and carry them around
        act = np.where(rng.random((n_envs, 2)) < 0.3, 4, rng.integers(0, 4, (n_envs, 2)))
        obs, *_, info = env.step(act)
        rows.append(obs)
        finals.append(info["final_obs"])
        states.append((env.shelf_x.copy(), env.shelf_y.copy(), env.requests.copy()))
    return env, np.stack(rows), np.stack(finals), states


@pytest.mark.parametrize("n_envs", [1, 3], ids=["list-kernel", "array-kernel"])
def test_the_row_goes_on_with_the_requested_shelves_and_the_rest_is_rwares(n_envs):
    plain_env, plain, plain_final, _ = _play(n_envs)
    env, rows, finals, states = _play(n_envs, obs_requests=True)
    rq = env.request_queue_size
    assert rq == 2 and env.obs_dim == plain_env.obs_dim + 2 * rq
    assert env.request_cols == slice(plain_env.obs_dim, plain_env.obs_dim + 4)
    np.testing.assert_array_equal(rows[..., : plain_env.obs_dim], plain)  # same episodes
    np.testing.assert_array_equal(finals[..., : plain_env.obs_dim], plain_final)
    for t, (sx, sy, req) in enumerate(states):
        row = rows[t + 1]  # after step t (a new episode's first row where one ended)
        for b in range(n_envs):
            want = np.stack([sx[b, req[b]], sy[b, req[b]]], -1).reshape(-1)
            for robot in range(2):  # every robot is told the same positions, in queue order
                np.testing.assert_array_equal(row[b, robot, env.request_cols], want)
    # a requested shelf being carried is reported where its robot is
    carried = 0
    env2 = VecWarehouse("paper", 2, n_envs, max_steps=60, obs_requests=True)
    env2.reset(seed=list(range(n_envs)))
    for t in range(300):
        obs, *_ = env2.step(np.full((n_envs, 2), 4 if t % 3 == 0 else 1))
        for b in range(n_envs):
            for robot in range(2):
                s = env2.carried[b, robot]
                if s >= 0 and s in env2.requests[b]:
                    j = list(env2.requests[b]).index(s)
                    got = obs[b, 0, env2.request_cols][2 * j : 2 * j + 2]
                    assert tuple(got) == (env2.agent_x[b, robot], env2.agent_y[b, robot])
                    carried += 1
    assert carried > 0  # the check above ran
    lo, hi = observation_bounds(env)
    assert np.all((rows >= lo) & (rows <= hi))


def test_requests_come_before_the_step_count():
    env, rows, *_ = _play(2, steps=50, obs_requests=True, obs_time=True)
    plain_env, plain, *_ = _play(2, steps=50, obs_requests=True)
    assert env.obs_dim == plain_env.obs_dim + 1
    np.testing.assert_array_equal(rows[..., :-1], plain)
    np.testing.assert_array_equal(rows[:, 0, 0, -1], np.arange(51) % 60)


def test_the_run_config_key_reaches_the_simulator_scale_and_gym_space():
    cfg = compose_config(["env.obs_requests=true"])
    env = make_sim(cfg.env, 1)
    assert env.obs_requests and env.obs_dim == 71 + 4
    scale = obs_scale(env)
    # x by the width, y by the height: every coordinate in [0, 1] once scaled
    assert (env.width, env.height) == (11, 10)
    np.testing.assert_allclose(scale[env.request_cols], [1 / 10, 1 / 9, 1 / 10, 1 / 9])
    obs = env.reset(seed=0)
    assert np.all(obs[0, :, env.request_cols] * scale[env.request_cols] <= 1.0)
    gym_env = WarehouseEnv("paper", 2, obs_requests=True)
    first, _ = gym_env.reset(seed=0)
    assert gym_env.observation_space.contains(first)
    assert first[0].shape == (75,)
    # off (RWARE's observation): the length RWARE gives
    assert make_sim(compose_config([]).env, 1).obs_dim == 71
