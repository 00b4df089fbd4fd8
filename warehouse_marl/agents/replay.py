"""One preallocated replay memory for a pack of R runs that step together.

All runs add one row per env step, so they share the write position and fill level; each run samples
its own rows with its own ``np.random.Generator`` (uniform with replacement over the filled part, as
SB3's ``ReplayBuffer`` used by CleanRL), so a run's minibatches do not depend on its pack.
Observations are small non-negative integers (coordinates and binary flags), so the default
``uint8`` storage is exact and 4x smaller than float32; ``add`` checks that values fit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from numpy.typing import ArrayLike, DTypeLike
from torch import Tensor

_KEYS = ("obs", "actions", "rewards", "next_obs", "terminated", "ended")


def _check_fits(x: np.ndarray, dtype: np.dtype, name: str) -> None:
    """Raise unless ``x`` is stored exactly by ``dtype`` (integer range and no fractions)."""
    if np.issubdtype(dtype, np.floating) or x.dtype == dtype:
        return
    info = np.iinfo(dtype)
    lo, hi = x.min(), x.max()
    if not (lo >= info.min and hi <= info.max):  # also catches NaN
        raise ValueError(f"{name} values in [{lo}, {hi}] do not fit {dtype}")
    if np.issubdtype(x.dtype, np.floating) and not np.array_equal(np.floor(x), x):
        raise ValueError(f"{name} has non-integer values; cannot store them as {dtype}")


class BatchedReplay:
    """Ring buffer ``[R, capacity, N, ...]``: obs/next_obs ``[R, C, N, D]`` (``obs_dtype``),
    actions ``[R, C, N]``, rewards ``[R, C, N]`` float32, terminated ``[R, C]`` bool.

    ``terminated`` must be the *true* terminal flag (not ``terminated | truncated``): a time-limit
    truncation still bootstraps from ``next_obs``, which must then be the final observation of the
    episode (the sim's ``info["final_obs"]``), not the first one of the next. ``ended`` ``[R, C]``
    marks the last transition of an episode (terminated or truncated): n-step returns stop there.
    """

    def __init__(
        self,
        R: int,
        capacity: int,
        N: int,
        obs_dim: int,
        obs_dtype: DTypeLike = np.uint8,
        *,
        act_dtype: DTypeLike = np.uint8,
        check: bool = True,
        device: str | torch.device = "cpu",
    ) -> None:
        self.R, self.capacity, self.N, self.obs_dim = R, capacity, N, obs_dim
        self.obs_dtype, self.act_dtype = np.dtype(obs_dtype), np.dtype(act_dtype)
        self.check = check
        self.device = torch.device(device)
        self.obs = np.zeros((R, capacity, N, obs_dim), self.obs_dtype)
        self.next_obs = np.zeros((R, capacity, N, obs_dim), self.obs_dtype)
        self.actions = np.zeros((R, capacity, N), self.act_dtype)
        self.rewards = np.zeros((R, capacity, N), np.float32)
        self.terminated = np.zeros((R, capacity), bool)
        self.ended = np.zeros((R, capacity), bool)
        self.pos = 0  # next row to write
        self.size = 0  # filled rows

    def __len__(self) -> int:
        return self.size

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, k).nbytes for k in _KEYS)

    def add(
        self,
        obs: ArrayLike,
        actions: ArrayLike,
        rewards: ArrayLike,
        next_obs: ArrayLike,
        terminated: ArrayLike,
        ended: ArrayLike | None = None,
    ) -> None:
        """Write one transition for every run: obs/next_obs ``[R, N, D]``, actions/rewards
        ``[R, N]``, terminated and ended ``[R]`` (``ended`` defaults to ``terminated``).
        Overwrites the oldest row once full."""
        obs, next_obs, actions = np.asarray(obs), np.asarray(next_obs), np.asarray(actions)
        if self.check:
            _check_fits(obs, self.obs_dtype, "obs")
            _check_fits(next_obs, self.obs_dtype, "next_obs")
            _check_fits(actions, self.act_dtype, "actions")
        i = self.pos
        self.obs[:, i] = obs
        self.next_obs[:, i] = next_obs
        self.actions[:, i] = actions
        self.rewards[:, i] = rewards
        self.terminated[:, i] = terminated
        self.ended[:, i] = terminated if ended is None else ended
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample_indices(self, batch_size: int, rngs: Sequence[np.random.Generator]) -> np.ndarray:
        """Row indices ``[R, batch]``, uniform with replacement over the filled rows: run ``r``'s
        from one ``rngs[r].random(batch)`` call (``floor(u * size)``: 6x cheaper than
        ``Generator.integers``, with a relative bias below ``size / 2**53``)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return self._uniform(batch_size, rngs, self.size)

    def _uniform(self, batch_size: int, rngs: Sequence[np.random.Generator], n: int) -> np.ndarray:
        """``[R, batch]`` integers uniform in ``[0, n)``, run ``r``'s from one
        ``rngs[r].random(batch)`` call (``floor(u * n)``)."""
        if len(rngs) != self.R:
            raise ValueError(f"need one Generator per run: R={self.R}, got {len(rngs)}")
        u = np.empty((self.R, batch_size))
        for r, rng in enumerate(rngs):
            rng.random(out=u[r])
        return np.minimum((u * n).astype(np.int64), n - 1)

    def sample(
        self, batch_size: int, rngs: Sequence[np.random.Generator], n_step: int = 1
    ) -> dict[str, Tensor]:
        """A minibatch per run as tensors on ``device``: ``obs``/``next_obs`` float32
        ``[R, B, N, D]``, ``actions`` int64 ``[R, B, N]``, ``rewards`` float32 ``[R, B, N]``,
        ``terminated`` float32 ``[R, B]``.

        With ``n_step > 1``: ``rewards [R, B, n, N]`` holds the rewards of the ``k <= n`` steps
        from each sampled row up to its episode's end or the newest row (zeros after), ``steps``
        ``[R, B]`` is ``k``, and ``next_obs`` / ``terminated`` are those of step ``k``, so the
        learner bootstraps from ``s_{t+k}`` with ``gamma^k``. The draws are the same as for
        ``n_step = 1``."""
        idx = self.sample_indices(batch_size, rngs)
        C, R = self.capacity, self.R
        base = np.arange(R)[:, None] * C
        shape = (R, batch_size)
        dev = self.device

        def take(arr: np.ndarray, at: np.ndarray) -> Tensor:
            flat = arr.reshape(R * C, -1)
            rows = (at + base).ravel()  # into [R * C, ...]
            return torch.from_numpy(np.take(flat, rows, axis=0).reshape(*shape, *arr.shape[2:]))

        out = {
            "obs": take(self.obs, idx).to(dev).float(),
            "actions": take(self.actions, idx).to(dev).long(),
        }
        if n_step == 1:
            last = idx
            out["rewards"] = take(self.rewards, idx).to(dev)
        else:
            avail = (self.pos - 1 - idx) % C + 1  # rows from idx to the newest, inclusive
            live = np.ones(shape, bool)  # step j is part of the return
            steps = np.zeros(shape, np.int64)
            rewards = np.zeros((R, batch_size, n_step, self.N), np.float32)
            for j in range(n_step):
                live &= j < avail
                at = (idx + j) % C
                rewards[:, :, j] = take(self.rewards, at).numpy() * live[..., None]
                steps += live
                live &= ~take(self.ended, at).numpy()
            last = (idx + steps - 1) % C
            out["rewards"] = torch.from_numpy(rewards).to(dev)
            out["steps"] = torch.from_numpy(steps).to(dev)
        out["next_obs"] = take(self.next_obs, last).to(dev).float()
        out["terminated"] = take(self.terminated, last).to(dev).float()
        return out

    def sample_sequences(
        self,
        batch_size: int,
        rngs: Sequence[np.random.Generator],
        seq_len: int,
        burn_in: int = 0,
        n_step: int = 1,
    ) -> dict[str, Tensor]:
        """Windows of ``W = burn_in + seq_len + n_step - 1`` consecutive rows per run for a
        recurrent learner (R2D2's sequence replay with burn-in; the window may cross episode
        ends, where ``resets`` restarts the state). Starts are uniform, with replacement, over the
        windows that lie inside the filled rows without crossing the newest one; run ``r``'s from
        one ``rngs[r].random(batch)`` call.

        ``obs [R, B, W, N, D]`` and ``resets [R, B, W]`` (an episode starts at that row: the row
        before ended it) cover the window; the ``L = seq_len`` trained rows follow the burn-in:
        ``actions [R, B, L, N]``, n-step ``rewards [R, B, L, n, N]`` and ``steps [R, B, L]`` as in
        ``sample``, ``boot [R, B, L]`` the row (counted from the first trained row) whose
        ``next_obs`` is bootstrapped from, and ``terminated`` that row's flag; ``next_obs
        [R, B, W - burn_in, N, D]`` the stored next observations of the rows after the burn-in."""
        W = burn_in + seq_len + n_step - 1
        if self.size < W:
            raise ValueError(f"replay holds {self.size} rows: fewer than a window of {W}")
        C, R, L, b = self.capacity, self.R, seq_len, burn_in
        start = self._uniform(batch_size, rngs, self.size - W + 1)  # window starts
        oldest = (self.pos - self.size) % C
        rows = (oldest + start[..., None] + np.arange(W)) % C  # [R, B, W]
        flat_rows = (rows + np.arange(R)[:, None, None] * C).ravel()

        def take(arr: np.ndarray) -> np.ndarray:  # [R, C, ...] -> [R, B, W, ...]
            flat = arr.reshape(R * C, *arr.shape[2:])
            return np.take(flat, flat_rows, axis=0).reshape(R, batch_size, W, *arr.shape[2:])

        ended = take(self.ended)
        resets = np.zeros_like(ended)
        resets[:, :, 1:] = ended[:, :, :-1]
        rewards_w = take(self.rewards)
        rewards = np.zeros((R, batch_size, L, n_step, self.N), np.float32)
        live = np.ones((R, batch_size, L), bool)  # step j is part of row i's return
        steps = np.zeros((R, batch_size, L), np.int64)
        for j in range(n_step):
            rewards[:, :, :, j] = rewards_w[:, :, b + j : b + j + L] * live[..., None]
            steps += live
            live &= ~ended[:, :, b + j : b + j + L]
        boot = np.arange(L) + steps - 1  # [R, B, L], counted from row b
        terminated = np.take_along_axis(take(self.terminated)[:, :, b:], boot, axis=2)
        dev = self.device
        return {
            "obs": torch.from_numpy(take(self.obs)).to(dev).float(),
            "next_obs": torch.from_numpy(take(self.next_obs)[:, :, b:]).to(dev).float(),
            "resets": torch.from_numpy(resets).to(dev),
            "actions": torch.from_numpy(take(self.actions)[:, :, b : b + L]).to(dev).long(),
            "rewards": torch.from_numpy(rewards).to(dev),
            "steps": torch.from_numpy(steps).to(dev),
            "boot": torch.from_numpy(boot).to(dev),
            "terminated": torch.from_numpy(terminated).to(dev).float(),
        }

    # ------------------------------------------------------------- checkpoints
    def state_dict(self, runs: Sequence[int] | None = None) -> dict[str, Any]:
        """Filled rows as numpy arrays plus the ring position. With ``runs=None`` the arrays are
        views (no copy): save them before the next ``add``. ``runs`` selects a subset (copies)."""
        n = self.size
        sel = slice(None) if runs is None else list(runs)
        state: dict[str, Any] = {k: getattr(self, k)[sel, :n] for k in _KEYS}
        state.update(pos=self.pos, size=self.size, capacity=self.capacity)
        return state

    def load_state_dict(self, state: dict[str, Any], runs: Sequence[int] | None = None) -> None:
        """Restore from ``state_dict`` (into all runs, or into ``runs`` of this buffer)."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(f"capacity mismatch: {state['capacity']} != {self.capacity}")
        n = int(state["size"])
        sel = slice(None) if runs is None else list(runs)
        n_runs = self.R if runs is None else len(sel)
        for k in _KEYS:
            arr = getattr(self, k)
            src = np.asarray(state[k] if k in state else state["terminated"])  # pre-n-step files
            if src.shape != (n_runs, n, *arr.shape[2:]):
                raise ValueError(f"{k}: state shape {src.shape} does not match buffer {arr.shape}")
            arr[sel, :n] = src.astype(arr.dtype, copy=False)
        self.pos, self.size = int(state["pos"]), n
