"""PettingZoo adapter: the parallel API test, per-agent dicts, the missing-extra error."""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from warehouse_marl.sim import pettingzoo as wpz  # noqa: E402


@pytest.mark.parametrize(("layout", "n_agents"), [("paper", 2), ("tiny", 3)])
def test_parallel_api(layout: str, n_agents: int) -> None:
    env = wpz.parallel_env(layout, n_agents, max_steps=60)
    parallel_api_test(env, num_cycles=100)


def test_agents_spaces_and_per_agent_values() -> None:
    env = wpz.parallel_env("small", 3, max_steps=5, render_mode="rgb_array")
    assert isinstance(env, wpz.WarehouseParallelEnv)
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2"]
    obs, infos = env.reset(seed=4)
    assert env.agents == env.possible_agents
    assert set(infos) == set(env.agents)
    core_obs = env.core.observe()[0]
    for i, a in enumerate(env.agents):
        assert env.observation_space(a).shape == (71,)
        assert env.action_space(a).n == 5
        np.testing.assert_array_equal(obs[a], core_obs[i])
        assert obs[a] in env.observation_space(a)
    for t in range(5):
        obs, rew, term, trunc, info = env.step({a: 1 for a in env.agents})
        assert set(rew) == set(info) == {"robot_0", "robot_1", "robot_2"}
        assert all(isinstance(v, float) for v in rew.values())
        assert all({"events", "deliveries"} <= set(v) for v in info.values())
        assert not any(term.values())
        assert all(trunc.values()) == (t == 4)
    assert env.agents == []
    assert env.render().dtype == np.uint8
    assert env.state().shape == (3 * 71,)


def test_seeded_resets_repeat() -> None:
    env = wpz.parallel_env("tiny", 2)
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_missing_pettingzoo_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pettingzoo", None)  # makes `import pettingzoo` fail
    wpz._env_class.cache_clear()
    try:
        with pytest.raises(ImportError, match=r"warehouse-marl\[pettingzoo\]"):
            wpz.parallel_env("tiny", 2)
    finally:
        monkeypatch.undo()
        wpz._env_class.cache_clear()
