"""The reward models on the real simulator, driven by the scripted BFS planner (paper layout)."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse_marl.rewards import RewardConfig, make_reward_model
from warehouse_marl.sim.events import DELIVERED, PICKED, REACHED, RETURNED

core = pytest.importorskip("warehouse_marl.sim.core")
planner = pytest.importorskip("warehouse_marl.sim.planner")

EPISODE = 200
RM1 = {"reach": 0.3, "pick": 0.3, "deliver": 0.3, "return": 0.1}
SEG_OF = {REACHED: 0, PICKED: 1, DELIVERED: 2, RETURNED: 3}


def rollout(cfg: RewardConfig, episodes: int, seed: int = 0):
    """Per-episode shaped/task returns [E, N], completions [E, N], and per-step logs."""
    env = core.VecWarehouse("paper", 2, n_envs=1, max_steps=EPISODE)
    env.reset(seed=seed)
    bfs = planner.BFSPlanner(env, seed=seed)
    model = make_reward_model(cfg, 1, 2, total_episodes=episodes)
    shaped = np.zeros((episodes, 2))
    task = np.zeros((episodes, 2))
    comp = np.zeros((episodes, 2), dtype=np.int64)
    steps = []
    e = 0
    while e < episodes:
        _, sim_r, _, _, info = env.step(bfs.act())
        out = model(info["events"], sim_r)
        shaped[e] += out.shaped[0]
        task[e] += out.task[0]
        comp[e] += out.completions[0]
        steps.append((e, info["events"][0].copy(), out.shaped[0].copy(), out.task[0].copy()))
        model.reset(info["done"])
        e += int(info["done"][0])
    return shaped, task, comp, steps


def test_bfs_earns_every_segment_in_cycle_order():
    cfg = RewardConfig(model="segmented", relationship="individual", segments=RM1, decay="none")
    shaped, task, comp, steps = rollout(cfg, 2)
    assert comp.min() >= 1
    for agent in range(2):
        paid = []  # (episode, segment) of every step where the agent's own event paid
        for e, ev, sh, _ in steps:
            if sh[agent] > 0:
                segs = [s for flag, s in SEG_OF.items() if ev[agent] & flag]
                assert len(segs) == 1
                assert sh[agent] == pytest.approx(
                    RM1[("reach", "pick", "deliver", "return")[segs[0]]]
                )
                paid.append((e, segs[0]))
        assert {s for _, s in paid} == {0, 1, 2, 3}
        # Within an episode the paid segments run through the cycle in order (a cycle may skip
        # reach when the robot found itself under a requested shelf), a return closing each cycle.
        for (e0, s0), (e1, s1) in zip(paid, paid[1:], strict=False):
            if e0 == e1:
                assert s1 > s0 or (s0 == 3 and s1 in (0, 1)), (paid, agent)


def test_bfs_shaped_reward_is_denser_early_and_decays_to_the_exempt_delivery():
    # An RM1-only setting (one decayed table); lam = 0.5 so that lam**m vanishes in a few episodes.
    cfg = RewardConfig(
        model="segmented", relationship="individual", segments=RM1, decay="rm1", lam=0.5
    )
    shaped, task, comp, steps = rollout(cfg, 8)
    deliveries = task  # individual, max_reward 1: task return = deliveries
    # Dense early: in the first episode shaped reward starts before the first delivery and
    # arrives on more steps (the paper's Figure 18 observation).
    first = [(i, s, t) for i, (e, _, s, t) in enumerate(steps) if e == 0]
    first_shaped = next(i for i, s, _ in first if s.sum() > 0)
    first_task = next(i for i, _, t in first if t.sum() > 0)
    assert first_shaped < first_task
    assert sum(s.sum() > 0 for _, s, _ in first) > 2 * sum(t.sum() > 0 for _, _, t in first)
    # At m = 0 a full cycle pays max_reward, as the sparse delivery does (eq. 10).
    assert shaped[0].sum() == pytest.approx(deliveries[0].sum(), abs=1.0 * 2)
    # eq. 14: shaped_m = 0.3 * deliveries + (0.3 + 0.3 + 0.1) * lam^m * (segments earned) ...
    for m in range(8):
        rest = shaped[m] - 0.3 * deliveries[m]
        assert np.all(rest >= -1e-5)
        assert np.all(rest <= 0.7 * 0.5**m * (comp[m] + 1) + 1e-5)
    # ... so the shaped return converges to the undecayed delivery part (0.3 of the sparse return).
    assert shaped[-1].sum() / deliveries[-1].sum() == pytest.approx(0.3, abs=0.01)


# tables with a non-zero reach in both models, so that the switch shows in what a reach pays
SWITCH_RM1 = {"reach": 0.3, "pick": 0.3, "deliver": 0.3, "return": 0.1}
SWITCH_RM2 = {"reach": 0.1, "pick": 0.1, "deliver": 0.5, "return": 0.3}


def test_bfs_under_the_paper_dual_model_switches_after_the_first_full_action():
    shaped, task, comp, steps = rollout(RewardConfig(rm1=SWITCH_RM1, rm2=SWITCH_RM2), 3)
    assert comp[0].min() >= 1
    checked = {0: 0, 1: 0}
    for e in range(3):
        lam_m = 0.99**e
        done = np.zeros(2, dtype=np.int64)
        for ep, ev, sh, _ in steps:
            if ep != e:
                continue
            for agent in range(2):
                if ev[agent] & REACHED and sh[agent] > 0 and not (ev[1 - agent] & DELIVERED):
                    want = 0.3 * lam_m if done[agent] == 0 else 0.1  # RM1 (decayed), then RM2
                    assert sh[agent] == pytest.approx(want, rel=1e-5)
                    checked[int(done[agent] > 0)] += 1
                done[agent] += bool(ev[agent] & RETURNED)
    assert checked[0] >= 6 and checked[1] >= 6, checked
    # Mixed relationship: every delivery pays the team the whole delivery value of its cycle.
    assert np.all(shaped > 0) and np.all(task > 0)


def test_bfs_under_the_shipped_dual_config_earns_every_segment_of_its_first_cycle_in_order():
    from warehouse_marl.config import compose_config

    dual = compose_config(["reward=dual"]).reward
    shaped, task, comp, steps = rollout(dual, 1)
    assert comp.min() >= 1
    rm1 = dict(dual.rm1)
    for agent in range(2):
        order = []
        for _, ev, sh, _ in steps:
            own = [s for flag, s in SEG_OF.items() if ev[agent] & flag]
            if own and sh[agent] > 0:
                order.append(own[0])
            if ev[agent] & RETURNED:
                break  # the first full action: RM2 prices the next cycles
        # reach may be skipped (a robot that spawned under a requested shelf), the rest in order
        assert order in ([0, 1, 2, 3], [1, 2, 3]), order
        first_reach = next(sh[agent] for _, ev, sh, _ in steps if ev[agent] & REACHED)
        assert first_reach == pytest.approx(rm1["reach"])  # m = 0: no decay yet
