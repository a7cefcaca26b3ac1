"""The configured initial state checked before a run starts: a state the
bicycle cannot be in is the user's mistake (exit 2, naming the key), not a
run that fails a few milliseconds in.

Three ways a state can be impossible: the steer angle beyond the steer
stop (its spring would throw a wheel off the ground at t = 0), a lean and
steer with no contact solution (a wheel below the ground), and a state in
which a wheel would be lifted at once (a negative normal force at t = 0,
from a violent initial rate, say).
"""

from __future__ import annotations

import math

from bikesim.loop.config import ConfigError
from bikesim.physics import core
from bikesim.physics.model import Inputs, SolveError

# the initial keys, in the order a message names them, with their units
KEYS = (("speed", "m/s"), ("lean", "rad"), ("steer", "rad"), ("lean_rate", "rad/s"),
        ("steer_rate", "rad/s"))


def _named(c: dict, keys) -> str:
    return ", ".join(f"initial.{k} = {c[k]:g} {unit}" for k, unit in KEYS
                     if k in keys) or "the initial state"


def check_initial_state(model, cfg: dict) -> None:
    """ConfigError if the configuration's [initial] state is outside the
    steer stop, has no contact solution, or lifts a wheel at t = 0.

    Parameters
    ----------
    model : bikesim.physics.model.Model
        The bicycle the run is on (its steer stop angle, rad).
    cfg : dict
        The configuration in force (``bikesim.loop.config.load``).
    """
    c = cfg["initial"]
    stop = model.params.steer_stop.angle
    if abs(c["steer"]) > stop:
        raise ConfigError(f"initial.steer = {c['steer']:g} rad is beyond the steer stop "
                          f"at {math.degrees(stop):.0f} degrees ({stop:.3f} rad)")
    try:
        state = model.state(speed=c["speed"], lean=c["lean"], steer=c["steer"],
                            yaw=c["heading"], x=c["x"], y=c["y"],
                            lean_rate=c["lean_rate"], steer_rate=c["steer_rate"])
    except SolveError:
        raise ConfigError(f"{_named(c, ('lean', 'steer'))}: no contact solution (a "
                          "wheel would be below the ground)") from None
    try:
        _, out, _, _ = model.evaluate(state, Inputs(steer_mode=cfg["modes"]["steer"],
                                                    speed_mode=cfg["modes"]["speed"]))
    except SolveError as e:
        raise ConfigError(f"{_named(c, dict(KEYS))}: the initial state cannot be "
                          f"solved ({e})") from None
    for wheel, index in (("rear", core.OUT_REAR_NORMAL), ("front", core.OUT_FRONT_NORMAL)):
        if out[index] < 0:
            moving = [k for k, _ in KEYS if c[k] != 0.0]
            raise ConfigError(f"{_named(c, moving)}: the {wheel} wheel is lifted at t = 0 "
                              f"(its normal force would be {out[index]:.1f} N): "
                              "start from a gentler state")
