"""The rider's arms and legs, which join two bodies and so are posed every
frame: arms from the shoulders (upper body) to the grips (front frame),
legs from the hips (rear frame) to the pedals, which turn with the rear
wheel through the gear ratio. Each limb is two rigid segments whose middle
joint (elbow, knee) is placed by two-bone inverse kinematics, bending
toward a pole (elbows out and down, knees forward and up).

World frame of kinematics.py (Y up). The segment lengths are fixed per
bicycle: an arm reaches its grip at any steer the stop allows (slightly
bent when straight ahead), a leg reaches its pedal at the bottom of the
stroke slightly bent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bikesim.render import meshes

GEAR_RATIO = 2.6          # rear wheel turns per crank turn
CRANK = 0.17              # m
SHOULDER_HALF = 0.19      # m either side of the upper body's plane
HIP_HALF = 0.10
PEDAL_HALF = 0.11         # pedal centres either side of the frame
UPPER_LEAN_REACH = 0.4    # rad: the arms reach the grips up to this upper-body lean


@dataclass
class Limb:
    """A two-segment limb in world coordinates."""
    root: np.ndarray          # shoulder or hip
    joint: np.ndarray         # elbow or knee
    end: np.ndarray           # hand (on the grip) or foot (on the pedal)
    radii: tuple              # (first segment, second segment), m
    colour: tuple


def two_bone(root, end, first, second, pole):
    """The middle joint of a two-segment chain from root to end (lengths
    first, second), bent toward pole (a direction). If end is out of reach
    the chain points straight at it (and falls short)."""
    d_vec = end - root
    d = float(np.linalg.norm(d_vec))
    u = d_vec / d if d > 0 else np.array([1.0, 0.0, 0.0])
    if d >= first + second:
        return root + first * u
    d = max(d, abs(first - second) + 1e-9)
    a = (first * first - second * second + d * d) / (2 * d)
    h = math.sqrt(max(first * first - a * a, 0.0))
    n = pole - np.dot(pole, u) * u
    norm = np.linalg.norm(n)
    n = n / norm if norm > 1e-9 else np.cross(u, [0.0, 1.0, 0.0])
    return root + a * u + h * n


def _world(T, p):
    return (T @ np.append(p, 1.0))[:3]


class RiderRig:
    """Where the limbs attach on the bodies (local coordinates from
    meshes.rider_points) and their segment lengths, for one bicycle."""

    def __init__(self, params):
        self.params = params
        self.points = meshes.rider_points(params)
        pts = self.points
        self.present = params.rider.mass > 0
        if not self.present:             # a bare bicycle: cranks, no limbs
            self.upper_arm = self.forearm = self.thigh = self.shin = 0.0
            return
        # arms: reach the grips at zero steer with 8 % to spare, so the
        # elbows bend, and stay within reach at any steer the stop allows
        # with the upper body leaned either way
        reach = np.linalg.norm((pts["grip_right"] - pts["shoulder_right"]))
        longest = reach
        lock = params.steer_stop.angle + 0.05
        for steer in np.linspace(-lock, lock, 25):
            grip = _steered(params, pts["grip_right"], steer)
            for lean in np.linspace(-UPPER_LEAN_REACH, UPPER_LEAN_REACH, 9):
                shoulder = _leaned(params, pts["shoulder_right"], lean)
                longest = max(longest, np.linalg.norm(grip - shoulder))
        self.upper_arm = self.forearm = 0.5 * max(1.08 * reach, 1.01 * longest)
        # legs: reach the farthest pedal position with 3 % to spare
        far = max(np.linalg.norm(self.pedal_local(GEAR_RATIO * a, 1.0) - pts["hip_right"])
                  for a in np.linspace(0.0, 2 * math.pi, 73))
        self.thigh = 0.53 * 1.03 * far
        self.shin = 0.47 * 1.03 * far

    def crank_angle(self, rear_wheel: float) -> float:
        """The right crank's angle (rad, 0 forward, turning as the wheel
        does) for a rear wheel angle."""
        return rear_wheel / GEAR_RATIO

    def pedal_local(self, rear_wheel: float, side: float) -> np.ndarray:
        """A pedal centre in rear-frame local coordinates (side +1 right,
        -1 left, whose crank is opposite)."""
        a = self.crank_angle(rear_wheel) + (0.0 if side > 0 else math.pi)
        # the wheel's own rotation: a forward point goes down (z is down)
        offset = np.array([CRANK * math.cos(a), side * PEDAL_HALF, CRANK * math.sin(a)])
        return self.points["bottom_bracket"] + offset

    def limbs(self, y, poses) -> list[Limb]:
        """The four limbs for state y (kinematics.poses(y) given)."""
        if not self.present:
            return []
        from bikesim.physics import core
        pts = self.points
        T_U, T_E, T_C = poses.upper_body, poses.front_frame, poses.rear_frame
        up = T_C[:3, :3] @ np.array([0.0, 0.0, -1.0])     # the rear frame's up
        fwd = T_C[:3, :3] @ np.array([1.0, 0.0, 0.0])
        right = T_C[:3, :3] @ np.array([0.0, 1.0, 0.0])
        out = []
        for side, name in ((1.0, "right"), (-1.0, "left")):
            shoulder = _world(T_U, pts[f"shoulder_{name}"])
            grip = _world(T_E, pts[f"grip_{name}"])
            elbow = two_bone(shoulder, grip, self.upper_arm, self.forearm,
                             side * 0.8 * right - up - 0.3 * fwd)
            out.append(Limb(shoulder, elbow, grip, (0.045, 0.038), meshes.TORSO))
            hip = _world(T_C, pts[f"hip_{name}"])
            pedal = _world(T_C, self.pedal_local(y[core.REAR_WHEEL], side))
            knee = two_bone(hip, pedal, self.thigh, self.shin, fwd + 0.3 * up)
            out.append(Limb(hip, knee, pedal, (0.065, 0.048), meshes.LEGS))
        return out

    def cranks(self, y, poses) -> list[tuple]:
        """(bottom bracket, pedal) world points of both cranks."""
        from bikesim.physics import core
        bb = _world(poses.rear_frame, self.points["bottom_bracket"])
        return [(bb + poses.rear_frame[:3, :3] @ np.array([0.0, side * PEDAL_HALF, 0.0]),
                 _world(poses.rear_frame, self.pedal_local(y[core.REAR_WHEEL], side)))
                for side in (1.0, -1.0)]


def _steered(params, grip, steer):
    """A front-frame point in rear-frame local coordinates at a steer angle
    (as kinematics.poses places the front frame)."""
    from bikesim.render.kinematics import _ry, _rz
    b = params.bicycle
    R = _ry(b.lam) @ _rz(steer) @ _ry(-b.lam)
    s0 = np.array([b.w + b.c, 0.0, b.rR])
    return s0 + R @ (grip - s0)


def _leaned(params, point, lean):
    """An upper-body point in rear-frame local coordinates at an upper-body
    lean (as kinematics.poses places the upper body)."""
    from bikesim.render.kinematics import _rx
    b, r = params.bicycle, params.rider
    hip = np.array([r.hip_x, 0.0, r.hip_z + b.rR])
    return hip + _rx(lean) @ (point - hip)
