"""Independent Q-learning (DQN / Double DQN) for a pack of R runs x N agents, all networks stacked.

Readable top to bottom like CleanRL's ``dqn.py``: ``td_target`` (eq. 7 / eq. 8, on the n-step
return when ``n_step > 1``), ``td_loss`` (eq. 5), per-network gradient clipping, a stacked Adam, and
the ``BatchedDQN`` learner.

Pack independence: every op is elementwise, a batched matmul, or a reduction *within* one network
(over its minibatch or its parameter row); nothing mixes networks. So a network trained in a pack
is bitwise equal to the same network trained alone on CPU (``tests/agents/test_pack.py``). Where a
kernel has a SIMD body and a scalar tail that round differently (torch's fused Adam), the buffers
are laid out so that no network's elements fall into a tail (rows padded to 64 floats).
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Iterator, Sequence
from typing import Any, Literal, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from numpy.typing import ArrayLike
from torch import Tensor

from warehouse_marl.config import AlgoConfig

from .explore import select_actions
from .qnet import ROW_ALIGN, BatchedQNet, network_seeds

LossKind = Literal["mse", "huber"]
# the defaults of every algo value live once, in the config schema (with their sources)
_ALGO = AlgoConfig()


class UpdateStats(NamedTuple):
    """Per-network diagnostics of one update, each ``[K]`` (on the learner's device)."""

    loss: Tensor
    q_mean: Tensor  # mean Q(s, a) of the minibatch
    grad_norm: Tensor  # global L2 norm of the network's gradient before clipping


def _per_row(x: float | Tensor, like: Tensor) -> Tensor | float:
    """A per-network ``[K]`` tensor broadcast against ``[K, B]``; scalars and ``[K, 1]`` pass."""
    if isinstance(x, Tensor) and 0 < x.dim() < like.dim():
        return x.reshape(-1, *([1] * (like.dim() - 1)))
    return x


def td_target(
    reward: Tensor,
    terminated: Tensor,
    q_next_target: Tensor,
    q_next_online: Tensor | None,
    gamma: float | Tensor,
    double: bool | Tensor,
) -> Tensor:
    """TD targets ``[K, B]`` from ``reward``, ``terminated`` ``[K, B]`` and ``Q(s', .) [K, B, A]``.

    ``double`` (a bool, or a bool tensor ``[K]`` so DQN and DDQN networks share a pack) is the only
    difference between eq. 7 and eq. 8; ``gamma`` is a float or ``[K]``. ``terminated`` must be the
    true terminal flag: a time-limit truncation is not terminal and still bootstraps.
    """
    not_done = 1.0 - (terminated if terminated.is_floating_point() else terminated.float())
    boot = q_next_target.max(-1).values  # eq. 7: max_a' Q(s', a'; theta^-)
    if isinstance(double, Tensor) or double:
        if q_next_online is None:
            raise ValueError("Double DQN needs q_next_online")
        a_star = q_next_online.argmax(-1, keepdim=True)  # eq. 8: argmax_a' Q(s', a'; theta)
        boot_double = q_next_target.gather(-1, a_star).squeeze(-1)  # eq. 8: evaluated by theta^-
        if isinstance(double, Tensor):
            boot = torch.where(_per_row(double, boot), boot_double, boot)
        else:
            boot = boot_double
    return reward + _per_row(gamma, boot) * not_done * boot


def n_step_return(rewards: Tensor, steps: Tensor, gamma: Tensor) -> tuple[Tensor, Tensor]:
    """The n-step return ``sum_{j<k} gamma^j r_{t+j}`` ``[K, B]`` and its bootstrap discount
    ``gamma^k`` from ``rewards [K, B, n]`` (zero past the ``k = steps [K, B]`` steps used: the
    episode's end or the newest transition) and ``gamma [K, 1]``: eq. 7 / 8 then read
    ``y = R^(n) + gamma^k (1 - terminated_{t+k-1}) max_a' Q(s_{t+k}, a')`` (Sutton & Barto 7.1)."""
    n = rewards.shape[-1]
    powers = gamma.unsqueeze(-1) ** torch.arange(n, device=rewards.device, dtype=rewards.dtype)
    return (rewards * powers).sum(-1), gamma**steps


def advantage_gap(q_target: Tensor, actions: Tensor) -> Tensor:
    """``max_b Q(s, b; theta^-) - Q(s, a; theta^-)`` ``[K, B]``: the term advantage learning
    (Baird 1999; Bellemare et al. 2016, eq. 4 ``T_AL Q = T Q - alpha (V(s) - Q(s, a))``) subtracts
    from the target, widening the gap between the greedy action and the others."""
    return q_target.max(-1).values - q_target.gather(-1, actions.unsqueeze(-1)).squeeze(-1)


def td_loss(q_sa: Tensor, target: Tensor, kind: LossKind = "mse") -> Tensor:
    """Per-network loss ``[K]``: mean over the minibatch (last dim) of the squared TD error
    (eq. 5), or of the Huber / smooth-L1 loss (delta 1, as in Mnih et al. 2015's error clipping)."""
    if kind == "mse":
        d = q_sa - target
        return (d * d).mean(-1)  # eq. 5
    if kind == "huber":
        return F.smooth_l1_loss(q_sa, target, reduction="none").mean(-1)
    raise ValueError(f"unknown loss {kind!r} (mse | huber)")


def row_norm(flat: Tensor) -> Tensor:
    """L2 norm of each row of ``[K, P]``. Reduced in fixed chunks of ``ROW_ALIGN`` first, so the
    reduction never becomes a single-output (thread-split) reduction when ``K == 1``."""
    K, P = flat.shape
    if P % ROW_ALIGN == 0:
        flat = torch.linalg.vector_norm(flat.view(K, P // ROW_ALIGN, ROW_ALIGN), dim=2)
    return torch.linalg.vector_norm(flat, dim=1)


def clip_rows_(grad: Tensor, max_norm: float | Tensor) -> Tensor:
    """Clip each network's gradient (row of ``[K, P]``) to global norm ``max_norm`` (float or
    ``[K]``) in place, with ``torch.nn.utils.clip_grad_norm_``'s formula; returns the norms."""
    norm = row_norm(grad)
    coef = (max_norm / (norm + 1e-6)).clamp(max=1.0)
    # x * 1.0 == x exactly, so skipping the pass when nothing is clipped changes no bit (CPU only:
    # on a GPU the check would cost a device sync).
    if grad.device.type != "cpu" or bool((coef < 1.0).any()):
        grad.mul_(coef.unsqueeze(1))
    return norm


class BatchedAdam:
    """Adam (Kingma & Ba 2015) with ``torch.optim.Adam``'s update (no weight decay / amsgrad) on a
    ``[K, P]`` parameter buffer, with a per-network learning rate ``lr [K]``.

    Uses torch's fused Adam kernel (one pass over memory instead of ~12), one call per block of
    consecutive rows sharing a learning rate (see ``_fused_groups`` for why results still do not
    depend on K). Falls back to plain tensor ops where the fused kernel is missing (torch < 2.4 on
    CPU); those agree with it to ~1 ulp, not bitwise, so a pack must not mix the two.

    Every ``flush_every`` steps, moments below ``FLUSH`` are set to 0: a moment whose gradient stays
    0 (dead ReLU units, constant-zero inputs) decays into subnormal floats and gets stuck there
    (``x * 0.999`` rounds back to ``x``), and subnormal arithmetic is ~20x slower on x86. Such
    values change the update by < 1e-20.
    """

    FLUSH = 1e-30

    def __init__(
        self,
        param: Tensor,
        lr: float | Sequence[float] | np.ndarray,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
        *,
        fused: bool | None = None,
        flush_every: int = 1000,
    ) -> None:
        self.param = param
        K = param.shape[0]
        self.lr = np.broadcast_to(np.asarray(lr, dtype=np.float64), (K,)).copy()
        self.betas, self.eps = betas, eps
        self.m = torch.zeros_like(param)
        self.v = torch.zeros_like(param)
        self.t = 0
        self.flush_every = flush_every
        self.fused = _fused_adam_available(param.device) if fused is None else fused
        # Fused calls: one per block of consecutive rows sharing a learning rate, or one per row.
        bounds = [0, *(np.flatnonzero(np.diff(self.lr)) + 1).tolist(), K]
        self._blocks = [(float(self.lr[a]), slice(a, b)) for a, b in itertools.pairwise(bounds)]
        self._rows = [(float(self.lr[k]), slice(k, k + 1)) for k in range(K)]
        self._split_ok: dict[int, bool] = {}  # thread count -> blocks split on SIMD boundaries

    @torch.no_grad()
    def step(self, grad: Tensor, lr_scale: float = 1.0) -> None:
        """One Adam step; every row's learning rate is multiplied by ``lr_scale``."""
        self.t += 1
        if self.fused:
            self._step_fused(grad, lr_scale)
        else:
            self._step_plain(grad, lr_scale)
        if self.flush_every and self.t % self.flush_every == 0:
            for buf in (self.m, self.v):
                buf.masked_fill_(buf.abs() < self.FLUSH, 0.0)

    def _step_fused(self, grad: Tensor, lr_scale: float) -> None:
        b1, b2 = self.betas
        step = torch.tensor(float(self.t), device=self.param.device)
        for lr, sl in self._fused_groups():
            torch._fused_adam_(
                [self.param[sl]],
                [grad[sl]],
                [self.m[sl]],
                [self.v[sl]],
                [],
                [step],
                lr=lr * lr_scale,
                beta1=b1,
                beta2=b2,
                weight_decay=0.0,
                eps=self.eps,
                amsgrad=False,
                maximize=False,
            )

    def _fused_groups(self) -> list[tuple[float, slice]]:
        """The CPU kernel splits a tensor evenly over threads and runs a scalar tail (computed in
        double) after the last full SIMD vector of each chunk. Blocks of rows are used when every
        split falls on a 16-float boundary (always for <= 2 threads, as rows are multiples of 64
        floats), so every element takes the SIMD path; otherwise one call per row keeps each
        row's arithmetic independent of K. (CUDA computes every element alike.)"""
        if self.param.device.type == "cuda":
            return self._blocks
        n_threads = torch.get_num_threads()
        ok = self._split_ok.get(n_threads)
        if ok is None:
            P = self.param.shape[1]
            ok = all(_even_split(sl.stop - sl.start, P, n_threads) for _, sl in self._blocks)
            self._split_ok[n_threads] = ok
        return self._blocks if ok else self._rows

    def _step_plain(self, grad: Tensor, lr_scale: float) -> None:
        """The fused kernel's formula, op by op, with plain ``+ - * / sqrt`` only: no
        ``addcmul``/``lerp``/``alpha=``, whose SIMD body may use FMA where the scalar tail does
        not."""
        b1, b2 = self.betas
        self.m.mul_(b1).add_(grad * (1 - b1))
        self.v.mul_(b2).add_(grad * grad * (1 - b2))
        bc1 = 1 - b1**self.t
        bc2_sqrt = math.sqrt(1 - b2**self.t)
        lr = self.lr * lr_scale
        step_size = torch.as_tensor(lr / bc1, dtype=self.param.dtype, device=self.param.device)
        denom = (self.v.sqrt() / bc2_sqrt).add_(self.eps)
        self.param.sub_(self.m * step_size.unsqueeze(1) / denom)


def _even_split(rows: int, row_size: int, n_threads: int) -> bool:
    """Whether splitting ``rows * row_size`` floats into ``t <= n_threads`` equal chunks
    (``ceil(n / t)`` each) keeps every chunk boundary on a multiple of 16 floats."""
    n = rows * row_size
    return all(-(-n // t) % 16 == 0 for t in range(1, n_threads + 1))


def _fused_adam_available(device: torch.device) -> bool:
    """Whether ``torch._fused_adam_`` runs on ``device`` (CPU support arrived in torch 2.4)."""
    try:
        z = [torch.zeros(16, device=device) for _ in range(4)]
        one = torch.tensor(1.0, device=device)
        torch._fused_adam_(
            [z[0]],
            [z[1]],
            [z[2]],
            [z[3]],
            [],
            [one],
            lr=1e-3,
            beta1=0.9,
            beta2=0.999,
            weight_decay=0.0,
            eps=1e-8,
            amsgrad=False,
            maximize=False,
        )
    except (AttributeError, RuntimeError, NotImplementedError):
        return False
    return True


def _per_run(x: Any, R: int, name: str) -> np.ndarray:
    arr = np.asarray(x)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != R):
        raise ValueError(f"{name} must be a scalar or have one value per run (R={R})")
    return np.broadcast_to(arr, (R,)).copy()


class BatchedDQN:
    """IQL learner for ``n_runs`` runs x ``n_agents`` agents: ``K = R * N`` Q-networks (network
    ``r * N + n`` is agent ``n`` of run ``r``), or ``K = R`` with ``share_params`` (one network per
    run serving all its agents, each agent's transitions being separate minibatch rows).

    Per run (scalar = same for all): ``seeds`` (required), ``double`` (DQN eq. 7 / DDQN eq. 8),
    ``gamma``, ``lr``, ``max_grad_norm``. Pack-wide: network shape, ``loss``, Adam betas/eps,
    ``tau``. Defaults are the config schema's (``warehouse_marl.config.AlgoConfig``, each with its
    source); ``max_grad_norm=None`` turns clipping off (CleanRL's dqn.py does not clip).

    ``device``: ``"cpu"`` (default; bitwise pack independence is tested there), ``"cuda"``, or
    ``"auto"`` (CUDA when available).

    The trainer calls ``act`` every env step, ``update(replay.sample(...))`` every train step and
    ``sync_target()`` every ``target_update`` steps (hard copy; Polyak averaging with ``tau < 1``).
    It must store the true ``terminated`` flag (not ``done``): time-limit truncations bootstrap.
    """

    def __init__(
        self,
        n_runs: int,
        n_agents: int,
        obs_dim: int,
        n_actions: int,
        seeds: Sequence[int],
        *,
        hidden: Sequence[int] = tuple(_ALGO.hidden),
        double: bool | Sequence[bool] = _ALGO.double,
        gamma: float | Sequence[float] = _ALGO.gamma,
        lr: float | Sequence[float] = _ALGO.lr,
        max_grad_norm: float | Sequence[float] | None = _ALGO.max_grad_norm,
        loss: LossKind = _ALGO.loss,  # type: ignore[assignment]
        adam_betas: tuple[float, float] = (0.9, 0.999),
        adam_eps: float = _ALGO.adam_eps,
        tau: float = _ALGO.tau,
        action_gap: float | Sequence[float] = _ALGO.action_gap,
        eval_ema: float | Sequence[float] = _ALGO.eval_ema,
        share_params: bool = _ALGO.share_params,
        agent_id: bool = _ALGO.agent_id,
        dueling: bool = _ALGO.dueling,
        layer_norm: bool = _ALGO.layer_norm,
        recurrent: bool = _ALGO.recurrent,
        input_scale: Sequence[float] | np.ndarray | None = None,
        device: str | torch.device = "cpu",
    ) -> None:
        R, N = n_runs, n_agents
        if len(seeds) != R:
            raise ValueError(f"need one seed per run: R={R}, got {len(seeds)}")
        if loss not in ("mse", "huber"):
            raise ValueError(f"unknown loss {loss!r} (mse | huber)")
        self.R, self.N, self.obs_dim, self.n_actions = R, N, obs_dim, n_actions
        self.share_params = share_params
        self.nets_per_run = 1 if share_params else N
        self.K = K = R * self.nets_per_run
        self.seeds = [int(s) for s in seeds]
        self.loss_kind: LossKind = loss
        self.tau = tau
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.device = dev = torch.device(device)

        def per_net(x: Any, name: str, dtype: torch.dtype) -> Tensor:
            vals = np.repeat(_per_run(x, R, name), self.nets_per_run)
            return torch.as_tensor(
                vals.astype(np.float64 if dtype.is_floating_point else bool),
                dtype=dtype,
                device=dev,
            )

        self.double = per_net(double, "double", torch.bool)
        self.any_double = bool(self.double.any())
        self.gamma = per_net(gamma, "gamma", torch.float32)
        self._double_col, self._gamma_col = self.double[:, None], self.gamma[:, None]  # [K, 1]
        self.action_gap = per_net(action_gap, "action_gap", torch.float32)
        self.any_gap = bool((self.action_gap != 0).any())
        self._gap_col = self.action_gap[:, None]
        self.max_grad_norm = None
        if max_grad_norm is not None:
            self.max_grad_norm = per_net(max_grad_norm, "max_grad_norm", torch.float32)
        # agent id: a one-hot of the robot's index appended to its observation (EPyMARL's
        # obs_agent_id), so one shared network can act differently per robot
        self.agent_id = bool(agent_id)
        self._eye = torch.eye(N, device=dev) if self.agent_id else None
        in_dim = obs_dim + (N if self.agent_id else 0)
        if input_scale is not None and self.agent_id:
            input_scale = np.concatenate(
                [np.asarray(input_scale, np.float32), np.ones(N, np.float32)]
            )
        self.online = BatchedQNet(
            K,
            in_dim,
            n_actions,
            hidden,
            network_seeds(self.seeds, N, share_params),
            dueling=dueling,
            layer_norm=layer_norm,
            recurrent=recurrent,
            input_scale=input_scale,
            requires_grad=True,
            device=dev,
        )
        self.target = self.online.copy(requires_grad=False)
        # algo.eval_ema: a Polyak average of each network's weights after every update
        # (theta_bar <- theta_bar + beta (theta - theta_bar); Polyak & Juditsky 1992, for DQN
        # Nikishin et al. 2018), which greedy evaluation acts with (`averaged`); training acts
        # and learns with theta alone, so its numbers do not change
        self.eval_ema = per_net(eval_ema, "eval_ema", torch.float32)
        self._ema_col = self.eval_ema[:, None]
        self.average = self.online.copy() if bool((self.eval_ema > 0).any()) else None
        self._acting = self.online  # the networks q_values (and so act) reads
        # DRQN: the acting GRU state [K, M, H] of every robot (None: zeros, or feed-forward)
        self.recurrent = bool(recurrent)
        self.h: Tensor | None = None
        lr_net = np.repeat(_per_run(lr, R, "lr"), self.nets_per_run)
        self.optim = BatchedAdam(self.online.flat, lr_net, adam_betas, adam_eps)

    # --------------------------------------------------------------- layout
    def run_rows(self, runs: Sequence[int]) -> list[int]:
        """Network indices (rows of the stacked buffers) of the given runs."""
        n = self.nets_per_run
        return [r * n + j for r in runs for j in range(n)]

    def _with_id(self, x: Tensor) -> Tensor:
        """Observations ``[..., N, D]`` -> ``[..., N, D + N]`` with the agent one-hot (if on)."""
        if not self.agent_id:
            return x
        return torch.cat([x, self._eye.expand(*x.shape[:-1], self.N)], dim=-1)

    def _to_nets(self, x: Tensor, dtype: torch.dtype) -> Tensor:
        """``[R, B, N, ...]`` -> ``[R*N, B, ...]`` (``[R, B*N, ...]`` if shared), on the device."""
        if x.dtype != dtype or x.device != self.device:
            x = x.to(self.device, dtype)
        R, B, N = x.shape[:3]
        if self.share_params or N == 1:
            return x.reshape(R * self.nets_per_run, B * N // self.nets_per_run, *x.shape[3:])
        return x.movedim(2, 1).reshape(R * N, B, *x.shape[3:])

    # --------------------------------------------------------------- acting
    @torch.no_grad()
    def q_values(self, obs: ArrayLike | Tensor) -> Tensor:
        """Online Q-values ``[R, N, A]`` for one observation per agent ``obs [R, N, D]``.

        Recurrent: the observation is the next step of each robot's episode, and the acting
        state ``h`` moves on (``end_episodes`` zeroes it when an episode ends)."""
        x = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
        x = self._with_id(x.reshape(self.R, self.N, self.obs_dim))
        x = x.reshape(self.K, -1, self.online.obs_dim)  # [R*N, 1, D], or [R, N, D] when shared
        net = self._acting
        if not self.recurrent:
            return net(x).reshape(self.R, self.N, self.n_actions)
        h = net.zero_state(x.shape[1]) if self.h is None else self.h
        q, self.h = net.step(x, h)
        return q.reshape(self.R, self.N, self.n_actions)

    @torch.no_grad()
    def end_episodes(self, done: ArrayLike) -> None:
        """Zero the acting state of the runs whose episode ended (``done [R]``); feed-forward
        learners have none."""
        if self.h is not None:
            rows = self.run_rows(np.flatnonzero(np.asarray(done)).tolist())
            self.h[rows] = 0.0

    @contextlib.contextmanager
    def fresh_state(self) -> Iterator[None]:
        """Act from zero states inside the block (evaluation episodes), then give the training
        episodes their states back."""
        saved, self.h = self.h, None
        try:
            yield
        finally:
            self.h = saved

    @contextlib.contextmanager
    def averaged(self) -> Iterator[None]:
        """Act with the averaged weights (``eval_ema``) inside the block, the online ones for
        runs without an average; a no-op where no run keeps one."""
        if self.average is None:
            yield
            return
        self._sync_unaveraged()
        self._acting = self.average
        try:
            yield
        finally:
            self._acting = self.online

    def act(
        self,
        obs: ArrayLike | Tensor,
        eps: ArrayLike | float | None = None,
        rngs: Sequence[np.random.Generator] | None = None,
        temperature: ArrayLike | float = 0.0,
    ) -> np.ndarray:
        """Actions int64 ``[R, N]``: greedy when ``eps is None`` (no RNG used), else epsilon-greedy
        per agent with run ``r``'s draws from ``rngs[r]``, Boltzmann in place of the argmax where
        a run's ``temperature`` > 0 (see ``select_actions``)."""
        q = self.q_values(obs).cpu().numpy()
        if eps is None:
            return q.argmax(-1)
        if rngs is None:
            raise ValueError("epsilon-greedy needs one Generator per run")
        return select_actions(q, eps, rngs, temperature)

    # ------------------------------------------------------------- learning
    def update(self, batch: dict[str, Tensor], lr_scale: float = 1.0) -> UpdateStats:
        """One gradient step of every network on its run's minibatch (``BatchedReplay.sample``:
        ``[R, B, N, ...]``; with n-step replay ``rewards [R, B, n, N]`` and ``steps [R, B]``),
        each network's learning rate times ``lr_scale`` (the annealing schedule's factor).
        Recurrent learners take ``BatchedReplay.sample_sequences`` batches (``_sequence_loss``)."""
        if self.recurrent:
            loss, q_sa = self._sequence_loss(batch)
            return self._descend(loss, q_sa, lr_scale)
        f32 = torch.float32
        obs = self._to_nets(self._with_id(batch["obs"].to(self.device, f32)), f32)
        next_obs = self._to_nets(self._with_id(batch["next_obs"].to(self.device, f32)), f32)
        actions = self._to_nets(batch["actions"], torch.int64)
        term = batch["terminated"]  # [R, B]: one flag for all agents of an env
        term = self._to_nets(term.unsqueeze(2).expand(*term.shape, self.N), f32)
        if "steps" in batch:  # n-step: rewards [R, B, n, N] -> [K, B', n]
            rewards = self._to_nets(batch["rewards"].movedim(2, 3), f32)
            steps = batch["steps"]
            steps = self._to_nets(steps.unsqueeze(2).expand(*steps.shape, self.N), f32)
            rewards, gamma = n_step_return(rewards, steps, self._gamma_col)
        else:
            rewards, gamma = self._to_nets(batch["rewards"], f32), self._gamma_col

        with torch.no_grad():
            q_next_target = self.target(next_obs)
            q_next_online = self.online(next_obs) if self.any_double else None
            double = self._double_col if self.any_double else False
            y = td_target(rewards, term, q_next_target, q_next_online, gamma, double)
            if self.any_gap:  # advantage learning: y - alpha (V(s) - Q(s, a)), both by theta^-
                y = y - self._gap_col * advantage_gap(self.target(obs), actions)
        with torch.enable_grad():  # callers may be inside no_grad (benchmarks)
            q_sa = self.online(obs).gather(2, actions.unsqueeze(2)).squeeze(2)
            loss = td_loss(q_sa, y, self.loss_kind)  # eq. 5, per network
        return self._descend(loss, q_sa, lr_scale)

    def _sequence_loss(self, batch: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """DRQN's loss (eq. 5 on eq. 7 / 8, n-step) over replayed sequences (R2D2's zero start
        state with burn-in, Kapturowski et al. 2019): both networks unroll their GRU from zeros
        over the burn-in rows (no gradient), then over the trained rows; Q(s', .) of a trained row
        is one more GRU step on its stored next observation, from the state after s, so an
        episode's true last observation is used, as in the feed-forward update. Per network:
        ``(loss [K], Q(s, a) [K, B * L])``."""
        f32 = torch.float32

        def nets(x: Tensor, dtype: torch.dtype = f32) -> Tensor:  # [R,B,T,N,..] -> [K,B',T,..]
            return self._to_nets(x.movedim(3, 2), dtype)

        def per_env(x: Tensor, dtype: torch.dtype) -> Tensor:  # [R, B, T] -> [K, B', T]
            return self._to_nets(x.unsqueeze(2).expand(x.shape[0], x.shape[1], self.N, -1), dtype)

        obs = nets(self._with_id(batch["obs"].to(self.device, f32)))  # [K, B', W, D]
        next_obs = nets(self._with_id(batch["next_obs"].to(self.device, f32)))  # rows b..W-1
        resets = per_env(batch["resets"], torch.bool)  # [K, B', W]
        actions = nets(batch["actions"], torch.int64)  # [K, B', L]
        rewards = nets(batch["rewards"].movedim(4, 3), f32)  # [R, B, L, N, n] -> [K, B', L, n]
        steps, boot, term = (per_env(batch[k], f32) for k in ("steps", "boot", "terminated"))
        K, B, L = actions.shape
        b = obs.shape[2] - next_obs.shape[2]  # burn-in rows
        flat = (K, B * L)

        def at_boot(q: Tensor) -> Tensor:  # [K, B', W-b, A] -> Q at each row's bootstrap row
            idx = boot.long().unsqueeze(-1).expand(K, B, L, q.shape[-1])
            return q.gather(2, idx).reshape(*flat, -1)

        with torch.no_grad():
            h_t = self.target.unroll(obs, resets)  # theta^-'s own burn-in, then the rest
            gi = self.target.gru_input(next_obs.reshape(K, -1, next_obs.shape[-1]))
            h_next = self.target.gru_step(gi, h_t[:, :, b:].reshape(K, -1, h_t.shape[-1]))
            q_next_target = at_boot(self.target.head(h_next).reshape(K, B, -1, self.n_actions))
            h0 = self.online.unroll(obs[:, :, :b], resets[:, :, :b])[:, :, -1] if b else None
        with torch.enable_grad():
            h_o = self.online.unroll(obs[:, :, b:], resets[:, :, b:], h0)  # [K, B', W-b, H]
            q = self.online.head(h_o[:, :, :L])
            q_sa = q.gather(3, actions.unsqueeze(3)).reshape(flat)
        with torch.no_grad():
            q_next_online = None
            if self.any_double:  # eq. 8's argmax by theta, from theta's own states
                h_flat = h_o.detach().reshape(K, -1, h_o.shape[-1])
                gi = self.online.gru_input(next_obs.reshape(K, -1, next_obs.shape[-1]))
                q_on = self.online.head(self.online.gru_step(gi, h_flat))
                q_next_online = at_boot(q_on.reshape(K, B, -1, self.n_actions))
            ret, gamma = n_step_return(
                rewards.reshape(*flat, -1), steps.reshape(flat), self._gamma_col
            )
            double = self._double_col if self.any_double else False
            y = td_target(ret, term.reshape(flat), q_next_target, q_next_online, gamma, double)
            if self.any_gap:  # advantage learning on theta^-'s Q(s, .)
                q_t = self.target.head(h_t[:, :, b : b + L]).reshape(*flat, -1)
                y = y - self._gap_col * advantage_gap(q_t, actions.reshape(flat))
        with torch.enable_grad():
            loss = td_loss(q_sa, y, self.loss_kind)
        return loss, q_sa

    def _descend(self, loss: Tensor, q_sa: Tensor, lr_scale: float) -> UpdateStats:
        """The gradient of each network's loss, clipped per network, and one Adam step."""
        with torch.no_grad():
            grad = self.online.loss_grad(loss)
            if self.max_grad_norm is None:
                norm = row_norm(grad)
            else:
                norm = clip_rows_(grad, self.max_grad_norm)
            self.optim.step(grad, lr_scale)
            if self.average is not None:  # eval_ema: theta_bar += beta (theta - theta_bar)
                self.average.flat.lerp_(self.online.flat, self._ema_col)
        return UpdateStats(loss.detach(), q_sa.detach().mean(1), norm)

    @torch.no_grad()
    def sync_target(self, tau: float | None = None, runs: Sequence[int] | None = None) -> None:
        """Target <- online (``tau = 1``), or Polyak ``tau * online + (1 - tau) * target`` as
        CleanRL; for all networks or only those of ``runs``."""
        tau = self.tau if tau is None else tau
        src, dst = self.online.flat, self.target.flat
        if runs is not None:
            rows = torch.as_tensor(self.run_rows(runs), device=self.device)
            src, new = src[rows], dst[rows]
            dst[rows] = src if tau >= 1.0 else tau * src + (1.0 - tau) * new
        elif tau >= 1.0:
            dst.copy_(src)
        else:
            dst.copy_(tau * src + (1.0 - tau) * dst)

    # ----------------------------------------------------------- checkpoints
    def state_dict(self, runs: Sequence[int] | None = None) -> dict[str, Any]:
        """Everything needed to resume (CPU tensors): online/target/Adam buffers ``[K, P]``, the
        Adam step, and the pack's shape. ``runs`` keeps only those runs (to split a pack)."""
        rows = slice(None) if runs is None else self.run_rows(runs)
        seeds = self.seeds if runs is None else [self.seeds[r] for r in runs]

        def take(t: Tensor) -> Tensor:
            return t[rows].detach().cpu().clone()

        return {
            "online": take(self.online.flat),
            "target": take(self.target.flat),
            "adam_m": take(self.optim.m),
            "adam_v": take(self.optim.v),
            "adam_step": self.optim.t,
            "hidden": None if self.h is None else take(self.h),  # DRQN's acting states
            "average": self._average_state(rows),  # eval_ema's weights, where kept
            "seeds": seeds,
            "n_agents": self.N,
            "share_params": self.share_params,
            "layer_sizes": self.online.layer_sizes,
            "net_options": self._net_options(),
        }

    def _sync_unaveraged(self) -> None:
        """The rows of runs without an average (``eval_ema`` 0) set to their online weights, so
        that ``average`` holds what every run's evaluation acts with."""
        off = self.eval_ema == 0
        self.average.flat[off] = self.online.flat[off]

    def _average_state(self, rows) -> Tensor | None:
        """The weights evaluation acts with for ``rows``; None when none of them keeps an
        average."""
        if self.average is None or not bool((self.eval_ema[rows] > 0).any()):
            return None
        self._sync_unaveraged()
        return self.average.flat[rows].detach().cpu().clone()

    def _net_options(self) -> dict[str, bool]:
        return {
            "dueling": self.online.dueling,
            "layer_norm": self.online.layer_norm,
            "agent_id": self.agent_id,
            "recurrent": self.recurrent,
        }

    @torch.no_grad()
    def load_state_dict(self, state: dict[str, Any], runs: Sequence[int] | None = None) -> None:
        """Restore ``state_dict`` into all runs, or into ``runs`` of this pack (in order)."""
        if [tuple(s) for s in state["layer_sizes"]] != self.online.layer_sizes:
            raise ValueError(f"network shape mismatch: {state['layer_sizes']}")
        options = {"recurrent": False, **state.get("net_options", self._net_options())}
        if options != self._net_options():
            raise ValueError(f"network options mismatch: {state['net_options']}")
        if state["n_agents"] != self.N or state["share_params"] != self.share_params:
            raise ValueError("n_agents / share_params mismatch")
        rows = slice(None) if runs is None else self.run_rows(runs)
        for key, buf in (
            ("online", self.online.flat),
            ("target", self.target.flat),
            ("adam_m", self.optim.m),
            ("adam_v", self.optim.v),
        ):
            src = torch.as_tensor(state[key])
            if src.shape != buf[rows].shape:
                raise ValueError(f"{key}: shape {tuple(src.shape)} != {tuple(buf[rows].shape)}")
            buf[rows] = src.to(buf.device, buf.dtype)
        self.optim.t = int(state["adam_step"])
        if self.average is not None:  # eval_ema: a state without an average starts it at theta
            avg = state.get("average")
            src = torch.as_tensor(state["online"] if avg is None else avg)
            self.average.flat[rows] = src.to(self.device, self.average.flat.dtype)
        hidden = state.get("hidden")
        if hidden is not None:
            if self.h is None:
                self.h = self.online.zero_state(hidden.shape[1])
            self.h[rows] = torch.as_tensor(hidden).to(self.device, self.h.dtype)
        elif self.h is not None:
            self.h[rows] = 0.0
        if runs is None:
            self.seeds = list(state["seeds"])
        else:
            for r, seed in zip(runs, state["seeds"], strict=True):
                self.seeds[r] = int(seed)
