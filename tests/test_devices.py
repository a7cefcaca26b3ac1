"""Devices through SDL virtual joysticks (no hardware), and the IMU tilt
estimator on synthetic sensor data."""
import math
import os

import numpy as np
import pytest

os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from bikesim.devices import (  # noqa: E402
    AxisMap,
    DeviceSource,
    ProfileError,
    TiltEstimator,
    choose_profile,
    load_profile,
    shipped_profiles,
)
from bikesim.loop import config  # noqa: E402
from bikesim.loop.engine import Engine, Listener  # noqa: E402
from bikesim.physics import core  # noqa: E402
from bikesim.physics.model import Model  # noqa: E402


@pytest.fixture(scope="module")
def joy():
    import pygame
    # events need SDL's video subsystem: the dummy driver (no window) serves
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    pygame.display.init()
    pygame.joystick.init()
    from sdl_virtual import Virtual, sdl
    lib = sdl()
    return pygame, lambda *a, **k: Virtual(lib, *a, **k)


def attach(joy, name, axes=6, buttons=24):
    pygame, make = joy
    v = make(name, axes=axes, buttons=buttons)
    pygame.event.pump()
    return v, pygame.joystick.Joystick(v.index)


@pytest.mark.parametrize("device, profile", [
    ("Logitech G29 Driving Force Racing Wheel", "Logitech G29/G920"),
    ("Thrustmaster T300RS Racing wheel", "Thrustmaster T150/T300"),
    ("Xbox Wireless Controller", "Xbox controller"),
    ("Sony Interactive Entertainment Wireless Controller", "PlayStation controller"),
    ("Some Flight Stick", "generic joystick"),
])
def test_the_right_profile_is_chosen(joy, device, profile):
    v, js = attach(joy, device)
    try:
        assert choose_profile(js.get_name(), js.get_numaxes()).name == profile
    finally:
        v.unplug()


def test_axes_arrive_scaled_deadzoned_curved_filtered_and_pedals_rest_at_zero(joy):
    pygame, _ = joy
    v, js = attach(joy, "Xbox Wireless Controller")
    try:
        p = choose_profile(js.get_name(), js.get_numaxes())
        src = DeviceSource(js, p)
        v.axis(5, -1.0)                       # triggers released: at -1
        v.axis(2, -1.0)
        v.axis(0, 0.05)                       # inside the dead zone
        pygame.event.pump()
        src.poll(0.01)
        assert src.values["drive_power"] == 0.0 and src.values["brake_rear"] == 0.0
        assert src.values["steer_torque"] == 0.0
        v.axis(0, 0.5)
        v.axis(5, 1.0)                        # trigger fully pressed
        pygame.event.pump()
        for _ in range(200):                   # let the 15 Hz filter settle
            src.poll(0.01)
        m = p.axes["steer_torque"]
        x = (js.get_axis(0) - 0.08) / 0.92
        expected = 4.0 * ((1 - 0.4) * x + 0.4 * x ** 3)
        assert src.values["steer_torque"] == pytest.approx(expected, rel=1e-6)
        assert src.values["drive_power"] == pytest.approx(400.0, rel=1e-4)   # W
        # the filter: one poll after a step moves only part of the way
        v.axis(0, -0.5)
        pygame.event.pump()
        src.poll(0.01)
        a = 0.01 / (0.01 + 1 / (2 * math.pi * 15.0))
        assert src.values["steer_torque"] == pytest.approx(expected + a * (-2 * expected), rel=1e-6)
        u = src.inputs(0.0, 0.001, 3)
        assert np.all(u[:, core.IN_STEER_TORQUE] == src.values["steer_torque"])
        assert m.range == 4.0
    finally:
        v.unplug()


def test_buttons_trigger_actions(joy):
    pygame, _ = joy
    v, js = attach(joy, "Xbox Wireless Controller")
    try:
        fired = []
        src = DeviceSource(js, choose_profile(js.get_name(), 6),
                           actions={"pause": lambda: fired.append("pause"),
                                    "reset": lambda: fired.append("reset")})
        v.button(7, True)
        pygame.event.pump()
        src.poll(0.01)
        src.poll(0.01)                         # held: fires once
        v.button(7, False)
        v.button(6, True)
        pygame.event.pump()
        src.poll(0.01)
        assert fired == ["pause", "reset"]
    finally:
        v.unplug()


