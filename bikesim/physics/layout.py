"""The numeric core's array layouts: what each slot of the flat float64
arrays means, and the scratch of one run (``Work``, ``make_work``).

Everything the compiled functions pass around is a flat array (numba
compiles them once and the stepping loop never allocates); the named Python
structures over them are in ``bikesim.physics.model``. Plain constants, so
that numba folds them into the machine code.
"""

import types
from collections import namedtuple

import numpy as np
from numba import njit

from bikesim._data.generated_eom.whipple import PARAMETER_NAMES as _GENERATED_PARAMETERS

# The stepping path is compiled without numba's reference counting: it
# allocates nothing and every array it touches is owned by its caller, and
# the atomic count updates on the array views of a step cost more than a
# third of it (measured 3.1 -> 1.9 us per RK4 step). `_nrt` is numba's own
# switch for that (see numba/numba#2345); what allocates keeps the counting.
HOT = dict(cache=True, _nrt=False, error_model="numpy")

# --- state vector y
X, Y, YAW, LEAN, PITCH, REAR_WHEEL, STEER, FRONT_WHEEL, XI = range(9)
LEAN_RATE, STEER_RATE, REAR_WHEEL_RATE, UPPER_LEAN, UPPER_LEAN_RATE = range(9, 14)
N_STATE = 14

# --- input vector u
(IN_STEER_TORQUE, IN_HANDLEBAR_TORQUE, IN_ROLL_TORQUE, IN_LATERAL_FORCE,
 IN_DRIVE_TORQUE, IN_BRAKE_FRONT, IN_BRAKE_REAR, IN_STEER_ANGLE,
 IN_STEER_RATE, IN_STEER_ACCEL, IN_SPEED, IN_SPEED_RATE, IN_UPPER_LEAN,
 IN_UPPER_LEAN_RATE, IN_UPPER_LEAN_ACCEL, IN_STEER_MODE,
 IN_SPEED_MODE) = range(17)
# the rider's pedalling power (W, at the pedals: the drivetrain's efficiency
# and torque limit turn it into rear-wheel torque, beside IN_DRIVE_TORQUE)
# and the wind: its speed (m/s) and the direction it blows TOWARD, in the
# ground frame N, measured like yaw (rad: 0 along x, pi/2 along y, so a
# head wind at yaw 0 has direction pi)
IN_DRIVE_POWER, IN_WIND_SPEED, IN_WIND_DIRECTION = range(17, 20)
N_INPUT = 20

# --- output vector (describes the state at the start of a step)
(OUT_STEER_TORQUE, OUT_DRIVE_TORQUE, OUT_HIP_TORQUE,
 OUT_REAR_LONGITUDINAL, OUT_REAR_LATERAL, OUT_REAR_NORMAL,
 OUT_FRONT_LONGITUDINAL, OUT_FRONT_LATERAL, OUT_FRONT_NORMAL,
 OUT_KINETIC, OUT_POTENTIAL, OUT_ENERGY,
 OUT_RESIDUAL_HEIGHT, OUT_RESIDUAL_LOWEST, OUT_NEWTON_ITERATIONS,
 OUT_SPEED, OUT_LATERAL_SPEED, OUT_YAW_RATE, OUT_PITCH_RATE,
 OUT_FRONT_WHEEL_RATE, OUT_XI_RATE,
 OUT_LEAN_ACCEL, OUT_STEER_ACCEL, OUT_REAR_WHEEL_ACCEL, OUT_STATUS) = range(25)
N_OUT = 25

# OUT_STATUS codes
STATUS_OK, STATUS_NEWTON_FAILED, STATUS_SINGULAR, STATUS_NOT_FINITE = 0, 1, 2, 3

