"""The progress bar (tqdm underneath) shows what it always showed: the bar,
the simulated seconds or the count, the rate and the ETA, averaged over the
caller's wall time; it draws nothing until asked and redraws at most every
interval."""
import io

import pytest

from bikesim.loop.progress import Progress


def _lines(text):
    """What the terminal showed, one entry per redraw."""
    return [part.rstrip() for part in text.split("\r") if part.strip()]


def test_a_run_shows_bar_time_speed_and_eta():
    buf = io.StringIO()
    p = Progress(buf, interval=0.0, width=20)
    p.update(15.0, 60.0, 0.1)
    last = _lines(buf.getvalue())[-1]
    assert last.startswith("[" + "#" * 5 + " " * 15 + "]")     # a quarter of 20
    assert "15.00 / 60.00 s" in last and "150x real time" in last
    assert "ETA    0.3 s" in last                                # 45 s at 150x


def test_the_speed_and_eta_are_averages_over_the_callers_wall_time():
    buf = io.StringIO()
    p = Progress(buf, interval=0.0)
    p.update(10.0, 40.0, 1.0)
    p.update(20.0, 40.0, 4.0)          # 5x on average (not 10/3 s, the last stretch)
    last = _lines(buf.getvalue())[-1]
    assert " 5x real time" in last and "ETA    4.0 s" in last


def test_before_anything_is_done_the_eta_is_unknown():
    buf = io.StringIO()
    Progress(buf, interval=0.0).update(0.0, 60.0, 0.5)
    assert "ETA    inf s" in buf.getvalue()


def test_a_count_shows_rate_and_eta_and_draws_the_last_one():
    buf = io.StringIO()
    p = Progress(buf, interval=1e9)     # throttled: only the first and the last
    p.count(1000, 4000, 4.0, "bicycles")
    p.count(2000, 4000, 8.0, "bicycles")
    p.count(4000, 4000, 16.0, "bicycles")
    p.close()
    shown = _lines(buf.getvalue())
    assert "2,000 / 4,000" not in buf.getvalue()
    assert "1,000 / 4,000 bicycles" in shown[0] and "250/s" in shown[0]
    assert "ETA     12 s" in shown[0]
    assert "4,000 / 4,000 bicycles" in shown[-1] and "ETA      0 s" in shown[-1]
    assert buf.getvalue().endswith("\n")


def test_redraws_wait_for_the_interval_unless_forced():
    buf = io.StringIO()
    p = Progress(buf, interval=1e9)
    p.update(1.0, 10.0, 0.1)
    p.update(2.0, 10.0, 0.2)
    assert "2.00 / 10.00" not in buf.getvalue()
    p.update(3.0, 10.0, 0.3, force=True)
    assert "3.00 / 10.00" in _lines(buf.getvalue())[-1]


@pytest.mark.parametrize("used", [False, True])
def test_close_ends_the_line_only_when_a_bar_was_shown(used):
    buf = io.StringIO()
    p = Progress(buf)
    if used:
        p.update(1.0, 2.0, 0.5)
    p.close()
    p.close()                           # twice is harmless
    assert buf.getvalue().count("\n") == (1 if used else 0)
    assert buf.getvalue() == "" or buf.getvalue().startswith("\r[")
