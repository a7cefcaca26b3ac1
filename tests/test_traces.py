"""Input traces: the shipped examples and their expected outcomes, the
interpolation, and every bad-trace error."""
import math
import pathlib

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop.trace import Trace, TraceError
from bikesim.physics import core

TRACES = pathlib.Path(__file__).resolve().parents[1] / "config" / "traces"


def run_trace(tmp_path, name, *extra):
    out = tmp_path / f"{name}.csv"
    rc = main(["run", str(TRACES / f"{name}.csv"), "--out", str(out),
               "--no-progress", *extra])
    # the log's "# set:" lines (its bicycle and settings) above the header
    log = np.genfromtxt([line for line in open(out) if not line.startswith("#")],
                        delimiter=",", names=True, dtype=None, encoding="utf-8")
    return rc, log


def test_every_shipped_trace_is_tested():
    assert sorted(p.stem for p in TRACES.glob("*.csv")) == [
        "coast_push", "countersteer", "crosswind_gusts", "lean_step", "slalom"]


def test_coast_push_recovers_hands_free(tmp_path):
    rc, log = run_trace(tmp_path, "coast_push")
    assert rc == 0
    t, lean = log["time"], log["lean"]
    assert t[-1] == pytest.approx(9.99)
    peak = np.abs(lean[(t > 1) & (t < 3)]).max()
    assert peak > math.radians(1.0)                     # the push leaned it
    assert np.abs(lean[t > 8]).max() < 0.1 * peak       # and it recovered
    assert abs(log["speed"][-1] - 5.0) < 0.05           # coasting, free speed
    assert np.all(log["speed_mode"] == 0)


def test_countersteer_first_turns_the_wrong_way(tmp_path):
    rc, log = run_trace(tmp_path, "countersteer")
    assert rc == 0
    t = log["time"]
    # imposed: the rear wheel turns at speed / rR (the contact speed also
    # carries rR x pitch rate)
    assert np.all(np.abs(log["rear_wheel_rate"] * 0.3 - 4.0) < 1e-12)
    pulse = (t > 0.5) & (t < 0.8)
    assert np.all(log["yaw_rate"][pulse] > 0)           # first to the right
    assert log["yaw"][-1] < -0.1                        # the turn: left
    assert log["y"][-1] < -1.0
    assert np.all(log["lean"][pulse] < 0)               # because it leans left


def test_imposed_steer_slalom_does_not_fall(tmp_path):
    rc, log = run_trace(tmp_path, "slalom")
    assert rc == 0 and "fall" not in "".join(log["events"].astype(str))
    trace = Trace.load(TRACES / "slalom.csv")
    steer, _ = trace.channels["steer_angle"]
    # the steer followed the trace exactly at its knots
    k = np.searchsorted(trace.times, log["time"])
    on_knot = np.isclose(trace.times[np.clip(k, 0, len(k) - 1)], log["time"])
    np.testing.assert_allclose(log["steer"][on_knot],
                               steer[k[on_knot]], atol=1e-12)
    assert np.all(log["steer_mode"] == 1)
    assert np.count_nonzero(np.diff(np.sign(log["steer"][log["time"] > 0.3]))) >= 2
    assert np.abs(log["lean"]).max() < math.radians(20)
    assert np.abs(log["steer_torque"]).max() > 0.1      # the torque it needs


def test_upper_body_lean_rolls_the_frame_the_other_way(tmp_path):
    rc, log = run_trace(tmp_path, "lean_step")
    assert rc == 0
    t = log["time"]
    leaning = (t > 0.55) & (t < 0.95)
    assert np.all(log["upper_lean"][leaning] > 0)
    assert np.all(log["lean"][leaning] < 0)             # roll opposite
    assert log["upper_lean"][-1] == pytest.approx(0.2)
    assert log["lean"][-1] > 0.05 and log["yaw"][-1] > 0.1  # then it turns right