# --- loads: the generalised-force inputs of the generated equations
# (generated LOAD_NAMES), as loads.assemble_loads fills them. The front
# brake is held as its magnitude (N m, >= 0): the generated reduced()
# turns it into a torque with the front wheel's rate, which it computes;
# eom() and vertical_row() take that torque instead (loads.eom_loads).
# The wind's velocity in heading-frame comps (m/s) and the rolling couples'
# magnitudes Crr r N (N m) follow: the generated code turns them into the
# resistances' forces with the speeds.
(LOAD_STEER, LOAD_HANDLEBAR, LOAD_ROLL, LOAD_LATERAL, LOAD_REAR_WHEEL,
 LOAD_FRONT_BRAKE, LOAD_WIND_FORWARD, LOAD_WIND_RIGHT, LOAD_REAR_ROLLING,
 LOAD_FRONT_ROLLING) = range(10)
N_LOADS = 10

# --- a run's history between steps (Work.history)
H_AB4_ENTRIES = 0      # past derivatives in Work.ab4_rates that still hold (0..3)
H_AB4_DT = 1           # the step (s) they were taken with
H_CONTINUES = 2        # 1: y is the consistent state the last step left; 0: set from outside
H_NEWTON_UPDATES = 3   # the Newton updates that made the present state consistent
H_TRIG_UPPER_LEAN = 4  # the upper lean and heading (rad) Work.trig_start was computed with
H_TRIG_YAW = 5
H_TRIG_AGE = 6         # steps since Work.trig_start was fresh (not rotated)
N_HISTORY = 7

# --- a run carried between calls (core.save_run, core.resume_run: the
# environments' control periods): what a continuing step reads of the work
# the last one left, in one row: history, ab4_rates (N_STATE x 3, row by
# row), ab4_inputs, trig_start. A row of zeros is a run set from outside.
C_HISTORY = 0
C_AB4_RATES = C_HISTORY + N_HISTORY
C_AB4_INPUTS = C_AB4_RATES + 3 * N_STATE
C_TRIG_START = C_AB4_INPUTS + N_INPUT
N_CARRY = C_TRIG_START + 12

# speed indices in w (see generated_eom SPEED_NAMES)
W_U1, W_U2, W_YAW, W_LEAN, W_PITCH, W_RW, W_STEER, W_FW, W_XI, W_UL = range(10)
DEPENDENT = np.array([W_U1, W_U2, W_YAW, W_PITCH, W_FW, W_XI])
INDEPENDENT = np.array([W_LEAN, W_STEER, W_RW, W_UL])
FRONT_DEPENDENT = np.array([W_YAW, W_PITCH, W_FW, W_XI])
# nonzero rows of B's columns 0..2 (its own speed, u1, the front dependents)
B_ROWS = np.array([[W_LEAN, W_U1, W_YAW, W_PITCH, W_FW, W_XI],
                   [W_STEER, W_U1, W_YAW, W_PITCH, W_FW, W_XI],
                   [W_RW, W_U1, W_YAW, W_PITCH, W_FW, W_XI]])
CA_ROWS = np.array([W_U1, W_YAW, W_PITCH, W_FW, W_XI])   # nonzero rows of c

NEWTON_TOL = 1e-13      # m; residuals of the contact constraints
# The integrated pitch and xi stay within round-off of the constraint
# solution (about 1e-13 rad per step); a larger end-of-step correction means
# the step crossed a singular configuration and its result is not trusted.
DRIFT_LIMIT = 1e-7      # rad
NEWTON_MAX_ITER = 30
SETTLED_STEP = 1e-9     # rad: a Newton update this small leaves a round-off residual

P_RR = 0                # par index of rR (generated PARAMETER_NAMES[0])
# after the generated parameters (parameters.EXTRA_PARAMETER_NAMES): the
# steer stop's angle (rad), stiffness (N m/rad) and damping (N m s/rad)
P_STEER_STOP = len(_GENERATED_PARAMETERS)
# then (parameters.EXTRA_PARAMETER_NAMES, resistance.py): the rolling
# arms Crr r (m, rear then front: the couple per newton of the wheel's
# dynamic normal force, physics/rolling.py), the drivetrain's efficiency (-)
# and the largest rear-wheel torque pedalling power gives (N m)
P_ROLLING_REAR = P_STEER_STOP + 3
P_ROLLING_FRONT = P_STEER_STOP + 4
P_DRIVETRAIN_EFFICIENCY = P_STEER_STOP + 5
P_MAX_DRIVE_TORQUE = P_STEER_STOP + 6

