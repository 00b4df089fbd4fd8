"""One random stream per env, read through a buffer of uniforms: many envs draw in one gather.

Env `e`'s stream is a `numpy.random.Generator`; `buf[e]` holds its next `cap` uniforms and
`pos[e]` how many of them are used. The checkpointable state of a stream is the generator's
state at the last refill plus `pos`. `buf` and `pos` are allocated once and only written in place
(the differential test writes RWARE's draws into `buf`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class EnvStreams:
    """`n_envs` buffered streams of uniforms in [0, 1)."""

    def __init__(self, n_envs: int, cap: int) -> None:
        self.n_envs, self.cap = n_envs, cap
        self.rngs: list[np.random.Generator] | None = None  # None until seeded
        self.snap: list[dict] = []  # generator state at each env's last refill
        self.buf = np.zeros((n_envs, cap), dtype=np.float64)
        self.pos = np.zeros(n_envs, dtype=np.int64)

    def seed(self, seed: int | Sequence[int] | None) -> None:
        """int: env `i` gets `default_rng(SeedSequence(seed).spawn(B)[i])`; a sequence of B ints:
        env `i` gets `default_rng(seed[i])`; None: fresh entropy."""
        B = self.n_envs
        if seed is None or isinstance(seed, int | np.integer):
            seqs = np.random.SeedSequence(None if seed is None else int(seed)).spawn(B)
            self.rngs = [np.random.default_rng(s) for s in seqs]
        else:
            seeds = list(seed)
            if len(seeds) != B:
                raise ValueError(f"seed sequence has {len(seeds)} entries, expected n_envs = {B}")
            self.rngs = [np.random.default_rng(int(s)) for s in seeds]
        self.snap = [{} for _ in range(B)]
        for e in range(B):
            self.refill(e)

    def refill(self, e: int) -> None:
        assert self.rngs is not None
        rng = self.rngs[e]
        self.snap[e] = rng.bit_generator.state
        self.buf[e] = rng.random(self.cap)
        self.pos[e] = 0

    def draw(self, envs: np.ndarray, count: int) -> np.ndarray:
        """`count` uniforms for each env in `envs` (int array) -> `[len(envs), count]`."""
        pos = self.pos[envs]
        low = pos + count > self.cap
        if low.any():
            for e in envs[low]:
                self.refill(int(e))
            pos = self.pos[envs]
        out = self.buf[envs[:, None], pos[:, None] + np.arange(count)]
        self.pos[envs] = pos + count
        return out

    def uniform(self, e: int) -> float:
        """The next uniform of env `e` (the same stream `draw` reads)."""
        pos = int(self.pos[e])
        if pos + 1 > self.cap:
            self.refill(e)
            pos = 0
        self.pos[e] = pos + 1
        return float(self.buf[e, pos])

    def get_state(self) -> list[dict]:
        """Per env `{"bit_generator": state at the last refill, "pos": draws used since}`."""
        if self.rngs is None:
            raise RuntimeError("get_rng_state() before the first reset()")
        return [
            {"bit_generator": self.snap[e], "pos": int(self.pos[e])} for e in range(self.n_envs)
        ]

    def set_state(self, states: Sequence[dict]) -> None:
        """Restore what `get_state` returned (same n_envs): later draws repeat exactly."""
        states = list(states)
        if len(states) != self.n_envs:
            raise ValueError(f"got {len(states)} RNG states, expected n_envs = {self.n_envs}")
        if self.rngs is None:
            self.rngs = [np.random.default_rng(0) for _ in range(self.n_envs)]
            self.snap = [{} for _ in range(self.n_envs)]
        for e, st in enumerate(states):
            if "bit_generator" not in st or "pos" not in st:
                raise ValueError(f"RNG state {e} must have keys 'bit_generator' and 'pos'")
            self.rngs[e].bit_generator.state = st["bit_generator"]
            self.refill(e)
            pos = int(st["pos"])
            if not 0 <= pos <= self.cap:
                raise ValueError(f"RNG state {e}: pos {pos} outside [0, {self.cap}]")
            self.pos[e] = pos
