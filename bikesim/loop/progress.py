"""A one-line progress bar for long headless runs (on stderr)."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, stream=None, interval=0.25, width=28):
        self.stream = stream or sys.stderr
        self.interval = interval
        self.width = width
        self._last = -1e9
        self._shown = False

    def update(self, sim_time, total, wall, force=False):
        now = time.monotonic()
        if not force and now - self._last < self.interval:
            return
        self._last = now
        frac = min(1.0, sim_time / total) if total > 0 else 1.0
        speed = sim_time / wall if wall > 0 else float("inf")
        eta = (total - sim_time) / speed if speed > 0 else float("inf")
        bar = "#" * int(self.width * frac)
        self.stream.write(
            f"\r[{bar:<{self.width}}] {sim_time:8.2f} / {total:.2f} s  "
            f"{speed:7.0f}x real time  ETA {eta:6.1f} s ")
        self.stream.flush()
        self._shown = True

    def close(self):
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()
