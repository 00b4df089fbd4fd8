"""`wmarl sweep` (and `wmarl train -m`) append their invocation to the sweep's sweep.json, as
`wmarl reproduce` does (one home: warehouse_marl/train/record.py), so `wmarl plot --report`
states the command, wall time and hardware of any sweep."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from warehouse_marl.train import app
from warehouse_marl.train import record as rec


def test_sweep_records_its_invocation(
    tmp_path: Path, small_overrides: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    launched: list[list[str]] = []
    sweep_dir = tmp_path / "sw"

    def fake_hydra(argv: list[str]) -> int:  # trains "every planned run": marks them done
        launched.append(argv)
        for run in ("dqn-sparse-s0", "dqn-sparse-s1"):
            (sweep_dir / run).mkdir(parents=True, exist_ok=True)
            (sweep_dir / run / "summary.json").write_text('{"status": "done"}')
        return 0

    monkeypatch.setattr(app, "run_hydra", fake_hydra)
    monkeypatch.setattr(app, "_not_done", lambda packs: 0)  # the fake runs have no results
    monkeypatch.setattr(rec, "hardware", lambda: "test cpu")
    (sweep_dir / "old-run").mkdir(parents=True)
    (sweep_dir / "old-run" / "summary.json").write_text('{"status": "done"}')
    argv = [*small_overrides, f"results_dir={tmp_path}", "name=sw", "algo=dqn", "reward=sparse"]
    argv += ["seed=0,1"]
    assert app.sweep_main(argv) == 0
    assert launched
    got = json.loads((sweep_dir / "sweep.json").read_text())["invocations"]
    assert len(got) == 1
    inv = got[0]
    assert inv["command"] == rec.shell_command("wmarl sweep", argv)
    assert inv["command"].startswith("wmarl sweep env=paper-compact ")
    assert inv["hardware"] == "test cpu" and inv["jobs"] == 1
    assert (inv["runs_trained"], inv["runs_done_before"]) == (2, 1)
    assert isinstance(inv["wall_s"], float)
    # `wmarl reproduce` records its own invocation: its sweep_main call records nothing.
    (sweep_dir / "sweep.json").unlink()
    for run in ("dqn-sparse-s0", "dqn-sparse-s1"):
        (sweep_dir / run / "summary.json").unlink()
    assert app.sweep_main(argv, record=None) == 0
    assert not (sweep_dir / "sweep.json").exists()


@pytest.mark.parametrize(
    ("argv", "jobs"),
    [
        ([], 1),
        (["hydra/launcher=basic"], 1),
        (["hydra/launcher=joblib", "hydra.launcher.n_jobs=3"], 3),
        (["hydra/launcher=joblib"], None),
    ],
)
def test_launcher_jobs(argv: list[str], jobs: int | None) -> None:
    assert rec.launcher_jobs(argv) == jobs


def test_train_multirun_records_and_a_done_sweep_does_not(
    tmp_path: Path, small_overrides: list[str], run_cli
) -> None:  # noqa: ANN001 - the fixture's function
    args = [*small_overrides, f"results_dir={tmp_path}", "name=m", "seed=0,1"]
    out = run_cli("train", "-m", *args)
    assert out.returncode == 0, out.stderr[-2000:]
    path = tmp_path / "m" / "sweep.json"
    (inv,) = json.loads(path.read_text())["invocations"]
    assert inv["command"].startswith("wmarl train -m ") and "seed=0,1" in inv["command"]
    assert (inv["runs_trained"], inv["runs_done_before"], inv["jobs"]) == (2, 0, 1)
    assert "logical CPUs" in inv["hardware"]
    again = run_cli("train", "-m", *args)  # every run done: nothing launched, nothing recorded
    assert again.returncode == 0 and "nothing to train" in again.stdout
    assert len(json.loads(path.read_text())["invocations"]) == 1


def test_a_sweep_stopped_by_a_signal_is_recorded_and_its_time_reported(
    tmp_path: Path, small_overrides: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from warehouse_marl.analysis.report import _record_lines
    from warehouse_marl.train.interrupt import Interrupted

    sweep_dir = tmp_path / "sw"

    def stopped_hydra(argv: list[str]) -> int:  # one run finished, then SIGTERM mid-pack
        (sweep_dir / "dqn-sparse-s0").mkdir(parents=True, exist_ok=True)
        (sweep_dir / "dqn-sparse-s0" / "summary.json").write_text('{"status": "done"}')
        raise Interrupted(15, 1234)

    monkeypatch.setattr(app, "run_hydra", stopped_hydra)
    monkeypatch.setattr(rec, "hardware", lambda: "test cpu")
    argv = [*small_overrides, f"results_dir={tmp_path}", "name=sw", "algo=dqn", "reward=sparse"]
    argv += ["seed=0,1"]
    with pytest.raises(Interrupted):  # still stops: the CLI prints where it resumes
        app.sweep_main(argv)
    (inv,) = json.loads((sweep_dir / "sweep.json").read_text())["invocations"]
    assert inv["stopped"] == "SIGTERM at step 1234"
    assert (inv["runs_trained"], inv["runs_done_before"]) == (1, 0)
    # the resumed invocation runs to its end: the report sums both and says which one stopped
    rec.record_sweep(sweep_dir, inv["command"], 100.0, "test cpu", 1, 1, 1)
    record = json.loads((sweep_dir / "sweep.json").read_text())
    lines = "\n".join(_record_lines(record, None, None))
    assert "over 2 invocations" in lines
    assert lines.count("stopped by SIGTERM at step 1234") == 1


def test_a_reproduce_stopped_by_a_signal_is_recorded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from warehouse_marl import reproduce
    from warehouse_marl.train.interrupt import Interrupted

    sweep_dir = tmp_path / "demo"

    def stopped_sweep(overrides: list[str], **kw: object) -> int:
        (sweep_dir / "dqn-sparse-s0").mkdir(parents=True)
        raise Interrupted(2, 99)

    monkeypatch.setattr(app, "sweep_main", stopped_sweep)
    monkeypatch.setattr(reproduce, "hardware", lambda: "test cpu")
    with pytest.raises(Interrupted):
        reproduce.main(["--demo", "--results-dir", str(tmp_path)])
    (inv,) = json.loads((sweep_dir / "sweep.json").read_text())["invocations"]
    assert inv["stopped"] == "SIGINT at step 99" and inv["runs_trained"] == 0
    assert inv["command"].startswith("wmarl reproduce --demo")
