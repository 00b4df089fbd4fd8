"""BatchedReplay: ring buffer, per-run sampling, exact compact storage, checkpoints."""

import numpy as np
import pytest
import torch

from warehouse_marl.agents import BatchedReplay

R, N, D = 3, 2, 4


def _row(t: int) -> tuple[np.ndarray, ...]:
    """Transition number t for every run, tagged with t so rows can be recognised."""
    obs = np.full((R, N, D), t % 256, np.float32)
    obs[:, :, 0] = np.arange(R)[:, None]  # run id
    return obs, np.full((R, N), t % 5), np.full((R, N), float(t)), obs + 1, np.full(R, t % 2 == 1)


def test_add_and_wraparound() -> None:
    rep = BatchedReplay(R, 4, N, D)
    for t in range(6):
        rep.add(*_row(t))
    assert len(rep) == 4 and rep.pos == 2
    # rows 0, 1 were overwritten by transitions 4, 5
    assert rep.rewards[0, :, 0].tolist() == [4.0, 5.0, 2.0, 3.0]
    assert rep.terminated[1].tolist() == [False, True, False, True]
    assert rep.obs.dtype == np.uint8 and rep.actions.dtype == np.uint8


def test_samples_only_filled_rows_with_types() -> None:
    rep = BatchedReplay(R, 100, N, D)
    for t in range(1, 8):  # rewards 1..7; unfilled rows hold reward 0
        rep.add(*_row(t))
    rngs = [np.random.default_rng(s) for s in range(R)]
    batch = rep.sample(500, rngs)
    assert batch["obs"].shape == (R, 500, N, D) and batch["obs"].dtype == torch.float32
    assert batch["actions"].shape == (R, 500, N) and batch["actions"].dtype == torch.int64
    assert batch["rewards"].shape == (R, 500, N) and batch["terminated"].shape == (R, 500)
    r = batch["rewards"][:, :, 0]
    assert r.min() >= 1 and r.max() <= 7 and len(torch.unique(r)) == 7
    # each run gets its own rows; transitions stay consistent across fields
    assert torch.equal(batch["obs"][:, :, 0, 0], torch.arange(R)[:, None].float().expand(R, 500))
    assert torch.equal(batch["next_obs"], batch["obs"] + 1)
    assert torch.equal(batch["actions"][..., 0], (r.long() % 5))
    with pytest.raises(ValueError):
        BatchedReplay(R, 4, N, D).sample(2, rngs)


def test_sampling_is_per_run() -> None:
    """Run r's indices come from rngs[r] alone, so they equal sampling it without its pack."""
    rep = BatchedReplay(R, 50, N, D)
    for t in range(30):
        rep.add(*_row(t))
    idx = rep.sample_indices(16, [np.random.default_rng(10 + r) for r in range(R)])
    for r in range(R):
        alone = BatchedReplay(1, 50, N, D)
        alone.size = rep.size
        assert np.array_equal(idx[r], alone.sample_indices(16, [np.random.default_rng(10 + r)])[0])


@pytest.mark.parametrize(
    "bad",
    [
        np.full((R, N, D), 256.0),
        np.full((R, N, D), -1.0),
        np.full((R, N, D), 0.5),
        np.full((R, N, D), np.nan),
    ],
)
def test_dtype_check_raises(bad: np.ndarray) -> None:
    rep = BatchedReplay(R, 4, N, D)
    obs, act, rew, nxt, term = _row(0)
    with pytest.raises(ValueError):
        rep.add(bad, act, rew, nxt, term)
    with pytest.raises(ValueError):
        rep.add(obs, act, rew, bad, term)
    with pytest.raises(ValueError):
        rep.add(obs, np.full((R, N), 300), rew, nxt, term)
    wide = BatchedReplay(R, 4, N, D, obs_dtype=np.float32)
    wide.add(np.full((R, N, D), 0.5), act, rew, nxt, term)  # float storage accepts anything
    assert wide.obs[0, 0, 0, 0] == np.float32(0.5)


def test_state_dict_round_trip() -> None:
    rep = BatchedReplay(R, 5, N, D)
    for t in range(7):
        rep.add(*_row(t))
    state = {k: np.copy(v) if isinstance(v, np.ndarray) else v for k, v in rep.state_dict().items()}
    new = BatchedReplay(R, 5, N, D)
    new.load_state_dict(state)
    for k in ("obs", "next_obs", "actions", "rewards", "terminated"):
        assert np.array_equal(getattr(new, k), getattr(rep, k))
    assert (new.pos, new.size) == (rep.pos, rep.size)
    rngs_a = [np.random.default_rng(r) for r in range(R)]
    rngs_b = [np.random.default_rng(r) for r in range(R)]
    a, b = rep.sample(8, rngs_a), new.sample(8, rngs_b)
    assert all(torch.equal(a[k], b[k]) for k in a)
    # one run of the pack, restored on its own
    solo = BatchedReplay(1, 5, N, D)
    solo.load_state_dict(rep.state_dict(runs=[2]))
    assert np.array_equal(solo.obs[0], rep.obs[2]) and solo.size == rep.size
    partial = BatchedReplay(R, 5, N, D)
    for t in range(2):
        partial.add(*_row(t))
    small = partial.state_dict()
    assert small["obs"].shape == (R, 2, N, D)  # only filled rows are saved
    with pytest.raises(ValueError):
        BatchedReplay(R, 6, N, D).load_state_dict(state)
