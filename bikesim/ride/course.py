"""A course's result for the rider: the HUD's lines, and once the course
is over the banner's text, the result kept in the user's best results once
(bikesim.world.score.keep_best). A listener of the engine, after the
Scorer."""

from __future__ import annotations

from bikesim.loop.engine import Listener
from bikesim.world.score import best_of, keep_best


class CourseResult(Listener):
    """Watches a Scorer: when the course ends without a fall, keeps the
    result in the best results and says so; a reset starts it over.

    Parameters
    ----------
    scorer : bikesim.world.score.Scorer
        The course's scorer, a listener of the same engine placed before
        this one.
    folder : path, optional
        Where best.json is (None: the user's data folder).

    Attributes
    ----------
    best : float or None
        The best result on this course (s, or m for the farthest goal).
    finish_text : tuple of str or None
        (headline, details) for the banner once the course is over.
    """

    def __init__(self, scorer, folder=None):
        self.scorer = scorer
        self.folder = folder
        self.best = best_of(scorer.course.name, folder)
        self.finish_text = None

    def on_batch(self, batch):
        sc = self.scorer
        if sc.ended and self.finish_text is None and not sc.falls:
            self.finish_text = self._finish()

    def on_event(self, event):
        if event.kind == "reset":
            self.finish_text = None          # the scorer restarts on the reset

    def _finish(self):
        r = self.scorer.result()
        previous, new, message = keep_best(r, self.folder)
        if new:
            self.best = r["result"]
        head = self.scorer.summary().split(",")[0].upper()
        unit = r["result_unit"]
        tail = ("a new best!" if new and previous is not None else
                "your first result here" if new else
                f"best {previous:.2f} {unit}" if previous is not None else "")
        result = f"result {r['result']:.2f} {unit}" if r["result"] is not None else ""
        return head, "; ".join(filter(None, [tail, message, result, "R to ride again"]))

    def lines(self) -> list:
        """The HUD's course lines: gates, cones, time and the best."""
        c, r = self.scorer.course, self.scorer.result()
        gates = (f"gate {r['gates_passed'] + len(r['gates_missed'])}/{r['gates_total']}, "
                 f"missed {len(r['gates_missed'])}, " if c.gates else "")
        best = ("" if self.best is None else f"   best {self.best:.2f} {r['result_unit']}")
        return [f"{c.name}: {gates}cones {r['cones_hit']}", f"time {r['elapsed_s']:.1f} s{best}"]
