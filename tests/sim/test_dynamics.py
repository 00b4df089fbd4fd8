"""One rule per test, on hand-built situations, for both the fast (B = 1) and the array path.

Where the rule is about conflicts, RWARE itself is asked too (`rware_positions_after`), so each
expectation written here is also checked against the reference.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from warehouse_marl.sim import (
    DELIVERED,
    DIR_DOWN,
    DIR_LEFT,
    DIR_RIGHT,
    DIR_UP,
    DROPPED_UNDELIVERED,
    FORWARD,
    LEFT,
    NOOP,
    PICKED,
    REACHED,
    RETURNED,
    RIGHT,
    TOGGLE_LOAD,
    VecWarehouse,
)

F, N0, T = FORWARD, NOOP, TOGGLE_LOAD
U, D, L, R = DIR_UP, DIR_DOWN, DIR_LEFT, DIR_RIGHT


def moves(world: Any, agents: list[tuple], actions: list[int], **kw) -> list[tuple[int, int]]:
    """Positions after one step; also asserts RWARE reaches the same positions."""
    env = world.make(agents, **kw)
    ref = world.rware_positions_after(env, actions)
    world.step(env, actions)
    got = world.pos(env)
    if ref is not None:
        assert got == ref, f"ours {got} != rware {ref}"
    return got


# ---------------------------------------------------------------- turning and moving


@pytest.mark.parametrize(("d", "left", "right"), [(U, L, R), (R, U, D), (D, R, L), (L, D, U)])
def test_turns_in_place(world: Any, d: int, left: int, right: int) -> None:
    env = world.make([(2, 0, d), (2, 3, d)])
    world.step(env, [LEFT, RIGHT])
    assert env.agent_dir[0].tolist() == [left, right]
    assert world.pos(env) == [(2, 0), (2, 3)]


def test_forward_moves_one_cell_and_clamps_at_walls(world: Any) -> None:
    assert moves(world, [(0, 0, U)], [F]) == [(0, 0)]
    assert moves(world, [(0, 0, L)], [F]) == [(0, 0)]
    assert moves(world, [(0, 0, R)], [F]) == [(1, 0)]
    assert moves(world, [(0, 0, D)], [F]) == [(0, 1)]
    assert moves(world, [(4, 4, D)], [F]) == [(4, 4)]
    assert moves(world, [(4, 4, R)], [F]) == [(4, 4)]


def test_unloaded_robot_drives_under_shelves(world: Any) -> None:
    assert moves(world, [(1, 0, D)], [F]) == [(1, 1)]
    assert moves(world, [(1, 1, D)], [F]) == [(1, 2)]


def test_loaded_robot_cannot_enter_a_standing_shelf(world: Any) -> None:
    # carrying shelf 0 (slot (1, 1) is now empty), (3, 1) holds shelf 1
    assert moves(world, [(2, 1, R, 0)], [F]) == [(2, 1)]
    assert moves(world, [(2, 1, L, 0)], [F]) == [(1, 1)]


def test_carried_shelf_moves_with_its_robot(world: Any) -> None:
    env = world.make([(2, 1, D, 0)])
    world.step(env, [F])
    assert (env.shelf_x[0, 0], env.shelf_y[0, 0]) == (2, 2)
    assert env.carried[0, 0] == 0


def test_loaded_robot_may_follow_a_loaded_robot(world: Any) -> None:
    # B carries shelf 1 out of (3, 1); A (carrying shelf 0) follows into the cell
    agents = [(2, 1, R, 0), (3, 1, R, 1)]
    assert moves(world, agents, [F, F]) == [(3, 1), (4, 1)]
    assert moves(world, agents, [F, N0]) == [(2, 1), (3, 1)]


def test_loaded_robot_blocked_by_unloaded_robot_leaving_a_shelf_cell(world: Any) -> None:
    # RWARE: the target holds a standing shelf and its robot carries nothing -> cancelled
    assert moves(world, [(2, 1, R, 0), (3, 1, R)], [F, F]) == [(2, 1), (4, 1)]


# ---------------------------------------------------------------- conflicts


def test_swap_blocks_both_and_their_queue(world: Any) -> None:
    agents = [(0, 0, R), (1, 0, L), (2, 0, L)]
    assert moves(world, agents, [F, F, F]) == [(0, 0), (1, 0), (2, 0)]


def test_rotation_of_four_moves_all_but_not_the_queue(world: Any) -> None:
    cyc = [(0, 3, R), (1, 3, D), (1, 4, L), (0, 4, U)]
    assert moves(world, cyc, [F] * 4) == [(1, 3), (1, 4), (0, 4), (0, 3)]
    tail = [*cyc, (2, 3, L)]  # queued into the rotation: not on the cycle, stays
    assert moves(world, tail, [F] * 5) == [(1, 3), (1, 4), (0, 4), (0, 3), (2, 3)]


def test_chain_moves_together(world: Any) -> None:
    assert moves(world, [(0, 0, R), (1, 0, R)], [F, F]) == [(1, 0), (2, 0)]


def test_chain_into_a_standing_robot_stays(world: Any) -> None:
    assert moves(world, [(0, 0, R), (1, 0, R)], [F, N0]) == [(0, 0), (1, 0)]
    assert moves(world, [(0, 0, R), (1, 0, R)], [F, LEFT]) == [(0, 0), (1, 0)]


def test_equal_chains_tie_to_the_lower_index(world: Any) -> None:
    assert moves(world, [(1, 0, R), (3, 0, L)], [F, F]) == [(2, 0), (3, 0)]
    assert moves(world, [(3, 0, L), (1, 0, R)], [F, F]) == [(2, 0), (1, 0)]


def test_longest_chain_wins_over_index(world: Any) -> None:
    agents = [(1, 0, R), (3, 0, L), (4, 0, L)]
    assert moves(world, agents, [F, F, F]) == [(1, 0), (2, 0), (3, 0)]


def test_tie_follows_networkx_node_order_not_plain_index(world: Any) -> None:
    # chains 0 -> 2 -> (2, 0) and 3 -> 1 -> (2, 0) are equally long; agent 0 mentions agent 2's
    # cell first, so networkx lists agent 2 before agent 1 and the chain {2, 0} moves.
    agents = [(4, 0, L), (1, 0, R), (3, 0, L), (0, 0, R)]
    assert moves(world, agents, [F] * 4) == [(3, 0), (1, 0), (2, 0), (0, 0)]


def test_tie_in_a_small_component_follows_set_order(world: Any) -> None:
    # agents 1 and 2 tie for (0, 1); their component has 3 of the graph's 7 nodes, so networkx
    # iterates a Python set of (x, y) tuples and agent 2 wins (the lower index would say 1).
    agents = [(2, 2, L), (0, 0, D), (1, 1, L), (4, 1, U)]
    assert moves(world, agents, [F] * 4) == [(1, 2), (0, 0), (0, 1), (4, 0)]


# ---------------------------------------------------------------- load / unload


def test_pick_any_shelf_and_event_only_for_requested(world: Any) -> None:
    env = world.make([(1, 1, U), (3, 2, U)], requests=[3, 2])
    _, _, _, _, info = world.step(env, [T, T])
    assert env.carried[0].tolist() == [0, 3]
    assert info["events"][0].tolist() == [0, PICKED]


def test_toggle_without_shelf_does_nothing(world: Any) -> None:
    env = world.make([(2, 0, U)])
    _, _, _, _, info = world.step(env, [T])
    assert env.carried[0, 0] == -1 and info["events"][0, 0] == 0


def test_drop_only_off_the_highway(world: Any) -> None:
    env = world.make([(2, 1, U, 0)], requests=[1])
    world.step(env, [T])
    assert env.carried[0, 0] == 0  # (2, 1) is a corridor
    world.step(env, [LEFT])
    world.step(env, [F])  # to the empty slot (1, 1)
    world.step(env, [T])
    assert env.carried[0, 0] == -1
    assert (env.shelf_x[0, 0], env.shelf_y[0, 0]) == (1, 1)


def test_dropped_undelivered_and_returned_events(world: Any) -> None:
    env = world.make([(1, 1, U)], requests=[0])
    _, _, _, _, info = world.step(env, [T])
    assert info["events"][0, 0] == PICKED
    _, _, _, _, info = world.step(env, [T])
    assert info["events"][0, 0] == DROPPED_UNDELIVERED
    # a non-requested shelf dropped: no event
    env = world.make([(3, 1, U)], requests=[0])
    world.step(env, [T])
    _, _, _, _, info = world.step(env, [T])
    assert info["events"][0, 0] == 0


# ---------------------------------------------------------------- delivery and rewards


def _deliver_env(world: Any, reward_type: str, n: int = 1) -> VecWarehouse:
    agents = [(2, 3, D, 0), (0, 0, U), (4, 0, U)][:n]  # agent 0 one step above the goal
    return world.make(agents, requests=[0, 1], reward_type=reward_type)


def test_delivery_pays_and_replaces_the_request(world: Any) -> None:
    env = _deliver_env(world, "individual")
    _, rew, _, _, info = world.step(env, [F])
    assert rew[0].tolist() == [1.0]
    assert info["deliveries"][0].tolist() == [1]
    assert info["events"][0, 0] & DELIVERED
    req = env.requests[0].tolist()
    assert req[1] == 1 and req[0] in (2, 3)  # slot of shelf 0 redrawn among non-requested ones
    _, rew, _, _, info = world.step(env, [N0])  # no longer requested: nothing more
    assert rew[0].tolist() == [0.0] and info["deliveries"][0, 0] == 0


def test_replacement_is_uniform_over_non_requested_shelves() -> None:
    env = VecWarehouse("paper-compact", 1, 1)
    env.reset(seed=1)
    counts = np.zeros(env.n_shelves, dtype=np.int64)
    goal = env.goals[0]
    for _ in range(600):
        agent = {"x": goal[0], "y": goal[1] - 1, "dir": D, "carrying": 0}
        env.load_state_dict({"agents": [agent], "requests": [0]})
        env.step(np.array([[F]]))
        counts[env.requests[0, 0]] += 1
    assert counts[0] == 0
    assert counts[1:].min() > 600 / 14 / 3


def test_global_reward_pays_everyone(world: Any) -> None:
    env = _deliver_env(world, "global", n=3)
    _, rew, _, _, info = world.step(env, [F, N0, N0])
    assert rew[0].tolist() == [1.0, 1.0, 1.0]
    assert info["deliveries"][0].tolist() == [1, 0, 0]


def test_two_stage_reward(world: Any) -> None:
    env = _deliver_env(world, "two_stage", n=2)
    _, rew, _, _, _ = world.step(env, [F, N0])
    assert rew[0].tolist() == [0.5, 0.0]
    assert env.has_delivered[0].tolist() == [True, False]
    # dropping a delivered shelf on a slot pays the second half and is a RETURN
    env2 = world.make([(1, 1, U, 0)], requests=[1], reward_type="two_stage")
    st = env2.state_dict()
    st["agents"][0]["has_delivered"] = True
    env2.load_state_dict(st)
    _, rew, _, _, info = world.step(env2, [T])
    assert rew[0].tolist() == [0.5]
    assert info["events"][0, 0] == RETURNED
    assert env2.has_delivered[0, 0] == False  # noqa: E712


def test_has_delivered_resets_on_drop(world: Any) -> None:
    env = world.make([(1, 1, U, 0)], requests=[1], reward_type="individual")
    st = env.state_dict()
    st["agents"][0]["has_delivered"] = True
    env.load_state_dict(st)
    _, rew, _, _, info = world.step(env, [T])
    assert rew[0].tolist() == [0.0]  # only TWO_STAGE pays the return
    assert info["events"][0, 0] == RETURNED and not env.has_delivered[0, 0]


def test_reached_event(world: Any) -> None:
    env = world.make([(1, 0, D), (3, 0, D), (0, 1, U)], requests=[0, 2])
    _, _, _, _, info = world.step(env, [F, F, F])  # onto shelf 0 (requested), shelf 1 (not)
    assert info["events"][0].tolist() == [REACHED, 0, 0]
    _, _, _, _, info = world.step(env, [F, N0, N0])  # onto shelf 2 (requested)
    assert info["events"][0].tolist() == [REACHED, 0, 0]
    _, _, _, _, info = world.step(env, [N0, N0, N0])  # staying is not reaching
    assert info["events"][0].tolist() == [0, 0, 0]


# ---------------------------------------------------------------- episode ends


def test_step_limit_is_truncated_by_default(world: Any) -> None:
    env = world.make([(0, 0, U)], max_steps=3, autoreset=False)
    for i in range(3):
        obs, _, term, trunc, info = world.step(env, [N0])
        assert bool(trunc[0]) == (i == 2) and not term[0]
        assert bool(info["done"][0]) == (i == 2)


def test_step_limit_done_mode_is_terminated(world: Any) -> None:
    env = world.make([(0, 0, U)], max_steps=2, time_limit="done", autoreset=False)
    world.step(env, [N0])
    _, _, term, trunc, _ = world.step(env, [N0])
    assert term[0] and not trunc[0]


def test_inactivity_limit(world: Any) -> None:
    env = world.make([(0, 0, U)], max_steps=None, max_inactivity_steps=4, autoreset=False)
    ends = [bool(world.step(env, [N0])[3][0]) for _ in range(5)]
    assert ends == [False, False, False, True, True]


def test_autoreset_returns_new_episode_and_final_obs(world: Any) -> None:
    env = world.make([(0, 0, U), (4, 4, D)], max_steps=2)
    o1, *_ = world.step(env, [RIGHT, N0])
    obs, _, _, trunc, info = world.step(env, [F, N0])
    assert trunc[0]
    final = info["final_obs"][0]
    assert final[0, :2].tolist() == [1.0, 0.0]  # the episode's last position
    assert env.steps[0] == 0
    np.testing.assert_array_equal(obs, env.observe())
    assert info["done"][0]


# ---------------------------------------------------------------- observation


def test_observation_layout_matches_rware_convention(world: Any) -> None:
    env = world.make([(0, 1, R), (1, 1, D, 0)], requests=[0])
    obs = env.observe()[0]
    assert obs.shape == (2, 71) and obs.dtype == np.float32
    a0 = obs[0]
    assert a0[:8].tolist() == [0, 1, 0, 0, 0, 0, 1, 1]  # x, y, carrying, dir one-hot, highway
    cells = a0[8:].reshape(9, 7)
    assert cells[0].tolist() == [0, 1, 0, 0, 0, 0, 0]  # (-1, 0) off the map: "empty"
    assert cells[4].tolist() == [1, 0, 0, 0, 1, 0, 0]  # itself, facing RIGHT
    assert cells[5].tolist() == [1, 0, 1, 0, 0, 1, 1]  # agent 1 facing DOWN on requested shelf 0
    assert cells[2].tolist() == [0, 1, 0, 0, 0, 0, 0]  # (1, 0) corridor, nobody
    assert obs[1][:8].tolist() == [1, 1, 1, 0, 1, 0, 0, 0]


def test_observation_sensor_range_two() -> None:
    env = VecWarehouse("tiny", 2, 3, sensor_range=2)
    obs = env.reset(seed=0)
    assert obs.shape == (3, 2, 8 + 7 * 25)


def test_state_json_round_trip_exact(world: Any) -> None:
    env = world.make([(1, 1, U, 0), (3, 0, R)], requests=[2, 3])
    st = env.state_dict()
    again = json.loads(json.dumps(st))
    env2 = world.make([(0, 0, U), (4, 4, U)], requests=[0, 1])
    env2.load_state_dict(again)
    assert env2.state_dict() == st
    np.testing.assert_array_equal(env2.observe(), env.observe())
