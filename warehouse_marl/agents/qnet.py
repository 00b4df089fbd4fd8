"""K independent MLP Q-networks stored in one flat, stacked parameter buffer.

Network ``k`` owns row ``k`` of ``flat [K, P]``; the layer weights ``[K, in, out]`` and biases
``[K, 1, out]`` are views into it. One row per network makes everything the learner does per network
(gradient norm, clipping, Adam, target copies, checkpoints) a single elementwise or row-wise op
with no reduction across networks, so a network's numbers never depend on what it is packed with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor, nn

# Rows are padded to a multiple of this many floats (256 bytes): every network's slice then has the
# same memory alignment, and per-row reductions split into fixed chunks (see ``dqn.row_norm``).
ROW_ALIGN = 64

_SEED_SALT = 0x51_4E_45_54  # "QNET": keeps network seeds apart from other streams of a run seed


def network_seeds(run_seeds: Sequence[int], n_agents: int, share_params: bool = False) -> list[int]:
    """Per-network init seeds: network ``(run r, agent n)`` gets a seed derived from
    ``(run_seeds[r], n)`` alone (with shared parameters: one network per run, agent 0's seed)."""
    agents = [0] if share_params else range(n_agents)
    seeds = []
    for s in run_seeds:
        for n in agents:
            state = np.random.SeedSequence([int(s), _SEED_SALT, n]).generate_state(2, np.uint32)
            seeds.append(int(state[0]) << 31 | int(state[1]) >> 1)  # 62 bits: fits torch's seed
    return seeds


def _padded(n: int) -> int:
    return -(-n // ROW_ALIGN) * ROW_ALIGN


class BatchedQNet:
    """``K`` MLPs ``obs_dim -> hidden... -> n_actions`` (ReLU), evaluated with one ``baddbmm``
    per layer: ``forward(x [K, M, D]) -> [K, M, A]``.

    Each network is initialised like ``nn.Linear``'s default (Kaiming-uniform weights, uniform
    biases, bound ``1/sqrt(fan_in)``) from ``torch.Generator().manual_seed(seeds[k])``, in the order
    ``nn.Sequential`` would draw them, so slice ``k`` equals an ``nn.Sequential`` of ``nn.Linear``
    built right after ``torch.manual_seed(seeds[k])`` (see ``network_state``).

    ``input_scale`` (optional, ``[D]``) multiplies observations before the first layer (a fixed
    normalisation, e.g. ``1 / max value`` per feature). Gradients come from ``backward`` (no
    autograd needed); ``requires_grad=True`` makes the parameter views autograd leaves as well.
    Not an ``nn.Module`` on purpose: the parameters are views of ``flat`` and must stay so
    (``.to()`` would break that); pass ``device``.
    """

    def __init__(
        self,
        K: int,
        obs_dim: int,
        n_actions: int,
        hidden: Sequence[int] = (64, 64),
        seeds: Sequence[int] | None = None,
        *,
        input_scale: Sequence[float] | np.ndarray | Tensor | None = None,
        requires_grad: bool = False,
        device: str | torch.device = "cpu",
    ) -> None:
        seeds = list(range(K)) if seeds is None else [int(s) for s in seeds]
        if len(seeds) != K:
            raise ValueError(f"need one seed per network: K={K}, got {len(seeds)} seeds")
        self.K, self.obs_dim, self.n_actions = K, obs_dim, n_actions
        self.hidden = tuple(int(h) for h in hidden)
        self.seeds = seeds
        self.device = torch.device(device)
        sizes = [obs_dim, *self.hidden, n_actions]
        self.layer_sizes: list[tuple[int, int]] = list(zip(sizes[:-1], sizes[1:], strict=True))
        self.n_params = sum(i * o + o for i, o in self.layer_sizes)
        self.row_size = _padded(self.n_params)

        flat = torch.zeros(K, self.row_size)
        for k, seed in enumerate(seeds):
            flat[k, : self.n_params] = self._init_row(seed)
        self.flat = flat.to(self.device)
        self.weights, self.biases = self._views(self.flat, requires_grad)
        self._grad_pad = self.flat.new_zeros(K, self.row_size - self.n_params)
        self.grad = torch.zeros_like(self.flat)  # written by ``backward``; padding stays 0
        self._grad_w, self._grad_b = self._views(self.grad, False)
        self.input_scale: Tensor | None = None
        if input_scale is not None:
            scale = torch.as_tensor(np.asarray(input_scale, dtype=np.float32), device=self.device)
            if scale.shape != (obs_dim,):
                raise ValueError(f"input_scale must have shape ({obs_dim},): {tuple(scale.shape)}")
            self.input_scale = scale

    # ------------------------------------------------------------------ layout
    def _init_row(self, seed: int) -> Tensor:
        """One network's parameters, drawn exactly as ``nn.Linear.reset_parameters`` draws them."""
        g = torch.Generator().manual_seed(seed)
        parts = []
        for fan_in, fan_out in self.layer_sizes:
            w = torch.empty(fan_out, fan_in)  # nn.Linear's [out, in]
            nn.init.kaiming_uniform_(w, a=math.sqrt(5), generator=g)
            b = torch.empty(fan_out)
            bound = 1 / math.sqrt(fan_in)
            nn.init.uniform_(b, -bound, bound, generator=g)
            parts += [w.t().reshape(-1), b]  # stored as [in, out] for x @ W
        return torch.cat(parts)

    def _offsets(self) -> list[tuple[int, int, int]]:
        """(weight offset, bias offset, end) of each layer within a row."""
        out, off = [], 0
        for i, o in self.layer_sizes:
            out.append((off, off + i * o, off + i * o + o))
            off += i * o + o
        return out

    def _views(self, flat: Tensor, requires_grad: bool) -> tuple[list[Tensor], list[Tensor]]:
        """Layer weights ``[K, in, out]`` / biases ``[K, 1, out]`` as (leaf) views of ``flat``."""
        K = flat.shape[0]
        weights, biases = [], []
        for (i, o), (w0, b0, end) in zip(self.layer_sizes, self._offsets(), strict=True):
            w = flat[:, w0:b0].view(K, i, o)
            b = flat[:, b0:end].view(K, 1, o)  # broadcasts over the M rows in baddbmm
            if requires_grad:
                w.requires_grad_(True)
                b.requires_grad_(True)
            weights.append(w)
            biases.append(b)
        return weights, biases

    @property
    def params(self) -> list[Tensor]:
        """Parameter views in layer order (w0, b0, w1, b1, ...): what autograd differentiates."""
        return [p for wb in zip(self.weights, self.biases, strict=True) for p in wb]

    def flatten_grads(self, grads: Sequence[Tensor]) -> Tensor:
        """Gradients in ``params`` order -> one ``[K, row_size]`` buffer laid out like ``flat``."""
        K = self.K
        return torch.cat([*(g.reshape(K, -1) for g in grads), self._grad_pad], dim=1)

    # ----------------------------------------------------------------- compute
    def forward(self, x: Tensor) -> Tensor:
        """``x [K, M, D] -> Q [K, M, A]``: network ``k`` sees only ``x[k]``."""
        return self.forward_train(x)[-1]

    __call__ = forward

    def forward_train(self, x: Tensor) -> list[Tensor]:
        """Forward pass keeping every layer's input for ``backward``: ``[x, h1, ..., Q]``."""
        if self.input_scale is not None:
            x = x * self.input_scale
        acts = [x]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = x.relu_()
            acts.append(x)
        return acts

    def backward(self, acts: list[Tensor], grad_q: Tensor) -> Tensor:
        """Backpropagate ``dL/dQ [K, M, A]`` through the activations of ``forward_train``; returns
        ``dL/dparams`` in ``self.grad`` (``[K, row_size]``, laid out like ``flat``; overwritten by
        the next call).

        Hand-written because autograd's per-node overhead is most of an update's time for small
        MLPs; the ops are the ones autograd runs (``bmm``, batch sums, ``threshold_backward``), so
        the gradients are identical to ``torch.autograd.grad`` (tested). Results are copied into
        the views of ``self.grad`` (``bmm(out=)`` into a strided view, or ``torch.cat``, is
        slower).
        """
        g = grad_q
        for i in range(len(self.weights) - 1, -1, -1):
            self._grad_w[i].copy_(torch.bmm(acts[i].transpose(1, 2), g))  # dL/dW_i = h_i^T g
            torch.sum(g, 1, keepdim=True, out=self._grad_b[i])  # dL/db_i
            if i > 0:
                g = torch.bmm(g, self.weights[i].transpose(1, 2))  # dL/dh_i
                g = torch.ops.aten.threshold_backward(g, acts[i], 0.0)  # ReLU'
        return self.grad

    def copy(self, requires_grad: bool = False) -> BatchedQNet:
        """A separate pack with the same parameters (e.g. the target networks)."""
        new = object.__new__(BatchedQNet)
        new.__dict__.update(self.__dict__)
        new.flat = self.flat.detach().clone()
        new.weights, new.biases = new._views(new.flat, requires_grad)
        new._grad_pad = self._grad_pad.clone()
        new.grad = torch.zeros_like(new.flat)
        new._grad_w, new._grad_b = new._views(new.grad, False)
        return new

    # ------------------------------------------------------ per-network access
    def network_state(self, k: int) -> dict[str, Tensor]:
        """Network ``k`` as an ``nn.Sequential(Linear, ReLU, ..., Linear)`` state dict
        (``"0.weight" [out, in]``, ``"0.bias"``, ``"2.weight"``, ...), as CleanRL's QNetwork."""
        state = {}
        for j, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            state[f"{2 * j}.weight"] = w[k].detach().t().clone().cpu()
            state[f"{2 * j}.bias"] = b[k, 0].detach().clone().cpu()
        return state

    @torch.no_grad()
    def load_network_state(self, k: int, state: dict[str, Tensor]) -> None:
        """Inverse of ``network_state``: overwrite network ``k`` only."""
        for j, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            w[k].copy_(torch.as_tensor(state[f"{2 * j}.weight"]).t())
            b[k, 0].copy_(torch.as_tensor(state[f"{2 * j}.bias"]))

    def to_sequential(self, k: int) -> nn.Sequential:
        """A standalone ``nn.Sequential`` copy of network ``k`` (for evaluation or export)."""
        layers: list[nn.Module] = []
        for i, o in self.layer_sizes:
            layers += [nn.Linear(i, o), nn.ReLU()]
        seq = nn.Sequential(*layers[:-1])
        seq.load_state_dict(self.network_state(k))
        return seq
