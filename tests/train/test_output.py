"""Output without a terminal: start, progress and end lines on stdout and in train.log."""

from __future__ import annotations

import re


def test_lines_without_a_terminal_and_in_train_log(tmp_path, small_overrides, run_cli):
    p = run_cli(
        "train", *small_overrides, f"results_dir={tmp_path}", "name=out", "train.log_every_s=0.05"
    )  # stdout and stderr are pipes here, as under tee, nohup, SLURM or CI
    assert p.returncode == 0, p.stderr
    run_dir = tmp_path / "out" / "dqn-dual-s0"
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("wmarl: ")]
    assert lines[0].startswith(f"wmarl: start dqn-dual-s0 -> {run_dir} (starting, 1,200 steps")
    assert "algo=dqn reward=dual env=paper-compact train=paper seed=0 |" in lines[0]
    progress = [ln for ln in lines if re.search(r"step [\d,]+/1,200 \(\d+%\)", ln)]
    assert progress, p.stdout
    for field in ("env-steps/s", "ETA", "deliveries/episode", "epsilon"):
        assert field in progress[-1]
    assert lines[-1].startswith("wmarl: done dqn-dual-s0: 1,200 steps, 12 episodes")
    assert lines[-1].endswith(f"| next: wmarl plot {tmp_path / 'out'}")
    # the same lines, time-stamped, in the run directory
    logged = [ln.split(" ", 2)[2] for ln in (run_dir / "train.log").read_text().splitlines()]
    assert logged == [ln.removeprefix("wmarl: ") for ln in lines]
    # resuming says so
    (run_dir / "summary.json").write_text('{"status": "running"}')
    again = run_cli("train", *small_overrides, f"results_dir={tmp_path}", "name=out")
    assert again.returncode == 0, again.stderr
    assert "(resuming from step 1,200" in again.stdout
    assert '"status": "done"' in (run_dir / "summary.json").read_text()
