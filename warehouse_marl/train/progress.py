"""Progress of a pack while it trains: a tqdm bar on a terminal."""

from __future__ import annotations

from typing import Any


class Progress:
    """`update(n)` after each pack step, `episodes(...)` when episodes end, `close()` at the end."""

    def __init__(self, total: int, initial: int, desc: str, enabled: bool):
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            # disable=None: tqdm stays quiet when stderr is not a TTY (CI logs, launcher jobs)
            self.bar = tqdm(
                total=total,
                initial=initial,
                unit="step",
                unit_scale=True,
                desc=desc,
                disable=None,
                smoothing=0.05,
            )

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def episodes(self, episodes: int, deliveries: float) -> None:
        if self.bar is not None:
            self.bar.set_postfix(episodes=episodes, deliveries=f"{deliveries:.2f}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
