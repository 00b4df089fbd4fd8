"""Reading a sweep's result files (docs/interfaces.md, "result files") into memory.

Analysis reads files only, never the trainer's objects, so that a sweep can be analysed while it
is still running, after a crash, or on another machine. Everything that can go wrong with the
files the user points at becomes an ``AnalysisError`` with a one-line message naming the file.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

__all__ = [
    "AnalysisError",
    "REQUIRED_COLUMNS",
    "Run",
    "Sweep",
    "case_label",
    "case_sort_key",
    "load_sweep",
]

# The columns analysis uses; the other documented ones (completions, length, epsilon, loss,
# q_mean) are read when present but never required.
REQUIRED_COLUMNS = ("step", "episode", "agent", "shaped_return", "task_return", "deliveries")
EVAL_COLUMNS = ("step", "agent", "task_return", "shaped_return", "deliveries")

# The paper's four test cases, in its figure order (Fig. 16: DQN, DDQN, DQN+dual, DDQN+dual).
PAPER_CASES = (("dqn", "sparse"), ("ddqn", "sparse"), ("dqn", "dual"), ("ddqn", "dual"))


class AnalysisError(ValueError):
    """A user-facing problem with the result files (the CLI prints it on one line, exit 2)."""


def case_label(case: tuple[str, str]) -> str:
    """Human label for a case: 'DQN, sparse' reads like the paper's 'DQN Test'."""
    algo, reward = case
    return f"{algo.upper()}, {reward}"


def case_sort_key(case: tuple[str, str]) -> tuple[int, str, str]:
    """Paper cases first in the paper's order, then the rest alphabetically."""
    if case in PAPER_CASES:
        return (PAPER_CASES.index(case), "", "")
    return (len(PAPER_CASES), case[0], case[1])


@dataclass
class Run:
    """One run directory: its config, per-(episode, agent) rows and optional eval rows."""

    path: Path
    name: str  # path relative to the sweep directory
    algo: str
    reward: str
    seed: int | str
    status: str  # summary.json "status", or "missing" when there is no summary.json
    config: dict[str, Any]
    episodes: pd.DataFrame
    eval: pd.DataFrame | None = None
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def case(self) -> tuple[str, str]:
        return (self.algo, self.reward)

    @property
    def complete(self) -> bool:
        return self.status == "done"

    @property
    def total_steps(self) -> int | None:
        """The run's planned length (``train.total_steps``), when the config says it."""
        v = _get(self.config, "train.total_steps")
        try:
            return int(v) if v is not None else None
        except (TypeError, ValueError):
            return None

    @property
    def last_step(self) -> int:
        return int(self.episodes["step"].max()) if len(self.episodes) else 0

    @property
    def n_agents(self) -> int:
        return int(self.episodes["agent"].nunique()) if len(self.episodes) else 0

    @property
    def seed_label(self) -> str:
        return f"seed {self.seed}" if isinstance(self.seed, int) else str(self.seed)

    def summed(self) -> pd.DataFrame:
        """Per-episode totals over agents (the paper's 'sum of the rewards of Agent 1 and 2')."""
        if not len(self.episodes):
            return pd.DataFrame(columns=["episode", "step", "task_return", "shaped_return",
                                         "deliveries"])
        g = self.episodes.groupby("episode", sort=False)
        out = g.agg(
            step=("step", "max"),
            task_return=("task_return", "sum"),
            shaped_return=("shaped_return", "sum"),
            deliveries=("deliveries", "sum"),
        ).reset_index()
        return out.sort_values(["step", "episode"], kind="stable").reset_index(drop=True)


@dataclass
class Sweep:
    """All runs found under a directory, plus the scripted baseline if the sweep has one."""

    path: Path
    runs: list[Run]
    baseline: dict[str, Any] | None = None
    warnings: list[str] = field(default_factory=list)
    # Runs found without a single episode row yet (just started): listed, never plotted.
    empty: list[Run] = field(default_factory=list)

    @property
    def cases(self) -> dict[tuple[str, str], list[Run]]:
        """Runs grouped by (algo.name, reward.name), cases in paper order, runs by seed."""
        groups: dict[tuple[str, str], list[Run]] = {}
        for r in self.runs:
            groups.setdefault(r.case, []).append(r)
        return {
            c: sorted(groups[c], key=lambda r: (str(type(r.seed)), r.seed, r.name))
            for c in sorted(groups, key=case_sort_key)
        }

    @property
    def incomplete(self) -> list[Run]:
        return [r for r in self.runs if not r.complete]


def _get(cfg: dict[str, Any], dotted: str) -> Any:
    cur: Any = cfg
    for part in dotted.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None
        cur = cur[part]
    return cur


def _read_config(path: Path) -> dict[str, Any]:
    try:
        with path.open() as f:
            cfg = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise AnalysisError(f"{path}: cannot read config ({type(e).__name__}: {e})") from e
    if not isinstance(cfg, dict):
        raise AnalysisError(f"{path}: expected a mapping, got {type(cfg).__name__}")
    return cfg


