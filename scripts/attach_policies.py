"""Give committed runs whose checkpoints were never kept their policy.pt, from a verified re-run.

    wmarl reproduce --jobs 2 --name paper-rerun sweep.pack_size=10   # the same grid, again
    python scripts/attach_policies.py results/paper-rerun results/paper

For every run of DST, the run of the same name in SRC must have trained the same thing: the same
seed and run name and a byte-identical episodes.csv (every episode's returns, deliveries, loss and
mean Q, to 6 significant digits). Only then is SRC's policy.pt copied into DST, which gains that one
new file; nothing of DST is rewritten. A run that differs, or a policy.pt already in DST, stops
the script before anything is copied.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__)
        return 2
    src, dst = Path(argv[0]), Path(argv[1])
    runs = sorted(d for d in dst.iterdir() if (d / "episodes.csv").exists())
    if not runs:
        print(f"attach_policies: no runs under {dst}", file=sys.stderr)
        return 2
    for d in runs:
        s = src / d.name
        if (d / "policy.pt").exists():
            print(f"attach_policies: {d}/policy.pt exists already", file=sys.stderr)
            return 2
        if not (s / "policy.pt").exists():
            print(f"attach_policies: {s} has no policy.pt", file=sys.stderr)
            return 2
        if (s / "episodes.csv").read_bytes() != (d / "episodes.csv").read_bytes():
            print(f"attach_policies: {s}/episodes.csv differs from {d}'s", file=sys.stderr)
            return 2
    for d in runs:
        shutil.copy2(src / d.name / "policy.pt", d / "policy.pt")
        print(f"{d}/policy.pt <- {src / d.name}/policy.pt (episodes.csv identical)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
