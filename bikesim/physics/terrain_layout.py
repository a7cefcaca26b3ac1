"""The terrain model's array layouts (numba constants): the state's extra
slot, the speeds' order, the partitioning's index sets and the scratch of
one run (``TerrainWork``, ``make_terrain_work``)."""

from collections import namedtuple

import numpy as np
from numba import njit

from bikesim.physics.layout import (plain, LEAN, N_INPUT, N_LOADS, N_STATE, PITCH, STEER,
                                    UPPER_LEAN, XI, make_work)

XI_REAR = N_STATE
N_TERRAIN_STATE = N_STATE + 1
# speed indices in w (generated SPEED_NAMES)
(T_U1, T_U2, T_YAW, T_LEAN, T_PITCH, T_RW, T_STEER, T_FW, T_XI, T_XI_REAR,
 T_UL) = range(11)
N_SPEEDS = 11
N_ROWS = 7
T_DEPENDENT = np.array([T_U1, T_U2, T_YAW, T_PITCH, T_FW, T_XI, T_XI_REAR])
T_INDEPENDENT = np.array([T_LEAN, T_STEER, T_RW, T_UL])
# the configuration angles in trig's order (generated TRIG_NAMES)
T_ANGLES = np.array([LEAN, PITCH, STEER, XI, UPPER_LEAN, XI_REAR])
N_TRIG = 14         # trig: T_ANGLES' sines, their cosines, sin and cos of the yaw
# trig_of: the angles (T_ANGLES', then the yaw) whose trig trig_start
# holds, then the steps it has been rotated since computed afresh (NaN:
# none holds)
TRIG_OF_AGE = 7
# history slots: 1 where y is the consistent state the last step left (0:
# set from outside), the Newton updates that made it so, the past
# derivatives in ab4_rates that still hold (0..3) and the step they were
# taken with (s)
TH_CONTINUES, TH_NEWTON_UPDATES, TH_AB4_ENTRIES, TH_AB4_DT = 0, 1, 2, 3
N_TERRAIN_HISTORY = 4

# The scratch and history of one terrain run: trig (sin, cos of T_ANGLES,
# then sin, cos of the heading), trig_start (trig at the step's start,
# which the RK4 stages rotate: trig.shift_trig's trick; the step's end
# rotates it to the new state, for the next step's start), trig_of (the
# angles trig_start is of, and its age: TRIG_OF_AGE),
# jn (a jet in N), jc jp (the jets at C and P in A), pc (front_contact()),
# con (contact()), Jn res (Newton's 3x3), D Dd piv B w (the partitioning),
# M F gamma ca MB M4 F4 acc fidx sol A r (the equations), wd lam vrow (the
# multipliers), loads eom_loads scratch, stages y_stage y_start (RK4),
# history (TH_*), ab4_rates (the last three derivatives, newest first),
# ab4_inputs (the inputs they were taken under), flat (the flat core's
# Work: a FLAT surface is stepped by core.step) and wi (the independent
# speeds the generated reduced() takes), lamrows no_lam (the multipliers'
# rows reduced() gives for the outputs, and the empty array that asks for
# none), nrm no_nrm (likewise its rolling rows) and the rolling coupling's
# M4c F4c (the equations with the couples) G Nrow N0 Ng gains (k) couples,
# and lamstep (the step's own multipliers' rows: the contact forces' six,
# without the tangency rows', which vanish), trig_start and trig_of.
TerrainWork = namedtuple("TerrainWork", [
    "trig", "jn", "jc", "jp", "pc", "con", "Jn", "res",
    "D", "Dd", "piv", "B", "w", "M", "F", "gamma", "ca", "MB", "M4", "F4", "acc",
    "fidx", "sol", "A", "r", "wd", "lam", "vrow", "loads", "eom_loads", "scratch",
    "stages", "y_stage", "y_start", "history", "ab4_rates", "ab4_inputs", "flat", "wi", "lamrows", "no_lam",
    "nrm", "no_nrm", "M4c", "F4c", "G", "Nrow", "N0", "Ng", "gains", "couples",
    "lamstep", "trig_start", "trig_of"])


@njit(cache=True)
def make_terrain_work():
    """The scratch and history of one terrain run (positional, in the
    order of the TerrainWork fields)."""
    n, k = N_SPEEDS, N_ROWS
    return TerrainWork(
        np.zeros(N_TRIG), np.zeros(10), np.zeros(10), np.zeros(10), np.zeros(6),
        np.zeros(12), np.zeros((3, 3)), np.zeros(3),
        np.zeros((k, n)), np.zeros((k, k)), np.zeros(k, np.int64), np.zeros((n, 4)),
        np.zeros(n), np.zeros((n, n)), np.zeros(n), np.zeros(k), np.zeros(n),
        np.zeros((n, 4)),
        np.zeros((4, 4)), np.zeros(4), np.zeros(4),
        np.zeros(3, np.int64), np.zeros(3), np.zeros((3, 3)), np.zeros(n),
        np.zeros(n), np.zeros(k), np.zeros(n + 1), np.zeros(N_LOADS), np.zeros(N_LOADS),
        np.zeros(n),
        np.zeros((N_TERRAIN_STATE, 4)), np.zeros(N_TERRAIN_STATE),
        np.zeros(N_TERRAIN_STATE), np.zeros(N_TERRAIN_HISTORY),
        np.zeros((N_TERRAIN_STATE, 3)), np.full(N_INPUT, np.nan), make_work(),
        np.zeros(4), np.zeros((8, 7)), np.zeros((0, 7)),
        np.zeros((2, 11)), np.zeros((0, 11)), np.zeros((4, 4)), np.zeros(4), np.zeros((4, 2)),
        np.zeros((2, 4)), np.zeros(2), np.zeros((2, 2)), np.zeros(2), np.zeros(2),
        np.zeros((6, 7)), np.zeros(N_TRIG), np.full(TRIG_OF_AGE + 1, np.nan))


new_terrain_work = plain(make_terrain_work)     # for callers in Python


