"""Where the bicycle is on a surface: the front contact and the lowest body
part's height above the ground, per logged or stepped state, for the
layers that check and score a ride (fall checks, the course scorer).

``core.front_contacts`` and ``core.lowest_heights`` place the bicycle on
flat ground: the ground is the plane z = 0 through the rear contact and the
rear wheel's centre is straight above it. On a surface z = -h(x, y) a
terrain state (``N_TERRAIN_STATE`` entries, the rear rim angle xi_rear
last) has its rear contact C at (X, Y, -h(X, Y)), the rear rim touching at
xi_rear, and each body point p (the terrain derivation's ``points``,
relative to C in the heading frame A = Rz(yaw)) stands
``h(C) - p_z - h(x_p, y_p)`` above the ground directly below it.

``front_contacts_of(model, ...)`` and ``lowest_heights_of(model, ...)``
pick the flat or the terrain geometry by the model (a ``GroundModel``
carries its surface), so that callers need not know which they have.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bikesim._data.generated_eom import terrain as generated
from bikesim.physics import core
from bikesim.physics.surface import height_jet

# the generated points take sin then cos of these state entries
# (lean, pitch, steer, xi, upper lean, xi_rear: generated.CONFIG_NAMES)
_ANGLES = np.array([core.LEAN, core.PITCH, core.STEER, core.XI, core.UPPER_LEAN,
                    core.N_STATE])
assert generated.CONFIG_NAMES == ("lean", "pitch", "steer", "xi", "upper_lean", "xi_rear")
_BODY_ROWS = 5           # rows of points: wheel centres and the bodies' centres of mass
_FRONT_CONTACT_ROW = 5


@njit(cache=True)
def _points_in_ground(y, par, trig, pts):
    """pts (6 x 3): the terrain points of state y relative to C, turned
    from the heading frame into the ground frame (x, y; z down)."""
    for i in range(6):
        a = y[_ANGLES[i]]
        trig[i] = np.sin(a)
        trig[6 + i] = np.cos(a)
    generated.points(trig, par, pts)
    c, s = np.cos(y[core.YAW]), np.sin(y[core.YAW])
    for i in range(6):
        px, py = pts[i, 0], pts[i, 1]
        pts[i, 0] = c * px - s * py
        pts[i, 1] = s * px + c * py


@njit(cache=True)
def terrain_front_contacts(states, par, surface, out):
    """Ground-frame (x, y) of the front contact (m), per terrain state
    (states: n x N_TERRAIN_STATE; out: n x 2)."""
    trig, pts = np.zeros(12), np.zeros((6, 3))
    for k in range(states.shape[0]):
        _points_in_ground(states[k], par, trig, pts)
        out[k, 0] = states[k, core.X] + pts[_FRONT_CONTACT_ROW, 0]
        out[k, 1] = states[k, core.Y] + pts[_FRONT_CONTACT_ROW, 1]


@njit(cache=True)
def terrain_lowest_heights(states, par, surface, out):
    """Height (m) above the surface directly below it of the lowest body
    point (the wheels' centres and the bodies' centres of mass), per
    terrain state (states: n x N_TERRAIN_STATE; out: n)."""
    trig, pts, jet = np.zeros(12), np.zeros((6, 3)), np.zeros(10)
    for k in range(states.shape[0]):
        _points_in_ground(states[k], par, trig, pts)
        x, y = states[k, core.X], states[k, core.Y]
        height_jet(surface, x, y, jet)
        h_c = jet[0]
        low = np.inf
        for i in range(_BODY_ROWS):
            height_jet(surface, x + pts[i, 0], y + pts[i, 1], jet)
            above = h_c - pts[i, 2] - jet[0]
            if above < low:
                low = above
        out[k] = low


def _on_terrain(model, states) -> bool:
    return bool(getattr(model, "on_terrain", False)) and states.shape[1] > core.N_STATE


def front_contacts_of(model, states, out) -> None:
    """The front contact's ground (x, y) in m per state (out: n x 2), on the
    model's ground: a ``GroundModel``'s surface for its terrain states,
    else flat (``core.front_contacts``)."""
    states = np.ascontiguousarray(states, dtype=np.float64)
    if _on_terrain(model, states):
        terrain_front_contacts(states, model.par, model.surface, out)
    else:
        core.front_contacts(states, model.par, out)


def lowest_heights_of(model, states, out) -> None:
    """The lowest body part's height above the ground (m) per state (out:
    n), on the model's ground as ``front_contacts_of``."""
    states = np.ascontiguousarray(states, dtype=np.float64)
    if _on_terrain(model, states):
        terrain_lowest_heights(states, model.par, model.surface, out)
    else:
        core.lowest_heights(states, model.par, out)


def _compile_geometry():
    """Both kernels on a terrain ride's argument types (read-only parameters
    and surface, as a GroundModel holds them)."""
    from bikesim.physics import jit
    par = jit.sample_arguments()[0]
    surface = np.array([1.0, 0.0, 0.0, 0.0, 0.0])             # INCLINE of angle 0
    surface.flags.writeable = False
    states = np.zeros((2, core.N_STATE + 1))
    terrain_lowest_heights(states, par, surface, np.zeros(2))
    terrain_front_contacts(states, par, surface, np.zeros((2, 2)))


def register_compile() -> None:
    """Add the fall check's and the scorer's terrain geometry to the compile
    step (``physics.jit.prepare``), so that a terrain ride does not stop to
    compile it at its first check."""
    from bikesim.physics import jit
    jit.register("terrain geometry", terrain_lowest_heights, _compile_geometry, needs=())
