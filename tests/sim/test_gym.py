"""Gymnasium wrapper: the env checker, registered ids, kwargs passthrough, rewards and infos."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from warehouse_marl.sim import events as ev
from warehouse_marl.sim.core import DIR_UP, FORWARD, NOOP, TOGGLE_LOAD, VecWarehouse
from warehouse_marl.sim.gym import ENV_IDS, WarehouseEnv, register_envs


@pytest.mark.parametrize(
    ("env_id", "n_agents"),
    [("wmarl/Warehouse-paper-v0", 2), ("wmarl/Warehouse-small-3ag-v0", 3)],
)
def test_env_checker_passes_without_warnings(env_id: str, n_agents: int) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gymnasium.make(env_id, max_steps=50, render_mode="rgb_array")
        check_env(env.unwrapped)
    assert not caught, [str(w.message) for w in caught]
    assert env.action_space == gymnasium.spaces.MultiDiscrete([5] * n_agents)
    assert env.observation_space.shape == (n_agents, 71)
    assert np.isfinite(env.observation_space.high).all()


def test_registered_ids_and_idempotent_registration() -> None:
    ids = register_envs()  # a second registration must neither fail nor warn
    assert ids == ENV_IDS
    assert len(ids) == 2 + 4 * 10
    for env_id in (
        "wmarl/Warehouse-paper-compact-v0",
        "wmarl/Warehouse-tiny-1ag-v0",
        "wmarl/Warehouse-large-10ag-v0",
    ):
        assert env_id in gymnasium.registry
    env = gymnasium.make("wmarl/Warehouse-medium-4ag-v0")
    assert env.unwrapped.core.n_agents == 4
    assert env.unwrapped.core.layout.name == "medium"


def test_kwargs_pass_through_and_time_limit_is_truncation() -> None:
    env = gymnasium.make("wmarl/Warehouse-paper-v0", max_steps=7, reward_type="global")
    assert env.unwrapped.core.reward_type == "global"
    env.reset(seed=0)
    for t in range(7):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated
        assert truncated == (t == 6)
    env = gymnasium.make("wmarl/Warehouse-paper-v0", max_steps=3, time_limit="done")
    env.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.int64))
    assert terminated and not truncated


def test_reward_is_the_sum_and_infos_carry_per_agent_values() -> None:
    env = WarehouseEnv("paper", 2, max_steps=100)
    env.reset(seed=0)
    slots = env.core.layout.shelf_slots
    gx, gy = env.core.goals[0]
    # robot 0 carries requested shelf 0 one step above the goal, facing down; robot 1 far away
    state = {
        "agents": [
            {"x": gx, "y": gy - 1, "dir": 1, "carrying": 0},
            {"x": 0, "y": 0, "dir": DIR_UP, "carrying": None},
        ],
        "shelves": [{"x": gx, "y": gy - 1}] + [{"x": int(x), "y": int(y)} for x, y in slots[1:]],
        "requests": [0, 1],
    }
    obs, _ = env.reset(seed=1, options={"state": state})
    assert obs[0, 0] == gx and obs[0, 1] == gy - 1
    obs, reward, terminated, truncated, info = env.step(np.array([FORWARD, NOOP]))
    assert info["rewards"].shape == (2,)
    np.testing.assert_allclose(info["rewards"], [1.0, 0.0])
    assert reward == pytest.approx(float(info["rewards"].sum()))
    assert info["events"][0] & ev.DELIVERED
    assert info["deliveries"].tolist() == [1, 0]
    assert obs in env.observation_space
    _, _, _, _, info = env.step(np.array([NOOP, TOGGLE_LOAD]))
    assert info["events"].tolist() == [0, 0]


def test_seeding_and_observations_in_bounds() -> None:
    env = gymnasium.make("wmarl/Warehouse-tiny-4ag-v0", max_steps=40, render_mode="rgb_array")
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    # the same episode as the training simulator's with that seed
    core = VecWarehouse("tiny", 4, n_envs=1, autoreset=False)
    np.testing.assert_array_equal(a, core.reset(seed=3)[0])
    env.action_space.seed(0)
    done = False
    steps = 0
    while not done:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert obs.dtype == np.float32 and obs in env.observation_space
        assert isinstance(r, float)
        done = term or trunc
        steps += 1
    assert steps == 40
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3


def test_bad_render_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="render_mode"):
        WarehouseEnv("tiny", 2, render_mode="human")


def test_vector_options_are_refused() -> None:
    with pytest.raises(TypeError, match="n_envs"):
        gymnasium.make("wmarl/Warehouse-tiny-2ag-v0", n_envs=4)