class Steps(Listener):
    def __init__(self):
        self.rows = []

    def on_batch(self, batch):
        k = batch.output_steps          # the steps that have outputs
        self.rows.append((batch.times[k].copy(), batch.states[k].copy(),
                          batch.outputs.copy(), batch.inputs[k].copy()))

    def get(self, i):
        return np.concatenate([r[i] for r in self.rows])


def ride(pygame, src, eng, frames, frame_steps=10, on_frame=None):
    for f in range(frames):
        if on_frame:
            on_frame(f)
        for ev in pygame.event.get():
            what = src.handle_event(ev, pygame)
            if what == "removed":
                eng.pause()
            elif what == "returned":
                eng.resume()
        src.poll(frame_steps * eng.dt)
        eng.advance(frame_steps)


def test_wheel_in_angle_mode_and_pad_in_torque_mode_reach_the_model(joy):
    pygame, _ = joy
    model = Model()
    # a wheel: the steer follows it, and the torque it takes is reported
    v, js = attach(joy, "Logitech G29 Driving Force Racing Wheel")
    try:
        src = DeviceSource(js, choose_profile(js.get_name(), 6))
        for a in (2, 3):
            v.axis(a, 1.0)                      # pedals released
        rec = Steps()
        eng = Engine(model, config.load(sets=['modes.speed="imposed"']), src, [rec])

        def turn(f):
            v.axis(0, 0.1 if f >= 20 else 0.0)  # 45 degrees of wheel
            pygame.event.pump()
        ride(pygame, src, eng, 80, on_frame=turn)
        steer, torque = rec.get(1)[:, core.STEER], rec.get(2)[:, core.OUT_STEER_TORQUE]
        assert steer[-1] == pytest.approx(0.1 * 0.6 * js.get_axis(0) / 0.1, rel=0.02)
        assert np.all(rec.get(3)[:, core.IN_STEER_MODE] == 1)
        assert np.abs(torque).max() > 0.5
    finally:
        v.unplug()
    # a pad: its stick gives steer torque, the bicycle steers freely
    v, js = attach(joy, "Xbox Wireless Controller")
    try:
        src = DeviceSource(js, choose_profile(js.get_name(), 6))
        v.axis(2, -1.0)
        v.axis(5, -1.0)
        rec = Steps()
        eng = Engine(model, config.load(), src, [rec])

        def push(f):
            v.axis(0, 0.6 if 10 <= f < 30 else 0.0)
            pygame.event.pump()
        ride(pygame, src, eng, 250, on_frame=push)
        assert np.all(rec.get(3)[:, core.IN_STEER_MODE] == 0)
        assert rec.get(2)[:, core.OUT_STEER_TORQUE].max() > 1.0
        assert rec.get(1)[-1, core.YAW] < -0.02       # countersteer: left turn
    finally:
        v.unplug()


def test_unplug_and_replug_mid_ride(joy, tmp_path):
    from bikesim.loop.log import CsvLog
    pygame, make = joy
    v, js = attach(joy, "Xbox Wireless Controller")
    src = DeviceSource(js, choose_profile(js.get_name(), 6))
    log = CsvLog(tmp_path / "ride.csv", 1000.0, 100.0)
    eng = Engine(Model(), config.load(), src, [log])
    state = {"v": v}

    def plug(f):
        if f == 20:
            state["v"].unplug()
        if f == 40:
            state["v"] = make("Xbox Wireless Controller", axes=6, buttons=24)
        pygame.event.pump()
    times = []

    def watch(f):
        plug(f)
        times.append((f, eng.t, src.paused, eng.paused))
    ride(pygame, src, eng, 60, on_frame=watch)
    state["v"].unplug()
    log.close()
    paused = [t for t in times if t[3]]
    assert paused and all(t[2] for t in paused)        # paused while unplugged
    assert src.message.endswith("back")                 # and it came back
    # the ride stood still while the device was away, then went on
    t_pause = [t[1] for t in times if 22 <= t[0] <= 38]
    assert max(t_pause) - min(t_pause) < 0.02
    assert times[-1][1] > max(t_pause) + 0.1 and not times[-1][3]
    rows = (tmp_path / "ride.csv").read_text().splitlines()
    assert len(rows) > 30 and len(set(r.count(",") for r in rows)) == 1


