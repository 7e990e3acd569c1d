"""Progress on stderr: a tqdm bar per stage, one stage at a time."""

from __future__ import annotations

import sys

__all__ = ["TqdmProgress"]


class TqdmProgress:
    """A ``progress(label, done, total)`` callback drawing one tqdm bar per label on stderr."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self.bars: dict[str, object] = {}

    def __call__(self, label: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        from tqdm import tqdm

        bar = self.bars.get(label)
        if bar is None:
            # One bar at a time: finish the others (an optimiser that stopped early has finished).
            self.close()
            bar = tqdm(
                total=total or None, desc=f"{label:>18}", unit="it", file=sys.stderr, leave=True, dynamic_ncols=True
            )
            self.bars[label] = bar
        bar.update(done - bar.n)  # type: ignore[attr-defined]

    def close(self) -> None:
        for bar in self.bars.values():
            if bar.total:  # type: ignore[attr-defined]
                bar.update(bar.total - bar.n)  # type: ignore[attr-defined]  # an early stop is a finish
            bar.close()  # type: ignore[attr-defined]
        self.bars.clear()
