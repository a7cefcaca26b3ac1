"""Runs that end badly end cleanly: every event reaches the log, a wheel
pulled off the ground ends the ride as a fall, SIGTERM and SIGHUP keep the
log like Ctrl-C (also while a trace loads), numba finds a writable cache,
and a large trace loads in bounded memory with progress. (That the first
run compiles once, says so once and that info tells the truth is checked
on the suite's one cold compile: test_layout's fresh wheel install.)"""
import csv
import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop.trace import Trace

ROOT = pathlib.Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT), PYGAME_HIDE_SUPPORT_PROMPT="1",
           SDL_AUDIODRIVER="dummy")


def rows(path):
    with open(path) as f:      # past the "# set:" lines of a log
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def test_a_failed_solve_is_in_the_logs_events_column(tmp_path, capsys):
    # the bicycle tumbles at 3 m/s with every fall limit off, until the
    # contact constraints can no longer be solved
    trace = tmp_path / "push.csv"
    trace.write_text("time,lateral_force:hold\n0,0\n1,50\n1.2,0\n8,0\n")
    out = tmp_path / "log.csv"
    code = main(["run", str(trace), "--out", str(out), "--no-progress",
                 "--set", "initial.speed=3", "--set", "events.fall_lean=1.57",
                 "--set", "events.friction=10", "--set", "events.lift_off_time=1"])
    assert code == 1
    assert "solve_failed" in capsys.readouterr().err
    log = rows(out)
    assert log[-1]["events"] == "solve_failed"
    assert float(log[-1]["time"]) > float(log[-2]["time"])
    assert log[-1]["lean"] == ""              # no state invented for it


@pytest.mark.parametrize("channel, torque, wheel, what", [
    ("brake_front", 400, "rear", "over the bars"),
    ("drive_torque", 10000, "front", "a wheelie"),
])
def test_a_wheel_off_the_ground_for_20_ms_is_a_fall(tmp_path, capsys, channel, torque,
                                                    wheel, what):
    trace = tmp_path / "t.csv"
    trace.write_text(f"time,{channel}:hold\n0,0\n0.5,{torque}\n3,{torque}\n")
    out = tmp_path / "log.csv"
    code = main(["run", str(trace), "--out", str(out), "--no-progress",
                 "--set", "initial.speed=10"])
    assert code == 1
    printed = capsys.readouterr()
    assert what in printed.err and "fall" in printed.err
    log = rows(out)
    kinds = [(float(r["time"]), r["events"]) for r in log if r["events"]]
    lift = next(t for t, k in kinds if "lift_off" in k)
    fall = next(t for t, k in kinds if "fall" in k)
    assert fall - lift == pytest.approx(0.02, abs=1.5e-3)
    assert float(log[-1]["time"]) == pytest.approx(fall)
    normal = np.array([float(r[f"{wheel}_normal_force"]) for r in log])
    assert normal[-1] < 0                        # the wheel was off the ground


def test_the_lift_off_time_is_configurable(tmp_path, capsys):
    trace = tmp_path / "t.csv"
    trace.write_text("time,brake_front:hold\n0,0\n0.5,400\n3,400\n")
    out = tmp_path / "log.csv"
    main(["run", str(trace), "--out", str(out), "--no-progress", "--set",
          "initial.speed=10", "--set", "events.lift_off_time=0.1"])
    log = rows(out)
    kinds = [(float(r["time"]), r["events"]) for r in log if r["events"]]
    lift = next(t for t, k in kinds if "lift_off" in k)
    fall = next(t for t, k in kinds if "fall" in k)
    assert fall - lift == pytest.approx(0.1, abs=1.5e-3)


def _start_run(tmp_path, out, extra=()):
    trace = tmp_path / "long.csv"
    trace.write_text("time,lateral_force:hold\n0,0\n1,20\n1.2,0\n3600,0\n")
    err = open(tmp_path / "stderr.txt", "w+")
    proc = subprocess.Popen(
        [sys.executable, "-m", "bikesim", "run", str(trace), "--out", str(out),
         "--realtime", "--progress", *extra],
        stdout=subprocess.PIPE, stderr=err, text=True, env=ENV)
    return proc, err