def test_input_latency_is_within_one_step_of_the_poll(joy):
    """Fake clock: frames every 10 ms; an axis change made just before a
    poll is in the very next physics step (latency 0 steps, under 1)."""
    pygame, _ = joy
    v, js = attach(joy, "Some Flight Stick")
    try:
        src = DeviceSource(js, choose_profile(js.get_name(), 6))
        rec = Steps()
        eng = Engine(Model(), config.load(), src, [rec])
        ride(pygame, src, eng, 5)
        v.axis(0, 0.8)
        pygame.event.pump()
        t_poll = eng.t
        ride(pygame, src, eng, 2)
        times, inputs = rec.get(0), rec.get(3)
        first = times[np.argmax(inputs[:, core.IN_STEER_TORQUE] > 0)]
        latency_steps = round((first - t_poll) / eng.dt)
        print(f"input latency: {latency_steps} physics steps after the poll")
        assert latency_steps < 1
    finally:
        v.unplug()


def test_profile_errors_name_file_and_key(tmp_path, joy):
    bad = tmp_path / "bad.toml"
    for text, message in (
            ("[axes.steer]\naxis = 0\nrange = 1\n", "axes.steer: unknown input"),
            ("[axes.steer_torque]\naxis = 0\n", "needs axis and range"),
            ("[axes.steer_torque]\naxis = 0\nrange = 1\ncurve = 'cubic'\n", "curve"),
            ("[axes.drive_torque]\naxis = 1\nrange = 1\nrest = 0\n", "rest"),
            ("[buttons]\nexplode = 1\n", "buttons.explode: unknown action"),
            ("[axes\n", "not valid TOML")):
        bad.write_text(text)
        with pytest.raises(ProfileError, match=message) as e:
            load_profile(bad)
        assert "bad.toml" in str(e.value)
    bad.write_text("[axes.steer_torque]\naxis = 7\nrange = 4.0\n")
    v, js = attach(joy, "Some Flight Stick", axes=3)
    try:
        with pytest.raises(ProfileError, match=r"bad.toml: axes.steer_torque.axis = 7: the device has 3 axes"):
            DeviceSource(js, load_profile(bad))
    finally:
        v.unplug()


def test_shipped_profiles_load():
    names = {p.name for p in shipped_profiles()}
    assert {"Logitech G29/G920", "Thrustmaster T150/T300", "Xbox controller",
            "PlayStation controller", "generic joystick"} <= names


def test_pedal_and_curve_shaping():
    pedal = AxisMap(axis=0, range=30.0, rest=-1.0)
    assert pedal.value(-1.0) == 0.0 and pedal.value(1.0) == 30.0
    assert pedal.value(0.0) == pytest.approx(15.0)
    inverted = AxisMap(axis=0, range=30.0, rest=1.0, invert=True)
    assert inverted.value(1.0) == 0.0 and inverted.value(-1.0) == 30.0


def test_tilt_estimator_recovers_the_lean_within_a_degree():
    """Synthetic IMU: the rider leans sinusoidally; accelerometer noise
    0.5 m/s^2, gyro noise 0.02 rad/s and a 0.05 rad/s gyro bias; the
    sensor is mounted upside-down sideways (direction calibrated)."""
    rng = np.random.default_rng(3)
    dt, g = 0.005, 9.81
    est = TiltEstimator()
    rest = 400
    est.calibrate_rest(0.05 + 0.02 * rng.standard_normal(rest),
                       0.5 * rng.standard_normal(rest), g + 0.5 * rng.standard_normal(rest))
    tilted = 0.3
    est.calibrate_direction(np.full(50, -g * math.sin(tilted)), np.full(50, g * math.cos(tilted)))
    assert est.sign == -1.0
    t = np.arange(0, 20, dt)
    lean = math.radians(12) * np.sin(2 * math.pi * 0.4 * t)
    rate = np.gradient(lean, dt)
    errs = []
    for k in range(len(t)):
        gyro = -(rate[k]) + 0.05 + 0.02 * rng.standard_normal()   # mounted reversed
        ay = -g * math.sin(lean[k]) + 0.5 * rng.standard_normal()
        az = g * math.cos(lean[k]) + 0.5 * rng.standard_normal()
        errs.append(est.update(gyro, ay, az, dt) - lean[k])
    errs = np.abs(np.array(errs)[int(2 / dt):])
    assert errs.max() < math.radians(1.0), math.degrees(errs.max())


