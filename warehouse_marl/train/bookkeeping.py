"""Per-run bookkeeping of a pack: the episode counters, the rows of episodes.csv and eval.csv, and
each run's files and summary.

`Counters.FIELDS` is the one list of running sums: creating, zeroing at an episode's end,
checkpointing and restoring all follow it, so a new counter is one line there (plus its use).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from warehouse_marl.train import tensorboard
from warehouse_marl.train.results import (
    EPISODE_COLUMNS,
    EVAL_COLUMNS,
    CsvLog,
    atomic_write_json,
)


class Counters:
    """Running sums since each run's episode began, for all runs of a pack at once.

    Axes: `agent` [R, N], `run` [R], `net` [K] (the learner's networks, `nets_per_run` per run).
    """

    FIELDS: dict[str, tuple[str, type]] = {
        "ep_shaped": ("agent", np.float64),  # shaped reward (what the agents learn from)
        "ep_task": ("agent", np.float64),  # task reward (what sparse would pay)
        "ep_deliv": ("agent", np.int64),  # deliveries
        "ep_compl": ("agent", np.int64),  # full reach-pick-deliver-return cycles
        "ep_len": ("run", np.int64),  # steps
        "loss_sum": ("net", np.float64),  # TD loss summed over updates
        "q_sum": ("net", np.float64),  # mean Q(s, a) of the minibatch summed over updates
        "n_upd": ("run", np.int64),  # updates
    }

    def __init__(self, R: int, N: int, nets_per_run: int):
        self.N, self.nets_per_run = N, nets_per_run
        shapes = {"agent": (R, N), "run": (R,), "net": (R * nets_per_run,)}
        self.a = {k: np.zeros(shapes[ax], dtype=dt) for k, (ax, dt) in self.FIELDS.items()}

    def _rows(self, name: str, r: int) -> Any:
        """Index of run r in a counter's array."""
        if self.FIELDS[name][0] == "net":
            return slice(r * self.nets_per_run, (r + 1) * self.nets_per_run)
        return r

    def add_step(self, shaped, task, deliveries, completions) -> None:
        a = self.a
        a["ep_shaped"] += shaped
        a["ep_task"] += task
        a["ep_deliv"] += deliveries
        a["ep_compl"] += completions
        a["ep_len"] += 1

    def add_update(self, stats) -> None:
        """One learner update (`agents.UpdateStats`) of every run."""
        self.a["loss_sum"] += stats.loss.cpu().numpy()
        self.a["q_sum"] += stats.q_mean.cpu().numpy()
        self.a["n_upd"] += 1

    def reset(self, r: int) -> None:
        for k, arr in self.a.items():
            arr[self._rows(k, r)] = 0

    def state(self, r: int) -> dict[str, Any]:
        """Run r's counters (arrays copied; scalars as Python ints and floats)."""
        out = {}
        for k, arr in self.a.items():
            v = arr[self._rows(k, r)]
            out[k] = v.copy() if isinstance(v, np.ndarray) else v.item()
        return out

    def load(self, r: int, state: dict[str, Any]) -> None:
        for k, arr in self.a.items():
            arr[self._rows(k, r)] = state[k]

    def episode_rows(self, r: int, step: int, episode: int, eps: float) -> list[tuple]:
        """Run r's rows of episodes.csv (`EPISODE_COLUMNS`) for the episode that just ended."""
        a, n_upd = self.a, int(self.a["n_upd"][r])
        rows = []
        for i in range(self.N):
            k = r * self.nets_per_run + (0 if self.nets_per_run == 1 else i)
            rows.append(
                (
                    step,
                    episode,
                    i,
                    float(a["ep_shaped"][r, i]),
                    float(a["ep_task"][r, i]),
                    int(a["ep_deliv"][r, i]),
                    int(a["ep_compl"][r, i]),
                    int(a["ep_len"][r]),
                    eps,
                    float(a["loss_sum"][k] / n_upd) if n_upd else None,
                    float(a["q_sum"][k] / n_upd) if n_upd else None,
                )
            )
        return rows


@dataclasses.dataclass
class RunLog:
    """One run's result files and the counters that outlive episodes (episode index, wall time)."""

    cfg: Any
    run_dir: Path
    r: int  # row in the pack
    episode: int = 0
    wall_s: float = 0.0
    # the length the epsilon schedule is laid out for: train.total_steps when the run started,
    # kept when a finished run is extended (its epsilon stays at eps_end)
    schedule_steps: int = 0
    episodes_csv: CsvLog = dataclasses.field(init=False)
    eval_csv: CsvLog = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        self.schedule_steps = self.schedule_steps or int(self.cfg.train.total_steps)
        self.episodes_csv = CsvLog(self.run_dir / "episodes.csv", EPISODE_COLUMNS)
        self.eval_csv = CsvLog(self.run_dir / "eval.csv", EVAL_COLUMNS)
        if self.cfg.train.get("tensorboard", False):
            tensorboard.summary_writer_class()  # a missing package fails before any file is written

    def open(self, csv_bytes: dict[str, int] | None, start_step: int = 0) -> None:
        """New CSVs, or the existing ones cut back to a checkpoint's byte lengths; with
        train.tensorboard=true their rows also go to TensorBoard (train/tensorboard.py)."""
        if self.cfg.train.get("tensorboard", False):
            logs = tensorboard.attach(self.run_dir, start_step, self.episodes_csv, self.eval_csv)
            self.episodes_csv, self.eval_csv = logs
        self.episodes_csv.open(None if csv_bytes is None else csv_bytes["episodes"])
        self.eval_csv.open(None if csv_bytes is None else csv_bytes["eval"])

    def csv_bytes(self) -> dict[str, int]:
        return {"episodes": self.episodes_csv.tell(), "eval": self.eval_csv.tell()}

    def close(self) -> None:
        self.episodes_csv.close()
        self.eval_csv.close()

    def summary(self, status: str, step: int) -> dict:
        return {
            "status": status,
            "run": self.cfg.run,
            "step": step,
            "episodes": self.episode,
            "wall_s": round(self.wall_s, 3),
            "total_steps": int(self.cfg.train.total_steps),
        }

    def write_summary(self, status: str, step: int) -> dict:
        s = self.summary(status, step)
        atomic_write_json(self.run_dir / "summary.json", s)
        return s


def eval_rows(step: int, task, shaped, deliveries, episodes: int) -> list[tuple]:
    """One run's rows of eval.csv (`EVAL_COLUMNS`) from per-agent means [N]."""
    return [
        (step, i, float(task[i]), float(shaped[i]), float(deliveries[i]), episodes)
        for i in range(len(task))
    ]
