import pytest

from warehouse_marl.train.sweep import SweepError, expand_grid, make_packs, split_cli_overrides

PAPER = {"algo": ["dqn", "ddqn"], "reward": ["sparse", "dual"], "seed": [0, 1, 2, 3, 4]}


def test_paper_grid_is_20_runs_in_a_fixed_order():
    runs = expand_grid(PAPER)
    assert len(runs) == 20
    assert runs[0] == ["algo=dqn", "reward=sparse", "seed=0"]
    assert runs[-1] == ["algo=ddqn", "reward=dual", "seed=4"]
    assert len({tuple(r) for r in runs}) == 20


def test_packs_cover_every_run_once_and_respect_size():
    runs = expand_grid(PAPER)
    for size in (1, 3, 20, 50):
        packs = make_packs(runs, size)
        assert all(1 <= len(p) <= size for p in packs)
        assert sorted(map(tuple, (r for p in packs for r in p))) == sorted(map(tuple, runs))
    assert len(make_packs(runs, 1)) == 20
    assert len(make_packs(runs, 20)) == 1


def test_packs_never_mix_layouts():
    runs = expand_grid({"env": ["paper", "tiny"], "seed": [0, 1, 2]})
    for p in make_packs(runs, 10):
        assert len({o for r in p for o in r if o.startswith("env=")}) == 1


def test_bad_grids_are_refused():
    with pytest.raises(SweepError, match="empty"):
        expand_grid({})
    with pytest.raises(SweepError, match="sweep.grid.seed"):
        expand_grid({"seed": []})
    with pytest.raises(SweepError, match="pack_size"):
        make_packs([["seed=0"]], 0)


def test_cli_overrides_replace_grid_axes():
    rest, grid = split_cli_overrides(
        ["seed=0,1", "algo=ddqn", "train=demo", "hydra/launcher=joblib", "reward.lam=0.9,0.95"],
        PAPER,
    )
    assert grid["seed"] == ["0", "1"]
    assert grid["algo"] == ["ddqn"]
    assert grid["reward"] == ["sparse", "dual"]
    assert grid["reward.lam"] == ["0.9", "0.95"]
    assert rest == ["train=demo", "hydra/launcher=joblib"]
    assert len(expand_grid(grid)) == 2 * 1 * 2 * 2
