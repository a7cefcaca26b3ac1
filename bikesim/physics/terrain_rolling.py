"""Rolling resistance on the terrain at the dynamic normal forces (numba):
the generated reduced()'s rolling rows (its ``nrm`` branch: the normal
forces along the surface normals as affine functions of the independent
accelerations and of the couples, and G, the couples' generalised forces)
fed to ``physics.rolling``'s exact coupling.

Each wheel's couple is C = k N, k = arm fade(rate): the arm Crr r
(par[P_ROLLING_REAR], par[P_ROLLING_FRONT], m), faded in below
ROLLING_SLIP_RATE of the wheel's rate relative to its frame (rear:
rear_wheel', front: front_wheel') as the flat derivation's couples, so a
stopped bicycle stays stopped; N the wheel's normal force, which depends
on the accelerations: rolling.couple_rolling solves that exactly."""

from numba import njit

from bikesim.physics.layout import HOT, P_ROLLING_FRONT, P_ROLLING_REAR
from bikesim.physics.rolling import couple_rolling, normal_forces, rolling_gain
from bikesim.physics.terrain_layout import T_FW, T_RW


@njit(**HOT)
def has_rolling(par):
    """True where either tyre has a rolling arm."""
    return par[P_ROLLING_REAR] != 0.0 or par[P_ROLLING_FRONT] != 0.0


@njit(**HOT)
def couple_terrain_rolling(par, work):
    """work.M4c, work.F4c: the reduced equations work.M4, work.F4 with the
    rolling couples at the dynamic normal forces (from work.nrm, which
    reduced() filled); work.gains: the couples' k (rear, front; m). With
    no rolling arm, plain copies and zero gains."""
    M4, F4, M4c, F4c = work.M4, work.F4, work.M4c, work.F4c
    for i in range(4):
        F4c[i] = F4[i]
        for j in range(4):
            M4c[i, j] = M4[i, j]
    k = work.gains
    if not has_rolling(par):
        k[0] = 0.0
        k[1] = 0.0
        return
    nrm, G, Nrow, N0, Ng = work.nrm, work.G, work.Nrow, work.N0, work.Ng
    for c in range(2):
        for j in range(4):
            Nrow[c, j] = nrm[c, j]
            G[j, c] = nrm[c, 7 + j]
        N0[c] = nrm[c, 4]
        Ng[c, 0] = nrm[c, 5]
        Ng[c, 1] = nrm[c, 6]
    w = work.w
    k[0] = rolling_gain(par[P_ROLLING_REAR], w[T_RW])
    k[1] = rolling_gain(par[P_ROLLING_FRONT], w[T_FW])
    couple_rolling(M4c, F4c, G, Nrow, N0, Ng, k[0], k[1])


@njit(**HOT)
def rolling_couples(work, acc, couples):
    """couples[0:2]: the rolling couples k N (rear, front; N m) at the
    accelerations acc, after couple_terrain_rolling (zero without arms)."""
    k = work.gains
    if k[0] == 0.0 and k[1] == 0.0:
        couples[0] = 0.0
        couples[1] = 0.0
        return
    normal_forces(work.Nrow, work.N0, work.Ng, k[0], k[1], acc, couples)
    couples[0] *= k[0]
    couples[1] *= k[1]