APP_DEVICE_SCRIPT = r"""
import json, sys
sys.path.insert(0, "tests")
import pygame
pygame.init()
from sdl_virtual import Virtual, sdl
from bikesim.loop import config
from bikesim.physics import core
from bikesim.physics.model import Model
from bikesim.render.app import App
lib = sdl()
wheel = Virtual(lib, "Logitech G29 Driving Force Racing Wheel", axes=6, buttons=24)
for a in (2, 3):
    wheel.axis(a, 1.0)
pygame.event.pump()
# the held steer tips the bicycle over after about 1.1 s: reset and go on,
# so that a fall cannot stop the clock this test watches
import person as P
clock = P.FrameClock()          # every frame 1/60 s: the ride does not race the wall clock
app = App(Model(), config.load(sets=['modes.speed="imposed"', 'events.on_fall="reset"']),
          size=(320, 180), device="G29", force_feedback=True, clock=clock)
log = {}
state = {"wheel": wheel}
def script(frame):
    if frame == 10:
        state["wheel"].axis(0, 0.1)
    if frame == 60:
        log["steer_before_unplug"] = app.engine.state.steer
        log["torque"] = float(app.latest.out[core.OUT_STEER_TORQUE])
        state["wheel"].unplug()
    if frame == 70:
        log["paused"] = app.pacer.paused and app.device.paused
        log["t_paused"] = app.engine.t
        log["message"] = app.device.message
    if frame == 90:
        log["t_still"] = app.engine.t
        state["wheel"] = Virtual(lib, "Logitech G29 Driving Force Racing Wheel", axes=6, buttons=24)
        for a in (2, 3):
            state["wheel"].axis(a, 1.0)
        state["wheel"].axis(0, 0.1)
orig = app.frame
def frame(dt):
    script(app.frames)
    orig(dt)
app.frame = frame
app.run(max_frames=140, each_frame=lambda a: clock.tick())
log["resumed"] = not app.pacer.paused and not app.device.paused
log["t_end"] = app.engine.t
log["ff"] = app.ff is not None
print(json.dumps(log))
"""


def test_ride_in_the_app_with_a_wheel_unplugged_and_replugged():
    import json
    import pathlib
    import subprocess
    import sys
    root = pathlib.Path(__file__).resolve().parents[1]
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS="1", PYTHONPATH=str(root),
               PYGAME_HIDE_SUPPORT_PROMPT="1")
    r = subprocess.run([sys.executable, "-c", APP_DEVICE_SCRIPT], capture_output=True,
                       text=True, env=env, timeout=120, cwd=root)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["steer_before_unplug"] == pytest.approx(0.06, rel=0.05)  # followed the wheel
    assert abs(res["torque"]) > 0.01                   # the torque it takes, reported
    assert res["paused"] and "unplugged" in res["message"]
    assert res["t_still"] == pytest.approx(res["t_paused"], abs=0.02)  # stood still
    assert res["resumed"] and res["t_end"] > res["t_still"] + 0.1     # and went on
    assert res["ff"]


