"""Run directories: resolved config, tidy CSVs, summary and checkpoints, all written safely.

Two rules keep results whole when a run is killed at any instant:
- files that are rewritten (config, summary, checkpoint) go to a temporary file in the same
  directory, are fsync'd, then `os.replace`d over the old one, so a reader sees the old or the
  new file, never half of one;
- CSVs are append-only, one `write` per episode, and every checkpoint records their byte lengths.
  Resuming truncates each CSV back to the length recorded with the checkpoint, so rows written after
  it (which the resumed run will write again, identically) are neither lost nor duplicated.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import torch

EPISODE_COLUMNS = (
    "step",
    "episode",
    "agent",
    "shaped_return",
    "task_return",
    "deliveries",
    "completions",
    "length",
    "epsilon",
    "loss",
    "q_mean",
)
EVAL_COLUMNS = ("step", "agent", "task_return", "shaped_return", "deliveries", "episodes")


class ResultsError(RuntimeError):
    """A results directory that cannot be used (unwritable, corrupt checkpoint, config clash)."""


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def atomic_torch_save(path: Path, obj: Any) -> None:
    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(path, buf.getvalue())


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


class CsvLog:
    """An append-only CSV whose length can be recorded and restored (see module docstring)."""

    def __init__(self, path: Path, columns: tuple[str, ...]):
        self.path = path
        self.columns = columns
        self._f: io.TextIOWrapper | None = None

    def open(self, truncate_to: int | None) -> None:
        """Open for appending; `truncate_to`: byte length recorded by the checkpoint (None: new)."""
        header = ",".join(self.columns) + "\n"
        if truncate_to is None or not self.path.exists():
            atomic_write_text(self.path, header)
        else:
            size = self.path.stat().st_size
            if size < truncate_to:
                raise ResultsError(
                    f"{self.path} is shorter ({size} B) than its checkpoint says ({truncate_to} B)"
                )
            with open(self.path, "r+b") as f:
                f.truncate(truncate_to)
        self._f = open(self.path, "a", encoding="utf-8", newline="")

    def write_rows(self, rows: list[tuple]) -> None:
        assert self._f is not None
        self._f.write("".join(",".join(_fmt(v) for v in row) + "\n" for row in rows))
        self._f.flush()

    def tell(self) -> int:
        assert self._f is not None
        self._f.flush()
        return self._f.tell()

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None


def check_writable(path: Path) -> None:
    """Fail early, with one line, when a results directory cannot be created or written."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write_probe"
        probe.write_text("ok")
        probe.unlink()
    except OSError as e:
        raise ResultsError(f"results directory {path} is not writable: {e.strerror or e}") from e
