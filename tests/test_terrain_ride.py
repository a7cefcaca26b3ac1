"""Riding the terrain courses: the model on a course's surface in the loop
(physics.ground), the rider's speed hold on grades, the lift-off event
over a bump, the logs' xi_rear, and check 6 of issue 22 (steady speed at
constant power on an incline against Martin et al. 1998)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bikesim.cli import main
from bikesim.loop.log import read_log
from bikesim.physics import layout
from bikesim.physics.ground import GroundModel, model_on
from bikesim.physics.model import Model
from bikesim.physics.parameters import ModelParameters
from bikesim.physics.resistance import martin_speed
from bikesim.physics.surface import flat, incline
from bikesim.world import course as world_course


def run_scored(tmp_path, *args):
    out, score = tmp_path / "log.csv", tmp_path / "score.json"
    code = main(["run", *args, "--out", str(out), "--score", str(score), "--no-progress"])
    return code, json.loads(score.read_text()), read_log(out)


def test_flat_ground_keeps_the_flat_model_and_a_surface_gets_the_terrain_one():
    assert type(model_on(None, "rk4", flat())) is Model
    assert type(model_on(None, "rk4", None)) is Model
    m = model_on(None, "rk4", incline(math.atan(0.06), 0.0))
    assert isinstance(m, GroundModel)
    s = m.state(speed=4.0)
    assert s.vector.shape == (layout.N_STATE + 1,)
    # the contact lies on the surface: pitch tilts the frame with the grade
    # (pitch positive nose up); the rear contact moves forward round the
    # rim by the grade's angle, under the centre along the surface normal
    assert s.vector[layout.PITCH] == pytest.approx(math.atan(0.06), abs=0.02)
    assert s.vector[-1] == pytest.approx(math.atan(0.06), rel=1e-9)


def test_a_ground_model_steps_with_the_integrator_asked():
    # physics.integrator = "ab4" on terrain is the terrain kernel's AB4 (RK4
    # until three past derivatives hold, as the flat core): the same ride as
    # RK4 to integration accuracy, but not the same numbers
    surface = incline(math.atan(0.06), 0.3)
    finals = {}
    for integrator in ("rk4", "ab4"):
        m = model_on(None, integrator, surface)
        state = m.state(speed=5.0, lean_rate=0.2)
        inputs = np.zeros((2000, layout.N_INPUT))
        _, _, done = m.simulate(state, inputs, 1e-3)
        assert done == 2000
        finals[integrator] = state.vector.copy()
    difference = np.max(np.abs(finals["rk4"] - finals["ab4"]))
    assert 0.0 < difference < 1e-5


def test_the_path_rider_climbs_the_hill_and_is_scored_by_time(tmp_path):
    code, r, log = run_scored(tmp_path, "--course", "hill_climb", "--rider", "path")
    assert code == 0 and r["finished"] and r["falls"] == 0
    c = world_course.load("hill_climb")
    # the speed hold feeds the grade forward: it holds the course's 4 m/s
    # up the 6 % (time within a few per cent of finish / speed)
    assert r["time_s"] == pytest.approx(c.finish / c.speed, rel=0.05)
    states = log.states()
    assert states.shape[1] == layout.N_STATE + 1          # xi_rear logged
    climbing = (log.columns["x"] > 60) & (log.columns["x"] < 320)
    assert np.all(np.abs(log.columns["speed"][climbing] - c.speed) < 0.2)
    # the drive on the climb carries m g sin(a) rR more than on the level
    b = ModelParameters().bicycle                    # the benchmark, the default bicycle
    level = log.columns["x"] < 30
    extra = (np.median(log.columns["drive_torque"][climbing])
             - np.median(log.columns["drive_torque"][level]))
    weight = (b.mR + b.mB + b.mH + b.mF) * b.g
    assert extra == pytest.approx(weight * math.sin(math.atan(0.06)) * b.rR, rel=0.05)


def test_the_rider_brakes_down_the_rolling_hills(tmp_path):
    code, r, log = run_scored(tmp_path, "--course", "rolling_hills", "--rider", "path")
    c = world_course.load("rolling_hills")
    # once round (the scorer's lap count on this closed road is another
    # matter: it says "not finished" after a lap)
    assert code == 0 and r["falls"] == 0
    assert log.columns["path_progress"][-1] > c.road.length
    assert np.max(log.columns["speed"]) < 1.1 * c.speed
    braking = log.columns["brake_front"] + log.columns["brake_rear"]
    assert np.max(braking) > 5.0


@pytest.mark.parametrize("speed, rate", [(3.0, 1000), (5.0, 1000), (8.0, 1000)])
def test_balance_stays_upright_over_the_speed_bumps(tmp_path, speed, rate):
    # From about 5.8 m/s the wheels go light over the crests (v^2 kappa > g:
    # the lift-off events below); the knife-edge contact is two-sided and
    # holds them, so here a lift-off does not end the ride as a fall
    code, r, log = run_scored(tmp_path, "--course", "speed_bumps", "--rider", "path",
                              "--speed", str(speed), "--set", "events.lift_off_time=1",
                              "--set", f"physics.rate={rate}",
                              "--duration", str(100.0 / speed + 3.0))   # past the finish
    assert code == 0 and r["finished"] and r["falls"] == 0
    assert np.max(np.abs(log.columns["lean"])) < 0.05
    ridden = log.columns["x"] < 100.0
    assert np.median(log.columns["speed"][ridden]) == pytest.approx(speed, rel=0.02)
    # the bicycle rode over the bumps: the normal force rose over them
    rear_normal = log.columns["rear_normal_force"]
    assert np.nanmax(rear_normal) > 1.1 * np.nanmedian(rear_normal)


def steady_speed_on(grade, power, resistance, seconds=1.0, dt=2e-3):
    """The steady speed of the ridden model at constant pedalling power
    (drive_power channel) straight up a constant grade, hands free and
    upright, from its rate of change near Martin's speed v_m: over a short
    run from v_m the speed changes at a = (F(v) / m_eff) with F the net
    force; the steady speed is where F = 0, v_m + a m_eff / (-dF/dv)
    (dF/dv from the power balance's slope at v_m, Martin's terms). Returns
    (the model's steady speed, v_m) in m/s."""
    params = ModelParameters(resistance=resistance)
    b = params.bicycle
    mass = b.mR + b.mB + b.mH + b.mF
    v_m = martin_speed(power, mass, resistance.CdA, resistance.Crr_rear, grade,
                       params.air_density, resistance.drivetrain_efficiency, b.g)
    model = model_on(params, "rk4", incline(math.atan(grade), 0.0))
    state = model.state(speed=v_m)
    n = int(round(seconds / dt))
    u = np.zeros((n, layout.N_INPUT))
    u[:, layout.IN_DRIVE_POWER] = power
    states, _, done = model.simulate(state, u, dt)
    assert done == n
    assert np.max(np.abs(states[:, layout.LEAN])) < 1e-9      # straight and upright
    v = states[:, layout.REAR_WHEEL_RATE] * b.rR
    t = dt * np.arange(n + 1)
    accel = np.polyfit(t, v, 1)[0]
    m_eff = mass + b.IRyy / b.rR ** 2 + b.IFyy / b.rF ** 2
    slope = (resistance.drivetrain_efficiency * power / v_m ** 2
             + params.air_density * resistance.CdA * v_m)         # -dF/dv (N s/m)
    return v_m + accel * m_eff / slope, v_m


@pytest.mark.parametrize("grade", [-0.03, 0.0, 0.03, 0.06])
def test_steady_speed_at_constant_power_matches_martin_on_grades(grade):
    from bikesim.physics.resistance import Resistance
    res = Resistance(CdA=0.4, Crr_front=0.004, Crr_rear=0.004)
    v, v_m = steady_speed_on(grade, 200.0, res)
    assert v == pytest.approx(v_m, rel=5e-3)


def test_coasting_down_the_hill_gathers_speed_and_the_brakes_slow_it(tmp_path):
    # down the hill_climb's 6 % from its top (a trace: coast 3 s, then the
    # rear brake's 30 N m, more than the grade's pull)
    trace = tmp_path / "coast_brake.csv"
    trace.write_text("time,brake_rear:hold\n0,0\n3,30\n6,30\n")
    out = tmp_path / "log.csv"
    code = main(["run", str(trace), "--course", "hill_climb", "--out", str(out),
                 "--set", "initial.x=300", "--set", f"initial.heading={math.pi}",
                 "--set", "initial.speed=4.5", "--no-progress"])
    assert code == 0
    log = read_log(out)
    t, v = log.times, log.columns["speed"]
    at = lambda s: v[np.argmin(np.abs(t - s))]  # noqa: E731
    assert at(2.9) > at(0.0) + 1.0            # about g sin(a) m / m_eff: 0.55 m/s^2
    assert at(5.9) < at(3.1) - 0.5


@pytest.mark.parametrize("speed, lifts", [(5.0, False), (8.0, True)])
def test_a_bump_taken_fast_lifts_the_wheel_and_the_lift_off_event_fires(tmp_path, speed,
                                                                         lifts):
    # the short 40 mm bump over 2 m: its crest's curvature 32 h / L^2 =
    # 0.32 1/m, the wheel centre's path (rF further out) about 0.29 1/m: the
    # wheel leaves the ground where v^2 kappa > g, about 5.8 m/s (7.0 and
    # 7.7 m/s on the other two)
    out = tmp_path / "log.csv"
    code = main(["run", "--course", "speed_bumps", "--rider", "path", "--speed", str(speed),
                 "--out", str(out), "--no-progress"])
    kinds = [kind for _, kind in read_log(out).events]
    assert ("lift_off" in kinds) == lifts, kinds
    # a lift-off longer than events.lift_off_time ends the ride as a fall (exit 1)
    assert code == (1 if lifts else 0)