def test_calibrate_walks_through_and_writes_a_profile(joy, tmp_path, monkeypatch, capsys):
    from bikesim.cli import main
    pygame, _ = joy
    v, js = attach(joy, "Unknown Racing Wheel 3000", axes=4)
    try:
        # pedals rest at +1 on axes 2, 3; the wheel is axis 1, turning right = -1
        moves = {"centre": {1: 0.0, 2: 1.0, 3: 1.0}, "LEFT": {1: 1.0},
                 "RIGHT": {1: -1.0}, "THROTTLE": {1: 0.0, 2: -1.0},
                 "BRAKE": {2: 1.0, 3: -1.0}}

        def answer(prompt):
            key = next(k for k in moves if k in prompt)
            for a, x in moves[key].items():
                v.axis(a, x)
            pygame.event.pump()
            return ""
        monkeypatch.setattr("builtins.input", answer)
        out = tmp_path / "wheel.toml"
        assert main(["calibrate", "--device", "Unknown Racing", "--out", str(out)]) == 0
        p = load_profile(out)
        assert p.axes["steer_angle"].axis == 1 and p.axes["steer_angle"].invert
        assert p.axes["drive_power"].axis == 2 and p.axes["drive_power"].rest == 1.0
        assert p.axes["brake_rear"].axis == 3
        assert p.matches("Unknown Racing Wheel 3000")
        # the calibrated profile maps the device right: full right = +0.6 rad
        v.axis(1, -1.0)
        v.axis(2, 1.0)
        v.axis(3, 1.0)
        pygame.event.pump()
        src = DeviceSource(js, p)
        src.poll(0.01)
        assert src.values["steer_angle"] == pytest.approx(0.6, rel=0.03)
        assert src.values["drive_power"] == 0.0
    finally:
        v.unplug()


def test_devices_lists_what_is_connected(joy, capsys):
    from bikesim.cli import main
    v, js = attach(joy, "Logitech G29 Driving Force Racing Wheel")
    try:
        assert main(["devices"]) == 0
        out = capsys.readouterr().out
        assert "Logitech G29 Driving Force Racing Wheel" in out
        assert "profile Logitech G29/G920" in out and "6 axes" in out
        assert main(["devices", "--watch", "0.2", "--device", "G29"]) == 0
        assert "steer_angle=" in capsys.readouterr().out
    finally:
        v.unplug()


def test_wheel_and_imu_together(joy):
    """Several devices at once: the wheel steers, the IMU leans the rider."""
    from bikesim.devices import CombinedSource, ImuSource, SyntheticSensors
    pygame, _ = joy
    v, js = attach(joy, "Logitech G29 Driving Force Racing Wheel")
    try:
        wheel = DeviceSource(js, choose_profile(js.get_name(), 6))
        v.axis(2, 1.0)
        v.axis(3, 1.0)
        v.axis(0, 0.05)
        pygame.event.pump()
        g = 9.81
        lean = math.radians(8.0)
        n = 400
        sensors = SyntheticSensors(np.zeros(n), np.full(n, g * math.sin(lean)),
                                   np.full(n, g * math.cos(lean)))
        est = TiltEstimator(time_constant=0.1)
        est.calibrate_rest(np.zeros(10), np.zeros(10), np.full(10, g))
        both = CombinedSource([ImuSource(sensors, est), wheel])
        rec = Steps()
        eng = Engine(Model(), config.load(sets=['modes.speed="imposed"']), both, [rec])
        ride(pygame, both, eng, 80)    # before the steer-locked bicycle falls
        inputs = rec.get(3)
        assert inputs[-1, core.IN_UPPER_LEAN] == pytest.approx(lean, rel=0.05)
        assert np.all(inputs[:, core.IN_STEER_MODE] == 1)
        assert rec.get(1)[-1, core.STEER] == pytest.approx(0.6 * js.get_axis(0), rel=0.05)
    finally:
        v.unplug()


def test_force_feedback_sends_the_torque_as_rumble():
    from bikesim.devices import ForceFeedback
    from bikesim.devices.feedback import FeedbackSettings

    class FakePad:
        def __init__(self):
            self.calls = []

        def rumble(self, low, high, ms):
            self.calls.append((low, high, ms))
            return True
    pad = FakePad()
    ff = ForceFeedback(pad, FeedbackSettings(max_torque=5.0))
    assert ff.send(2.5) == 0.5 and pad.calls[-1][:2] == (0.5, 0.5)
    assert ff.send(-20.0) == 1.0

    class NoRumble:
        def rumble(self, *a):
            return False
    ff = ForceFeedback(NoRumble(), FeedbackSettings(max_torque=5.0))
    ff.send(1.0)
    assert not ff.ok and ff.send(1.0) == 0.2          # still reported for the HUD


