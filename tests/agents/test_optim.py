"""Per-network gradient clipping and the stacked Adam."""

import pytest
import torch
from torch import nn

from warehouse_marl.agents import BatchedAdam, BatchedQNet, clip_rows_, row_norm


def test_clipping_is_per_network() -> None:
    g = torch.Generator().manual_seed(0)
    grad = torch.randn(3, 128, generator=g) * 0.5  # norms ~5.7 < 10
    grad[1] *= 1e6  # one network with huge gradients
    before = grad.clone()
    norm = clip_rows_(grad, 10.0)
    torch.testing.assert_close(norm, before.norm(dim=1))
    for k in (0, 2):  # small rows: below max_norm, so untouched
        assert torch.equal(grad[k], before[k])
    torch.testing.assert_close(grad[1].norm(), torch.tensor(10.0))
    # same result as torch's clip_grad_norm_ on each network alone
    for k in range(3):
        p = nn.Parameter(torch.zeros(128))
        p.grad = before[k].clone()
        total = nn.utils.clip_grad_norm_([p], 10.0)
        torch.testing.assert_close(total, norm[k])
        torch.testing.assert_close(p.grad, grad[k])


def test_per_network_max_norm_and_row_norm() -> None:
    grad = torch.ones(2, 64) * 3.0  # norm 24 each
    clip_rows_(grad, torch.tensor([12.0, 100.0]))
    torch.testing.assert_close(row_norm(grad), torch.tensor([12.0, 24.0]))


@pytest.mark.parametrize("anneal", [False, True], ids=["constant", "lr_scale"])
@pytest.mark.parametrize("fused", [True, False])
def test_adam_matches_torch_adam_per_network(fused: bool, anneal: bool) -> None:
    """Per row, torch's Adam; with ``step(grad, s)`` torch's Adam whose lr is set to lr * s before
    that step (algo.lr_anneal)."""
    lrs = [8e-4, 1e-2, 8e-4]
    g = torch.Generator().manual_seed(1)
    p0 = torch.randn(3, 64, generator=g)
    param = p0.clone()
    opt = BatchedAdam(param, lrs, fused=fused)
    refs = [nn.Parameter(p0[k].clone()) for k in range(3)]
    ref_opts = [torch.optim.Adam([refs[k]], lr=lrs[k]) for k in range(3)]
    for i in range(30):
        scale = 1.0 - i / 30 if anneal else 1.0
        grad = torch.randn(3, 64, generator=g)
        opt.step(grad, scale)
        for k in range(3):
            ref_opts[k].param_groups[0]["lr"] = lrs[k] * scale
            refs[k].grad = grad[k].clone()
            ref_opts[k].step()
    for k in range(3):
        torch.testing.assert_close(param[k], refs[k].detach(), rtol=1e-5, atol=1e-6)


def test_adam_rows_independent_and_flush() -> None:
    g = torch.Generator().manual_seed(2)
    p0 = torch.randn(5, 128, generator=g)
    grads = [torch.randn(5, 128, generator=g) for _ in range(20)]
    for gr in grads:
        gr[:, :16] = 0.0  # dead parameters: their moments decay
    pack = p0.clone()
    opt = BatchedAdam(pack, [1e-3, 2e-3, 1e-3, 1e-3, 5e-4], flush_every=10)
    opt.m[:, :16] = 1e-39  # subnormal moments are flushed to zero
    for gr in grads:
        opt.step(gr)
    assert torch.all(opt.m[:, :16] == 0)
    for k, lr in [(1, 2e-3), (3, 1e-3)]:
        alone = p0[k : k + 1].clone()
        solo = BatchedAdam(alone, lr, flush_every=10)
        solo.m[:, :16] = 1e-39
        for gr in grads:
            solo.step(gr[k : k + 1].clone())
        assert torch.equal(alone[0], pack[k])


def test_learner_buffers_are_adam_rows() -> None:
    net = BatchedQNet(2, 5, 3, (4,), [0, 1])
    opt = BatchedAdam(net.flat, 1e-3)
    before = net.p["w0"].detach().clone()
    opt.step(torch.ones_like(net.flat))
    assert not torch.equal(net.p["w0"], before)  # the layer views see the update