def write(tmp_path, text, name="t.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, message", [
    ("", "empty trace"),
    ("# only a comment\n", "empty trace"),
    ("time,steer_torque\n", "empty trace: a header but no data rows"),
    ("t,steer_torque\n0,1\n", "t.csv:1: column 1 't': unknown channel"),
    ("steer_torque\n1\n", "t.csv:1: no 'time' column"),
    ("time,steer_torqe\n0,1\n", "t.csv:1: column 2 'steer_torqe': unknown channel"),
    ("time,steer_torque:spline\n0,1\n", "unknown interpolation 'spline'"),
    ("time,steer_torque\n0,1\n1,abc\n", "t.csv:3: column 'steer_torque': 'abc' is not a number"),
    ("time,steer_torque\n0,1\n1,nan\n", "t.csv:3: column 'steer_torque': nan: expected a finite number"),
    ("time,steer_torque\n0,1\n# c\n1,2\n1,3\n", "t.csv:5: column 'time': 1 is not after the previous time 1"),
    ("time,steer_torque\n0,1\n1\n", "t.csv:3: 1 fields, expected 2"),
    ("time,steer_mode\n0,wheel\n", "t.csv:2: column 'steer_mode': 'wheel': expected torque or angle"),
    ("time,brake_rear\n0,-5\n", "brake torque is a magnitude"),
])
def test_bad_trace_errors_name_file_line_and_column(tmp_path, text, message):
    p = write(tmp_path, text)
    with pytest.raises(TraceError, match=message):
        Trace.load(p)


def test_bad_trace_on_the_command_line_exits_2_without_traceback(tmp_path, capsys):
    p = write(tmp_path, "time,steer_torque\n0,1\n1,x\n")
    assert main(["run", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "t.csv:3" in err and "Traceback" not in err
    assert main(["run", str(tmp_path / "missing.csv"), "--out",
                 str(tmp_path / "o.csv")]) == 2


def test_interpolation_linear_hold_cubic(tmp_path):
    p = write(tmp_path, "time,steer_torque,lateral_force:hold,steer_angle:cubic,"
              "speed\n0,0,0,0,4\n1,2,10,0.1,6\n2,0,0,0,6\n")
    tr = Trace.load(p)
    u = tr.inputs(0.0, 0.25, 9)
    np.testing.assert_allclose(u[:, core.IN_STEER_TORQUE],
                               [0, .5, 1, 1.5, 2, 1.5, 1, .5, 0])
    np.testing.assert_allclose(u[:, core.IN_LATERAL_FORCE],
                               [0, 0, 0, 0, 10, 10, 10, 10, 0])
    # the cubic passes through its knots; its rate is the derivative
    assert u[4, core.IN_STEER_ANGLE] == pytest.approx(0.1)
    h = 1e-6
    a = tr.inputs(0.6 - h, h, 3)[:, core.IN_STEER_ANGLE]
    rate = tr.inputs(0.6, 1.0, 1)[0, core.IN_STEER_RATE]
    assert rate == pytest.approx((a[2] - a[0]) / (2 * h), rel=1e-6)
    accel = tr.inputs(0.6, 1.0, 1)[0, core.IN_STEER_ACCEL]
    assert accel == pytest.approx((a[2] - 2 * a[1] + a[0]) / h ** 2, rel=1e-3)
    # a steer_angle column means angle mode, a speed column imposed speed
    assert np.all(u[:, core.IN_STEER_MODE] == 1) and np.all(u[:, core.IN_SPEED_MODE] == 1)
    assert u[2, core.IN_SPEED_RATE] == pytest.approx(2.0)
    # after the end: the last values hold
    assert tr.inputs(5.0, 1.0, 1)[0, core.IN_SPEED] == 6.0


def test_mode_columns_switch_modes_inside_a_trace(tmp_path):
    p = write(tmp_path, "time,steer_mode,steer_angle\n0,torque,0\n1,angle,0.05\n2,angle,0.05\n")
    u = Trace.load(p).inputs(0.0, 0.5, 5)
    np.testing.assert_array_equal(u[:, core.IN_STEER_MODE], [0, 0, 1, 1, 1])


def test_trace_cones_are_read_and_bad_ones_named(tmp_path):
    tr = Trace.load(TRACES / "slalom.csv")
    assert len(tr.markers) == 4 and tr.markers[0] == (8.64, -0.66)
    p = write(tmp_path, "# cones: 1,2 3\ntime,steer_torque\n0,0\n")
    with pytest.raises(TraceError, match="t.csv:1: cone '3': expected x,y"):
        Trace.load(p)
