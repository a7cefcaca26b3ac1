"""Writes tests/data/zero_resistance_reference.npz: trajectories of today's
(resistance-free) model, the reference of check 1 for the flat model
(tests/test_resistance.py: zero resistances give these trajectories).

Made with the code of the main branch before the resistances came in
(commit c315f84); run again only to make a new reference on purpose:

    PYTHONPATH=$PWD python tests/data/make_zero_resistance_reference.py
"""

import pathlib

import numpy as np

from bikesim.physics import core
from bikesim.physics.bicycles import load
from bikesim.physics.model import Inputs, Model

OUT = pathlib.Path(__file__).with_name("zero_resistance_reference.npz")
DT = 1e-3
STEPS = 3000
SAMPLE = 10


def inputs():
    """A ride that uses every load: a steer-torque pulse, a lateral push,
    pedalling, then both brakes."""
    u = np.tile(Inputs().as_array(), (STEPS, 1))
    t = DT * np.arange(STEPS)
    u[:, core.IN_STEER_TORQUE] = np.where((t > 0.5) & (t < 0.8), 0.6, 0.0)
    u[:, core.IN_LATERAL_FORCE] = np.where((t > 1.0) & (t < 1.1), 40.0, 0.0)
    u[:, core.IN_DRIVE_TORQUE] = np.where(t < 1.5, 8.0, 0.0)
    u[:, core.IN_BRAKE_FRONT] = np.where(t > 2.2, 3.0, 0.0)
    u[:, core.IN_BRAKE_REAR] = np.where(t > 2.4, 2.0, 0.0)
    return u


def trajectories():
    """{integrator: every SAMPLE-th state (from STEPS + 1 x N_STATE)} of
    the city bicycle (it has an upper body) from 5 m/s with a lean-rate
    kick."""
    out = {}
    for integrator in ("rk4", "ab4"):
        model = Model(load("city"), integrator=integrator)
        state = model.state(speed=5.0, lean_rate=0.3)
        states, _, done = model.simulate(state, inputs(), DT, STEPS + 1)
        assert done == STEPS
        out[integrator] = states[::SAMPLE]
    return out


if __name__ == "__main__":
    np.savez_compressed(OUT, **trajectories())
    print(f"wrote {OUT}")
