"""TD targets (eq. 7 / eq. 8) and losses (eq. 5) on hand-built Q tables."""

import pytest
import torch

from warehouse_marl.agents import td_loss, td_target

# Q(s', .) for 1 network x 3 transitions x 3 actions. Row 0: online and target agree on the argmax;
# rows 1-2: the online argmax (action 0) is not the target's (action 2).
Q_TARGET = torch.tensor([[[1.0, 5.0, 2.0], [0.5, 1.0, 4.0], [3.0, 0.0, 6.0]]])
Q_ONLINE = torch.tensor([[[0.0, 9.0, 1.0], [7.0, 1.0, 2.0], [8.0, 0.0, 1.0]]])
REWARD = torch.tensor([[1.0, -1.0, 0.5]])
NOT_TERM = torch.zeros(1, 3)


def test_dqn_target_eq7() -> None:
    y = td_target(REWARD, NOT_TERM, Q_TARGET, None, 0.9, double=False)
    torch.testing.assert_close(y, torch.tensor([[1 + 0.9 * 5, -1 + 0.9 * 4, 0.5 + 0.9 * 6]]))


def test_double_dqn_target_eq8() -> None:
    y = td_target(REWARD, NOT_TERM, Q_TARGET, Q_ONLINE, 0.9, double=True)
    # argmax online = [1, 0, 0] -> evaluated by the target network: [5, 0.5, 3]
    torch.testing.assert_close(y, torch.tensor([[1 + 0.9 * 5, -1 + 0.9 * 0.5, 0.5 + 0.9 * 3]]))


def test_ddqn_differs_from_dqn_exactly_where_argmaxes_differ() -> None:
    y_dqn = td_target(REWARD, NOT_TERM, Q_TARGET, Q_ONLINE, 0.9, double=False)
    y_ddqn = td_target(REWARD, NOT_TERM, Q_TARGET, Q_ONLINE, 0.9, double=True)
    differ = Q_ONLINE.argmax(-1) != Q_TARGET.argmax(-1)
    assert torch.equal(y_dqn != y_ddqn, differ)


def test_terminal_zeroes_bootstrap() -> None:
    term = torch.tensor([[1.0, 0.0, 1.0]])
    for double in (False, True):
        y = td_target(REWARD, term, Q_TARGET, Q_ONLINE, 0.99, double=double)
        assert y[0, 0] == REWARD[0, 0] and y[0, 2] == REWARD[0, 2]
        assert y[0, 1] != REWARD[0, 1]
    # a bool flag works as well
    y = td_target(REWARD, term.bool(), Q_TARGET, None, 0.99, double=False)
    assert y[0, 0] == REWARD[0, 0]


def test_per_network_double_and_gamma() -> None:
    """A pack mixing DQN and DDQN networks with different gammas equals each computed alone."""
    qt = torch.cat([Q_TARGET, Q_TARGET * 2])
    qo = torch.cat([Q_ONLINE, Q_ONLINE])
    r = torch.cat([REWARD, REWARD])
    term = torch.zeros(2, 3)
    y = td_target(r, term, qt, qo, torch.tensor([0.9, 0.5]), torch.tensor([False, True]))
    assert torch.equal(y[0], td_target(REWARD, NOT_TERM, Q_TARGET, None, 0.9, False)[0])
    assert torch.equal(y[1], td_target(REWARD, NOT_TERM, Q_TARGET * 2, Q_ONLINE, 0.5, True)[0])


def test_ddqn_needs_online_values() -> None:
    with pytest.raises(ValueError):
        td_target(REWARD, NOT_TERM, Q_TARGET, None, 0.9, double=True)


def test_losses_per_network_mean() -> None:
    q = torch.tensor([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    y = torch.tensor([[1.0, 0.0, 6.0], [0.5, -3.0, 0.0]])
    mse = torch.tensor([(0 + 4 + 9) / 3, (0.25 + 9) / 3])
    torch.testing.assert_close(td_loss(q, y, "mse"), mse)
    # Huber (delta 1): 0.5 d^2 if |d| < 1 else |d| - 0.5
    torch.testing.assert_close(
        td_loss(q, y, "huber"), torch.tensor([(0 + 1.5 + 2.5) / 3, (0.125 + 2.5) / 3])
    )
    with pytest.raises(ValueError):
        td_loss(q, y, "l1")  # type: ignore[arg-type]


def test_advantage_learning_gap_by_hand() -> None:
    """T_AL Q = T Q - alpha (max_b Q(s, b) - Q(s, a)) (Bellemare et al. 2016, eq. 4)."""
    from warehouse_marl.agents import advantage_gap

    q = torch.tensor([[[1.0, 3.0, 2.0], [0.5, 0.5, -1.0]]])  # [K=1, B=2, A=3]
    a = torch.tensor([[0, 1]])
    assert advantage_gap(q, a).tolist() == [[2.0, 0.0]]  # greedy action: no change
