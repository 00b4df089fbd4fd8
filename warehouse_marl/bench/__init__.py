"""`wmarl bench <env|train>`: throughput against a baseline measured side by side in one process."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    usage = "usage: wmarl bench env|train [options]  (wmarl bench env --help for the options)"
    if argv and argv[0] in ("-h", "--help"):
        print(f"{usage}\n\n{__doc__}")
        return 0
    if not argv or argv[0] not in ("env", "train"):
        print(usage, file=sys.stderr)
        return 2
    if argv[0] == "env":
        from warehouse_marl.bench.env import main as env_main

        return env_main(argv[1:])
    from warehouse_marl.bench.train import main as train_main

    return train_main(argv[1:])
