"""The command line's edges: bare `wmarl`, --version, bench --help, sweep --cfg job, the README's
Python snippet, and the Makefile reinstalling torch when TORCH changes."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from warehouse_marl import __version__
from warehouse_marl.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_bare_wmarl_prints_the_commands_and_exits_2(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "wmarl train" in err and "wmarl sweep" in err and "--version" in err


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"wmarl {__version__}"


def test_bench_help(capsys):
    assert main(["bench", "--help"]) == 0
    assert "wmarl bench env|train" in capsys.readouterr().out


def test_sweep_cfg_job_prints_each_planned_run_and_creates_nothing(tmp_path, capsys):
    code = main(["sweep", "--cfg", "job", "seed=0,1", "algo=dqn", f"results_dir={tmp_path}"])
    assert code == 0
    out = capsys.readouterr().out
    assert "# pack 0: dqn-sparse-s0" in out and "# pack 0: dqn-dual-s1" in out
    assert out.count("\nalgo:\n") == 4  # the paper grid's reward axis x seeds 0, 1
    assert list(tmp_path.iterdir()) == []


def test_the_readme_python_snippet_runs_as_shown():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})


def test_make_reinstalls_torch_when_torch_changes(tmp_path):
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    calls = tmp_path / "calls"
    fake = venv / "bin" / "python"  # records what make asks pip to do, installs nothing
    fake.write_text(f'#!/bin/sh\necho "$@" >> {calls}\n')
    fake.chmod(0o755)

    def make(torch: str) -> list[str]:
        calls.write_text("")
        subprocess.run(
            ["make", "-s", "-C", str(ROOT), "install", f"VENV={venv}", f"TORCH={torch}"],
            check=True, capture_output=True,
        )  # fmt: skip
        return calls.read_text().splitlines()

    editable = "-m pip install -q -e .[dev]"
    assert make("torch==2.13.0") == ["-m pip install -q torch==2.13.0", editable]
    assert make("torch==2.13.0") == []  # up to date
    assert make("torch==2.13.0+cpu") == ["-m pip install -q torch==2.13.0+cpu", editable]


def test_the_readme_planner_figure_is_what_wmarl_demo_prints(capsys):
    from warehouse_marl.demo import main as demo_main

    assert demo_main([]) == 0
    out = capsys.readouterr().out
    planner = re.search(r"\| BFS planner \| ([\d.]+) \|", out).group(1)
    rand = re.search(r"\| random \| ([\d.]+) \|", out).group(1)
    text = " ".join((ROOT / "README.md").read_text().split())
    assert f"planner delivers {planner} pods per 500-step episode" in text
    assert f"a random team {rand}" in text