def test_calibration_with_an_imu_stores_bias_zero_and_direction(joy, tmp_path):
    from bikesim.devices import Calibration, SyntheticSensors, write_profile
    pygame, _ = joy
    v, js = attach(joy, "Sony Interactive Entertainment Wireless Controller", axes=6)
    try:
        rng = np.random.default_rng(5)
        g, n = 9.81, 100
        # upright (mounted with a 3 degree offset and a gyro bias), then
        # tilted right, which this sensor reports as negative y
        up = SyntheticSensors(0.03 + 0.01 * rng.standard_normal(n),
                              g * math.sin(0.05) + 0.3 * rng.standard_normal(n),
                              g * math.cos(0.05) + 0.3 * rng.standard_normal(n))
        cal = Calibration(js, steer="torque", sensors=up)
        moves = [{0: 0.0}, {0: -1.0}, {0: 1.0}, {0: 0.0}, {}, None, None]
        for k, step in enumerate(cal.steps):
            if step[0] == "imu_tilted":
                cal.sensors = SyntheticSensors(np.zeros(n), np.full(n, -g * math.sin(0.4)),
                                               np.full(n, g * math.cos(0.4)))
            for a, x in (moves[k] or {}).items():
                v.axis(a, x)
            pygame.event.pump()
            cal.capture()
        p = cal.profile()
        assert p.imu["sign"] == -1.0 and p.imu["bias"] == pytest.approx(0.03, abs=0.005)
        assert p.imu["zero"] == pytest.approx(0.05, abs=0.01)
        assert "steer_torque" in p.axes and not p.axes["steer_torque"].invert
        out = tmp_path / "pad.toml"
        write_profile(out, p)
        again = load_profile(out)
        assert again.imu == p.imu and again.axes == p.axes
        est = TiltEstimator(calibration=again.imu)
        for _ in range(400):     # the rider leans 10 degrees right
            lean = est.update(0.03, g * math.sin(0.05 - math.radians(10)),
                              g * math.cos(0.05 - math.radians(10)), 0.01)
        assert math.degrees(lean) == pytest.approx(10.0, abs=0.2)
    finally:
        v.unplug()


def test_handlebar_torque_profile_reaches_the_model(joy, tmp_path):
    pygame, _ = joy
    prof = tmp_path / "bar.toml"
    prof.write_text("name = 'bar'\nmatch = ['Bar Sensor']\n[axes.handlebar_torque]\n"
                    "axis = 0\nrange = 8.0\n")
    v, js = attach(joy, "Bar Sensor", axes=2)
    try:
        src = DeviceSource(js, load_profile(prof))
        v.axis(0, 0.5)
        pygame.event.pump()
        rec = Steps()
        eng = Engine(Model(), config.load(), src, [rec])
        ride(pygame, src, eng, 10)
        assert np.all(rec.get(3)[:, core.IN_HANDLEBAR_TORQUE] == pytest.approx(4.0, rel=1e-3))
        assert rec.get(1)[-1, core.STEER] != 0.0          # it steers the bicycle
    finally:
        v.unplug()


def test_calibration_inside_the_ride(joy, tmp_path, monkeypatch):
    """K, then Enter at each step, on the ride controller (no window): the
    calibrated profile is written and ridden."""
    from bikesim.ride import RideController
    pygame, make = joy
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    w = make("Unknown Racing Wheel 3000", axes=4, buttons=8)
    try:
        for a, x in ((1, 0.0), (2, 1.0), (3, 1.0)):
            w.axis(a, x)
        pygame.event.pump()
        ride = RideController(pygame, Model(), config.load(), device="Unknown Racing")
        key = lambda k: pygame.event.Event(pygame.KEYDOWN, key=k, mod=0,  # noqa: E731
                                           unicode="", scancode=0)
        plan = {5: ("k", None), 8: ("enter", None), 11: ("enter", {1: 1.0}),
                14: ("enter", {1: -1.0}), 17: ("enter", {1: 0.0, 2: -1.0}),
                20: ("enter", {2: 1.0, 3: -1.0})}
        paused = {}

        def each(r):
            if r.frames in plan:
                what, moves = plan[r.frames]
                for a, x in (moves or {}).items():
                    w.axis(a, x)
                pygame.event.pump()
                r.post(key(pygame.K_k if what == "k" else pygame.K_RETURN))
            paused[r.frames] = r.pacer.paused
        ride.run(max_frames=30, each_frame=each)
        p = ride.device.profile
        steer = p.axes.get("steer_angle") or p.axes["steer_torque"]   # keeps its strategy
        assert steer.axis == 1 and steer.invert and p.axes["drive_power"].axis == 2
        assert ride.device_message.startswith("calibrated: ") and not ride.pacer.paused
        assert paused[7] and not paused[4]              # paused while it calibrated
        assert list((tmp_path / "bikesim" / "devices").glob("*.toml"))
    finally:
        w.unplug()


