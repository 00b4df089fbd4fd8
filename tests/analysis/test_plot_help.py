"""`wmarl plot --help`, its argument errors and a missing directory answer without loading the
analysis's libraries."""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import contextlib, io, sys
from warehouse_marl.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = main({argv!r})
heavy = sorted(m for m in ("pandas", "matplotlib", "scipy", "torch") if m in sys.modules)
print(code, ",".join(heavy) or "-")
"""


@pytest.mark.parametrize(
    "argv, code",
    [
        (["plot", "--help"], 0),
        (["plot"], 2),
        (["plot", "results", "--bins", "0"], 2),
        (["plot", "/nonexistent/sweep"], 2),
        (["plot", "pyproject.toml"], 2),
    ],
)
def test_plot_help_and_argument_errors_load_no_heavy_library(argv, code):
    out = subprocess.run(
        [sys.executable, "-c", PROBE.format(argv=argv)], capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == [str(code), "-"], out
