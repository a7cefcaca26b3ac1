"""Cameras: chase (behind and above at a fixed distance, its heading
smoothed, not leaning), first person (the rider's eyes, leaning with the rider), orbit
(mouse drag and scroll, for the classroom) and top-down. World frame of
kinematics.py (Y up); matrices from pyglm, returned as numpy arrays."""

from __future__ import annotations

import math

import numpy as np
from pyglm import glm

from bikesim.render import meshes

MODES = ("chase", "first_person", "orbit", "top_down")


def _np(m) -> np.ndarray:
    return np.array(m, dtype=float)     # pyglm -> the mathematical matrix


def _look(eye, target, up, fovy, aspect, near=0.05, far=800.0):
    view = glm.lookAt(glm.vec3(*eye), glm.vec3(*target), glm.vec3(*up))
    proj = glm.perspective(glm.radians(fovy), aspect, near, far)
    return _np(view), _np(proj), np.asarray(eye, float)


class Camera:
    """One camera rig; ``mode`` switches between the four views."""

    def __init__(self, params, mode="chase", smoothing=0.35):
        if mode not in MODES:
            raise ValueError(f"camera {mode!r}: expected one of {', '.join(MODES)}")
        self.params = params
        self.mode = mode
        self.smoothing = smoothing      # s, time constant of the chase camera
        self.heading = None             # smoothed heading (world X-Z angle)
        self.target = None
        self.azimuth = math.radians(-60.0)   # orbit: from behind-left
        self.elevation = math.radians(20.0)
        self.distance = 4.5
        self._head = meshes.head_position(params)

    def cycle(self):
        self.mode = MODES[(MODES.index(self.mode) + 1) % len(MODES)]
        return self.mode

    def update(self, poses, dt):
        """Advance the chase camera's smoothing by dt seconds of real time."""
        fwd = poses.front_contact - poses.rear_contact
        heading = math.atan2(fwd[2], fwd[0])
        centre = 0.5 * (poses.rear_contact + poses.front_contact)
        if self.heading is None or dt <= 0:
            self.heading, self.target = heading, centre
            return
        # only the heading is smoothed (the view swings round gently in a
        # turn and ignores the weave); the position is the bicycle's own, so
        # the chase camera stays at the same distance at any speed
        k = 1.0 - math.exp(-dt / self.smoothing)
        d = (heading - self.heading + math.pi) % (2 * math.pi) - math.pi
        self.heading += k * d
        self.target = centre

    def orbit(self, d_azimuth=0.0, d_elevation=0.0, zoom=1.0):
        self.azimuth += d_azimuth
        self.elevation = min(max(self.elevation + d_elevation, math.radians(-5)),
                             math.radians(85))
        self.distance = min(max(self.distance * zoom, 1.0), 60.0)

    def matrices(self, poses, aspect):
        """(view, projection, eye position) for the bicycle at poses."""
        centre = 0.5 * (poses.rear_contact + poses.front_contact)
        if self.heading is None:
            self.update(poses, 0.0)
        if self.mode == "chase":
            h = self.heading
            fwd = np.array([math.cos(h), 0.0, math.sin(h)])
            target = self.target + np.array([0.0, 0.8, 0.0]) + 1.0 * fwd
            eye = self.target - 4.2 * fwd + np.array([0.0, 1.9, 0.0])
            return _look(eye, target, (0, 1, 0), 55.0, aspect)
        if self.mode == "first_person":
            T = poses.upper_body
            eye = (T @ np.append(self._head, 1.0))[:3]
            fwd = T[:3, 0]                       # the upper body's forward
            up = -T[:3, 2]                       # and up (local z is down)
            # looking 33 degrees down, a wide view: the bar and the hands at
            # the bottom, the road ahead to the horizon at the top
            target = eye + fwd - 0.65 * up
            return _look(eye, target, up, 80.0, aspect)
        if self.mode == "orbit":
            ce, se = math.cos(self.elevation), math.sin(self.elevation)
            off = self.distance * np.array([ce * math.cos(self.azimuth), se,
                                            ce * math.sin(self.azimuth)])
            target = centre + np.array([0.0, 0.7, 0.0])
            return _look(target + off, target, (0, 1, 0), 50.0, aspect)
        # top-down: above the bicycle, heading up the screen
        h = self.heading
        fwd = np.array([math.cos(h), 0.0, math.sin(h)])
        eye = centre + np.array([0.0, 9.0, 0.0])
        return _look(eye, centre, fwd, 50.0, aspect)


class MouseOrbit:
    """The mouse on the orbit camera: drag with the left button to turn it,
    the wheel to zoom (the ride's window and the replay's alike)."""

    def __init__(self):
        self.drag = None

    def handle(self, pg, ev, camera) -> bool:
        """Act on a pygame event; True if it was the mouse's."""
        if ev.type == pg.MOUSEBUTTONDOWN and ev.button == 1:
            self.drag = ev.pos
        elif ev.type == pg.MOUSEBUTTONUP and ev.button == 1:
            self.drag = None
        elif ev.type == pg.MOUSEMOTION and self.drag is not None:
            dx, dy = ev.pos[0] - self.drag[0], ev.pos[1] - self.drag[1]
            self.drag = ev.pos
            camera.orbit(0.01 * dx, 0.01 * dy)
        elif ev.type == pg.MOUSEWHEEL:
            camera.orbit(zoom=0.9 ** ev.y)
        else:
            return False
        return True


def side_camera(params, distance=4.0):
    """An orbit camera looking at the bicycle's right side (tests, figures)."""
    cam = Camera(params, "orbit")
    cam.azimuth = math.pi / 2             # from the +Z (right) side
    cam.elevation = 0.0
    cam.distance = distance
    return cam
