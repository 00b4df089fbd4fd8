"""Checkpoints: what a run needs to continue exactly, where it lives, and where a run starts.

`checkpoints/last.pt` of a run holds its rows of the pack's learner and replay, its reward-model
env, its simulator env and RNG streams, its counters and the byte lengths of its CSVs, so a run
resumes to the numbers of an uninterrupted one, in any pack. Every read of a checkpoint goes
through `load_checkpoint`. Checkpoints are plain data read with `weights_only=True`
(train/safe_io.py); each one also writes the run's small `policy.pt` (train/policy.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from warehouse_marl.train import safe_io
from warehouse_marl.train.bookkeeping import Counters, RunLog
from warehouse_marl.train.build import Pack
from warehouse_marl.train.policy import save_policy
from warehouse_marl.train.results import ResultsError, atomic_write_json

# keys that may change between a run and its resumption without changing its numbers
VOLATILE_KEYS = (
    "train.progress",
    "pack",
    "resume",
    "sweep",
    "train.torch_threads",
    "train.tensorboard",
)


def checkpoint_path(run_dir: Path) -> Path:
    return Path(run_dir) / "checkpoints" / "last.pt"


def load_checkpoint(path: Path) -> dict[str, Any]:
    """A checkpoint file as a dict; an unreadable one is a one-line `ResultsError`."""
    try:
        ckpt = safe_io.load(path)
        int(ckpt["step"])
    except safe_io.UnsafeFileError:
        raise  # holds more than plain data: refused, nothing in it was run
    except Exception as e:  # any unreadable checkpoint is a user-facing error, not a traceback
        raise ResultsError(
            f"checkpoint {path} is corrupt ({type(e).__name__}); delete it to restart the run"
        ) from None
    return ckpt


def save_checkpoint(
    pack: Pack, run: RunLog, counters: Counters, step: int, done: bool
) -> dict[str, Any]:
    """Write run `run.r`'s checkpoint and summary.json (each atomically); returns the state."""
    r = run.r
    model, j = pack.rewards.locate(r)
    summary = run.summary("done" if done else "running", step)
    state = {
        "step": step,
        "done": done,
        "episode": run.episode,
        "wall_s": run.wall_s,
        "learner": pack.learner.state_dict(runs=[r]),
        "replay": pack.replay.state_dict(runs=[r]),
        "reward": model.env_state_dict(j),
        "env": pack.sim.state_dict(r),
        "env_rng": pack.sim.get_rng_state()[r],
        "act_rng": pack.act_rngs[r].bit_generator.state,
        "replay_rng": pack.replay_rngs[r].bit_generator.state,
        "csv_bytes": run.csv_bytes(),
        "summary": summary,
        **counters.state(r),
    }
    save_policy(run.run_dir, run.cfg, step, state["learner"], state["reward"])
    safe_io.save(checkpoint_path(run.run_dir), state)
    atomic_write_json(run.run_dir / "summary.json", summary)
    return state


def restore_checkpoint(pack: Pack, run: RunLog, counters: Counters, ckpt: dict[str, Any]) -> None:
    """Put a checkpoint's state into run `run.r` of the pack (possibly another row than before)."""
    r = run.r
    model, j = pack.rewards.locate(r)
    try:
        pack.learner.load_state_dict(ckpt["learner"], runs=[r])
        pack.replay.load_state_dict(ckpt["replay"], runs=[r])
        model.load_env_state_dict(j, ckpt["reward"])
        pack.sim.load_state_dict(ckpt["env"], r)
        rng_state = pack.sim.get_rng_state()
        rng_state[r] = ckpt["env_rng"]
        pack.sim.set_rng_state(rng_state)
        pack.act_rngs[r].bit_generator.state = ckpt["act_rng"]
        pack.replay_rngs[r].bit_generator.state = ckpt["replay_rng"]
        counters.load(r, ckpt)
        run.episode = int(ckpt["episode"])
        run.wall_s = float(ckpt["wall_s"])
    except (KeyError, ValueError, RuntimeError, TypeError) as e:
        raise ResultsError(
            f"checkpoint of {run.run_dir} does not fit this run ({type(e).__name__}: {e});"
            " delete checkpoints/last.pt to restart it"
        ) from None


def _comparable(cfg: DictConfig) -> dict:
    c = OmegaConf.to_container(cfg, resolve=True)
    for k in VOLATILE_KEYS:
        head, _, tail = k.partition(".")
        if tail:
            c.get(head, {}).pop(tail, None)
        else:
            c.pop(head, None)
    return c


def resume_point(cfg: DictConfig, run_dir: Path) -> tuple[int, dict | None]:
    """Where a run starts: 0, its checkpoint's step, or -1 when it already finished."""
    ckpt_path = checkpoint_path(run_dir)
    cfg_path = run_dir / "config.yaml"
    if not cfg_path.exists():
        return 0, None
    old = OmegaConf.load(cfg_path)
    if _comparable(old) != _comparable(cfg):
        raise ResultsError(
            f"{run_dir} holds a run with a different config; use another name="
            " (results/<name>) or remove that directory"
        )
    if not cfg.resume:
        raise ResultsError(f"{run_dir} exists and resume=false: remove it or use another name=")
    if not ckpt_path.exists():
        return 0, None
    ckpt = load_checkpoint(ckpt_path)
    step = int(ckpt["step"])
    if step >= int(cfg.train.total_steps) and ckpt.get("done"):
        return -1, ckpt
    return step, ckpt
