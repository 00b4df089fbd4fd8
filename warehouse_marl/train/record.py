"""The sweep's own record, ``sweep.json``: one entry per invocation that trained it.

Written by `wmarl sweep` (and `wmarl train -m`) after its launch and by `wmarl reproduce` after
its sweep; `wmarl plot --report` reads it for the report's setup (command, wall time, hardware,
and how many runs each invocation trained and how many were done before it, so that the wall
time of a partly trained grid says which part it timed).

    {"invocations": [{"command": "wmarl sweep seed=0,1", "wall_s": 812.4,
                      "hardware": "<cpu>, 16 logical CPUs, ...", "jobs": 1,
                      "runs_trained": 4, "runs_done_before": 0}, ...]}

An invocation stopped by a signal (Ctrl-C, SIGTERM from `kill` or a scheduler) is recorded too,
with ``"stopped": "SIGTERM at step 351352"``: its time counts in the grid's wall time.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import subprocess
from collections.abc import Iterable
from pathlib import Path

__all__ = [
    "begin",
    "done_runs",
    "finish",
    "hardware",
    "launcher_jobs",
    "record_sweep",
    "shell_command",
    "stop_reason",
]

RECORD_FILE = "sweep.json"


def hardware() -> str:
    """'<cpu model>, N logical CPUs, <OS>, Python x, torch y (k threads available)'."""
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=5).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                cpu = line.split(":", 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return (
        f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, torch {torch.__version__} "
        f"({torch.get_num_threads()} threads available)"
    )


def done_runs(sweep_dir: Path) -> set[str]:
    """The run directories under ``sweep_dir`` whose summary.json says done."""
    from warehouse_marl.train.checkpoint import read_summary

    if not sweep_dir.is_dir():
        return set()
    return {d.name for d in sweep_dir.iterdir() if read_summary(d).get("status") == "done"}


def record_sweep(
    sweep_dir: Path,
    command: str,
    wall_s: float,
    hw: str,
    jobs: int | None,
    trained: int | None = None,
    done_before: int | None = None,
    stopped: str | None = None,
) -> dict:
    """Append this invocation to ``sweep_dir/sweep.json``: with ``trained`` (runs it finished)
    and ``done_before`` (runs done when it started); ``jobs`` None when not known; ``stopped``:
    why it ended before its runs were done (a signal), None when it ran to its end."""
    from warehouse_marl.train.results import atomic_write_json

    path = Path(sweep_dir) / RECORD_FILE
    try:
        rec = json.loads(path.read_text()) if path.is_file() else {}
    except (OSError, ValueError):
        rec = {}
    if not isinstance(rec, dict) or not isinstance(rec.get("invocations", []), list):
        rec = {}
    inv: dict = {"command": command, "wall_s": round(wall_s, 1), "hardware": hw}
    if jobs is not None:
        inv["jobs"] = jobs
    if trained is not None:
        inv |= {"runs_trained": trained, "runs_done_before": done_before or 0}
    if stopped is not None:
        inv["stopped"] = stopped
    rec.setdefault("invocations", []).append(inv)
    atomic_write_json(path, rec)
    return rec


def shell_command(prog: str, argv: Iterable[str]) -> str:
    """The invocation as a shell line: 'wmarl sweep seed=0,1 algo.lr=1e-3'."""
    return " ".join([prog, *(shlex.quote(a) for a in argv)]).strip()


def launcher_jobs(argv: Iterable[str]) -> int | None:
    """Packs trained in parallel: 1 with Hydra's basic launcher, the joblib launcher's
    ``hydra.launcher.n_jobs`` when given, None when that is not known."""
    args = list(argv)
    launcher = next((a.split("=", 1)[1] for a in args if a.startswith("hydra/launcher=")), None)
    if launcher in (None, "basic"):
        return 1
    for a in args:
        if a.startswith("hydra.launcher.n_jobs="):
            try:
                return int(a.split("=", 1)[1])
            except ValueError:
                return None
    return None


def begin(sweep_dirs: Iterable[Path]) -> dict[Path, set[str]]:
    """Before a launch: the runs already done in each sweep directory it trains into."""
    return {Path(d): done_runs(Path(d)) for d in sweep_dirs}


def stop_reason(e: BaseException) -> str:
    """'SIGTERM at step 351352' for a training stopped by a signal, else 'interrupted'."""
    from warehouse_marl.train.interrupt import Interrupted

    return f"{e.signame} at step {e.step}" if isinstance(e, Interrupted) else "interrupted"


def finish(
    prog: str,
    argv: Iterable[str],
    before: dict[Path, set[str]],
    wall_s: float,
    stopped: str | None = None,
) -> None:
    """After a launch (or its stop by a signal: ``stopped``): one invocation appended to each
    sweep directory's ``sweep.json``."""
    argv = list(argv)
    command, hw, jobs = shell_command(prog, argv), hardware(), launcher_jobs(argv)
    for d, done in before.items():
        if d.is_dir():
            trained = len(done_runs(d) - done)
            record_sweep(d, command, wall_s, hw, jobs, trained, len(done), stopped)
