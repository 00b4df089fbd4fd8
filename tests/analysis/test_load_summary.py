"""Reading result directories and the per-case numbers, on designed data with known answers."""

from __future__ import annotations

import ast
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from warehouse_marl.analysis import AnalysisError, Params, claims, load_sweep, summarise

EP = 1000  # steps per episode in the designed runs: with 20 bins over 20 episodes, one per bin


def _step_task(n_ep: int, k: int | None) -> np.ndarray:
    """Agent-summed task return 0 before episode k, 1 from k on (0.6 + 0.4, the mixed split)."""
    on = np.zeros(n_ep) if k is None else (np.arange(n_ep) >= k).astype(float)
    return np.stack([0.6 * on, 0.4 * on], axis=1)


def test_band_exact_on_designed_grid(tmp_path: Path, make_run: Callable) -> None:
    n_ep = 20
    e = np.arange(n_ep, dtype=float)
    expected = []
    for s in range(3):
        a0 = (s + 1) * e / 10.0
        a1 = np.full(n_ep, float(s))
        expected.append(a0 + a1)
        # Seed 1's episodes end half an episode later: binning must still put one in each bin.
        steps = EP * np.arange(1, n_ep + 1) - (EP // 2 if s == 1 else 0)
        make_run(tmp_path, f"r{s}", algo="dqn", reward="sparse", seed=s,
                  task=np.stack([a0, a1], axis=1), steps=steps, ep_len=EP)
    sm = summarise(load_sweep(tmp_path), Params(smooth=1, n_bins=20))
    assert sm.grid.width == EP and len(sm.grid) == n_ep
    cs = sm.cases[("dqn", "sparse")]
    b = cs.bands["task"]
    ex = np.array(expected)
    assert b["full"].all()
    np.testing.assert_allclose(b["min"], ex.min(axis=0))
    np.testing.assert_allclose(b["max"], ex.max(axis=0))
    np.testing.assert_allclose(b["mean"], ex.mean(axis=0))
    np.testing.assert_allclose(cs.band_width["task"][0], (ex.max(0) - ex.min(0)).mean())
    # Per-agent curves keep the agents apart.
    np.testing.assert_allclose(cs.runs[2].per_agent[1]["task_smooth"], 2.0)


def test_band_stops_where_a_seed_stops(tmp_path: Path, make_run: Callable) -> None:
    for s, n in enumerate((20, 20, 12)):
        make_run(tmp_path, f"r{s}", algo="dqn", reward="dual", seed=s,
                  task=np.ones((n, 2)), ep_len=EP, status="done" if n == 20 else "running",
                  total_steps=20 * EP)
    sm = summarise(load_sweep(tmp_path), Params(smooth=1, n_bins=20))
    b = sm.cases[("dqn", "dual")].bands["task"]
    assert b["full"][:12].all() and not b["full"][12:].any()
    assert np.isnan(b["mean"][12:]).all()


def test_onsets_failures_and_pending(tmp_path: Path, make_run: Callable) -> None:
    n_ep = 40
    ks = {0: 5, 1: 12, 2: 30, 3: None, 4: None}
    for s, k in ks.items():
        status = "running" if s == 4 else "done"
        make_run(tmp_path, f"r{s}", algo="ddqn", reward="sparse", seed=s,
                  task=_step_task(n_ep, k), ep_len=EP, status=status)
    sweep = load_sweep(tmp_path)
    cs = summarise(sweep, Params(smooth=1)).cases[("ddqn", "sparse")]
    assert cs.onsets == [EP * 6, EP * 13, EP * 31, None, None]  # step = end of episode k
    assert cs.n_failures == 1 and cs.n_pending == 1
    # Trailing window of 5: the mean reaches 0.5 once 3 of the last 5 episodes paid.
    cs5 = summarise(sweep, Params(smooth=5)).cases[("ddqn", "sparse")]
    assert cs5.onsets[:3] == [EP * 8, EP * 15, EP * 33]
    # Default threshold: 0.5 x max_reward (1 when the config does not say).
    assert summarise(sweep).threshold == 0.5


def test_one_lucky_episode_is_not_an_onset(tmp_path: Path, make_run: Callable) -> None:
    task = np.zeros((30, 2))
    task[0] = [0.6, 0.4]  # a lucky first delivery: with a partial window it would count
    make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=task, ep_len=EP)
    cs = summarise(load_sweep(tmp_path), Params(smooth=5)).cases[("dqn", "sparse")]
    assert cs.onsets == [None] and cs.n_failures == 1


