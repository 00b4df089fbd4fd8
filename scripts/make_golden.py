"""Regenerate tests/train/golden/: the CSVs of two fixed short runs (a pack of 2), current code.

Run only when a change is *meant* to change numbers (say so in the commit):
    python scripts/make_golden.py
tests/train/test_golden.py then checks that refactors leave these bytes unchanged.
"""

from __future__ import annotations

import importlib.util
import shutil
import tempfile
from pathlib import Path

_TEST = Path(__file__).resolve().parents[1] / "tests" / "train" / "test_golden.py"
_spec = importlib.util.spec_from_file_location("test_golden", _TEST)
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
GOLDEN_DIR, train_golden = _mod.GOLDEN_DIR, _mod.train_golden


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = train_golden(Path(tmp))
        GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
        for run, files in out.items():
            for name, text in files.items():
                (GOLDEN_DIR / f"{run}.{name}").write_text(text)
    print(f"wrote {sorted(p.name for p in GOLDEN_DIR.iterdir())}")
    shutil.rmtree(Path(tmp), ignore_errors=True)


if __name__ == "__main__":
    main()
