"""Real-time pacing with a fake clock: no sleeps."""
import pytest

from bikesim.loop import config
from bikesim.loop.engine import Engine, Pacer, ZeroSource
from bikesim.physics.model import Model


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_accumulator_runs_whole_steps_and_keeps_the_remainder():
    clock = FakeClock()
    p = Pacer(0.001, clock)
    assert p.frame() == 0                 # first call starts the clock
    clock.now += 0.0165                   # a 60 Hz frame
    assert p.frame() == 16
    assert p.alpha == pytest.approx(0.5)
    clock.now += 0.0165
    assert p.frame() == 17                # the half step carried over
    assert p.alpha == pytest.approx(0.0, abs=1e-6)


def test_late_frame_catches_up_within_a_bound_and_counts_dropped_time():
    clock = FakeClock()
    p = Pacer(0.001, clock, max_catch_up=0.25)
    p.frame()
    clock.now += 0.1
    assert p.frame() == 100               # late, but caught up fully
    clock.now += 2.0                      # the machine stalled
    assert p.frame() == 250
    assert p.dropped_time == pytest.approx(1.75)
    clock.now += 0.01
    assert p.frame() == 10                # and then on as normal


def test_time_scale_and_pause():
    clock = FakeClock()
    p = Pacer(0.001, clock)
    p.frame()
    p.set_time_scale(0.1)
    clock.now += 0.1
    assert p.frame() == 10                # slow motion
    p.set_time_scale(10.0)
    clock.now += 0.01
    assert p.frame() == 100               # fast
    p.paused = True
    clock.now += 1.0
    assert p.frame() == 0
    p.paused = False
    p.set_time_scale(1.0)
    clock.now += 0.001
    assert p.frame() == 1                 # the paused second is not owed
    with pytest.raises(ValueError):
        p.set_time_scale(20.0)


def test_engine_paced_run_follows_the_fake_clock():
    clock = FakeClock()
    slept = []

    def sleep(s):
        slept.append(s)
        clock.now += 0.02                 # each frame takes 20 ms

    cfg = config.load(sets=["run.time_scale=2.0"])
    eng = Engine(Model(), cfg, ZeroSource())
    r = eng.run(1.0, realtime=True, clock=clock, sleep=sleep)
    assert r.sim_time == pytest.approx(1.0)
    # at twice real time, one simulated second takes half a (fake) second
    assert r.wall_time == pytest.approx(0.5, abs=0.021)
    assert r.dropped_time == 0.0
    assert len(slept) == pytest.approx(25, abs=1)


def test_engine_time_scale_control_reaches_the_pacer():
    clock = FakeClock()
    cfg = config.load()
    eng = Engine(Model(), cfg, ZeroSource())
    calls = []

    def sleep(s):
        if len(calls) == 5:
            eng.set_time_scale(0.1)      # slow motion mid-run
        calls.append(eng.steps)
        clock.now += 0.01

    eng.run(0.1, realtime=True, clock=clock, sleep=sleep)
    steps_per_frame = [b - a for a, b in zip(calls, calls[1:])]
    assert steps_per_frame[1] == 10       # 10 ms of real time, 1 kHz
    assert steps_per_frame[-1] == 1       # a tenth of that in slow motion
    with pytest.raises(ValueError):
        eng.set_time_scale(0.01)


def test_progress_bar_shows_time_speedup_and_eta():
    import io

    from bikesim.loop.progress import Progress
    buf = io.StringIO()
    p = Progress(buf, interval=0.0)
    p.update(15.0, 60.0, 0.1)
    p.close()
    text = buf.getvalue()
    assert "15.00 / 60.00 s" in text
    assert "150x real time" in text
    assert "ETA    0.3 s" in text