def test_threshold_from_max_reward_and_explicit(tmp_path: Path, make_run: Callable) -> None:
    make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0,
              task=_step_task(10, 2) * 2, ep_len=EP, max_reward=2.0)
    sweep = load_sweep(tmp_path)
    assert summarise(sweep).threshold == 1.0
    assert summarise(sweep, Params(threshold=0.25)).threshold == 0.25


def test_final_return_auc_and_ci(tmp_path: Path, make_run: Callable) -> None:
    n_ep = 20
    for s in range(4):
        task = np.full((n_ep, 2), 0.5 * (s + 1))  # summed return s + 1, constant
        make_run(tmp_path, f"r{s}", algo="dqn", reward="dual", seed=s, task=task, ep_len=EP)
    cs = summarise(load_sweep(tmp_path), Params(smooth=1)).cases[("dqn", "dual")]
    assert [r.final_task for r in cs.runs] == [1.0, 2.0, 3.0, 4.0]
    assert [r.auc_task for r in cs.runs] == pytest.approx([1.0, 2.0, 3.0, 4.0])
    p, lo, hi = cs.final_task
    assert p == 2.5 and 1.0 <= lo < 2.5 < hi <= 4.0


def test_final_uses_last_fraction_of_steps(tmp_path: Path, make_run: Callable) -> None:
    task = np.zeros((20, 2))
    task[-2:] = [3.0, 1.0]  # only the last 2 of 20 episodes (10% of steps) pay 4
    make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=task, ep_len=EP)
    cs = summarise(load_sweep(tmp_path), Params(smooth=1)).cases[("dqn", "sparse")]
    assert cs.runs[0].final_task == pytest.approx(4.0)


def test_partial_runs_listed(tmp_path: Path, make_run: Callable) -> None:
    make_run(tmp_path, "a/done", algo="dqn", reward="sparse", seed=0, task=np.ones((10, 2)))
    make_run(tmp_path, "a/running", algo="dqn", reward="sparse", seed=1,
              task=np.ones((4, 2)), status="running", total_steps=5000)
    make_run(tmp_path, "b/nosummary", algo="dqn", reward="sparse", seed=2,
              task=np.ones((3, 2)), status=None)
    make_run(tmp_path, "b/justborn", algo="dqn", reward="sparse", seed=3,
              task=np.zeros((0, 2)), status="running")
    sweep = load_sweep(tmp_path)
    assert sorted(r.name for r in sweep.incomplete) == ["a/running", "b/nosummary"]
    assert [r.name for r in sweep.empty] == ["b/justborn"]
    sm = summarise(sweep, Params(smooth=1))
    md = sm.markdown()
    assert "`a/running`: status running, last step 2,000 of 5,000" in md
    assert "`b/nosummary`: status missing" in md and "`b/justborn`" in md
    row = sm.cases_frame().iloc[0]
    assert row["n_runs"] == 3 and row["n_complete"] == 1
    assert "a/running (running)" in row["incomplete_runs"]
    assert len(sm.runs_frame()) == 4


def test_torn_last_line_and_duplicates_dropped(tmp_path: Path, make_run: Callable) -> None:
    run = make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)))
    with (run / "episodes.csv").open("a") as f:
        f.write("3000,5,0,1.0,")  # killed mid-write
    sweep = load_sweep(tmp_path)
    assert len(sweep.runs[0].episodes) == 10


def test_hydra_folders_are_not_runs(tmp_path: Path, make_run: Callable) -> None:
    run = make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)))
    (run / ".hydra").mkdir()
    (run / ".hydra" / "config.yaml").write_text("x: 1\n")
    (tmp_path / "_hydra" / "pack0").mkdir(parents=True)
    (tmp_path / "_hydra" / "pack0" / "config.yaml").write_text("x: 1\n")
    assert [r.name for r in load_sweep(tmp_path).runs] == ["r0"]


