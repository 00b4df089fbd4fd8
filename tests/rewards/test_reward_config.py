"""Every refusal of the reward config, the YAML group files, and checkpoint round trips."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

import warehouse_marl
from warehouse_marl.rewards import (
    RewardConfig,
    RewardConfigError,
    make_reward_model,
    register_configs,
    validate_config,
)
from warehouse_marl.rewards.scripted import CYCLE, D, P, R, T, X

CONF = Path(warehouse_marl.__file__).parent / "conf"
GROUP_FILES = ("sparse", "dual", "dual_plus", "segmented", "dual_cooperative", "two_stage")


def bad(key_pattern: str, n_agents: int = 2, total_episodes: int | None = None, **kw):
    with pytest.raises(RewardConfigError, match=key_pattern) as info:
        make_reward_model(RewardConfig(**kw), 1, n_agents, total_episodes=total_episodes)
    assert "\n" not in str(info.value)  # one line


@pytest.mark.parametrize(
    ("pattern", "kw"),
    [
        (
            r"reward\.segments sums to 1\.1.*<= max_reward",
            {"model": "segmented", "segments": {"reach": 0.5, "pick": 0.6}},
        ),
        (r"reward\.rm1 sums to", {"rm1": {"reach": 0.5, "pick": 0.5, "deliver": 0.5}}),
        (r"reward\.rm2 sums to", {"rm2": {"deliver": 1.0, "return": 0.01}}),
        (r"reward\.rm1 sums to.*max_reward = 0\.5", {"max_reward": 0.5}),
        (r"reward\.w = -0\.1: must be in \[0, 1\]", {"w": -0.1}),
        (r"reward\.w = 1\.5: must be in \[0, 1\]", {"w": 1.5}),
        (r"reward\.lam = 0\.0: must be in \(0, 1\)", {"lam": 0.0}),
        (r"reward\.lam = 1\.0: must be in \(0, 1\)", {"lam": 1.0}),
        (r"reward\.lam = 1\.5", {"lam": 1.5}),
        (r"reward\.lam = -0\.5", {"lam": -0.5}),
        (r"reward\.max_reward = -1\.0: must be > 0", {"max_reward": -1.0}),
        (r"reward\.max_reward = 0", {"max_reward": 0}),
        (r"reward\.rm1\.reach = -0\.1: must be >= 0", {"rm1": {"reach": -0.1}}),
        (r"reward\.segments\.pick = -1", {"model": "sparse", "segments": {"pick": -1}}),
        (r"reward\.rm2\.reech: unknown segment", {"rm2": {"reech": 0.1}}),
        (r"reward\.exempt: unknown segment 'delivery'", {"exempt": ["delivery"]}),
        (r"reward\.exempt = 'deliver': must be a list", {"exempt": "deliver"}),
        (r"reward\.model = 'dense': must be one of", {"model": "dense"}),
        (r"reward\.relationship = 'competitive'", {"relationship": "competitive"}),
        (r"reward\.switch = 'halfway'", {"switch": "halfway"}),
        (r"reward\.decay = 'rm2'", {"decay": "rm2"}),
        (r"reward\.name", {"name": ""}),
        (r"reward\.w = nan: must be a finite number", {"w": float("nan")}),
        (r"reward\.rm1\.pick = inf", {"rm1": {"pick": float("inf")}}),
        (r"reward\.lam = '0\.9': must be a finite number", {"lam": "0.9"}),
        (r"reward\.max_steps = 0", {"switch": "half_episode", "max_steps": 0}),
    ],
)
def test_refusals(pattern, kw):
    bad(pattern, **kw)


def test_mixed_needs_two_agents():
    bad(r"reward\.relationship = 'mixed' needs n_agents >= 2 \(eq\. 13", n_agents=1)
    make_reward_model(RewardConfig(relationship="individual"), 1, 1)  # fine
    make_reward_model(RewardConfig(relationship="cooperative"), 1, 1)


def test_half_training_needs_total_episodes():
    bad(r"half_training.*total_episodes", switch="half_training")
    bad(r"total_episodes = 0: must be an int >= 1", switch="half_training", total_episodes=0)
    make_reward_model(RewardConfig(switch="half_training"), 1, 2, total_episodes=np.int64(10))


def test_n_agents_and_n_envs_are_checked():
    with pytest.raises(RewardConfigError, match="n_agents = 0"):
        make_reward_model(RewardConfig(relationship="individual"), 1, 0)
    with pytest.raises(ValueError, match="n_envs = 0"):
        make_reward_model(RewardConfig(), 0, 2)


def test_unused_tables_need_not_fit_but_must_be_well_formed():
    # sparse reads no table: a smaller max_reward does not refuse the dual defaults...
    validate_config(RewardConfig(model="sparse", max_reward=0.5), n_agents=2)
    # ...but a typo in any table is still refused.
    with pytest.raises(RewardConfigError, match=r"reward\.rm1\.pik"):
        validate_config(RewardConfig(model="sparse", rm1={"pik": 0.1}), n_agents=2)


def test_values_are_never_clamped():
    # A table exactly at max_reward (with float round-off) is accepted and paid verbatim.
    c = RewardConfig(
        model="segmented",
        relationship="individual",
        segments={"reach": 0.1, "pick": 0.2, "deliver": 0.3, "return": 0.4},
    )
    m = make_reward_model(c, 1, 1)
    got = [float(m(np.array([[f]], np.uint8), None).shaped[0, 0]) for f in CYCLE]
    assert np.allclose(got, [0.1, 0.2, 0.3, 0.4])


def test_mapping_configs_and_unknown_keys():
    m = make_reward_model({"model": "sparse", "w": 0.7}, 1, 2)
    assert np.allclose(m(np.array([[D, 0]], np.uint8), None).shaped, [[0.7, 0.3]])
    with pytest.raises(RewardConfigError, match=r"reward\.lamda: unknown key"):
        make_reward_model({"lamda": 0.9}, 1, 2)
    with pytest.raises(RewardConfigError, match="must be a RewardConfig or a mapping"):
        make_reward_model(3, 1, 2)


# ---- Hydra group files -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def store():
    register_configs(ConfigStore.instance())


@pytest.mark.parametrize("name", GROUP_FILES)
def test_group_files_compose_with_the_schema(store, name):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(overrides=[f"+reward={name}"])
    reward = OmegaConf.to_object(cfg.reward)
    assert isinstance(reward, RewardConfig)
    assert reward.name == name
    validate_config(reward, n_agents=2)
    make_reward_model(cfg.reward, 2, 2)  # a DictConfig works too
    assert (CONF / "reward" / f"{name}.yaml").read_text().startswith("# @package reward")


def test_dual_file_is_the_paper_setting(store):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(overrides=["+reward=dual", "reward.switch=half_episode"])
    reward = OmegaConf.to_object(cfg.reward)
    assert (reward.model, reward.relationship, reward.w, reward.max_reward, reward.lam) == (
        "dual",
        "mixed",
        0.6,
        1.0,
        0.99,
    )
    assert reward.max_steps == 500  # env.max_steps when composed with an env, else RWARE's 500


def test_schema_refuses_a_typo_key(store, tmp_path):
    (tmp_path / "reward").mkdir()
    (tmp_path / "reward" / "typo.yaml").write_text(
        "# @package reward\ndefaults:\n  - /reward_schema@_here_\n  - _self_\n\n"
        "name: typo\nlamda: 0.9\n"
    )
    with initialize_config_dir(config_dir=str(tmp_path), version_base="1.3"):
        with pytest.raises(Exception, match="lamda"):
            compose(overrides=["+reward=typo"])
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        with pytest.raises(Exception, match="lamda"):
            compose(overrides=["+reward=dual", "reward.lamda=0.9"])
        with pytest.raises(Exception, match="lam"):
            compose(overrides=["+reward=dual", "reward.lam=high"])  # type checked by the schema


# ---- checkpoints ----------------------------------------------------------------------------


def _stream(seed, steps, n_envs, n):
    rng = np.random.default_rng(seed)
    flags = np.array([0, R, P, D, T, X], np.uint8)
    return [
        (flags[rng.integers(0, 6, (n_envs, n))], rng.random(n_envs) < 0.1) for _ in range(steps)
    ]


@pytest.mark.parametrize("switch", ["first_completion", "half_episode", "half_training"])
def test_state_dict_resumes_identically(switch):
    c = RewardConfig(switch=switch, max_steps=8, decay="both")
    stream = _stream(0, 200, 3, 2)
    whole = make_reward_model(c, 3, 2, total_episodes=20)
    first = make_reward_model(c, 3, 2, total_episodes=20)
    outs_a, outs_b = [], []
    for i, (ev, done) in enumerate(stream):
        outs_a.append(whole(ev, None))
        whole.reset(done)
        if i < 120:
            outs_b.append(first(ev, None))
            first.reset(done)
        if i == 119:
            state = json.loads(json.dumps(first.state_dict()))  # JSON-able
            first = make_reward_model(c, 3, 2, total_episodes=20)
            first.load_state_dict(state)
        elif i >= 120:
            outs_b.append(first(ev, None))
            first.reset(done)
    for a, b in zip(outs_a, outs_b, strict=True):
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert np.array_equal(whole.m, first.m) and whole.m.max() > 0


def test_env_state_dict_moves_a_run_between_packs():
    # A run checkpointed as env 1 of a 3-env model resumes as env 0 of a 2-env model.
    c = RewardConfig(switch="half_episode", max_steps=8)
    stream = _stream(1, 150, 3, 2)
    big = make_reward_model(c, 3, 2)
    small = make_reward_model(c, 2, 2)
    for i, (ev, done) in enumerate(stream):
        out = big(ev, None)
        big.reset(done)
        if i == 80:
            state = json.loads(json.dumps(big.env_state_dict(1)))
            small.load_env_state_dict(0, state)
            assert small.m[0] == big.m[1]
        if i > 80:
            got = small(ev[[1, 0]], None)
            assert np.array_equal(got.shaped[0], out.shaped[1])
            assert np.array_equal(got.completions[0], out.completions[1])
            small.reset(done[[1, 0]])
    assert big.m[1] > 0
    with pytest.raises(ValueError, match="env = 2"):
        small.load_env_state_dict(2, state)


def test_load_state_dict_refuses_another_model():
    state = make_reward_model(RewardConfig(), 2, 2).state_dict()
    with pytest.raises(ValueError, match="n_envs"):
        make_reward_model(RewardConfig(), 3, 2).load_state_dict(state)
    with pytest.raises(ValueError, match="model"):
        make_reward_model(RewardConfig(model="sparse"), 2, 2).load_state_dict(state)
    state["m"] = [0, 0, 0]
    with pytest.raises(ValueError, match="shape"):
        make_reward_model(RewardConfig(), 2, 2).load_state_dict(state)
