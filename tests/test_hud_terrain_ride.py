"""What a rider sees on a terrain course's HUD, from a window ride with the
pedal on a pad axis and the brakes down the rolling hills' descent:

* the grade: a scored course's HUD had lost it (the score's fields replaced
  the surface instead of joining it), so a ride on hill_climb showed power
  and speed but no grade;
* the power: it was the drive torque less the rear brake's times the
  wheel's rate, so braking down a 10 % hill at 9.5 m/s read "power -1915
  W"; it is the power pedalled (the drivetrain's share of the pedal's).

The window's info is built here from a fake ride (no window, no device):
RideView.info reads only the ride's state, outputs and course."""
from types import SimpleNamespace

import numpy as np
import pytest

from bikesim.loop import config
from bikesim.physics import core
from bikesim.physics.model import Inputs, Model
from bikesim.render.info import hud_info, readout_lines
from bikesim.render.view import RideView
from bikesim.world import course as world_course
from bikesim.world.score import Scorer


def outputs(model, start_speed, **inputs):
    st = model.state(speed=start_speed)
    u = Inputs(**inputs)
    _, out, _, _ = model.evaluate(st, u)
    return st.vector.copy(), out.copy(), u.as_array()


def test_braking_down_a_hill_shows_no_negative_pedalling_power():
    m = Model()
    y, out, u = outputs(m, 9.5, brake_rear=60.0)
    assert out[core.OUT_DRIVE_TORQUE] == pytest.approx(-60.0)     # the brake's
    info = hud_info(y, out, u, 0.0)
    assert info.power == pytest.approx(0.0, abs=1e-9)
    assert "power      0 W" in readout_lines(y, out, info)


@pytest.mark.parametrize("brake", [0.0, 40.0])
def test_the_pedalled_power_is_the_drivetrains_share_braked_or_not(brake):
    m = Model()
    eta = m.params.resistance.drivetrain_efficiency
    y, out, u = outputs(m, 6.0, drive_power=250.0, brake_rear=brake)
    info = hud_info(y, out, u, 0.0)
    assert info.power == pytest.approx(eta * 250.0, rel=1e-12)


def test_imposed_speed_shows_the_power_it_takes():
    m = Model()
    y, out, u = outputs(m, 5.0, speed_mode="imposed", speed=5.0, brake_rear=30.0)
    info = hud_info(y, out, u, 0.0)
    assert info.power == pytest.approx(out[core.OUT_DRIVE_TORQUE] * y[core.REAR_WHEEL_RATE])


def fake_ride(model, course, y, out, u):
    """What RideView.info reads of a RideController, on a scored course."""
    cfg = config.load()
    scorer = Scorer(course, model)
    return SimpleNamespace(
        course=course, course_result=SimpleNamespace(lines=lambda: ("hill_climb 10 m",)),
        finish_text=None, latest=SimpleNamespace(out=out, inputs=u, fallen=False),
        engine=SimpleNamespace(t=1.0), cfg=cfg, warnings=lambda: [],
        pacer=SimpleNamespace(time_scale=1.0, paused=False), assist_text="off",
        stop_text=lambda: None, ff=None, scorer=scorer)


def test_a_scored_course_ride_shows_its_grade_power_and_progress():
    m, c = Model(), world_course.load("hill_climb")
    y, out, u = outputs(m, 5.0, drive_power=250.0)
    y[core.X] = 200.0                        # on the 6 % climb (40 m to 340 m)
    view = SimpleNamespace(ride=fake_ride(m, c, y, out, u),
                           camera=SimpleNamespace(mode="chase"))
    info = RideView.info(view, y)
    assert info.grade == pytest.approx(18.0 / 300.0, abs=1e-9)
    assert info.course_lines == ("hill_climb 10 m",) and info.minimap is not None
    lines = readout_lines(y, out, info)
    assert any("grade   6.0 %" in line for line in lines)
    assert np.isfinite(info.power) and info.power > 200
