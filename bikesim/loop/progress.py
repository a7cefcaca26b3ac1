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
        """Simulated seconds done of total, after wall seconds."""
        speed = sim_time / wall if wall > 0 else float("inf")
        eta = (total - sim_time) / speed if speed > 0 else float("inf")
        self.show(sim_time / total if total > 0 else 1.0,
                  f"{sim_time:8.2f} / {total:.2f} s  {speed:7.0f}x real time  "
                  f"ETA {eta:6.1f} s ", force)

    def count(self, done, total, wall, unit="items"):
        """done of total things (a sweep's bicycles) after wall seconds."""
        rate = done / wall if wall > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else float("inf")
        self.show(done / total if total > 0 else 1.0,
                  f"{done:>9,} / {total:,} {unit}  {rate:8,.0f}/s  ETA {eta:6.0f} s ",
                  done >= total)

    def show(self, frac, text, force=False):
        """The bar at frac (0 to 1) and text, at most every interval s."""
        now = time.monotonic()
        if not force and now - self._last < self.interval:
            return
        self._last = now
        bar = "#" * int(self.width * min(1.0, max(0.0, frac)))
        self.stream.write(f"\r[{bar:<{self.width}}] {text}")
        self.stream.flush()
        self._shown = True

    def close(self):
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()