# Work: the scratch and history of one run. The first group is the full
# equations' (full_equations.full_rhs): q the configuration (lean, pitch,
# steer, xi, upper lean), w the 10 speeds, M F the mass matrix and forces
# of M w' = F - D^T lambda, D gamma the velocity constraints D w' + gamma =
# 0, B ca the partitioning w = B w_i, w' = B w_i' + ca, M4 F4 the reduced
# system M4 w_i' = F4 + tau, acc w_i', vrow the rear normal force's row, r
# lam wd residual forces, multipliers and w', loads (layout LOAD_*),
# eom_loads (the same with the front brake as a torque), sol A fidx the
# small solve, c contact() at q, Df pf MB the front block's LU and M B,
# trig the sines and cosines of q. The second group is the stepping
# loop's: scratch, stages (the RK4 stage rates), y_stage, y_start (the
# state a step started from, after the imposed coordinates), wi red
# dy_outputs (rhs scratch), and the history a step leaves for the next:
# history (H_* slots), ab4_rates (the last three derivatives, newest
# first), ab4_inputs (the inputs they were taken under) and trig_start
# (the trig of the state the last step left); rolling: the outputs' path's
# scratch for the rolling couples (full_equations._couple_rolling).
# reduced()'s out: M4, F4 and the speeds (24), then the rolling terms
# (derive_rolling.py: G, Nrow, N0, Ng)
N_RED = 46
ROLLING_SCRATCH = 22
Work = namedtuple("Work", [
    "q", "w", "M", "F", "D", "gamma", "B", "ca", "M4", "F4",
    "acc", "vrow", "r", "lam", "wd", "loads", "eom_loads", "sol", "A", "fidx", "c",
    "Df", "pf", "MB", "trig",
    "scratch", "stages", "y_stage", "y_start", "wi", "red", "dy_outputs",
    "history", "ab4_rates", "ab4_inputs", "trig_start", "rolling"])


@njit(cache=True)
def make_work():
    """The scratch and history of one run (one engine, batch lane or
    environment), allocated once outside the hot loop: compiled, so that
    a parallel loop can make one per bicycle. Positional, in the order of
    the Work fields."""
    return Work(
        np.zeros(5), np.zeros(10), np.zeros((10, 10)), np.zeros(10),   # q w M F
        np.zeros((6, 10)), np.zeros(6), np.zeros((10, 4)), np.zeros(10),  # D gamma B ca
        np.zeros((4, 4)), np.zeros(4), np.zeros(4), np.zeros(11),      # M4 F4 acc vrow
        np.zeros(10), np.zeros(6), np.zeros(10),                       # r lam wd
        np.zeros(N_LOADS), np.zeros(N_LOADS),                          # loads eom_loads
        np.zeros(3), np.zeros((3, 3)), np.zeros(3, np.int64), np.zeros(9),  # sol A fidx c
        np.zeros((4, 4)), np.zeros(4, np.int64), np.zeros((10, 4)),    # Df pf MB
        np.zeros(12),                                                  # trig
        np.zeros(6), np.zeros((N_STATE, 4)), np.zeros(N_STATE),        # scratch stages y_stage
        np.zeros(N_STATE), np.zeros(4), np.zeros(N_RED), np.zeros(N_STATE),  # y_start wi red dy_outputs
        np.zeros(N_HISTORY), np.zeros((N_STATE, 3)),                   # history ab4_rates
        np.full(N_INPUT, np.nan), np.zeros(12),                        # ab4_inputs trig_start
        np.zeros(ROLLING_SCRATCH))                                     # rolling


def plain(maker):
    """A compiled maker of scratch arrays as the interpreter runs it, the
    compiled functions it calls by name run the same way: the same arrays
    of the same numba types, made by numpy, so that a caller in Python
    compiles nothing (a cold start's compile step begins with the
    arguments it samples)."""
    func = getattr(maker, "py_func", maker)
    names = {k: getattr(v, "py_func", v) for k, v in func.__globals__.items()
             if k in func.__code__.co_names}
    return types.FunctionType(func.__code__, {**func.__globals__, **names}, func.__name__)


new_work = plain(make_work)