def test_errors_are_one_line(tmp_path: Path, make_run: Callable) -> None:
    with pytest.raises(AnalysisError, match="no such directory"):
        load_sweep(tmp_path / "nope")
    with pytest.raises(AnalysisError, match="no runs found"):
        load_sweep(tmp_path)
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(AnalysisError, match="not a directory"):
        load_sweep(tmp_path / "x.txt")
    make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)),
              drop_columns=("task_return", "deliveries"))
    with pytest.raises(AnalysisError, match=r"missing column\(s\) task_return, deliveries") as e:
        load_sweep(tmp_path)
    assert "\n" not in str(e.value)


def test_missing_config_key(tmp_path: Path, make_run: Callable) -> None:
    run = make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)))
    (run / "config.yaml").write_text("algo: {name: dqn}\nseed: 0\n")
    with pytest.raises(AnalysisError, match="missing key reward.name"):
        load_sweep(tmp_path)


def test_all_runs_empty(tmp_path: Path, make_run: Callable) -> None:
    make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.zeros((0, 2)))
    (tmp_path / "r0" / "episodes.csv").write_text("")
    with pytest.raises(AnalysisError, match="none has written an episode"):
        load_sweep(tmp_path)


def _claims_sweep(
    make_run: Callable, tmp_path: Path, n: int, dual_fail: bool = False
) -> list[tuple[str, bool | None, str]]:
    """DQN sparse: late, scattered onsets with one failure; DQN dual: early, tight."""
    n_ep = 60
    rng = np.random.default_rng(0)
    sparse_k = [20, 35, 45, None, 28, 50][:n]
    dual_k = [4, 5, 6, 5, 4, 6][:n]
    for s in range(n):
        k = sparse_k[s]
        level = rng.uniform(1.0, 4.0)
        make_run(tmp_path, f"dqn-sparse-s{s}", algo="dqn", reward="sparse", seed=s,
                  task=_step_task(n_ep, k) * level, ep_len=EP)
        kd = None if (dual_fail and s == 0) else dual_k[s]
        shaped = _step_task(n_ep, kd) * 5.0 + 0.2  # a small shaped reward from the start
        make_run(tmp_path, f"dqn-dual-s{s}", algo="dqn", reward="dual", seed=s,
                  task=_step_task(n_ep, kd) * 5.0, shaped=shaped, ep_len=EP)
    return claims(summarise(load_sweep(tmp_path), Params(smooth=1, n_boot=500)))


def test_claims_supported_on_designed_sweep(tmp_path: Path, make_run: Callable) -> None:
    out = _claims_sweep(make_run, tmp_path, 5)
    texts = {t: ok for t, ok, _ in out}
    onset = next(ok for t, ok in texts.items() if "earlier" in t)
    band = next(ok for t, ok in texts.items() if "narrows" in t)
    fail = next(ok for t, ok in texts.items() if "No learning failures" in t)
    early = next(ok for t, ok in texts.items() if "from the beginning" in t)
    assert (onset, band, fail, early) == (True, True, True, True)
    # No DDQN case: the DDQN claims are absent rather than guessed.
    assert not any("DDQN" in t for t in texts)
    for _, ok, ev in out:
        assert ok in (True, False, None) and ev


def test_claims_dual_failure_and_too_few_seeds(tmp_path: Path, make_run: Callable) -> None:
    out = _claims_sweep(make_run, tmp_path / "a", 5, dual_fail=True)
    fail = next(ok for t, ok, _ in out if "No learning failures" in t)
    assert fail is False
    out = _claims_sweep(make_run, tmp_path / "b", 2)
    for t, ok, ev in out:
        assert ok is None, t
        assert "too few seeds" in ev or "need 3" in ev or "fewer than" in ev


def test_analysis_imports_no_training_code() -> None:
    pkg = Path(__file__).resolve().parents[2] / "warehouse_marl" / "analysis"
    for f in pkg.glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for n in names:
                assert not n.startswith(("warehouse_marl.train", "warehouse_marl.agents",
                                         "warehouse_marl.sim", "torch")), (f.name, n)
