"""Checkpoint files that load without running code: plain data only, read with `weights_only=True`.

`torch.load(..., weights_only=False)` unpickles anything, so opening a shared run directory could
execute code. Files written here hold only tensors, numbers, strings, bools, None, lists, tuples
and dicts (RNG states are such dicts already); numpy arrays are stored as tagged tensors
(`{"__ndarray__": tensor}`) and numpy scalars as Python numbers. `load` reads with
`weights_only=True`, so a file holding any other pickled object (a class, a callable) is refused
before anything in it runs, with one line naming the object.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch

from warehouse_marl.train.results import ResultsError, atomic_torch_save

NDARRAY_TAG = "__ndarray__"


class UnsafeFileError(ResultsError):
    """A file that holds pickled objects other than plain data: refused, never executed."""


def encode(obj: Any, where: str = "") -> Any:
    """`obj` with numpy arrays as tagged tensors and numpy scalars as Python numbers.

    Raises TypeError naming the path of anything that is not plain data.
    """
    if isinstance(obj, np.generic):  # before float: np.float64 is a float subclass
        if obj.dtype.kind not in "biuf":
            raise TypeError(f"{where or 'value'}: numpy {obj.dtype} scalar is not plain data")
        return obj.item()
    if obj is None or isinstance(obj, bool | int | float | str | torch.Tensor):
        return obj
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in "biufc":
            raise TypeError(f"{where or 'value'}: numpy array of {obj.dtype} is not plain data")
        return {NDARRAY_TAG: torch.from_numpy(np.ascontiguousarray(obj).copy())}
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str | int):
                raise TypeError(f"{where or 'value'}: dict key {k!r} is not a string or int")
            out[k] = encode(v, f"{where}.{k}" if where else str(k))
        return out
    if isinstance(obj, list | tuple):
        vals = [encode(v, f"{where}[{i}]") for i, v in enumerate(obj)]
        return vals if isinstance(obj, list) else tuple(vals)
    raise TypeError(f"{where or 'value'}: {type(obj).__name__} is not plain data")


def decode(obj: Any) -> Any:
    """Inverse of `encode`: tagged tensors back to numpy arrays (same dtype and shape)."""
    if isinstance(obj, dict):
        if len(obj) == 1 and NDARRAY_TAG in obj:
            return obj[NDARRAY_TAG].numpy()
        return {k: decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(decode(v) for v in obj)
    return obj


def save(path: Path, obj: Any) -> None:
    """Write `obj` (plain data, numpy allowed) atomically to `path` with `torch.save`."""
    atomic_torch_save(Path(path), encode(obj))


def load(path: Path) -> Any:
    """Read a file written by `save` with `weights_only=True`.

    Raises UnsafeFileError (nothing in the file is run) for a file holding other objects,
    ResultsError for a missing or unreadable one; both with a one-line message.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultsError(f"{path} does not exist")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        found = re.search(r"GLOBAL ([\w.]+)", str(e))
        if found:
            raise UnsafeFileError(
                f"refused to load {path}: it holds a pickled object ({found.group(1)}), not "
                "plain data; it could run code when unpickled, so it was not opened"
            ) from None
        raise ResultsError(f"{path} is unreadable or not plain data (UnpicklingError)") from None
    except Exception as e:  # truncated zip, not a torch file, ...
        raise ResultsError(f"{path} is unreadable ({type(e).__name__})") from None
    return decode(obj)
