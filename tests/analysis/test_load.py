"""Reading result directories: partial runs, malformed rows, one-line errors."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from warehouse_marl.analysis import AnalysisError, Params, load_sweep, summarise, tables


def test_partial_runs_listed(tmp_path: Path, make_run: Callable) -> None:
    kw = {"algo": "dqn", "reward": "sparse", "total_steps": 5000}
    make_run(tmp_path, "a/done", seed=0, task=np.ones((10, 2)), **kw)
    make_run(tmp_path, "a/running", seed=1, task=np.ones((4, 2)), status="running", **kw)
    make_run(tmp_path, "b/nosummary", seed=2, task=np.ones((3, 2)), status=None, **kw)
    make_run(tmp_path, "b/justborn", seed=3, task=np.zeros((0, 2)), status="running", **kw)
    sweep = load_sweep(tmp_path)
    assert sorted(r.name for r in sweep.incomplete) == ["a/running", "b/nosummary"]
    assert [r.name for r in sweep.empty] == ["b/justborn"]
    sm = summarise(sweep, Params(smooth=1))
    md = tables.markdown(sm)
    assert "`a/running`: status running, last step 2,000 of 5,000" in md
    assert "`b/nosummary`: status missing" in md and "`b/justborn`" in md
    row = tables.cases_frame(sm).iloc[0]
    assert row["n_runs"] == 3 and row["n_complete"] == 1
    assert "a/running (running)" in row["incomplete_runs"]
    assert len(tables.runs_frame(sm)) == 4


def _append(run: Path, text: str, name: str = "episodes.csv") -> None:
    with (run / name).open("a") as f:
        f.write(text)


def test_torn_last_line_of_a_running_run_is_skipped_with_a_warning(
    tmp_path: Path, make_run: Callable
) -> None:
    run = make_run(
        tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)), status="running"
    )
    _append(run, "3000,5,0,1.0,")  # killed mid-write: 5 of 11 fields, no line end
    sweep = load_sweep(tmp_path)
    assert len(sweep.runs[0].episodes) == 10
    assert len(sweep.warnings) == 1
    w = sweep.warnings[0]
    assert "episodes.csv line 12" in w and "expected 11 fields, got 5" in w and "skipped" in w


def test_torn_last_line_of_a_finished_run_is_an_error(tmp_path: Path, make_run: Callable) -> None:
    run = make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)))
    # All fields there, but no line end: the last number may be cut short.
    _append(run, "3000,5,0,1,1,0,0,500,0.1,,")
    with pytest.raises(AnalysisError, match=r"episodes.csv line 12: no line end") as e:
        load_sweep(tmp_path)
    assert str(run) in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize(
    ("row", "why"),
    [
        ("3000,5,0,1.0,abc,0,0,500,0.1,,\n", "task_return 'abc' is not a number"),
        ("3000,5,0,1.0,,0,0,500,0.1,,\n", "task_return is empty"),
        ("3000.5,5,0,1.0,1.0,0,0,500,0.1,,\n", "step '3000.5' is not an integer"),
        ("3000,5,0,1.0,1.0\n", "expected 11 fields, got 5"),
        ("3000,5,0,1.0,inf,0,0,500,0.1,,\n", "task_return 'inf' is not a number"),
    ],
)
def test_garbage_rows_are_errors_naming_file_and_line(
    tmp_path: Path, make_run: Callable, row: str, why: str
) -> None:
    run = make_run(
        tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)), status="running"
    )
    _append(run, row + "3500,6,0,1,1,0,0,500,0.1,,\n")  # a good row after it: not a torn tail
    with pytest.raises(AnalysisError) as e:
        load_sweep(tmp_path)
    assert str(e.value) == f"{run / 'episodes.csv'} line 12: {why}"


def test_bad_eval_row_is_an_error_too(tmp_path: Path, make_run: Callable) -> None:
    run = make_run(
        tmp_path,
        "r0",
        algo="dqn",
        reward="sparse",
        seed=0,
        task=np.ones((5, 2)),
        eval_deliveries=1.0,
    )
    _append(run, "x,0,0,0,0,5\n", "eval.csv")
    with pytest.raises(AnalysisError, match=r"eval.csv line 4: step 'x' is not a number"):
        load_sweep(tmp_path)


def test_repeated_rows_warned_later_kept(tmp_path: Path, make_run: Callable) -> None:
    run = make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)))
    _append(run, "2500,4,0,9,9,0,0,500,0.1,,\n")
    sweep = load_sweep(tmp_path)
    ep = sweep.runs[0].episodes
    assert len(ep) == 10 and ep.loc[(ep.episode == 4) & (ep.agent == 0), "task_return"].item() == 9
    assert "1 repeated (episode, agent) row(s)" in sweep.warnings[0]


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
    make_run(
        tmp_path,
        "r0",
        algo="dqn",
        reward="sparse",
        seed=0,
        task=np.ones((5, 2)),
        drop_columns=("task_return", "deliveries"),
    )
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


def test_bad_sweep_records(tmp_path: Path, make_run: Callable) -> None:
    make_run(tmp_path, "r0", algo="dqn", reward="sparse", seed=0, task=np.ones((5, 2)))
    (tmp_path / "sweep.json").write_text("[1, 2]")
    with pytest.raises(AnalysisError, match=r"sweep.json: expected a JSON mapping"):
        load_sweep(tmp_path)
    (tmp_path / "sweep.json").write_text('{"invocations": []}')
    (tmp_path / "baseline.json").write_text("{not json")
    with pytest.raises(AnalysisError, match=r"baseline.json: cannot read"):
        load_sweep(tmp_path)
