"""The pack's schedule: per-run epsilon, temperature and greedy episodes, the pack-wide
learning-rate factor."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from warehouse_marl.train.loop import Schedule


def test_lr_scale_falls_linearly_to_one_minus_lr_anneal(cfg_factory) -> None:
    cfgs = [cfg_factory("algo.lr_anneal=0.9", "train.total_steps=1000")]
    sched = Schedule.of(cfgs, [1000])
    assert sched.lr_scale(0) == 1.0
    assert sched.lr_scale(500) == pytest.approx(0.55)
    assert sched.lr_scale(1000) == pytest.approx(0.1)


def test_lr_scale_is_exactly_one_when_off(cfg_factory) -> None:
    """Off (the paper presets): the factor is exactly 1.0, so lr * factor is lr bit for bit."""
    sched = Schedule.of([cfg_factory("train.total_steps=1000")], [1000])
    assert all(sched.lr_scale(t) == 1.0 for t in (0, 1, 999, 1000))


def test_epsilon_is_per_run(cfg_factory) -> None:
    cfgs = [
        cfg_factory(
            "run=a", "algo.eps_end=0.05", "algo.eps_fraction=0.5", "train.total_steps=1000"
        ),
        cfg_factory(
            "run=b", "algo.eps_end=0.01", "algo.eps_fraction=0.1", "train.total_steps=1000"
        ),
    ]
    sched = Schedule.of(cfgs, [1000, 1000])
    assert sched.epsilon(0).tolist() == [1.0, 1.0]
    assert sched.epsilon(1000).tolist() == pytest.approx([0.05, 0.01])
    assert sched.epsilon(100)[1] == pytest.approx(0.01)
    assert sched.epsilon(100)[0] == pytest.approx(1.0 - 0.95 * 100 / 500)


def test_temperature_is_per_run_and_anneals_linearly(cfg_factory) -> None:
    cfgs = [
        cfg_factory("run=a", "algo.temperature=0.02", "train.total_steps=1000"),
        cfg_factory(
            "run=b", "algo.temperature=0.1", "algo.temperature_anneal=1.0", "train.total_steps=1000"
        ),
        cfg_factory("run=c", "train.total_steps=1000"),
    ]
    sched = Schedule.of(cfgs, [1000, 1000, 1000])
    assert sched.temperatures(0).tolist() == pytest.approx([0.02, 0.1, 0.0])
    assert sched.temperatures(250).tolist() == pytest.approx([0.02, 0.075, 0.0])
    assert sched.temperatures(1000).tolist() == pytest.approx([0.02, 0.0, 0.0])


def test_greedy_episodes_are_every_kth_episode_per_run(cfg_factory) -> None:
    cfgs = [
        cfg_factory("run=a", "algo.greedy_every=3"),
        cfg_factory("run=b", "algo.greedy_every=1"),
        cfg_factory("run=c"),  # off
    ]
    sched = Schedule.of(cfgs, [1200] * 3)
    got = [sched.greedy_episodes(np.array([e, e, e])).tolist() for e in range(6)]
    assert [g[0] for g in got] == [False, False, True, False, False, True]  # episodes 2, 5
    assert all(g[1] for g in got)  # every episode
    assert not any(g[2] for g in got)
    # per run: each run's own episode index
    assert sched.greedy_episodes(np.array([2, 0, 5])).tolist() == [True, True, False]


def test_greedy_episodes_play_the_argmax_in_training(cfg_factory, monkeypatch) -> None:
    """On a greedy episode the acting call gets eps 0 and temperature 0 for that run only, the
    episode's rows say epsilon 0, and the other episodes are the run without the option's."""
    import warehouse_marl.agents.dqn as dqn
    from warehouse_marl.train.loop import RunSpec, train_pack

    calls = []
    real = dqn.select_actions

    def spy(q, eps, rngs, temperature=0.0):
        calls.append((np.array(eps, float).copy(), np.array(temperature, float).copy()))
        return real(q, eps, rngs, temperature)

    monkeypatch.setattr(dqn, "select_actions", spy)
    over = ["algo.temperature=0.05", "train.eval_episodes=0", "name=g"]
    cfgs = [cfg_factory(*over, "run=on", "algo.greedy_every=3"), cfg_factory(*over, "run=off")]
    specs = [RunSpec(c, Path(c.results_dir) / c.name / c.run) for c in cfgs]
    train_pack(specs)
    eps, tau = map(np.array, zip(*calls[:1200], strict=True))  # 1200 steps, 100-step episodes
    episode = np.arange(1200) // 100
    on = np.isin(episode, [2, 5, 8, 11])
    assert (eps[on, 0] == 0).all() and (tau[on, 0] == 0).all()
    assert (eps[~on, 0] > 0).all() and (tau[~on, 0] > 0).all()
    assert (eps[:, 1] > 0).all() and (tau[:, 1] > 0).all()  # its pack mate explores throughout
    rows = {s.cfg.run: pd.read_csv(s.run_dir / "episodes.csv") for s in specs}
    zero = rows["on"].groupby("episode").epsilon.max() == 0
    assert zero[zero].index.tolist() == [2, 5, 8, 11]
    # same streams: identical until the first greedy episode, different from it on
    first = rows["on"].episode < 2
    assert rows["on"][first].equals(rows["off"][rows["off"].episode < 2])
    assert not rows["on"][~first].equals(rows["off"][rows["off"].episode >= 2])
