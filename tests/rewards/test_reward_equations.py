"""One test per equation of section 3 (eq. 1, 2, 10-14) and Algorithm 1, numbers by hand."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse_marl.rewards import RewardConfig, make_reward_model
from warehouse_marl.rewards.scripted import CYCLE, D, P, R, T, X, one, run, run_agent, total

# The hand-computed numbers below use these tables, pinned here so that a change of the shipped
# defaults (conf/reward/dual.yaml) does not change what the equations are checked with.
HAND_RM1 = {"reach": 0.3, "pick": 0.3, "deliver": 0.3, "return": 0.1}
HAND_RM2 = {"reach": 0.1, "pick": 0.1, "deliver": 0.5, "return": 0.3}


def cfg(**kw) -> RewardConfig:
    kw.setdefault("rm1", dict(HAND_RM1))
    kw.setdefault("rm2", dict(HAND_RM2))
    return RewardConfig(**kw)


# ---- relationship types (section 2.2.2 and 3.2.2) -------------------------------------------


def test_eq1_cooperative_is_a_common_reward():
    # eq. 1: R^1 = R^2 = ... = R^N when anyone delivers.
    m = make_reward_model(cfg(model="sparse", relationship="cooperative"), 1, 3)
    out = m(one(3, 1, D), None)
    assert np.allclose(out.shaped, [[1 / 3, 1 / 3, 1 / 3]])
    assert np.all(out.shaped == out.shaped[:, :1])


def test_eq2_cooperative_is_the_team_average_of_individual_rewards():
    # eq. 2: R_bar = N^-1 sum_i R^i; agents 0 and 2 deliver in the same step.
    events = np.array([[D, 0, D]], np.uint8)
    ind = make_reward_model(cfg(model="sparse", relationship="individual"), 1, 3)(events, None)
    coop = make_reward_model(cfg(model="sparse", relationship="cooperative"), 1, 3)(events, None)
    assert np.allclose(ind.shaped, [[1, 0, 1]])
    assert np.allclose(coop.shaped, ind.shaped.mean(axis=1, keepdims=True))
    assert np.allclose(coop.shaped, 2 / 3)


@pytest.mark.parametrize(
    ("n", "max_reward", "each"), [(2, 1.0, 0.5), (4, 1.0, 0.25), (4, 2.0, 0.5)]
)
def test_eq11_evenly_divided_reward(n, max_reward, each):
    # eq. 11: Maximum Reward Value / Number of Agents.
    c = cfg(model="sparse", relationship="cooperative", max_reward=max_reward)
    m = make_reward_model(c, 1, n)
    assert np.allclose(m(one(n, 0, D), None).shaped, each)


@pytest.mark.parametrize(("w", "max_reward", "achiever"), [(0.6, 1.0, 0.6), (0.8, 2.0, 1.6)])
def test_eq12_reward_for_achieving_goal(w, max_reward, achiever):
    # eq. 12: Maximum Reward Value x w.
    m = make_reward_model(cfg(model="sparse", w=w, max_reward=max_reward), 1, 2)
    assert m(one(2, 1, D), None).shaped[0, 1] == pytest.approx(achiever)


@pytest.mark.parametrize(
    ("n", "w", "max_reward", "other"), [(2, 0.6, 1.0, 0.4), (3, 0.6, 1.0, 0.2), (5, 0.2, 2.0, 0.4)]
)
def test_eq13_reward_for_not_achieving_goal(n, w, max_reward, other):
    # eq. 13: Maximum Reward Value x (1 - w) / (Number of Agents - 1).
    m = make_reward_model(cfg(model="sparse", w=w, max_reward=max_reward), 1, n)
    shaped = m(one(n, 0, D), None).shaped[0]
    assert np.allclose(shaped[1:], other)
    assert shaped.sum() == pytest.approx(max_reward)  # the split creates no reward


def test_paper_setting_achiever_06_other_04():
    # Section 4.3: "the agent who delivered ... 0.6, and the agent who failed ... 0.4".
    m = make_reward_model(cfg(name="sparse", model="sparse"), 1, 2)
    assert np.allclose(m(one(2, 0, D), None).shaped, [[0.6, 0.4]])


# ---- eq. 10: a full action is the sum of its partial actions, at most max_reward -----------


def test_eq10_full_action_is_the_sum_of_its_segments():
    table = {"reach": 0.1, "pick": 0.2, "deliver": 0.3, "return": 0.15}
    m = make_reward_model(cfg(model="segmented", relationship="individual", segments=table), 1, 2)
    shaped = run_agent(m, 0, CYCLE)[:, 0, 0]
    assert np.allclose(shaped, [0.1, 0.2, 0.3, 0.15])
    assert shaped.sum() == pytest.approx(0.75)  # R_i = r_i1 + ... + r_in <= max_reward


def test_eq10_mixed_split_keeps_the_full_action_within_max_reward():
    # Our rule: the deliver value is a team pot (0.4 -> 0.24 / 0.16); the team total of one full
    # action is the table sum, 1.0 = max_reward.
    m = make_reward_model(cfg(model="segmented"), 1, 2)
    shaped = run_agent(m, 0, CYCLE)[:, 0, :]
    assert np.allclose(shaped, [[0.2, 0], [0.2, 0], [0.24, 0.16], [0.2, 0]])
    assert shaped.sum() == pytest.approx(1.0)


def test_eq10_a_cycle_is_priced_by_one_model_across_a_mid_cycle_switch():
    # RM1 pays the early half, RM2 the late half: a cycle straddling the half_episode switch must
    # not collect both (2.0 > max_reward); it stays on the model it started with.
    c = cfg(
        relationship="individual",
        switch="half_episode",
        max_steps=4,
        rm1={"reach": 0.5, "pick": 0.5, "deliver": 0.0, "return": 0.0},
        rm2={"reach": 0.0, "pick": 0.0, "deliver": 0.5, "return": 0.5},
    )
    m = make_reward_model(c, 1, 1)
    shaped = run_agent(m, 0, (R, P, D, T, R))[:, 0, 0]
    assert np.allclose(shaped, [0.5, 0.5, 0.0, 0.0, 0.0])  # the next cycle is RM2's


# ---- eq. 14: reward decay -------------------------------------------------------------------


def _episodes(m, n_resets):
    for _ in range(n_resets):
        m(np.zeros((m.n_envs, m.n_agents), np.uint8), None)
        m.reset(np.ones(m.n_envs, bool))


def test_eq14_rm1_segments_decay_and_the_delivery_does_not():
    m = make_reward_model(cfg(relationship="individual"), 1, 2)
    _episodes(m, 2)
    assert m.m.tolist() == [2]
    shaped = run_agent(m, 0, CYCLE)[:, 0, 0]
    # lambda^2 = 0.9801: reach 0.3 -> 0.29403, pick 0.29403, deliver 0.3 (exempt), return 0.09801.
    assert np.allclose(shaped, [0.29403, 0.29403, 0.3, 0.09801])
    # eq. 14: R_i = sum_{j<n} r_ij lambda^m + r_in
    assert shaped.sum() == pytest.approx((0.3 + 0.3 + 0.1) * 0.99**2 + 0.3)


def test_eq14_mixed_delivery_stays_undecayed_and_split():
    m = make_reward_model(cfg(), 1, 2)
    _episodes(m, 3)
    shaped = run_agent(m, 1, CYCLE)
    assert np.allclose(shaped[2, 0], [0.12, 0.18])
    assert shaped[0, 0, 1] == pytest.approx(0.3 * 0.970299)


def test_eq14_literal_reading_exempts_the_return():
    m = make_reward_model(cfg(relationship="individual", exempt=["return"]), 1, 1)
    _episodes(m, 1)
    assert np.allclose(run_agent(m, 0, CYCLE)[:, 0, 0], [0.297, 0.297, 0.297, 0.1])


@pytest.mark.parametrize(("decay", "rm2_reach"), [("none", 0.1), ("rm1", 0.1), ("both", 0.099)])
def test_eq14_decay_modes(decay, rm2_reach):
    m = make_reward_model(cfg(relationship="individual", decay=decay), 1, 1)
    _episodes(m, 1)
    shaped = run_agent(m, 0, (*CYCLE, R))[:, 0, 0]
    rm1_reach = 0.3 if decay == "none" else 0.297
    assert shaped[0] == pytest.approx(rm1_reach)
    assert shaped[4] == pytest.approx(rm2_reach)  # after the first completion: RM2


def test_segmented_decays_its_table_when_asked():
    m = make_reward_model(cfg(model="segmented", relationship="individual", decay="rm1"), 1, 1)
    _episodes(m, 1)
    assert np.allclose(run_agent(m, 0, CYCLE)[:, 0, 0], [0.198, 0.198, 0.4, 0.198])


def test_m_counts_completed_episodes_per_env():
    m = make_reward_model(cfg(), 3, 2)
    m.reset(np.ones(3, bool))  # a reset before any step starts no episode
    assert m.m.tolist() == [0, 0, 0]
    m(np.zeros((3, 2), np.uint8), None)
    m.reset(np.array([True, False, True]))
    m(np.zeros((3, 2), np.uint8), None)
    m.reset(np.array([True, False, False]))
    assert m.m.tolist() == [2, 0, 1]


# ---- Algorithm 1: the switch from Reward Model No. 1 to No. 2 -------------------------------


def test_algorithm1_first_completion_switch_per_agent():
    m = make_reward_model(cfg(), 1, 2)
    shaped = run_agent(m, 0, (*CYCLE, R, P))[:, 0, :]
    # RM1: 0.3, 0.3, deliver 0.3 -> 0.18 / 0.12, 0.1; then RM2 for agent 0: reach 0.1, pick 0.1.
    assert np.allclose(shaped[:, 0], [0.3, 0.3, 0.18, 0.1, 0.1, 0.1])
    assert m.completions_in_episode.tolist() == [[1, 0]]
    assert m.active_rm.tolist() == [[1, 0]]
    # Agent 1 has not completed: still RM1.
    assert m(one(2, 1, R), None).shaped[0, 1] == pytest.approx(0.3)
    # A new episode restarts with RM1 (m = 1 now: decayed).
    m.reset(np.ones(1, bool))
    assert m(one(2, 0, R), None).shaped[0, 0] == pytest.approx(0.3 * 0.99)


def test_algorithm1_completion_step_is_still_priced_by_rm1():
    m = make_reward_model(cfg(relationship="individual"), 1, 1)
    out = run(m, [one(1, 0, f) for f in CYCLE])
    assert out[3].shaped[0, 0] == pytest.approx(0.1)  # RM1 return, not RM2's 0.3
    assert out[3].completions.tolist() == [[1]]


def test_algorithm1_half_episode_switch():
    c = cfg(relationship="individual", switch="half_episode", max_steps=10)
    m = make_reward_model(c, 1, 2)
    steps = [np.zeros((1, 2), np.uint8) for _ in range(10)]
    steps[0] = np.array([[R, 0]], np.uint8)  # step 1: agent 0 starts a cycle under RM1
    steps[5] = np.array([[P, R]], np.uint8)  # step 6 (> 10/2): agent 1's fresh cycle -> RM2
    steps[6] = np.array([[D, P]], np.uint8)
    steps[7] = np.array([[T, 0]], np.uint8)
    steps[8] = np.array([[R, 0]], np.uint8)  # agent 0's next cycle: RM2
    shaped = np.stack([o.shaped[0] for o in run(m, steps)])
    assert np.allclose(shaped[:, 0][[0, 5, 6, 7, 8]], [0.3, 0.3, 0.3, 0.1, 0.1])  # locked on RM1
    assert np.allclose(shaped[:, 1][[5, 6]], [0.1, 0.1])
    assert shaped.sum(axis=0)[0] == pytest.approx(1.1)  # one full RM1 cycle + one RM2 reach


def test_algorithm1_half_episode_step_boundary():
    m = make_reward_model(cfg(relationship="individual", switch="half_episode", max_steps=4), 1, 1)
    shaped = run_agent(m, 0, (0, 0, R, 0))[:, 0, 0]
    assert shaped[2] == pytest.approx(0.1)  # step 3 > 4 / 2: RM2
    m.reset(np.ones(1, bool))
    shaped = run_agent(m, 0, (0, R))[:, 0, 0]
    assert shaped[1] == pytest.approx(0.3 * 0.99)  # step 2 <= 2: RM1 (decayed, m = 1)


def test_algorithm1_half_training_switch():
    c = cfg(relationship="individual", switch="half_training", decay="none")
    m = make_reward_model(c, 1, 1, total_episodes=4)
    firsts = []
    for _ in range(4):
        shaped = run_agent(m, 0, (*CYCLE, R))[:, 0, 0]
        firsts.append((shaped[0], shaped[4]))
        m.reset(np.ones(1, bool))
    # m = 0, 1: RM1 all episode (even after a completion); m = 2, 3: RM2 from the start.
    assert np.allclose(firsts, [(0.3, 0.3), (0.3, 0.3), (0.1, 0.1), (0.1, 0.1)])


# ---- the other models -----------------------------------------------------------------------


def test_sparse_pays_the_task_on_every_delivery():
    m = make_reward_model(cfg(model="sparse"), 1, 2)
    outs = run(m, [one(2, 0, f) for f in (R, P, D, D, T)])
    assert np.allclose(total(outs), [1.2, 0.8])
    assert all(np.array_equal(o.shaped, o.task) for o in outs)


def test_two_stage_pays_half_on_delivery_and_half_on_return():
    m = make_reward_model(cfg(model="two_stage", relationship="individual", max_reward=2.0), 1, 2)
    shaped = run_agent(m, 0, (*CYCLE, *CYCLE))[:, 0, 0]
    assert np.allclose(shaped, [0, 0, 1.0, 1.0, 0, 0, 1.0, 1.0])


def test_task_is_the_sparse_reward_of_the_configs_relationship():
    for rel, n in (("individual", 2), ("cooperative", 3), ("mixed", 3)):
        c = {"relationship": rel, "w": 0.7, "max_reward": 2.0}
        sparse = make_reward_model(cfg(model="sparse", **c), 1, n)
        for model in ("segmented", "dual", "two_stage"):
            mm = make_reward_model(cfg(model=model, **c), 1, n)
            for f in (*CYCLE, D, X):
                e = one(n, 1, f)
                assert np.array_equal(mm(e, None).task, sparse(e, None).task)
            sparse.reset(np.ones(1, bool))


# ---- FSM rules --------------------------------------------------------------------------------


def test_pick_and_drop_again_pays_nothing_more():
    m = make_reward_model(cfg(model="segmented", relationship="individual"), 1, 1)
    shaped = run_agent(m, 0, (R, P, X, P, X, R, P, X, R, P, D, T))[:, 0, 0]
    assert np.allclose(shaped, [0.2, 0.2, 0, 0, 0, 0, 0, 0, 0, 0, 0.4, 0.2])
    # A completion re-arms the cycle.
    assert np.allclose(run_agent(m, 0, (R, P))[:, 0, 0], [0.2, 0.2])


def test_pick_without_reach_pays_pick_and_keeps_reach_armed():
    m = make_reward_model(cfg(model="segmented", relationship="individual"), 1, 1)
    shaped = run_agent(m, 0, (P, X, R, P, D, T))[:, 0, 0]
    assert np.allclose(shaped, [0.2, 0, 0.2, 0, 0.4, 0.2])
    assert m.completions_in_episode.tolist() == [[1]]


def test_delivery_of_a_shelf_requested_while_carried_completes_a_cycle():
    m = make_reward_model(cfg(model="segmented", relationship="individual"), 1, 1)
    outs = run(m, [one(1, 0, f) for f in (D, T)])
    assert np.allclose([o.shaped[0, 0] for o in outs], [0.4, 0.2])
    assert outs[1].completions.tolist() == [[1]]


def test_second_delivery_in_a_cycle_pays_the_task_but_no_shaping():
    m = make_reward_model(cfg(model="segmented", relationship="individual"), 1, 1)
    outs = run(m, [one(1, 0, f) for f in (R, P, D, D, T)])
    assert np.allclose([o.shaped[0, 0] for o in outs], [0.2, 0.2, 0.4, 0, 0.2])
    assert np.allclose([o.task[0, 0] for o in outs], [0, 0, 1, 1, 0])


def test_return_without_delivery_is_ignored():
    m = make_reward_model(cfg(model="segmented", relationship="individual"), 1, 1)
    outs = run(m, [one(1, 0, f) for f in (R, P, T, T)])
    assert np.allclose([o.shaped[0, 0] for o in outs], [0.2, 0.2, 0, 0])
    assert sum(int(o.completions.sum()) for o in outs) == 0


def test_envs_are_independent():
    m = make_reward_model(cfg(model="segmented", relationship="individual"), 2, 1)
    e = np.array([[R], [0]], np.uint8)
    assert np.allclose(m(e, None).shaped, [[0.2], [0]])
    e = np.array([[R], [R]], np.uint8)
    assert np.allclose(m(e, None).shaped, [[0], [0.2]])


def test_shapes_and_dtypes():
    m = make_reward_model(cfg(), 3, 2)
    out = m(np.zeros((3, 2), np.uint8), np.zeros((3, 2), np.float32))
    assert out.shaped.dtype == np.float32 and out.task.dtype == np.float32
    assert out.shaped.shape == out.task.shape == out.completions.shape == (3, 2)
    with pytest.raises(ValueError, match="shape"):
        m(np.zeros((2, 2), np.uint8), None)
    with pytest.raises(ValueError, match="shape"):
        m.reset(np.ones(2, bool))
