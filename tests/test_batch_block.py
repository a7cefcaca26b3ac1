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
    control_period_blocks (a lane each, the scalar step), each in
    stretches and in one, against control_period (one bicycle after
    another): five periods of 10 steps, some bicycles resting, one given a
    steer torque that fails it, the torques held over the first two (the
    runs carried between periods)."""
    from bikesim.gym import kernel
    models, starts, u, pars, y0 = batch
    rng = np.random.default_rng(3)
    u0 = np.zeros((N, core.N_INPUT))
    u0[:, core.IN_SPEED_MODE] = 1.0
    u0[:, core.IN_SPEED] = y0[:, core.REAR_WHEEL_RATE] * pars[:, core.P_RR]
    torques = [rng.normal(0.0, 1.0, N) for _ in range(5)]
    torques[1] = torques[0]
    torques[3][5] = np.nan
    runs = []
    # in one stretch as well: its one scratch goes from bicycle to bicycle
    # and from block to block, which must not show in the results
    for period, shares in ((kernel.control_period, 1), (kernel.control_period, 4),
                           (kernel.control_period_threads, N),
                           (kernel.control_period_threads, 1),
                           (kernel.control_period_blocks, 2),
                           (kernel.control_period_blocks, 1)):
        ys = y0.copy()
        status = np.zeros(N, np.int64)
        normals = np.zeros((N, 2))
        carry = np.zeros((N, core.N_CARRY))
        run = []
        for p in range(5):
            active = np.ones(N, dtype=np.bool_)
            active[[2, 9]] = p % 2 == 1
            aim = np.linspace(-0.1, 0.1, N)
            period(ys, pars, u0, active, torques[p], np.zeros(N), aim, 1e-3, 10, method,
                   status, normals, carry, shares)
            run.append((ys.copy(), status.copy(), normals.copy(), carry.copy()))
        runs.append(run)
    alone = runs[0]
    assert alone[2][1][5] == core.STATUS_OK and alone[3][1][5] != core.STATUS_OK
    for other in runs[1:]:
        for (ya, sa, na, ca), (yb, sb, nb, cb) in zip(alone, other):
            np.testing.assert_array_equal(ya, yb)
            np.testing.assert_array_equal(sa, sb)
            np.testing.assert_array_equal(na, nb)
            np.testing.assert_array_equal(ca, cb)
    # the failed bicycle's run is forgotten (its next episode starts anew)
    assert not alone[3][3][5].any() and alone[2][3][5].any()


PERIODS, SUBSTEPS = 6, 10


@pytest.mark.parametrize("kernel_name", ["control_period", "control_period_threads",
                                         "control_period_blocks"])
@pytest.mark.parametrize("method", [core.RK4, core.AB4])
def test_control_periods_of_held_inputs_step_as_one_run(batch, kernel_name, method):
    """A bicycle's periods carry its run (the AB4 history): under inputs
    held for six periods, its state after each is the state one
    Model.simulate of the whole stretch reaches at that step, bit for bit;
    a period that starts without the carry (zeros, as a new episode) is
    another step sequence, and one that resumes a saved run is the same."""
    from bikesim.gym import kernel
    period = getattr(kernel, kernel_name)
    models, starts, u, pars, y0 = batch
    lanes = [k for k in range(N) if k != 6]     # as the environments: no imposed steer
    rng = np.random.default_rng(5)
    torque = rng.normal(0.0, 0.2, N)
    u0 = np.zeros((N, core.N_INPUT))
    u0[:, core.IN_SPEED_MODE] = 1.0
    u0[:, core.IN_SPEED] = y0[:, core.REAR_WHEEL_RATE] * pars[:, core.P_RR]
    ys, carry = y0.copy(), np.zeros((N, core.N_CARRY))
    status, normals = np.zeros(N, np.int64), np.zeros((N, 2))
    active = np.ones(N, dtype=np.bool_)
    zeros = np.zeros(N)
    after = []
    for p in range(PERIODS):
        if p == 3:
            saved = carry.copy()
            ys_saved = ys.copy()
        period(ys, pars, u0, active, torque, zeros, zeros, 1e-3, SUBSTEPS, method, status,
               normals, carry, 2)
        after.append(ys.copy())
    assert (status == core.STATUS_OK).all()
    integrator = {core.RK4: "rk4", core.AB4: "ab4"}[method]
    for k in lanes:
        m = Model(models[k].params, integrator=integrator)
        held = np.tile(u0[k], (PERIODS * SUBSTEPS, 1))
        held[:, core.IN_STEER_TORQUE] = torque[k]
        states, _, done = m.simulate(starts[k].copy(), held, 1e-3)
        assert done == PERIODS * SUBSTEPS
        for p in range(PERIODS):
            np.testing.assert_array_equal(after[p][k], states[(p + 1) * SUBSTEPS], (k, p))
    # resuming the saved run repeats periods 3 to 5; a fresh start does not
    ys_again, carry_again = ys_saved.copy(), saved.copy()
    fresh, no_carry = ys_saved.copy(), np.zeros((N, core.N_CARRY))
    for p in range(3, PERIODS):
        period(ys_again, pars, u0, active, torque, zeros, zeros, 1e-3, SUBSTEPS, method,
               status, normals, carry_again, 2)
        period(fresh, pars, u0, active, torque, zeros, zeros, 1e-3, SUBSTEPS, method,
               status, normals, no_carry, 2)
        no_carry[:] = 0.0
    np.testing.assert_array_equal(ys_again, after[-1])
    assert all((fresh[k] != after[-1][k]).any() for k in lanes)
