"""The tilted-gravity reference from Python (``TiltedModel``), and the map
between its state (the flat model in the slope frame S) and the pose of the
same bicycle on an incline seen from the level world frame W, as a
terrain model on the surface h = tan(slope) (cos(b) x + sin(b) y) takes it
(``to_world``, ``from_world``).

Frames (``bikesim/physics/derive_tilted.py``): S = Rz(b) Ry(slope) in W (x
uphill along the slope at bearing b, y level, z down into it). The tilted
state's X, Y are the rear contact's S coordinates, its YAW, LEAN, PITCH
the rear frame's orientation relative to S, R_C = S Rz(yaw) Rx(lean)
Ry(pitch). A terrain model's level-heading coordinates are the same
rotation's Z-X-Y angles relative to W. Steer, wheel angles, xi and the
upper lean are relative to the bicycle's own frames and carry over. With
the terrain model's rear-rim angle xi_rear (the rear contact at d_R = rR
(sin xi_rear, 0, cos xi_rear) below the axle in its level-lean frame B),
xi_rear = pitch_W - pitch_S: the slope's lowest point of the rear rim.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.physics import core, tilted
from bikesim.physics.model import Model, SolveError


def slope_frame(slope_angle: float, bearing: float = 0.0) -> np.ndarray:
    """S in W (3 x 3): Rz(bearing) Ry(slope_angle) (rad), columns S's axes."""
    cb, sb = math.cos(bearing), math.sin(bearing)
    ca, sa = math.cos(slope_angle), math.sin(slope_angle)
    return np.array([[cb, -sb, 0.0], [sb, cb, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
        [[ca, 0.0, sa], [0.0, 1.0, 0.0], [-sa, 0.0, ca]])


def zxy_rotation(yaw: float, lean: float, pitch: float) -> np.ndarray:
    """Rz(yaw) Rx(lean) Ry(pitch) (rad)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cx, sx = math.cos(lean), math.sin(lean)
    cy, sy = math.cos(pitch), math.sin(pitch)
    Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    return Rz @ Rx @ Ry


def zxy_angles(R: np.ndarray):
    """(yaw, lean, pitch) of R = Rz(yaw) Rx(lean) Ry(pitch), |lean| < pi/2."""
    return (math.atan2(-R[0, 1], R[1, 1]), math.asin(max(-1.0, min(1.0, R[2, 1]))),
            math.atan2(-R[2, 0], R[2, 2]))


def _rate_matrix(yaw, lean):
    """Columns: the angular velocity (frame comps of Rz Rx Ry's parent) per
    unit yaw', lean', pitch'."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cx, sx = math.cos(lean), math.sin(lean)
    return np.array([[0.0, cz, -sz * cx], [0.0, sz, cz * cx], [1.0, 0.0, sx]])


def _rate_matrix_rate(yaw, lean, yaw_rate, lean_rate):
    """d/dt of _rate_matrix(yaw, lean)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cx, sx = math.cos(lean), math.sin(lean)
    d_yaw = np.array([[0.0, -sz, -cz * cx], [0.0, cz, -sz * cx], [0.0, 0.0, 0.0]])
    d_lean = np.array([[0.0, 0.0, sz * sx], [0.0, 0.0, -cz * sx], [0.0, 0.0, cx]])
    return d_yaw * yaw_rate + d_lean * lean_rate


def _world_euler(S, angles, rates, accels):
    """Z-X-Y angles, rates and accelerations relative to W of a rotation
    S Rz Rx Ry(angles) whose angles relative to S move at rates, accels."""
    E = _rate_matrix(angles[0], angles[1])
    omega = S @ (E @ rates)
    omega_dot = S @ (E @ accels + _rate_matrix_rate(angles[0], angles[1], rates[0],
                                                     rates[1]) @ rates)
    world = zxy_angles(S @ zxy_rotation(*angles))
    Ew = _rate_matrix(world[0], world[1])
    world_rates = np.linalg.solve(Ew, omega)
    world_accels = np.linalg.solve(Ew, omega_dot - _rate_matrix_rate(
        world[0], world[1], world_rates[0], world_rates[1]) @ world_rates)
    return world, world_rates, world_accels


class TiltedModel:
    """The flat model under gravity tilted by a constant slope, in the
    slope frame: ``bikesim.physics.tilted`` with a Model's parameters.

    Parameters
    ----------
    model : Model
        The bicycle (its ``par``).
    slope_angle : float
        Rise of the slope frame's x axis (rad); 0 is the flat model.
    """

    def __init__(self, model: Model, slope_angle: float):
        self.model, self.slope_angle = model, float(slope_angle)
        self.work = core.new_work()

    def consistent(self, vector) -> np.ndarray:
        """A copy of the state (N_STATE) with pitch and xi solved."""
        y = np.array(vector, dtype=np.float64)
        if core.newton(y, self.model.par, self.work.q, self.work.c,
                       core.NEWTON_MAX_ITER, False) < 0:
            raise SolveError("no contact solution")
        return y

    def derivative(self, vector, inputs) -> np.ndarray:
        """dy/dt (N_STATE) at the state made consistent, under inputs
        (N_INPUT array)."""
        y = self.consistent(vector)
        dy = np.zeros(core.N_STATE)
        u = np.ascontiguousarray(inputs, dtype=np.float64)
        if tilted.tilted_rhs(y, u, self.model.par, self.slope_angle, dy,
                             self.work) != core.STATUS_OK:
            raise SolveError("singular equations")
        return dy

    def outputs(self, vector, inputs) -> np.ndarray:
        """The outputs (N_OUT, OUT_*) at the state made consistent; the
        potential energy is measured from the slope frame's origin."""
        y = self.consistent(vector)
        out = np.full(core.N_OUT, np.nan)
        tilted.tilted_outputs(y, np.ascontiguousarray(inputs, dtype=np.float64),
                              self.model.par, self.slope_angle, out, self.work)
        return out

    def simulate(self, vector, inputs, dt: float):
        """RK4 through inputs (n x N_INPUT) from the state: (states (n + 1)
        x N_STATE, energy (n + 1, J), steps completed)."""
        y = np.array(vector, dtype=np.float64)
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        n = inputs.shape[0]
        states = np.full((n + 1, core.N_STATE), np.nan)
        energy = np.full(n + 1, np.nan)
        done = tilted.tilted_simulate(y, inputs, self.model.par, self.slope_angle,
                                      dt, states, energy, self.work)
        return states, energy, done

    def to_world(self, vector, bearing: float = 0.0) -> dict:
        """The pose and rates of a state seen from W (see the module
        docstring): x, y, z of the rear contact (m); yaw, lean, pitch and
        their rates (rad, rad/s) relative to W; xi_rear; and the relative
        coordinates and rates as they are (steer, rear_wheel, front_wheel,
        xi, upper_lean, ...)."""
        y = self.consistent(vector)
        w = self._speeds(y)
        S = slope_frame(self.slope_angle, bearing)
        p = S @ np.array([y[core.X], y[core.Y], 0.0])
        R = S @ zxy_rotation(y[core.YAW], y[core.LEAN], y[core.PITCH])
        yaw, lean, pitch = zxy_angles(R)
        # the rear frame's angular velocity, W comps, then W's Z-X-Y rates
        omega = S @ (_rate_matrix(y[core.YAW], y[core.LEAN])
                     @ np.array([w[core.W_YAW], w[core.W_LEAN], w[core.W_PITCH]]))
        rates = np.linalg.solve(_rate_matrix(yaw, lean), omega)
        out = dict(x=p[0], y=p[1], z=p[2], yaw=yaw, lean=lean, pitch=pitch,
                   xi_rear=pitch - y[core.PITCH], yaw_rate=rates[0],
                   lean_rate=rates[1], pitch_rate=rates[2],
                   xi_rear_rate=rates[2] - w[core.W_PITCH])
        for name in ("steer", "rear_wheel", "front_wheel", "xi", "upper_lean",
                     "steer_rate", "rear_wheel_rate", "upper_lean_rate"):
            out[name] = y[getattr(core, name.upper())]
        out["front_wheel_rate"], out["xi_rate"] = w[core.W_FW], w[core.W_XI]
        return out

    def from_world(self, pose: dict, bearing: float = 0.0) -> np.ndarray:
        """The tilted state (N_STATE, consistent) of a pose seen from W
        (the keys of to_world: x, y, yaw, lean, pitch, yaw_rate, lean_rate,
        pitch_rate and the relative coordinates and rates)."""
        S = slope_frame(self.slope_angle, bearing)
        height = math.tan(self.slope_angle) * (math.cos(bearing) * pose["x"]
                                               + math.sin(bearing) * pose["y"])
        p = S.T @ np.array([pose["x"], pose["y"], -height])    # on the slope: p[2] = 0
        R = S.T @ zxy_rotation(pose["yaw"], pose["lean"], pose["pitch"])
        yaw, lean, pitch = zxy_angles(R)
        omega = S.T @ (_rate_matrix(pose["yaw"], pose["lean"]) @ np.array(
            [pose["yaw_rate"], pose["lean_rate"], pose["pitch_rate"]]))
        rates = np.linalg.solve(_rate_matrix(yaw, lean), omega)
        y = np.zeros(core.N_STATE)
        y[core.X], y[core.Y] = p[0], p[1]
        y[core.YAW], y[core.LEAN], y[core.PITCH] = yaw, lean, pitch
        y[core.LEAN_RATE] = rates[1]
        for name in ("steer", "rear_wheel", "front_wheel", "xi", "upper_lean",
                     "steer_rate", "rear_wheel_rate", "upper_lean_rate"):
            y[getattr(core, name.upper())] = pose[name]
        return self.consistent(y)

    def world_derivative(self, vector, inputs, bearing: float = 0.0) -> dict:
        """The time derivatives of to_world's coordinates and rates at the
        state made consistent, under inputs (N_INPUT): for each key k of
        to_world, out[k] = d(pose[k])/dt (so out["lean_rate"] is the
        lean's second derivative relative to W, out["x"] the horizontal
        velocity); z and the relative coordinates' accelerations too. What
        a terrain model's state derivative on the incline should equal."""
        y = self.consistent(vector)
        u = np.ascontiguousarray(inputs, dtype=np.float64)
        dy = self.derivative(y, u)
        self.outputs(y, u)                  # the full accelerations, in work.wd
        w, wd = self.work.w, self.work.wd
        slots = [core.W_YAW, core.W_LEAN, core.W_PITCH]
        S = slope_frame(self.slope_angle, bearing)
        _, rates, accels = _world_euler(
            S, (y[core.YAW], y[core.LEAN], y[core.PITCH]), w[slots], wd[slots])
        v = S @ np.array([dy[core.X], dy[core.Y], 0.0])
        out = dict(x=v[0], y=v[1], z=v[2], yaw=rates[0], lean=rates[1], pitch=rates[2],
                   xi_rear=rates[2] - w[core.W_PITCH], yaw_rate=accels[0],
                   lean_rate=accels[1], pitch_rate=accels[2],
                   xi_rear_rate=accels[2] - wd[core.W_PITCH])
        for name in ("steer", "rear_wheel", "upper_lean", "steer_rate", "rear_wheel_rate",
                     "upper_lean_rate"):
            out[name] = dy[getattr(core, name.upper())]
        out["front_wheel"], out["xi"] = w[core.W_FW], w[core.W_XI]
        out["front_wheel_rate"], out["xi_rate"] = wd[core.W_FW], wd[core.W_XI]
        return out

    def _speeds(self, y):
        """The 10 speeds w (SPEED_NAMES) at a consistent y."""
        self.derivative(y, np.zeros(core.N_INPUT))
        return self.work.w.copy()
