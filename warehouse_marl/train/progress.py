"""What a training pack tells its user: start, progress and end lines, and a tqdm bar on a terminal.

Lines go to the `wmarl` logger (Hydra's job logging prints them on stdout, so they reach `tee`,
nohup, SLURM and CI logs) and to `train.log` in every run directory of the pack. On a terminal the
tqdm bar shows progress and the periodic lines go to train.log only; elsewhere a progress line is
printed every `train.log_every_s` seconds.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Sequence
from datetime import timedelta
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from warehouse_marl.config import flatten, is_volatile, schema_defaults

log = logging.getLogger("wmarl")


def config_line(cfg: DictConfig) -> str:
    """A run's config in one line: its presets and seed, then every value off the schema default."""
    c = OmegaConf.to_container(cfg, resolve=True)
    head = [f"{g}={c[g]['name']}" for g in ("algo", "reward", "env", "train")]
    head.append(f"seed={c['seed']}")
    defaults = schema_defaults()
    rest = [
        f"{k}={v}"
        for k, v in flatten({g: c[g] for g in ("algo", "reward", "env", "train")}).items()
        if not k.endswith(".name") and not is_volatile(k) and defaults.get(k, object()) != v
    ]
    return " ".join(head) + (" | " + " ".join(rest) if rest else "")


def _hms(seconds: float) -> str:
    return str(timedelta(seconds=int(max(0.0, seconds))))


class Progress:
    """`step(t, eps)` after each pack step, `episodes(deliveries)` when episodes end, `close()`."""

    def __init__(
        self,
        runs: Sequence[Any],  # bookkeeping.RunLog
        total_steps: int,
        start: int,
        bar: bool,
        every_s: float,
    ):
        self.runs, self.T, self.start, self.every_s = runs, total_steps, start, every_s
        self.R = len(runs)
        self.tty = sys.stderr.isatty()
        self.t0 = self.t_last = time.perf_counter()
        self.step_last = start
        self.deliveries: float | None = None
        first = runs[0].cfg
        self.label = first.run if self.R == 1 else f"{first.run} +{self.R - 1} runs"
        self.bar: Any = None
        if bar and self.tty:
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.R * total_steps,
                initial=self.R * start,
                unit="step",
                unit_scale=True,
                desc=f"{first.name}: {self.R} run(s)",
                smoothing=0.05,
            )
        where = "starting" if start == 0 else f"resuming from step {start:,}"
        for run in runs:
            self._line(
                f"start {run.cfg.run} -> {run.run_dir} ({where}, {total_steps:,} steps, pack of "
                f"{self.R}): {config_line(run.cfg)}",
                runs=[run],
            )

    def _line(self, text: str, runs: Sequence[Any] | None = None, console: bool = True) -> None:
        if console:
            log.info(f"wmarl: {text}")
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        for run in self.runs if runs is None else runs:
            with open(Path(run.run_dir) / "train.log", "a", encoding="utf-8") as f:
                f.write(f"{stamp} {text}\n")

    def step(self, step: int, eps: Sequence[float]) -> None:
        if self.bar is not None:
            self.bar.update(self.R)
        now = time.perf_counter()
        if now - self.t_last < self.every_s or step >= self.T:
            return
        rate = self.R * (step - self.step_last) / max(now - self.t_last, 1e-9)
        total_rate = self.R * (step - self.start) / max(now - self.t0, 1e-9)
        eta = self.R * (self.T - step) / max(total_rate, 1e-9)
        deliv = "-" if self.deliveries is None else f"{self.deliveries:.2f}"
        self._line(
            f"{self.label}: step {step:,}/{self.T:,} ({100 * step / self.T:.0f}%) | "
            f"{rate:,.0f} env-steps/s | ETA {_hms(eta)} | deliveries/episode {deliv} | "
            f"epsilon {sum(eps) / len(eps):.3f}",
            console=self.bar is None,
        )
        self.t_last, self.step_last = now, step

    def episodes(self, deliveries: float) -> None:
        """Mean deliveries per episode (all robots) of the episodes that just ended."""
        self.deliveries = deliveries
        if self.bar is not None:
            self.bar.set_postfix(episodes=self.runs[0].episode, deliveries=f"{deliveries:.2f}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        wall = time.perf_counter() - self.t0
        for run in self.runs:
            sweep_dir = Path(run.run_dir).parent
            self._line(
                f"done {run.cfg.run}: {self.T:,} steps, {run.episode:,} episodes in {_hms(wall)} "
                f"-> {run.run_dir} | next: wmarl plot {sweep_dir}",
                runs=[run],
            )