def _simulated_so_far(err):
    """The simulated seconds the progress bar last showed (0 before it)."""
    err.seek(0)
    shown = re.findall(r"([0-9.]+) ?/ ?3600", err.read())
    return float(shown[-1]) if shown else 0.0


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_sigterm_and_sighup_keep_the_npz_log(tmp_path, sig, code):
    out = tmp_path / "run.npz"
    proc, err_file = _start_run(tmp_path, out)
    # imports, the model, then a second of riding: waited for on the
    # progress bar, not on the wall clock (a busy machine imports slowly)
    deadline = time.monotonic() + 300
    while _simulated_so_far(err_file) < 1.0 and proc.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.1)
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    err_file.seek(0)
    err = err_file.read()
    err_file.close()
    assert proc.returncode == code, err
    assert "interrupted" in err and signal.Signals(sig).name in err
    assert "Traceback" not in err
    log = np.load(out)
    assert len(log["time"]) > 10 and np.all(np.diff(log["time"]) > 0)


def _big_trace(path, rows_count):
    t = np.arange(rows_count) * 1e-3
    with open(path, "w") as f:
        f.write("time,steer_torque,lateral_force\n")
        np.savetxt(f, np.column_stack([t, 0.01 * np.sin(t), np.zeros_like(t)]),
                   fmt="%.6f", delimiter=",")


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_while_a_trace_loads_is_handled(tmp_path, sig, code):
    # the load's first progress report (after 65,536 lines) says "loading"
    # and waits there: the signal comes while the trace is half read, on
    # any machine, however fast or busy
    trace = tmp_path / "big.csv"
    _big_trace(trace, 100_000)
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; sys.argv[0] = 'bikesim'\n"
         "from bikesim.loop import trace as tr\n"
         "load = tr.Trace.load.__func__\n"
         "def held(done, total):\n"
         "    print('loading', flush=True)\n"
         "    time.sleep(120)\n"
         "def slow(cls, path, on_progress=None):\n"
         "    return load(cls, path, held)\n"
         "tr.Trace.load = classmethod(slow)\n"
         "from bikesim.cli import main\n"
         f"sys.exit(main(['run', {str(trace)!r}, '--out', {str(tmp_path / 'o.csv')!r}]))"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    if proc.stdout.readline().strip() != "loading":
        proc.kill()
        pytest.fail(f"the run ended before loading its trace: {proc.communicate()[1]}")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "interrupted" in err and "Traceback" not in err


def test_a_large_trace_loads_in_bounded_memory_with_progress(tmp_path):
    trace = tmp_path / "big.csv"
    _big_trace(trace, 1_000_000)
    size = trace.stat().st_size
    code = ("import resource, sys\n"
            "from bikesim.loop.trace import Trace\n"
            "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            "seen = []\n"
            f"t = Trace.load({str(trace)!r}, lambda d, n: seen.append((d, n)))\n"
            "after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            "print(len(t.times), (after - before) * 1024, len(seen), seen[-1][0] == seen[-1][1])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=ENV, timeout=300)
    assert r.returncode == 0, r.stderr
    n, grown, reports, finished = r.stdout.split()
    assert int(n) == 1_000_000
    assert int(grown) < 3 * size, f"peak grew {int(grown) / 1e6:.0f} MB for {size / 1e6:.0f} MB"
    assert int(reports) >= 10 and finished == "True"


def test_a_read_only_install_and_home_fall_back_to_a_writable_cache(tmp_path):
    # as root every folder is writable, so the read-only places are
    # simulated: os.access says no for the package's folders and the home
    package = ROOT
    home = tmp_path / "home"
    home.mkdir()
    code = ("import os, sys\n"
            "real = os.access\n"
            f"deny = ({str(package)!r}, {str(home)!r})\n"
            "os.access = lambda p, m, **k: False if (m & os.W_OK and "
            "str(p).startswith(deny)) else real(p, m, **k)\n"
            "from bikesim.physics import core\n"
            "from bikesim import jitcache\n"
            "print(jitcache.chosen)\n"
            "print(core.simulate.stats.cache_path)\n")
    env = {k: v for k, v in ENV.items() if k != "NUMBA_CACHE_DIR"}
    env.update(HOME=str(home), TMPDIR=str(tmp_path), XDG_CACHE_HOME="")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    chosen, used = r.stdout.split()
    assert chosen.startswith(str(tmp_path)) and used.startswith(chosen)


