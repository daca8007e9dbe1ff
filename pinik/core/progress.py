"""A one-line progress bar on standard error (for the demo and long batches)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``[#####.....] 12/40 label`` redrawn in place; silent when disabled."""

    def __init__(self, total: int, enabled: bool = True, width: int = 24) -> None:
        self.total = max(int(total), 1)
        self.enabled = enabled
        self.width = width
        self.began = time.perf_counter()
        self.shown = -1.0

    def update(self, done: int, label: str = "") -> None:
        """Redraw the bar with ``done`` of the total finished."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if done < self.total and now - self.shown < 0.1:  # at most ten redraws a second
            return
        self.shown = now
        filled = int(self.width * done / self.total)
        rate = done / max(now - self.began, 1e-9)
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (self.width - filled)}] {done}/{self.total} "
            f"{label:<28} {rate:8.1f}/s"
        )
        if done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()
