"""A one-line progress bar for long headless runs (on stderr), drawn by tqdm.

tqdm draws, throttles, clears and trims the line to the terminal; the
numbers on it are the caller's: the engine measures its own wall time, and
the rate and ETA are the average over the whole run so far (tqdm's default
would be a smoothed rate on tqdm's own clock). Whether a bar is shown at all
is the caller's choice (``bikesim run`` shows one on a terminal, or with
``--progress``).
"""

from __future__ import annotations

import math
import sys

from tqdm import tqdm

# [####      ]  15.00 / 60.00 s      150x real time  ETA    0.3 s
_TIME = ("[{bar:%d}] {n:8.2f} / {total:.2f} s  {speed:7.0f}x real time  "
         "ETA {eta:6.1f} s ")
# [####      ]     1,000 / 4,000 bicycles       250/s  ETA     12 s
_COUNT = ("[{bar:%d}] {n:>9,} / {total:,} {unit}  {speed:8,.0f}/s  "
          "ETA {eta:6.0f} s ")


class _Bar(tqdm):
    """tqdm on the caller's clock: ``wall`` (s) is the elapsed time."""

    monitor_interval = 0        # no monitor thread (sweeps fork workers)

    def __init__(self, *args, wall=0.0, **kwargs):
        self.wall = wall
        super().__init__(*args, **kwargs)

    @property
    def format_dict(self):
        d = super().format_dict
        n, total, wall = d["n"], d["total"] or 0, self.wall
        speed = n / wall if wall > 0 else (math.inf if n > 0 else 0.0)
        # when nothing is done yet the ETA is unknown (inf), as it always was
        d.update(elapsed=wall, rate=speed, speed=speed,
                 eta=(total - n) / speed if speed > 0 else math.inf)
        return d


class Progress:
    """A progress bar of a run (simulated seconds) or a count (bicycles).

    Parameters
    ----------
    stream : file-like, optional
        Where the bar is written; ``sys.stderr`` by default.
    interval : float, optional
        The least wall time between two redraws, s (``force`` overrides).
    width : int, optional
        The bar's width in characters.
    """

    def __init__(self, stream=None, interval=0.25, width=28):
        self.stream = stream or sys.stderr
        self.interval = interval
        self.width = width
        self._bar = None            # made at the first update: nothing shown before

    def update(self, sim_time, total, wall, force=False):
        """Show a run's progress.

        Parameters
        ----------
        sim_time : float
            Simulated time done, s.
        total : float
            Simulated time of the whole run, s.
        wall : float
            Wall time since the run began, s; the speed (times real time)
            and the ETA (s) are the averages over it.
        force : bool, optional
            Redraw even within ``interval`` of the last redraw.
        """
        self._show(_TIME, sim_time, total, wall, force, unit="s")

    def count(self, done, total, wall, unit="items"):
        """Show how many things (a sweep's bicycles) are done.

        Parameters
        ----------
        done, total : int
            Things done, and in all.
        wall : float
            Wall time since the work began, s; the rate (things per s) and
            the ETA (s) are the averages over it.
        unit : str, optional
            What the things are called, plural.
        """
        self._show(_COUNT, done, total, wall, done >= total, unit=unit)

    def _show(self, layout, n, total, wall, force, unit):
        bar = self._bar
        if bar is None:         # the first call draws at once, with its numbers
            self._bar = _Bar(initial=n, total=total, wall=wall, file=self.stream,
                             mininterval=self.interval, miniters=0, ascii=" #",
                             unit=unit, leave=True, bar_format=layout % self.width)
            return
        bar.total, bar.wall = total, wall
        if force:
            bar.n = n
            bar.refresh()
        else:
            bar.update(n - bar.n)        # tqdm throttles to mininterval

    def close(self):
        """End the line (if a bar was shown)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