def test_no_writable_cache_at_all_says_what_to_do(tmp_path):
    code = ("import os, sys\n"
            "real = os.access\n"
            "os.access = lambda p, m, **k: False if m & os.W_OK else real(p, m, **k)\n"
            "from bikesim.cli import main\n"
            "sys.exit(main(['linear']))\n")
    env = {k: v for k, v in ENV.items() if k != "NUMBA_CACHE_DIR"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 2, r.stderr
    assert "NUMBA_CACHE_DIR" in r.stderr and "Traceback" not in r.stderr


def test_an_internal_error_shows_a_traceback_and_asks_for_a_report(monkeypatch, capsys):
    from bikesim.cli import tools

    def broken(args):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(tools, "cmd_info", broken)
    from bikesim.cli import build_parser
    parser = build_parser()
    args = parser.parse_args(["info"])
    assert args.func is broken
    code = main(["info"])
    err = capsys.readouterr().err
    assert code == 70 and "Traceback" in err and "ZeroDivisionError" in err
    assert "bug in bikesim" in err and "report" in err


def test_a_trace_progress_callback_reports_bytes(tmp_path):
    trace = tmp_path / "t.csv"
    _big_trace(trace, 200_000)
    seen = []
    Trace.load(trace, lambda done, total: seen.append((done, total)))
    assert seen[-1] == (trace.stat().st_size, trace.stat().st_size)
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))


PLUG_SOAK = r"""
import json, sys
sys.path.insert(0, "tests")
import pygame
pygame.init()
from person import FrameClock
from sdl_virtual import Virtual, sdl
from bikesim.loop import config
from bikesim.physics.model import Model
from bikesim.render.app import App
lib = sdl()
name = "Logitech G29 Driving Force Racing Wheel"
def plug():
    w = Virtual(lib, name, axes=6, buttons=24)
    for a in (2, 3):
        w.axis(a, 1.0)
    w.axis(0, 0.02)
    return w
# ten seconds on a frame clock (60 frames a second, however long a frame
# takes to draw): the wheel goes or comes back every 60 frames
clock = FrameClock()
state = {"wheel": plug(), "next": 1.0, "toggles": 0, "paused_seen": 0, "resumed_seen": 0}
pygame.event.pump()
app = App(Model(), config.load(sets=['modes.speed="imposed"', 'events.on_fall="reset"']),
          size=(320, 180), device="G29", clock=clock)
orig = app.frame
def each(app):
    clock.tick()
    if clock() >= state["next"] - 1e-9:
        state["next"] += 1.0
        state["toggles"] += 1
        if state["wheel"] is not None:
            state["wheel"].unplug()
            state["wheel"] = None
        else:
            state["wheel"] = plug()
def frame(dt):
    orig(dt)
    if app.device is not None:
        if app.device.paused:
            state["paused_seen"] += 1
        else:
            state["resumed_seen"] += 1
app.frame = frame
app.run(each_frame=each, max_frames=600)
print(json.dumps({"toggles": state["toggles"], "t": app.engine.t, "frames": app.frames,
                  "paused": state["paused_seen"], "riding": state["resumed_seen"]}))
"""


def test_ten_seconds_in_the_window_with_the_wheel_unplugged_every_second():
    import json
    env = dict(ENV, SDL_VIDEODRIVER="offscreen", SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS="1")
    r = subprocess.run([sys.executable, "-c", PLUG_SOAK], capture_output=True, text=True,
                       env=env, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["toggles"] >= 9
    # time stood still while unplugged and went on while plugged: about half
    assert 3.0 < res["t"] < 7.0, res
    assert res["paused"] > 10 and res["riding"] > 10


def test_a_long_ridden_and_logged_run_holds_its_memory(tmp_path):
    # 80 s: the figure eight (181 m, 36 s at 5 m/s) twice and a bit, its
    # end joined to its start twice; four readings, 20 s apart
    from bikesim.bench.loop import soak
    rows = soak(80.0, every=20.0, out=tmp_path, say=lambda text: None)
    assert len(rows) == 4 and rows[-1][0] == pytest.approx(80.0)
    # the Python heap after the first reading stays where it was
    assert rows[-1][3] - rows[0][3] < 0.5
    assert (tmp_path / "soak.csv").stat().st_size > 1e6
