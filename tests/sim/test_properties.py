"""Invariants over random layouts, spawns and actions (hypothesis), and path equivalences."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from warehouse_marl.sim import VecWarehouse, parse_layout

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def worlds(draw: st.DrawFn) -> dict:
    h = draw(st.integers(2, 7))
    w = draw(st.integers(2, 7))
    cells = draw(st.lists(st.sampled_from("x.."), min_size=h * w, max_size=h * w))
    goal = draw(st.integers(0, h * w - 1))
    cells[goal] = "g"
    if cells.count("x") < 2:
        cells[(goal + 1) % (h * w)] = "x"
        cells[(goal + 2) % (h * w)] = "x" if h * w > 2 else cells[(goal + 2) % (h * w)]
    text = "\n".join("".join(cells[r * w : (r + 1) * w]) for r in range(h))
    lay = parse_layout(text)
    n_agents = draw(st.integers(1, max(1, min(8, lay.n_cells - 1))))
    rq = draw(st.integers(1, max(1, lay.n_shelves)))
    return {
        "layout": lay,
        "n_agents": n_agents,
        "rq": min(rq, lay.n_shelves),
        "seed": draw(st.integers(0, 2**31)),
        "p_forward": draw(st.floats(0.2, 0.8)),
        "reward": draw(st.sampled_from(["individual", "global", "two_stage"])),
    }


def _actions(rng: np.random.Generator, shape: tuple[int, int], p_forward: float) -> np.ndarray:
    rest = (1 - p_forward) / 4
    return rng.choice(5, size=shape, p=[rest, p_forward, rest, rest, rest])


def check_invariants(env: VecWarehouse, before: dict[str, np.ndarray]) -> None:
    B, N, S = env.n_envs, env.n_agents, env.n_shelves
    hw = env.layout.highway
    for e in range(B):
        cells = env.agent_y[e] * env.width + env.agent_x[e]
        assert len(set(cells.tolist())) == N, "two robots share a cell"
        scells = env.shelf_y[e] * env.width + env.shelf_x[e]
        assert len(set(scells.tolist())) == S, "two shelves share a cell"
        assert env.shelf_x.shape == (B, S)
        car = env.carried[e]
        held = car[car >= 0]
        assert len(set(held.tolist())) == len(held)
        for i in np.nonzero(car >= 0)[0]:
            s = car[i]
            assert (env.shelf_x[e, s], env.shelf_y[e, s]) == (env.agent_x[e, i], env.agent_y[e, i])
        for s in set(range(S)) - set(held.tolist()):
            assert not hw[env.shelf_y[e, s], env.shelf_x[e, s]], "a shelf rests on the highway"
        req = env.requests[e]
        assert len(req) == env.request_queue_size and len(set(req.tolist())) == len(req)
        assert ((req >= 0) & (req < S)).all()
        if env.steps[e] == 0:
            continue  # auto-reset this step: a new spawn
        # a shelf that stays uncarried does not move, robots move at most one cell
        free = (before["carried"][e][:, None] != np.arange(S)).all(axis=0) & (
            (car[:, None] != np.arange(S)).all(axis=0)
        )
        assert (env.shelf_x[e][free] == before["shelf_x"][e][free]).all()
        assert (env.shelf_y[e][free] == before["shelf_y"][e][free]).all()
        dist = np.abs(env.agent_x[e] - before["agent_x"][e])
        dist += np.abs(env.agent_y[e] - before["agent_y"][e])
        assert (dist <= 1).all()


def _snap(env: VecWarehouse) -> dict[str, np.ndarray]:
    return {
        k: getattr(env, k).copy()
        for k in ("carried", "shelf_x", "shelf_y", "agent_x", "agent_y", "steps")
    }


@SETTINGS
@given(worlds())
def test_invariants_hold_on_random_worlds(w: dict) -> None:
    env = VecWarehouse(
        w["layout"],
        w["n_agents"],
        3,
        request_queue_size=w["rq"],
        reward_type=w["reward"],
        max_steps=25,
    )
    env.reset(seed=w["seed"])
    rng = np.random.default_rng(w["seed"])
    check_invariants(env, _snap(env))
    for _ in range(60):
        before = _snap(env)
        obs, rew, term, trunc, info = env.step(_actions(rng, (3, w["n_agents"]), w["p_forward"]))
        assert obs.shape == (3, w["n_agents"], env.obs_dim) and obs.dtype == np.float32
        assert rew.dtype == np.float32 and info["events"].dtype == np.uint8
        assert (info["deliveries"] <= 1).all()
        check_invariants(env, before)


@SETTINGS
@given(worlds())
def test_state_dict_round_trips(w: dict) -> None:
    env = VecWarehouse(w["layout"], w["n_agents"], 2, request_queue_size=w["rq"])
    env.reset(seed=w["seed"])
    rng = np.random.default_rng(w["seed"])
    for _ in range(20):
        env.step(_actions(rng, (2, w["n_agents"]), w["p_forward"]))
    for e in range(2):
        st_e = env.state_dict(e)
        again = json.loads(json.dumps(st_e))
        other = VecWarehouse(w["layout"], w["n_agents"], 1, request_queue_size=w["rq"])
        other.reset(seed=0)
        other.load_state_dict(again)
        assert other.state_dict() == st_e
        np.testing.assert_array_equal(other.observe()[0], env.observe()[e])


@SETTINGS
@given(worlds())
def test_fast_path_equals_array_path_and_packing(w: dict) -> None:
    """Env 0 of a pack (array path) == the same env alone (B = 1 fast path), step by step."""
    kw = dict(request_queue_size=w["rq"], reward_type=w["reward"], max_steps=30)
    alone = VecWarehouse(w["layout"], w["n_agents"], 1, **kw)
    pack = VecWarehouse(w["layout"], w["n_agents"], 3, **kw)
    s = w["seed"]
    o1 = alone.reset(seed=[s])
    o3 = pack.reset(seed=[s, s + 1, s + 2])
    np.testing.assert_array_equal(o1[0], o3[0])
    rng = np.random.default_rng(s)
    for t in range(70):
        a = _actions(rng, (3, w["n_agents"]), w["p_forward"])
        r1 = alone.step(a[:1])
        r3 = pack.step(a)
        assert alone.state_dict(0) == pack.state_dict(0), f"step {t}"
        np.testing.assert_array_equal(r1[0][0], r3[0][0])
        np.testing.assert_array_equal(r1[1][0], r3[1][0])
        assert r1[2][0] == r3[2][0] and r1[3][0] == r3[3][0]
        for k in ("events", "deliveries", "final_obs", "done"):
            np.testing.assert_array_equal(r1[4][k][0], r3[4][k][0], err_msg=k)


def test_seeding_is_reproducible_and_per_env() -> None:
    a = VecWarehouse("tiny", 3, 4)
    b = VecWarehouse("tiny", 3, 4)
    np.testing.assert_array_equal(a.reset(seed=7), b.reset(seed=7))
    assert not np.array_equal(a.observe()[0], a.observe()[1])  # envs get different streams
    c = VecWarehouse("tiny", 3, 2)
    c.reset(seed=[11, 12])
    d = VecWarehouse("tiny", 3, 1)
    d.reset(seed=[12])
    assert c.state_dict(1) == d.state_dict(0)


def test_rng_state_checkpoint_resumes_exactly() -> None:
    env = VecWarehouse("paper-compact", 2, 3, max_steps=40)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    acts = [_actions(rng, (3, 2), 0.5) for _ in range(200)]
    for a in acts[:50]:
        env.step(a)
    rng_state = json.loads(json.dumps(env.get_rng_state()))
    world = [env.state_dict(e) for e in range(3)]
    first = [env.step(a)[0] for a in acts[50:]]
    env2 = VecWarehouse("paper-compact", 2, 3, max_steps=40)
    env2.reset(seed=99)
    env2.set_rng_state(rng_state)
    for e in range(3):
        env2.load_state_dict(world[e], e)
    second = [env2.step(a)[0] for a in acts[50:]]
    for x, y in zip(first, second, strict=True):
        np.testing.assert_array_equal(x, y)


def test_load_state_dict_validates() -> None:
    import pytest

    env = VecWarehouse("tiny", 2)
    env.reset(seed=0)
    good = env.state_dict()

    def bad(mutate, match: str) -> None:
        st_b = json.loads(json.dumps(good))
        mutate(st_b)
        with pytest.raises(ValueError, match=match):
            env.load_state_dict(st_b)

    bad(lambda s: s["agents"].pop(), "list of 2 agents")
    bad(
        lambda s: s["agents"][1].update(x=s["agents"][0]["x"], y=s["agents"][0]["y"]),
        "share a cell",
    )
    bad(lambda s: s["agents"][0].update(x=99), "outside")
    bad(lambda s: s["agents"][0].update(dir=4), "dir")
    bad(lambda s: s["agents"][0].update(carrying=999), "carrying shelf")
    bad(lambda s: s["requests"].__setitem__(0, s["requests"][1]), "distinct")
    bad(lambda s: s["requests"].__setitem__(0, -1), "shelf indices")
    bad(lambda s: s["shelves"][0].update(x=s["shelves"][1]["x"], y=s["shelves"][1]["y"]), "share")
    bad(lambda s: s["shelves"][0].update(x=0, y=0), "highway")
    bad(lambda s: s.update(width=3), "grid")
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((2, 2), dtype=np.int64))
    with pytest.raises(ValueError, match="0..4"):
        env.step(np.array([[5, 0]]))
    env.load_state_dict(good)
    assert env.state_dict() == good


def test_autoreset_only_ended_envs_and_final_obs() -> None:
    env = VecWarehouse("tiny", 2, 3, max_steps=10)
    env.reset(seed=4)
    st = env.state_dict(1)
    st["steps"] = 9
    env.load_state_dict(st, 1)
    last = env.state_dict(1)
    acts = np.zeros((3, 2), dtype=np.int64)
    obs, _, term, trunc, info = env.step(acts)
    assert trunc.tolist() == [False, True, False] and not term.any()
    assert info["done"].tolist() == [False, True, False]
    np.testing.assert_array_equal(info["final_obs"][[0, 2]], obs[[0, 2]])
    assert env.steps.tolist() == [1, 0, 1]
    expected = VecWarehouse("tiny", 2, 1, max_steps=10, autoreset=False)
    expected.reset(seed=0)
    last["steps"] = 9
    expected.load_state_dict(last)
    np.testing.assert_array_equal(info["final_obs"][1], expected.step(acts[:1])[0][0])
    np.testing.assert_array_equal(obs[1], env.observe()[1])
    assert env.state_dict(1)["steps"] == 0
