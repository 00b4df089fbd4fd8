"""Properties over random event streams: no reward model can be farmed (eq. 10)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from warehouse_marl.rewards import RewardConfig, make_reward_model
from warehouse_marl.rewards.relationship import share_weights
from warehouse_marl.rewards.scripted import D, P, R, T, X, one

SEGS = ("reach", "pick", "deliver", "return")
TOL = 1e-5  # float32 rewards summed over an episode


@st.composite
def tables(draw, max_reward):
    """A segment table summing to at most max_reward."""
    raw = draw(st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
    budget = draw(st.one_of(st.just(1.0), st.floats(0.0, 1.0))) * max_reward
    s = sum(raw)
    return {
        k: (v / s * budget if s > 0 else 0.0) * (1 - 1e-12) for k, v in zip(SEGS, raw, strict=True)
    }


@st.composite
def configs(draw):
    n_agents = draw(st.integers(1, 4))
    rel = draw(st.sampled_from(["individual", "cooperative"] + (["mixed"] if n_agents > 1 else [])))
    max_reward = draw(st.sampled_from([1.0, 0.5, 3.0]))
    cfg = RewardConfig(
        model=draw(st.sampled_from(["segmented", "dual", "two_stage"])),
        relationship=rel,
        w=draw(st.floats(0.0, 1.0)),
        max_reward=max_reward,
        segments=draw(tables(max_reward)),
        rm1=draw(tables(max_reward)),
        rm2=draw(tables(max_reward)),
        lam=draw(st.floats(0.5, 0.999)),
        decay=draw(st.sampled_from(["none", "rm1", "both"])),
        exempt=draw(st.lists(st.sampled_from(SEGS), max_size=4, unique=True)),
        switch=draw(st.sampled_from(["first_completion", "half_episode", "half_training"])),
        max_steps=draw(st.integers(1, 12)),
    )
    return cfg, n_agents


@settings(max_examples=80, deadline=None)
@given(
    setup=configs(),
    n_envs=st.integers(1, 3),
    data=st.data(),
)
def test_no_farming_bound_over_random_event_streams(setup, n_envs, data):
    """Per episode: team shaped <= max_reward * sum_i (c_i + 1); per agent the own-completion bound
    plus at most the other-agent share of each teammate's cycles (literal eq. 10 bound when the
    relationship is individual)."""
    cfg, n = setup
    model = make_reward_model(cfg, n_envs, n, total_episodes=data.draw(st.integers(1, 6)))
    _, other = share_weights(cfg.relationship, cfg.w, n)
    n_steps = data.draw(st.integers(1, 60))
    events = data.draw(
        st.lists(
            st.lists(
                st.lists(st.integers(0, 31), min_size=n, max_size=n),
                min_size=n_envs,
                max_size=n_envs,
            ),
            min_size=n_steps,
            max_size=n_steps,
        )
    )
    # An env ends after a step with probability 1/8.
    resets = data.draw(
        st.lists(
            st.lists(st.integers(0, 7), min_size=n_envs, max_size=n_envs),
            min_size=n_steps,
            max_size=n_steps,
        )
    )
    ret = np.zeros((n_envs, n))
    cycle = np.zeros((n_envs, n))  # own reward in the current cycle (individual relationship)
    comp = np.zeros((n_envs, n))

    def check():
        mr = cfg.max_reward
        team_bound = mr * (comp + 1).sum(axis=1)
        assert np.all(ret.sum(axis=1) <= team_bound + TOL)
        mates = (comp + 1).sum(axis=1, keepdims=True) - (comp + 1)
        assert np.all(ret <= mr * (comp + 1) + other * mr * mates + TOL)
        if cfg.relationship == "individual":
            assert np.all(ret <= mr * (comp + 1) + TOL)  # eq. 10, literally
            assert np.all(cycle <= mr + TOL)  # and per full action
        assert np.array_equal(comp, model.completions_in_episode)

    for ev, rs in zip(events, resets, strict=True):
        out = model(np.array(ev, np.uint8), np.zeros((n_envs, n), np.float32))
        assert np.all(out.shaped >= 0)
        ret += out.shaped
        comp += out.completions
        cycle += out.shaped
        check()
        cycle[out.completions > 0] = 0
        mask = np.array(rs) == 0
        model.reset(mask)
        ret[mask] = 0
        cycle[mask] = 0
        comp[mask] = 0


@settings(max_examples=300, deadline=None)
@given(
    rm1=tables(1.0),
    rm2=tables(1.0),
    max_steps=st.integers(2, 16),
    flags=st.lists(st.sampled_from([0, R, P, D, T, X]), min_size=1, max_size=40),
)
def test_a_cycle_never_pays_past_max_reward_across_the_half_episode_switch(
    rm1, rm2, max_steps, flags
):
    cfg = RewardConfig(
        relationship="individual", rm1=rm1, rm2=rm2, switch="half_episode", max_steps=max_steps
    )
    m = make_reward_model(cfg, 1, 1)
    cycle = 0.0
    for f in flags:
        out = m(one(1, 0, f), None)
        cycle += float(out.shaped.sum())
        assert cycle <= 1.0 + TOL
        if out.completions.any():
            cycle = 0.0


@settings(max_examples=100, deadline=None)
@given(
    model=st.sampled_from(["segmented", "dual", "two_stage"]),
    relationship=st.sampled_from(["individual", "mixed", "cooperative"]),
    first=st.sampled_from([(R, P), (P,)]),
    repeats=st.lists(st.sampled_from([(X, P), (X, R, P), (X,), (R,), (X, 0, P)]), max_size=25),
)
def test_pick_and_drop_pays_nothing_after_the_first_time(model, relationship, first, repeats):
    cfg = RewardConfig(model=model, relationship=relationship, decay="none")
    m = make_reward_model(cfg, 1, 2)
    for f in first:
        m(one(2, 0, f), None)
    table = {
        "segmented": cfg.segments,
        "dual": cfg.rm1,  # no completion yet in this episode: RM1 prices every segment
        "two_stage": {"reach": 0.0, "deliver": 0.5, "return": 0.5},
    }[model]
    reach = table["reach"]
    paid = 0.0
    for flags in repeats:
        for f in flags:
            out = m(one(2, 0, f), None)
            assert np.all(out.task == 0)
            paid += float(out.shaped.sum())
    # Only a reach that was skipped (spawned under the shelf: pick without reach) is paid, once.
    reached_later = first == (P,) and any(R in flags for flags in repeats)
    assert np.isclose(paid, reach if reached_later else 0.0, atol=1e-7)
    # The cycle still pays its delivery and return once the shelf finally gets delivered.
    expect = (table["deliver"], table["return"])
    if repeats and repeats[-1][-1] == X:
        m(one(2, 0, P), None)
    deliver = m(one(2, 0, D), None).shaped.sum()
    back = m(one(2, 0, T), None).shaped.sum()
    assert np.isclose(deliver, expect[0]) and np.isclose(back, expect[1])


@settings(max_examples=50, deadline=None)
@given(
    n=st.integers(2, 4),
    w=st.floats(0.0, 1.0),
    events=st.lists(st.lists(st.integers(0, 31), min_size=4, max_size=4), max_size=30),
)
def test_sparse_is_the_task_reward(n, w, events):
    m = make_reward_model(RewardConfig(model="sparse", w=w), 1, n)
    for ev in events:
        out = m(np.array([ev[:n]], np.uint8), None)
        assert np.array_equal(out.shaped, out.task)
        delivered = (np.array(ev[:n]) & D) != 0
        assert np.isclose(out.task.sum(), delivered.sum())  # max_reward per delivery, split
