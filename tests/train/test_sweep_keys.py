"""Sweeps over any config key: axes, packs by PACK_KEYS, names from the swept axes."""

from __future__ import annotations

from pathlib import Path

import pytest

from warehouse_marl.config import compose_config
from warehouse_marl.train.app import sweep_argv
from warehouse_marl.train.loop import RunSpec, train_pack
from warehouse_marl.train.packing import PACK_KEYS, pack_conflicts
from warehouse_marl.train.sweep import SweepError


def _plan(tmp_path, *args, default_grid=True):
    _, packs = sweep_argv([*args, f"results_dir={tmp_path}"], default_grid)
    return packs


def _names(packs):
    return [[c.run for c in p] for p in packs]


def test_a_sweep_over_lr_and_agents_packs_by_what_runs_share(tmp_path, small_overrides):
    packs = _plan(
        tmp_path, *small_overrides, "algo=dqn", "reward=sparse", "seed=0",
        "algo.lr=0.001,0.0001", "env.n_agents=2,3", "sweep.pack_size=10",
    )  # fmt: skip
    # learning rates share a pack (per-run values of one learner); agent counts cannot (one sim)
    assert _names(packs) == [
        ["dqn-sparse-lr0.001-s0", "dqn-sparse-lr0.0001-s0"],
        ["dqn-sparse-lr0.001-n_agents3-s0", "dqn-sparse-lr0.0001-n_agents3-s0"],
    ]
    assert pack_conflicts(packs[0][0], packs[1][0]) == ["env"]
    assert [c.algo.lr for c in packs[0]] == [0.001, 0.0001]
    assert list(tmp_path.iterdir()) == []  # planning creates nothing


def test_per_run_values_pack_together_and_the_rest_splits(tmp_path, small_overrides):
    per_run = ["algo.gamma=0.9,0.99", "algo=dqn,ddqn", "algo.eps_end=0.1,0.2", "reward.lam=0.5,0.9"]
    packs = _plan(tmp_path, *small_overrides, "seed=0", "reward=dual", *per_run)
    assert [len(p) for p in packs] == [16]
    axes = ["algo.batch_size=8,16", "env=tiny,paper"]
    packs = _plan(tmp_path, "algo=dqn", "reward=dual", "seed=0,1", *axes)
    assert [len(p) for p in packs] == [2, 2, 2, 2]  # batch_size and env are in PACK_KEYS
    assert "algo.batch_size" in PACK_KEYS and "algo.lr" not in PACK_KEYS


def test_hydra_sweep_syntax_and_swept_defaults(tmp_path, small_overrides):
    packs = _plan(
        tmp_path, *small_overrides, "algo=dqn", "reward=choice(sparse,dual)", "seed=range(0,2)",
        "env=glob(paper*)", "algo.lr=0.0008,0.01",
    )  # fmt: skip
    names = [n for p in _names(packs) for n in p]
    assert len(names) == len(set(names)) == 2 * 2 * 2 * 2
    # the default value of a swept axis keeps the plain name (the same config as a plain run)
    assert "dqn-sparse-s0" in names and "dqn-sparse-lr0.01-paper-compact-s1" in names


def test_train_multirun_sweeps_only_its_axes(tmp_path):
    packs = _plan(tmp_path, "algo.lr=0.001,0.0001", "seed=3", default_grid=False)
    assert _names(packs) == [["dqn-dual-lr0.001-s3", "dqn-dual-lr0.0001-s3"]]


def test_runs_that_would_share_a_directory_are_refused(tmp_path):
    with pytest.raises(SweepError, match="would share the directory"):
        _plan(tmp_path, "run=fixed", "seed=0,1", default_grid=False)


def test_a_packed_sweep_run_equals_the_same_run_alone(tmp_path, small_overrides, run_cli):
    args = [
        "sweep", *small_overrides, f"results_dir={tmp_path}", "name=sw", "algo=dqn",
        "reward=dual", "seed=1", "train.total_steps=400", "algo.lr=0.001,0.0001",
        "env.n_agents=2,3", "sweep.pack_size=10",
    ]  # fmt: skip
    p = run_cli(*args)
    assert p.returncode == 0, p.stderr
    assert "4 runs in 2 pack(s)" in p.stdout
    assert "pack 0: dqn-dual-lr0.001-s1, dqn-dual-lr0.0001-s1" in p.stdout
    done = sorted(d.name for d in (tmp_path / "sw").iterdir() if (d / "summary.json").exists())
    assert len(done) == 4
    alone = compose_config(
        [*small_overrides, f"results_dir={tmp_path}", "name=alone", "algo=dqn", "reward=dual",
         "seed=1", "train.total_steps=400", "algo.lr=0.0001", "env.n_agents=3"]
    )  # fmt: skip
    train_pack([RunSpec(alone, tmp_path / "alone" / "x")])
    for f in ("episodes.csv", "eval.csv"):
        packed = (tmp_path / "sw" / "dqn-dual-lr0.0001-n_agents3-s1" / f).read_text()
        assert packed == (tmp_path / "alone" / "x" / f).read_text()
    other = (tmp_path / "sw" / "dqn-dual-lr0.001-n_agents3-s1" / "episodes.csv").read_text()
    assert other != packed  # the learning rate made a difference
    # each pack logs its own lines, into the train.log of each of its runs
    log = (tmp_path / "sw" / "dqn-dual-lr0.0001-n_agents3-s1" / "train.log").read_text()
    assert "start dqn-dual-lr0.0001-n_agents3-s1" in log and "pack of 2" in log
    assert "done dqn-dual-lr0.0001-n_agents3-s1" in log and "dqn-dual-lr0.001-s1" not in log
    assert p.stdout.count("wmarl: start ") == 4 and p.stdout.count("wmarl: done ") == 4


def test_per_run_epsilon_and_gamma_in_a_pack_equal_the_run_alone(cfg_factory):
    over = ["train.total_steps=600", "algo.eps_end=0.3", "algo.gamma=0.9", "seed=5"]
    alone = cfg_factory(*over, "name=alone")
    train_pack([RunSpec(alone, Path(alone.results_dir) / "alone" / alone.run)])
    packed = [
        cfg_factory("train.total_steps=600", "seed=4", "name=pack"),
        cfg_factory(*over, "name=pack", "run=x"),
    ]
    train_pack([RunSpec(c, Path(c.results_dir) / "pack" / c.run) for c in packed])
    for f in ("episodes.csv", "eval.csv"):
        a = (Path(alone.results_dir) / "alone" / alone.run / f).read_text()
        assert (Path(alone.results_dir) / "pack" / "x" / f).read_text() == a


@pytest.mark.parametrize(
    ("axis", "names"),
    [
        ("env=tiny,paper-compact", ["dqn-dual-tiny-s0", "dqn-dual-paper-compact-s0"]),
        ("env.n_agents=2,4", ["dqn-dual-s0", "dqn-dual-n_agents4-s0"]),
        (
            "train.total_steps=1000,2000",
            ["dqn-dual-total_steps1000-s0", "dqn-dual-total_steps2000-s0"],
        ),
    ],
)
def test_the_issue_commands_sweep_and_split_packs(tmp_path, axis, names):
    packs = _plan(tmp_path, axis, "seed=0", "algo=dqn", "reward=dual")
    assert _names(packs) == [[n] for n in names]  # each of these keys is one a pack shares
