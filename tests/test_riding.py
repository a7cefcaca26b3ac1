"""Riding as a person would: key presses with a reaction time, on the
ride controller (no window: tests/test_render.py rides the window), paced
by a frame clock so that a minute's ride takes seconds. The assists keep
a novice up below the weave speed, the heading assist turns on command,
and raw keyboard steering is gentle enough that a tap does not throw the
bicycle over."""
import math
import pathlib

import numpy as np
import pytest

from bikesim.devices.keyboard import KeyboardSource

ROOT = pathlib.Path(__file__).resolve().parents[1]

RIDES = {
    # name: (speed, assist, policy, seconds)
    "balance_hands_off": (3.0, "balance", "hands_off", 60.0),
    "balance_tapping": (3.0, "balance", "random_taps", 60.0),
    "balance_correcting": (2.0, "balance", "correcting", 20.0),
    "heading_turn": (3.0, "heading", "turn", 12.0),
    "off_tap": (5.0, "off", "tap", 8.0),
}

def _ride(model, speed, assist, policy, seconds):
    """One ride on the ride controller (no window), paced by a frame clock."""
    import pygame

    import person as P
    from bikesim.loop import config
    from bikesim.ride import RideController
    clock = P.FrameClock()
    cfg = config.load(sets=[f"initial.speed={speed}", "initial.lean_rate=0.3"])
    ride = RideController(pygame, model, cfg, assist=assist, clock=clock)
    pol = {"hands_off": P.hands_off, "random_taps": P.random_taps(seed=3),
           "correcting": P.correcting(), "turn": P.hold("right", 1.0, math.pi / 2 / 0.5),
           "tap": P.hold("right", 3.0, 0.3)}[policy]
    person = P.Person(clock, pol, delay=0.2)
    ride.run(sim_seconds=seconds, each_frame=person, max_frames=int(seconds * 90))
    hist = person.history
    after_tap = [abs(lean) for t, lean, _ in hist if t >= 3.0]
    return dict(t=ride.engine.t, fell=person.fell, taps=person.taps,
                max_lean=math.degrees(person.max_lean),
                lean_after_tap=math.degrees(max(after_tap)) if after_tap else None,
                lean_at_tap=math.degrees(abs(next(lean for t, lean, _ in hist if t >= 3.0))),
                yaws=[math.degrees(yaw) for _, _, yaw in hist][::30],
                assist=ride.assist, stopped=ride.engine.stopped)


@pytest.fixture(scope="module")
def rides():
    """Each ride on the ride controller, in this process."""
    import sys
    sys.path.insert(0, str(ROOT / "tests"))
    from bikesim.physics.model import Model
    model = Model()
    return {name: _ride(model, *ride) for name, ride in RIDES.items()}


@pytest.mark.parametrize("name", ["balance_hands_off", "balance_tapping", "balance_correcting"])
def test_the_balance_assist_keeps_a_novice_up_below_the_weave_speed(rides, name):
    res = rides[name]
    assert res["assist"] == "balance"
    assert not res["fell"] and res["stopped"] is None
    assert res["t"] >= RIDES[name][3] - 1e-6
    if name != "balance_hands_off":
        assert res["taps"] >= 10          # the person did press keys


def test_the_heading_assist_turns_90_degrees_on_command_and_settles(rides):
    res = rides["heading_turn"]
    assert not res["fell"]
    yaws = np.array(res["yaws"])          # every half second
    assert abs(yaws[-1] - 90.0) < 3.0
    assert np.all(np.abs(yaws[-6:] - 90.0) < 3.0)     # settled for the last 3 s
    assert yaws.max() < 100.0             # no big overshoot


def test_a_tap_without_assist_at_5_m_s_leans_at_most_10_degrees(rides):
    res = rides["off_tap"]
    assert res["assist"] == "off" and not res["fell"]
    assert res["lean_after_tap"] - res["lean_at_tap"] <= 10.0
    assert res["lean_after_tap"] - res["lean_at_tap"] > 1.0   # the tap did something


def test_hands_free_without_assist_falls_at_3_m_s():
    """What the balance assist is for (the same ride without it falls)."""
    from bikesim.loop import config
    from bikesim.loop.engine import Engine, Listener
    from bikesim.physics.model import Model

    class Falls(Listener):
        fell = False

        def on_event(self, event):
            Falls.fell = Falls.fell or event.kind == "fall"
    cfg = config.load(sets=["initial.speed=3.0", "initial.lean_rate=0.3"])
    Engine(Model(), cfg, KeyboardSource(speed=3.0), [Falls()]).run(10.0)
    assert Falls.fell


def test_the_keyboard_torque_ramps_scales_with_speed_and_lets_go_fast():
    kb = KeyboardSource(speed=5.0)
    dt = 1e-3
    kb.held.add("right")
    held = kb.inputs(0.0, dt, 300)[:, 0]                  # 0.3 s held
    kb.held.clear()
    released = kb.inputs(0.3, dt, 300)[:, 0]
    assert held[-1] == pytest.approx(kb.TORQUE_RAMP * 0.3, rel=0.01)
    assert np.all(np.diff(held) > 0)
    gone = np.argmax(released == 0.0) * dt
    assert gone < 0.3 * kb.TORQUE_RAMP / kb.RELEASE_RAMP + 0.01
    slow = KeyboardSource(speed=2.5)
    slow.observe(2.5)
    slow.held.add("right")
    assert slow.inputs(0.0, dt, 300)[-1, 0] == pytest.approx(2 * held[-1], rel=0.01)


def test_in_angle_mode_the_bar_stops_when_the_key_is_let_go():
    kb = KeyboardSource(steer_mode="angle", speed=5.0)
    dt = 1e-3
    from bikesim.physics import core
    kb.held.add("right")
    u = kb.inputs(0.0, dt, 400)
    at_release = u[-1, core.IN_STEER_ANGLE]
    kb.held.clear()
    after = kb.inputs(0.4, dt, 400)[:, core.IN_STEER_ANGLE]
    assert at_release > 0.15
    # it arrives within a few hundredths of a radian, in a tenth of a second
    assert after[-1] - at_release < 0.03
    assert abs(after[100] - after[-1]) < 0.002
    assert after.max() <= after[-1] + 1e-9                 # no overshoot


def test_a_heading_assist_commands_the_heading_the_keys_turn():
    kb = KeyboardSource(speed=5.0, assist="heading", heading=0.2)
    kb.held.add("left")
    u = kb.inputs(0.0, 1e-3, 1000)
    targets = kb.targets(0.0, 1e-3, 1000)
    assert np.all(u[:, 0] == 0.0)                          # no torque of its own
    assert targets[-1, 0] == pytest.approx(0.2 - kb.TURN_RATE * 1.0)
    assert np.isnan(targets[:, 1:]).all()
    with pytest.raises(ValueError, match="assist 'auto'"):
        KeyboardSource(assist="auto")
