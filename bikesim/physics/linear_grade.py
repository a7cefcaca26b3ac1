"""Linearisation on a grade: steady straight running up (or down) a constant
incline at an imposed rear-wheel speed, from the flat model under tilted
gravity (``bikesim.physics.tilted``).

On the incline gravity's direction in the heading frame depends on the
heading, so the yaw is a state: x = [yaw, lean, steer, lean rate, steer
rate], yaw measured from the uphill direction (the reference runs straight
along the fall line: uphill for a positive grade, downhill for a negative
one, since a negative grade is a negative slope angle with x still the
direction of travel). The speed is held (the drive takes the grade). The
state matrix of x' = A x comes from central differences (Richardson
extrapolated, as ``linear``) of the nonlinear model's rates. Its speed
dependence is exactly A(v) = A0 + v A1 + v^2 A2 (gravity gives A0; the
rates' products with the speed A1 and A2), so three linearisations (v = 0,
+-v_ref) give every speed.

On flat ground (grade 0) the yaw decouples: A has a zero eigenvalue (the
heading stays where it is put) and the other four are those of ``linear``.
On a grade the heading's root moves off zero: the ``heading`` mode.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics import core, tilted
from bikesim.physics.linear import LinearBicycle, _jacobian
from bikesim.physics.model import Inputs, Model

# x = [yaw, lean, steer, lean rate, steer rate]
STATE = ("yaw", "lean", "steer", "lean_rate", "steer_rate")
MAX_GRADE = 100.0       # percent: 45 degrees


def slope_angle(grade: float) -> float:
    """The slope angle (rad) of a grade in percent (rise per 100 of run:
    6 -> atan(0.06))."""
    return math.atan(grade / 100.0)


def _rates(model: Model, angle: float, v: float, x, work) -> np.ndarray:
    """(yaw', lean'', steer'') at x (STATE) with the speed v imposed, under
    gravity tilted by angle (rad)."""
    y = np.zeros(core.N_STATE)
    y[core.YAW], y[core.LEAN], y[core.STEER] = x[0], x[1], x[2]
    y[core.LEAN_RATE], y[core.STEER_RATE] = x[3], x[4]
    y[core.REAR_WHEEL_RATE] = v / model.rR
    if core.newton(y, model.par, work.q, work.c, core.NEWTON_MAX_ITER, False) < 0:
        raise ValueError(f"no contact solution at {x}")
    dy = np.zeros(core.N_STATE)
    u = Inputs(speed=v, speed_mode="imposed").as_array()
    if tilted.tilted_rhs(y, u, model.par, angle, dy, work) != core.STATUS_OK:
        raise ValueError(f"singular equations at {x}")
    return np.array([dy[core.YAW], dy[core.LEAN_RATE], dy[core.STEER_RATE]])


def state_matrix(model: Model, grade: float, v: float) -> np.ndarray:
    """A (5 x 5) of x' = A x (x: STATE) about straight running along the
    fall line at speed v (m/s) on a grade in percent."""
    work = core.new_work()
    angle = slope_angle(grade)
    J = _jacobian(lambda dx: _rates(model, angle, v, dx, work), 5)
    A = np.zeros((5, 5))
    A[0, :] = J[0]
    A[1, 3] = A[2, 4] = 1.0
    A[3:, :] = J[1:]
    return A


class GradeBicycle(LinearBicycle):
    """The linearisation on a grade: A(v) (5 x 5, STATE), its eigenvalues,
    and the lean/steer modes (weave, capsize, castor) labelled as
    LinearBicycle labels them, the fifth root being the heading's.

    Parameters
    ----------
    A0, A1, A2 : ndarray
        A(v) = A0 + v A1 + v^2 A2 (5 x 5).
    grade : float
        Percent.
    g : float
        m/s^2.
    """

    def __init__(self, A0, A1, A2, grade, g=9.81):
        self.A0, self.A1, self.A2, self.grade, self.g = A0, A1, A2, grade, g

    @classmethod
    def from_model(cls, model: Model, grade: float = 0.0,
                   v_ref: float = 5.0) -> "GradeBicycle":
        """Linearised at v = 0 and +-v_ref (m/s) on the grade (percent),
        the resistance-free bicycle's, as ``eig`` on the flat (linear._whipple)."""
        from bikesim.physics.linear import _whipple
        model = _whipple(model)
        A0 = state_matrix(model, grade, 0.0)
        Ap = state_matrix(model, grade, v_ref)
        Am = state_matrix(model, grade, -v_ref)
        A1 = (Ap - Am) / (2 * v_ref)
        A2 = (Ap + Am - 2 * A0) / (2 * v_ref ** 2)
        return cls(A0, A1, A2, grade, g=model.params.bicycle.g)

    def A(self, v: float) -> np.ndarray:
        return self.A0 + v * self.A1 + v * v * self.A2

    def heading_direction(self) -> np.ndarray:
        """The heading mode's shape (STATE): turned by a yaw, the bicycle
        runs straight again at the lean that holds gravity in its plane,
        tan(lean) = -tan(slope) sin(yaw), steer zero: a family of steady
        states, so a neutral mode (eigenvalue zero) with this eigenvector."""
        return np.array([1.0, -self.grade / 100.0, 0.0, 0.0, 0.0])

    def split(self, v: float):
        """(heading root, the four lean/steer roots) at speed v: A in the
        basis [heading_direction, lean, steer, lean rate, steer rate], where
        the heading's column is (A n, its own root first: zero up to the
        differences' error) and the lower right 4 x 4 block holds the lean
        and steer dynamics about the gravity-aligned lean. On flat ground
        the basis is the identity and the block is that of ``linear``."""
        T = np.eye(5)
        T[:, 0] = self.heading_direction()
        R = np.linalg.solve(T, self.A(v) @ T)
        return complex(R[0, 0]), np.linalg.eigvals(R[1:, 1:])

    def _roots(self, v: float) -> np.ndarray:
        return self.split(v)[1]

    def heading_root(self, v: float) -> complex:
        """The heading mode's eigenvalue (1/s) at speed v."""
        return self.split(v)[0]
