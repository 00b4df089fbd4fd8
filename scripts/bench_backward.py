"""Is a hand-written backward worth keeping? Autograd vs the removed hand-written backward, side by
side in one process, for the plain stacked MLP (one core, medians of 5 windows).

    python scripts/bench_backward.py

The hand-written version below is the one `agents/qnet.py` had before it gained options (dueling,
LayerNorm); it is kept here only as the measurement's baseline. Both give the same gradients
(checked below, bitwise).
"""

from __future__ import annotations

import statistics
import time

import torch

from warehouse_marl.agents import BatchedQNet, td_loss


def hand_grad(net: BatchedQNet, x, a, y) -> torch.Tensor:
    """Forward keeping activations, dL/dQ of the mean squared TD error, then bmm backward."""
    n = len(net.layer_sizes)
    ws = [net.p[f"w{j}"].detach() for j in range(n)]
    bs = [net.p[f"b{j}"].detach() for j in range(n)]
    acts, h = [x], x
    for j in range(n):
        h = torch.baddbmm(bs[j], h, ws[j])
        if j < n - 1:
            h = h.relu_()
        acts.append(h)
    q = acts[-1].gather(2, a).squeeze(2)
    g = torch.zeros_like(acts[-1]).scatter_(2, a, ((q - y) * (2.0 / q.shape[1])).unsqueeze(2))
    grads = [None] * (2 * n)
    for j in range(n - 1, -1, -1):
        grads[2 * j] = torch.bmm(acts[j].transpose(1, 2), g)
        grads[2 * j + 1] = g.sum(1, keepdim=True)
        if j > 0:
            g = torch.ops.aten.threshold_backward(torch.bmm(g, ws[j].transpose(1, 2)), acts[j], 0.0)
    return net.flatten_grads(grads)


def auto_grad(net: BatchedQNet, x, a, y) -> torch.Tensor:
    return net.loss_grad(td_loss(net(x).gather(2, a).squeeze(2), y))


def timeit(fn, reps: int = 200, windows: int = 5) -> float:
    for _ in range(20):
        fn()
    ts = []
    for _ in range(windows):
        t0 = time.process_time()
        for _ in range(reps):
            fn()
        ts.append((time.process_time() - t0) / reps * 1e6)
    return statistics.median(ts)


def main() -> None:
    torch.set_num_threads(1)
    cols = ("K nets", "batch", "hidden", "hand us", "autograd us", "auto/hand")
    print(" ".join(f"{c:>11}" for c in cols))
    for K, M, hidden in (
        (1, 32, (64, 64)),
        (2, 32, (64, 64)),
        (20, 32, (64, 64)),
        (40, 32, (64, 64)),
        (40, 64, (128, 128)),
    ):
        net = BatchedQNet(K, 71, 5, hidden, list(range(K)), requires_grad=True)
        g = torch.Generator().manual_seed(0)
        x = torch.randint(0, 5, (K, M, 71), generator=g).float()
        a = torch.randint(0, 5, (K, M, 1), generator=g)
        y = torch.randn(K, M, generator=g)
        assert torch.equal(hand_grad(net, x, a, y), auto_grad(net, x, a, y))
        th = timeit(lambda f=hand_grad, args=(net, x, a, y): f(*args))
        ta = timeit(lambda f=auto_grad, args=(net, x, a, y): f(*args))
        print(f"{K:>11} {M:>11} {str(hidden):>11} {th:>11.0f} {ta:>11.0f} {ta / th:>10.2f}x")


if __name__ == "__main__":
    main()
