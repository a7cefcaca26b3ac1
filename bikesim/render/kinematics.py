"""Where each body is: the one kinematics function shared by the renderer
and the tests.

Input: a model state vector and the model's parameters. Output: 4x4
transforms from each body's local coordinates to the world, in the
renderer's world frame (OpenGL convention: X forward at yaw 0, Y up, Z to
the right of that; metres). The model's ground frame (x forward, y right,
z down) maps to it by X = x, Y = -z, Z = y (a proper rotation).

Body-local coordinates are the benchmark's axes (x forward, y right, z
down): for the rear frame, upper body and front frame relative to the rear
axle in the nominal configuration (a benchmark point (x, z) is (x, 0, z +
rR)); for the wheels relative to their centre. The rotation sequence is the
model's (bikesim/physics/derive.py): yaw, lean, pitch; steer about the tilted axis;
wheel spin about the axle, positive rolling forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bikesim.physics import core

NED_TO_WORLD = np.array([[1.0, 0.0, 0.0, 0.0],
                         [0.0, 0.0, -1.0, 0.0],
                         [0.0, 1.0, 0.0, 0.0],
                         [0.0, 0.0, 0.0, 1.0]])


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _affine(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


@dataclass
class Poses:
    """World transforms (4x4) of the bodies, and world points."""
    rear_frame: np.ndarray
    upper_body: np.ndarray
    front_frame: np.ndarray
    rear_wheel: np.ndarray
    front_wheel: np.ndarray
    rear_contact: np.ndarray      # (3,) world
    front_contact: np.ndarray     # (3,) world

    def items(self):
        return (("rear_frame", self.rear_frame), ("upper_body", self.upper_body),
                ("front_frame", self.front_frame), ("rear_wheel", self.rear_wheel),
                ("front_wheel", self.front_wheel))


def poses(y: np.ndarray, params, height: float = 0.0) -> Poses:
    """Body transforms for the state vector y (bikesim.physics.model.STATE_NAMES),
    the rear contact at height (m: the terrain's h under it). A terrain
    state (15 entries, ``physics.ground``) places the rear wheel's centre
    from its rim angle xi_rear as the terrain model does (O_R = C - R_B rR
    (sin xi_rear, 0, cos xi_rear)) and its pitch, the whole bicycle exact
    on the surface; a flat state (14) stands on the terrain there, raised
    by height."""
    b, r = params.bicycle, params.rider
    rR, rF, lam = b.rR, b.rF, b.lam
    R_A = _rz(y[core.YAW])
    R_B = R_A @ _rx(y[core.LEAN])
    R_C = R_B @ _ry(y[core.PITCH])
    R_S = _ry(lam) @ _rz(y[core.STEER]) @ _ry(-lam)
    C = np.array([y[core.X], y[core.Y], -height])
    xi_rear = y[core.N_STATE] if len(y) > core.N_STATE else 0.0
    O_R = C - R_B @ np.array([rR * math.sin(xi_rear), 0.0, rR * math.cos(xi_rear)])
    T_C = _affine(R_C, O_R)
    s0 = np.array([b.w + b.c, 0.0, rR])
    T_E = T_C @ _affine(R_S, s0 - R_S @ s0)
    hip = np.array([r.hip_x, 0.0, r.hip_z + rR])
    R_U = _rx(y[core.UPPER_LEAN])
    T_U = T_C @ _affine(R_U, hip - R_U @ hip)
    centre_F = (T_E @ np.array([b.w, 0.0, -rF + rR, 1.0]))[:3]
    R_E = T_E[:3, :3]
    T_RW = _affine(R_C @ _ry(-y[core.REAR_WHEEL]), O_R)
    T_FW = _affine(R_E @ _ry(-y[core.FRONT_WHEEL]), centre_F)
    xi = y[core.XI]
    P = centre_F + R_E @ np.array([rF * math.sin(xi), 0.0, rF * math.cos(xi)])
    W = NED_TO_WORLD
    to_world = lambda p: (W[:3, :3] @ p)  # noqa: E731
    return Poses(W @ T_C, W @ T_U, W @ T_E, W @ T_RW, W @ T_FW,
                 to_world(C), to_world(P))


def interpolate(y0: np.ndarray, y1: np.ndarray, alpha: float) -> np.ndarray:
    """A state between two consecutive physics states, for drawing (angles
    are continuous, never wrapped, so this is safe)."""
    return y0 + (y1 - y0) * alpha