def _read_csv(path: Path, required: tuple[str, ...]) -> pd.DataFrame:
    """Read a result CSV; a missing column is an error, a torn last line is dropped."""
    if path.stat().st_size == 0:  # created, nothing written yet: a run that just started
        return pd.DataFrame({c: pd.Series(dtype=float) for c in required})
    try:
        df = pd.read_csv(path, on_bad_lines="skip")
    except (OSError, pd.errors.ParserError, UnicodeDecodeError) as e:
        raise AnalysisError(f"{path}: cannot parse CSV ({type(e).__name__}: {e})") from e
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise AnalysisError(
            f"{path}: missing column(s) {', '.join(missing)} "
            f"(has {', '.join(map(str, df.columns))}; expected {', '.join(required)})"
        )
    for c in required:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    # A run killed mid-write can leave a partial last row: drop rows without the required values.
    df = df.dropna(subset=list(required)).copy()
    for c in ("step", "agent"):
        df[c] = df[c].astype(np.int64)
    return df


def _read_run(path: Path, root: Path) -> Run:
    cfg = _read_config(path / "config.yaml")
    algo, reward = _get(cfg, "algo.name"), _get(cfg, "reward.name")
    for key, val in (("algo.name", algo), ("reward.name", reward)):
        if val is None:
            raise AnalysisError(f"{path / 'config.yaml'}: missing key {key}")
    seed_raw = _get(cfg, "seed")
    try:
        seed: int | str = int(seed_raw) if seed_raw is not None else path.name
    except (TypeError, ValueError):
        seed = str(seed_raw)
    episodes = _read_csv(path / "episodes.csv", REQUIRED_COLUMNS)
    episodes["episode"] = episodes["episode"].astype(np.int64)
    # A resumed run should never repeat rows, but if it does the later write wins.
    episodes = episodes.drop_duplicates(["episode", "agent"], keep="last")
    episodes = episodes.sort_values(["step", "episode", "agent"], kind="stable")
    episodes = episodes.reset_index(drop=True)
    ev = None
    if (path / "eval.csv").is_file():
        ev = _read_csv(path / "eval.csv", EVAL_COLUMNS)
    summary: dict[str, Any] = {}
    status = "missing"
    if (path / "summary.json").is_file():
        try:
            summary = json.loads((path / "summary.json").read_text())
            status = str(summary.get("status", "missing"))
        except (OSError, json.JSONDecodeError):
            status = "unreadable"
    name = str(path.relative_to(root)) if path != root else path.name
    return Run(path=path, name=name, algo=str(algo), reward=str(reward), seed=seed, status=status,
               config=cfg, episodes=episodes, eval=ev, summary=summary)


def _find_run_dirs(root: Path) -> list[Path]:
    """Every directory under ``root`` (itself included) holding config.yaml and episodes.csv.

    A run directory is not searched further: its subfolders (checkpoints/, .hydra/) are its own.
    """
    found: list[Path] = []
    for dirpath, dirnames, filenames in os.walk(root):
        if "config.yaml" in filenames and "episodes.csv" in filenames:
            found.append(Path(dirpath))
            dirnames[:] = []
            continue
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
    return sorted(found)


def load_sweep(path: str | os.PathLike[str]) -> Sweep:
    """Read every run under ``path``; raise ``AnalysisError`` if there is nothing to analyse.

    Partial sweeps are fine: running, crashed or summary-less runs are read up to their last
    complete row and are reported as incomplete by the summary.
    """
    root = Path(path)
    if not root.exists():
        raise AnalysisError(f"{root}: no such directory")
    if not root.is_dir():
        raise AnalysisError(f"{root}: not a directory")
    dirs = _find_run_dirs(root)
    if not dirs:
        raise AnalysisError(
            f"{root}: no runs found (a run directory holds config.yaml and episodes.csv)"
        )
    runs = [_read_run(d, root) for d in dirs]
    warnings: list[str] = []
    empty = [r for r in runs if not len(r.episodes)]
    for r in empty:
        warnings.append(f"{r.name}: no episodes written yet (status {r.status}); left out")
    runs = [r for r in runs if len(r.episodes)]
    if not runs:
        raise AnalysisError(f"{root}: {len(dirs)} run(s) found but none has written an episode yet")
    seen: dict[tuple[str, str, int | str], str] = {}
    for r in runs:
        key = (r.algo, r.reward, r.seed)
        if key in seen:
            warnings.append(f"{r.name}: same case and seed as {seen[key]}; both kept")
        seen.setdefault(key, r.name)
    baseline = None
    bpath = root / "baseline.json"
    if bpath.is_file():
        try:
            baseline = json.loads(bpath.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise AnalysisError(f"{bpath}: cannot read ({type(e).__name__}: {e})") from e
        if not isinstance(baseline, dict) or "deliveries_per_episode" not in baseline:
            raise AnalysisError(f"{bpath}: expected a mapping with 'deliveries_per_episode'")
    return Sweep(path=root, runs=runs, baseline=baseline, warnings=warnings, empty=empty)