def test_hats_trigger_actions_and_a_joystick_imu_leans_the_rider(joy, tmp_path):
    from bikesim.devices import ImuSource, JoystickSensors
    pygame, make = joy
    prof = tmp_path / "imu.toml"
    prof.write_text("name = 'stick imu'\nmatch = ['Stick IMU']\n[hats]\ncamera = [0, 'up']\n"
                    "[imu_axes]\ngyro = 0\nacc_y = 1\nacc_z = 2\ngyro_range = 8.0\n"
                    "acc_range = 19.62\n")
    v = make("Stick IMU", axes=3, buttons=2, hats=1)
    pygame.event.pump()
    js = pygame.joystick.Joystick(v.index)
    try:
        p = load_profile(prof)
        fired = []
        src = DeviceSource(js, p, actions={"camera": lambda: fired.append("camera")})
        v.hat(0, 1)
        pygame.event.pump()
        src.poll(0.01)
        src.poll(0.01)
        v.hat(0, 0)
        pygame.event.pump()
        src.poll(0.01)
        assert fired == ["camera"]
        lean = math.radians(10)
        v.axis(0, 0.0)
        v.axis(1, 9.81 * math.sin(lean) / 19.62)
        v.axis(2, 9.81 * math.cos(lean) / 19.62)
        pygame.event.pump()
        est = TiltEstimator(time_constant=0.05)
        imu = ImuSource(JoystickSensors(js, p), est)
        for _ in range(100):
            imu.poll(0.01)
            u = imu.inputs(0.0, 0.001, 10)
        assert u[-1, core.IN_UPPER_LEAN] == pytest.approx(lean, abs=math.radians(0.2))
    finally:
        v.unplug()
    bad = tmp_path / "bad.toml"
    bad.write_text("[hats]\ncamera = [0, 'north']\n")
    with pytest.raises(ProfileError, match="bad.toml: hats.camera"):
        load_profile(bad)


def test_a_wheel_in_the_heading_assist_commands_the_turn(joy):
    """heading assist with a device: the wheel's angle turns the commanded
    heading (half a rad/s at full lock) and the controller steers there."""
    import math

    from bikesim.devices import CombinedSource, KeyboardSource
    from bikesim.rider.rider import assist
    pygame, _ = joy
    model = Model()
    v, js = attach(joy, "Logitech G29 Driving Force Racing Wheel")
    try:
        wheel = DeviceSource(js, choose_profile(js.get_name(), 6))
        for a in (2, 3):
            v.axis(a, 1.0)                      # pedals released
        kb = KeyboardSource(speed=4.0)
        src = CombinedSource([wheel, kb])
        for s in (wheel, kb):
            s.assist = "heading"
        cfg = config.load(sets=["initial.speed=4.0"])
        rec = Steps()
        eng = Engine(model, cfg, src, [rec], rider=assist(model, cfg, "heading"))
        lock = wheel.profile.axes["steer_angle"]

        def turn(f):                            # half lock for 2 s: 0.5 rad
            v.axis(0, 0.5 / (1.0 if not lock.invert else -1.0) if 10 <= f < 210 else 0.0)
            pygame.event.pump()
        ride(pygame, src, eng, 1000, on_frame=turn)
        yaw = rec.get(1)[:, core.YAW]
        assert np.all(rec.get(3)[:, core.IN_STEER_MODE] == 0)   # the controller steers
        assert yaw[-1] == pytest.approx(0.5 * wheel.TURN_RATE * 2.0, abs=math.radians(3))
    finally:
        v.unplug()
