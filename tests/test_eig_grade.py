"""eig --grade: the linearisation about straight running on an incline, from
the flat model under tilted gravity. On flat ground it is today's eig; on a
grade its heading mode is the predicted neutral one and its state matrix
predicts what a tilted RK4 run does."""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from bikesim.cli import main
from bikesim.physics import core
from bikesim.physics.incline import TiltedModel
from bikesim.physics.linear_grade import GradeBicycle, state_matrix
from bikesim.physics.model import Inputs, Model
from bikesim.teach.analysis import linear_of


@pytest.fixture(scope="module")
def bike():
    return Model()


def test_on_flat_ground_the_roots_are_todays(bike):
    flat = linear_of(bike)
    level = GradeBicycle.from_model(bike, 0.0)
    for v in np.arange(0.0, 10.01, 0.5):
        heading, four = level.split(v)
        four = np.array(sorted(four, key=lambda z: (round(z.real, 12), z.imag)))
        assert np.abs(four - flat.eigenvalues(v)).max() < 1e-8, v
        assert abs(heading) < 1e-8
    assert level.weave_speed() == pytest.approx(flat.weave_speed(), abs=1e-8)
    assert level.capsize_speed() == pytest.approx(flat.capsize_speed(), abs=1e-8)


@pytest.mark.parametrize("grade", [-6.0, 6.0, 20.0])
def test_the_heading_mode_is_the_neutral_family_of_straight_runs(bike, grade):
    # turned by a yaw off the fall line, the bicycle runs straight again at
    # the lean that holds gravity in its plane, tan(lean) = -tan(a) sin(yaw),
    # steer zero, for any speed: A n = 0 for n = (1, -tan(a), 0, 0, 0)
    lin = GradeBicycle.from_model(bike, grade)
    n = np.array([1.0, -grade / 100.0, 0.0, 0.0, 0.0])
    for v in (0.0, 3.0, 6.0):
        A = lin.A(v)
        assert np.abs(A @ n).max() < 1e-12 * np.abs(A).max(), v
        # and yaw really is coupled: gravity's turn with the heading acts on
        # the lean and the steer (on flat ground that column is zero)
        assert np.abs(A[3:, 0]).max() > 1e-2 * abs(grade) / 100.0


def test_the_speed_enters_as_a_polynomial_of_degree_two(bike):
    lin = GradeBicycle.from_model(bike, 6.0)
    direct = state_matrix(bike, 6.0, 3.7)
    assert np.abs(direct - lin.A(3.7)).max() < 1e-9 * np.abs(direct).max()


@pytest.mark.parametrize("grade, v", [(6.0, 5.0), (-10.0, 3.0)])
def test_the_state_matrix_predicts_a_tilted_rk4_run(bike, grade, v):
    # an independent linearisation: small perturbations of the steady run
    # integrated by the nonlinear model's RK4 loop, against exp(A T)
    lin = GradeBicycle.from_model(bike, grade)
    model = TiltedModel(bike, math.atan(grade / 100.0))
    T, dt, eps = 1.0, 1e-3, 1e-6
    inputs = np.tile(Inputs(speed=v, speed_mode="imposed").as_array(),
                     (int(round(T / dt)), 1))
    slots = [core.YAW, core.LEAN, core.STEER, core.LEAN_RATE, core.STEER_RATE]
    predicted = expm(lin.A(v) * T)
    for j, slot in enumerate(slots):
        y = bike.state(speed=v).vector.copy()
        y[slot] = eps
        states, _, done = model.simulate(y, inputs, dt)
        assert done == len(inputs)
        column = states[-1, slots] / eps
        err = np.abs(column - predicted[:, j]).max() / np.abs(predicted[:, j]).max()
        assert err < 1e-8, (slot, err, column, predicted[:, j])


def test_eig_grade_zero_prints_todays_table(tmp_path, capsys):
    flat, level = tmp_path / "flat.csv", tmp_path / "level.csv"
    assert main(["eig", "--speeds", "0:10:1", "--csv", str(flat)]) == 0
    printed_flat = capsys.readouterr().out
    assert main(["eig", "--speeds", "0:10:1", "--grade", "0", "--csv", str(level)]) == 0
    printed = capsys.readouterr().out
    a = np.genfromtxt(flat, delimiter=",", names=True)
    b = np.genfromtxt(level, delimiter=",", names=True)
    for name in a.dtype.names:
        np.testing.assert_allclose(b[name], a[name], atol=1e-8, equal_nan=True)
    assert np.abs(b["heading"]).max() < 1e-8
    crit = [line for line in printed_flat.splitlines() if " speed " in line]
    assert crit and all(line in printed for line in crit)


def test_eig_grade_on_a_climb_and_a_descent(tmp_path, capsys):
    up, down = tmp_path / "up.csv", tmp_path / "down.csv"
    assert main(["eig", "--speeds", "3:8:1", "--grade", "6", "--csv", str(up)]) == 0
    assert "up a 6 % grade" in capsys.readouterr().out
    assert main(["eig", "--speeds=3:8:1", "--grade=-6%", "--csv", str(down)]) == 0
    assert "down a 6 % grade" in capsys.readouterr().out
    a = np.genfromtxt(up, delimiter=",", names=True)
    b = np.genfromtxt(down, delimiter=",", names=True)
    # the climb and the descent are not mirror images: the slope's pull
    # along the bicycle enters the lean and steer at first order
    assert np.abs(a["capsize"] - b["capsize"]).max() > 0.1


@pytest.mark.parametrize("value", ["abc", "nan", "inf", "150", "-101", "", "6 %%", "0x10"])
def test_eig_refuses_a_bad_grade(capsys, value):
    assert main(["eig", "--speeds", "4:5:1", f"--grade={value}"]) == 2
    err = capsys.readouterr().err
    assert "--grade" in err and "percent" in err and "Traceback" not in err
