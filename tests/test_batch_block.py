"""RK4 on blocks of bicycles (physics.batch_block, simulate_batch's
default): each lane is bit for bit the bicycle's single run, whatever the
block holds: bicycles with and without rolling resistance side by side,
a block the batch does not fill, inputs that change every step, an
imposed steer angle, a lane that fails mid-run."""

import dataclasses

import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics.batch import simulate_batch
from bikesim.physics.model import Model
from bikesim.physics.parameters import Bicycle, ModelParameters
from bikesim.physics.resistance import Resistance

N = 11              # a block of 8 and one of 3
STEPS = 240
FAILS_AT = 150      # lane 4's steer torque is NaN from this step


@pytest.fixture(scope="module")
def batch():
    rng = np.random.default_rng(7)
    rolling = Resistance(CdA=0.5, CdA_side=1.0, Crr_rear=0.004, Crr_front=0.005)
    models = []
    for k in range(N):
        bike = dataclasses.replace(Bicycle(), c=0.06 + 0.01 * (k % 4), mB=80.0 + 3.0 * k)
        params = ModelParameters(bicycle=bike)
        if k % 3 == 1:
            params = dataclasses.replace(params, resistance=rolling)
        models.append(Model(params))
    starts = [m.state(speed=3.0 + 0.4 * k, lean_rate=0.1 * (k % 5) - 0.2)
              for k, m in enumerate(models)]
    u = np.zeros((N, STEPS, core.N_INPUT))
    u[:, :, core.IN_STEER_TORQUE] = rng.normal(0.0, 0.3, (N, STEPS))
    u[:, :, core.IN_DRIVE_TORQUE] = 2.0
    u[4, FAILS_AT:, core.IN_STEER_TORQUE] = np.nan
    # lane 6 has its steer angle imposed (a ramp)
    u[6, :, core.IN_STEER_MODE] = 1.0
    u[6, :, core.IN_STEER_ANGLE] = np.linspace(0.0, 0.05, STEPS)
    u[6, :, core.IN_STEER_RATE] = 0.05 / (STEPS * 1e-3)
    pars = np.array([m.par for m in models])
    y0 = np.array([s.vector for s in starts])
    return models, starts, u, pars, y0


def test_each_lane_is_its_single_run(batch):
    models, starts, u, pars, y0 = batch
    ys = y0.copy()
    outs, status, done, record = simulate_batch(ys, u, pars, 1e-3, STEPS, record_every=40)
    assert status[4] != core.STATUS_OK and done[4] == FAILS_AT
    for k, m in enumerate(models):
        states, o, completed = m.simulate(starts[k].copy(), u[k], 1e-3)
        assert done[k] == completed, k
        np.testing.assert_array_equal(ys[k], states[completed] if completed == STEPS
                                      else _failed_state(m, starts[k], u[k], completed))
        # (the batch records a state as it enters its step, before an imposed
        # steer angle takes its value: lane 6's rows differ from states[])
        rows = completed // 40 + (1 if completed == STEPS else 0)
        if k != 6:
            np.testing.assert_array_equal(record[k, :rows], states[:completed + 1:40][:rows])
        if completed == STEPS:
            assert status[k] == core.STATUS_OK
            physics = np.arange(core.N_OUT) != core.OUT_NEWTON_ITERATIONS
            np.testing.assert_array_equal(outs[k][physics],
                                          m.outputs_at(states[-1], u[k, -1])[physics])
        else:
            assert status[k] == int(o[completed, core.OUT_STATUS])


def _failed_state(model, start, u, completed):
    """The state a single run's failed step leaves in place (the step's
    start, after the imposed coordinates took their values)."""
    y = start.vector.copy()
    work = core.make_work()
    out = np.full(core.N_OUT, np.nan)
    for k in range(completed + 1):
        core.step(y, u[k], model.par, 1e-3, out, work, core.RK4, False)
    return y


def test_the_scalar_lanes_agree_with_the_blocks(batch):
    models, starts, u, pars, y0 = batch
    a, b = y0.copy(), y0.copy()
    ra = simulate_batch(a, u, pars, 1e-3, STEPS)
    rb = simulate_batch(b, u, pars, 1e-3, STEPS, vectorised=False)
    np.testing.assert_array_equal(a, b)
    for x, y in zip(ra[:3], rb[:3]):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("method", [core.RK4, core.AB4])
def test_the_environments_threads_and_blocks_are_their_control_period(batch, method):
    """gym.kernel.control_period_threads (across the cores) and
    control_period_blocks (a lane each, the scalar step) against
    control_period (one bicycle after another): five periods of 10 steps,
    some bicycles resting, one given a steer torque that fails it."""
    from bikesim.gym import kernel
    models, starts, u, pars, y0 = batch
    rng = np.random.default_rng(3)
    u0 = np.zeros((N, core.N_INPUT))
    u0[:, core.IN_SPEED_MODE] = 1.0
    u0[:, core.IN_SPEED] = y0[:, core.REAR_WHEEL_RATE] * pars[:, core.P_RR]
    torques = [rng.normal(0.0, 1.0, N) for _ in range(5)]
    torques[3][5] = np.nan
    runs = []
    for period in (kernel.control_period, kernel.control_period_threads,
                   kernel.control_period_blocks):
        ys = y0.copy()
        status = np.zeros(N, np.int64)
        normals = np.zeros((N, 2))
        run = []
        for p in range(5):
            active = np.ones(N, dtype=np.bool_)
            active[[2, 9]] = p % 2 == 1
            aim = np.linspace(-0.1, 0.1, N)
            period(ys, pars, u0, active, torques[p], np.zeros(N), aim, 1e-3, 10, method,
                   status, normals)
            run.append((ys.copy(), status.copy(), normals.copy()))
        runs.append(run)
    alone = runs[0]
    assert alone[2][1][5] == core.STATUS_OK and alone[3][1][5] != core.STATUS_OK
    for other in runs[1:]:
        for (ya, sa, na), (yb, sb, nb) in zip(alone, other):
            np.testing.assert_array_equal(ya, yb)
            np.testing.assert_array_equal(sa, sb)
            np.testing.assert_array_equal(na, nb)
