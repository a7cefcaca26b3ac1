"""The rider inside the stepping loop (numba): every control period the
controller reads the state, decides what a person would give (steer
torque; drive and brake torques) and holds it until the next period; a
human-like rider acts on it late (reaction delay) and smoothly
(neuromuscular lag). Running inside the compiled loop keeps a controller's
cost to a few per cent of the physics.

Controllers (``rp[P_MODE]``):

* BALANCE: the balance LQR tracking a lean (a target lean, else upright);
* HEADING: an outer loop asks a yaw rate of a heading error (or takes a
  target yaw rate, or a target lean), turned into the lean of a steady turn
  at that yaw rate, which the balance loop produces: the countersteer comes
  out by itself;
* PATH: Sharp's optimal preview control along a path.

Each can hold a speed with drive and brake torques (free speed mode).
Targets come per step from the source (NaN: not given): heading, lean,
speed, yaw rate. Layouts of the parameter (rp) and state (rs) arrays:
the P_ and S_ indices below; ``bikesim.rider.rider`` fills them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bikesim.physics import core
from bikesim.physics.layout import HOT

BALANCE, HEADING, PATH = 0, 1, 2
T_HEADING, T_LEAN, T_SPEED, T_YAW_RATE = range(4)
N_TARGETS = 4
X_PATH_ERROR, X_PATH_PROGRESS, X_TARGET_LEAN, X_TARGET_SPEED = range(4)
N_EXTRAS = 4

(P_MODE, P_EVERY, P_TC, P_RR, P_W, P_C, P_COSLAM, P_G, P_V0, P_DV, P_NS,
 P_MAX_TORQUE, P_MAX_LEAN, P_HEADING_GAIN, P_MAX_LAT, P_MAX_YAW_RATE,
 P_KP_SPEED, P_KI_SPEED, P_MAX_DRIVE, P_MAX_BRAKE, P_FRONT_SHARE,
 P_SPEED, P_HEADING, P_DELAY, P_LAG, P_CLOSED, P_LENGTH, P_DS, P_N_PATH,
 P_MAX_STEER, P_INERTIA, P_HEADING_DAMPING, P_SPEED_LEAN,
 P_DRAG, P_ROLLING, P_WEIGHT) = range(36)
N_P = 36
(S_PHASE, S_INT_Y, S_INT_V, S_INDEX, S_TORQUE, S_APPLIED, S_DRIVE, S_BRAKE,
 S_RING, S_ERROR, S_PROGRESS, S_TARGET_LEAN, S_TARGET_SPEED, S_FINISHED,
 S_LAPS) = range(15)
N_S = 15


@njit(cache=True)
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _table(rp, v):
    """Row and weight of speed v in the uniform gain table."""
    f = (v - rp[P_V0]) / rp[P_DV]
    ns = int(rp[P_NS])
    if f <= 0.0:
        return 0, 0.0
    if f >= ns - 1:
        return ns - 2, 1.0
    i = int(f)
    return i, f - i


@njit(cache=True)
def _project(rp, rs, y, px, py, pth):
    """Progress along the path, signed lateral error (right positive) and
    heading error of the rear contact; a local search from the last index."""
    n = int(rp[P_N_PATH])
    closed = rp[P_CLOSED] > 0.5
    i0 = int(rs[S_INDEX])
    best, bi = np.inf, i0
    lo, hi = -40, 80            # samples: 2 m back, 4 m on (0.1 m per update at 10 m/s)
    while True:
        edge = False
        for d in range(lo, hi):
            i = i0 + d
            if closed:
                i = i % n
            elif i < 0 or i >= n:
                continue
            dx, dy = y[core.X] - px[i], y[core.Y] - py[i]
            d2 = dx * dx + dy * dy
            if d2 < best:
                best, bi = d2, i
                edge = d == hi - 1
        if not edge or hi > n:
            break
        lo, hi = hi, hi + 80     # still getting closer at the far end: look on
    if closed and bi < i0 - n // 2:
        rs[S_LAPS] += 1.0          # went round
    elif closed and bi > i0 + n // 2:
        rs[S_LAPS] -= 1.0
    rs[S_INDEX] = bi
    th = pth[bi]
    dx, dy = y[core.X] - px[bi], y[core.Y] - py[bi]
    along = dx * math.cos(th) + dy * math.sin(th)
    side = -dx * math.sin(th) + dy * math.cos(th)
    s = bi * rp[P_DS] + along + rs[S_LAPS] * rp[P_LENGTH]
    return s, side, _wrap(y[core.YAW] - th)


@njit(cache=True)
def _curvature(rp, pk, s):
    n = int(rp[P_N_PATH])
    f = s / rp[P_DS]
    if rp[P_CLOSED] > 0.5:
        f = f % n
        i = int(f)
        a = f - i
        return (1.0 - a) * pk[i] + a * pk[(i + 1) % n]
    if f < 0.0 or f >= n - 1:
        return 0.0              # straight on beyond the ends
    i = int(f)
    a = f - i
    return (1.0 - a) * pk[i] + a * pk[i + 1]


@njit(cache=True)
def _row_turn(kmax, turns, i, kappa, out):
    """Steady turn (lean, steer, torque) of gain-table row i at curvature
    kappa (clipped to the row's range), linear in the row's points."""
    nk = turns.shape[1]
    u = max(-1.0, min(1.0, kappa / kmax[i]))
    f = (u + 1.0) * 0.5 * (nk - 1)
    j = min(int(f), nk - 2)
    b = f - j
    for c in range(3):
        out[c] = (1.0 - b) * turns[i, j, c] + b * turns[i, j + 1, c]


@njit(cache=True)
def _turn(kmax, turns, i, a, kappa, out):
    """The nonlinear model's steady turn at curvature kappa, between rows
    i and i + 1 (weight a)."""
    lo = np.zeros(3)
    hi = np.zeros(3)
    _row_turn(kmax, turns, i, kappa, lo)
    _row_turn(kmax, turns, i + 1, kappa, hi)
    for c in range(3):
        out[c] = (1.0 - a) * lo[c] + a * hi[c]


@njit(cache=True)
def _row_kappa(kmax, turns, i, lean):
    """The curvature of row i's steady turn at this lean (the lean grows
    with the curvature: a scan of the row)."""
    nk = turns.shape[1]
    if lean <= turns[i, 0, 0]:
        return -kmax[i]
    if lean >= turns[i, nk - 1, 0]:
        return kmax[i]
    for j in range(nk - 1):
        l0, l1 = turns[i, j, 0], turns[i, j + 1, 0]
        if l0 <= lean <= l1:
            b = (lean - l0) / (l1 - l0) if l1 > l0 else 0.0
            return kmax[i] * ((j + b) / (0.5 * (nk - 1)) - 1.0)
    return 0.0


@njit(cache=True)
def _kappa_for_lean(kmax, turns, i, a, lean):
    return (1.0 - a) * _row_kappa(kmax, turns, i, lean) + a * _row_kappa(kmax, turns, i + 1, lean)


@njit(cache=True)
def _lean_torque(balance, i, a, y, turn):
    """Balance LQR about a steady turn (lean, steer, torque): its torque
    minus the feedback on the departure from it."""
    x0 = y[core.LEAN] - turn[0]
    x1 = y[core.STEER] - turn[1]
    x2 = y[core.LEAN_RATE]
    x3 = y[core.STEER_RATE]
    u = turn[2]
    for j, xj in enumerate((x0, x1, x2, x3)):
        u -= ((1.0 - a) * balance[i, j] + a * balance[i + 1, j]) * xj
    return u


@njit(cache=True)
def command(rp, rs, y, target, balance, kmax, turns, path, preview, px, py, pth, pk,
            grade=0.0):
    """One control update: sets rs[S_TORQUE], rs[S_DRIVE], rs[S_BRAKE]
    (before delay and lag) and the logged quantities. grade: the sine of
    the road's angle along the heading at the rear contact (uphill
    positive; 0 on flat ground), whose weight component the speed hold
    feeds forward (and brakes for, downhill). The loops work on
    departures from the nonlinear model's steady turn at the curvature they
    aim at (``turns``), so that a hard turn needs no integrator to hold."""
    v = y[core.REAR_WHEEL_RATE] * rp[P_RR]
    i, a = _table(rp, v)
    vg = max(abs(v), 0.5)
    mode = int(rp[P_MODE])
    turn = np.zeros(3)
    torque = 0.0
    if mode == PATH:
        s, ey, epsi = _project(rp, rs, y, px, py, pth)
        rs[S_INT_Y] += ey * rp[P_TC]
        k0 = _curvature(rp, pk, s)
        _turn(kmax, turns, i, a, k0, turn)
        x = (y[core.LEAN] - turn[0], y[core.STEER] - turn[1], y[core.LEAN_RATE],
             y[core.STEER_RATE], epsi, ey, rs[S_INT_Y])
        torque = turn[2]
        for j in range(7):
            torque -= ((1.0 - a) * path[i, j] + a * path[i + 1, j]) * x[j]
        step = v * rp[P_TC]
        for j in range(preview.shape[1]):
            torque -= (((1.0 - a) * preview[i, j] + a * preview[i + 1, j])
                       * (_curvature(rp, pk, s + step * j) - k0))
        rs[S_ERROR] = ey
        rs[S_PROGRESS] = s
        if rp[P_CLOSED] < 0.5 and s >= rp[P_LENGTH] - 0.05:
            rs[S_FINISHED] = 1.0
    else:
        kappa = 0.0
        if not math.isnan(target[T_LEAN]):
            kappa = _kappa_for_lean(kmax, turns, i, a, target[T_LEAN])
        elif mode == HEADING:
            # a yaw rate the bicycle can turn at: within the lateral
            # acceleration, and the steer of a steady turn within max_steer
            r_max = min(rp[P_MAX_YAW_RATE], rp[P_MAX_LAT] / vg,
                        vg * rp[P_MAX_STEER] * rp[P_COSLAM] / rp[P_W])
            if not math.isnan(target[T_YAW_RATE]):
                r = target[T_YAW_RATE]
            else:
                aim = target[T_HEADING] if not math.isnan(target[T_HEADING]) else rp[P_HEADING]
                # the turn the present lean makes (its steady yaw rate) counts
                # against the error: that lean takes time to come out again
                # (the yaw rate itself would feed back the countersteer)
                turning = rp[P_G] * math.tan(y[core.LEAN]) / vg
                r = rp[P_HEADING_GAIN] * (_wrap(aim - y[core.YAW])
                                          - rp[P_HEADING_DAMPING] * turning)
            kappa = max(-r_max, min(r_max, r)) / vg
        most = _kappa_for_lean(kmax, turns, i, a, rp[P_MAX_LEAN])
        least = _kappa_for_lean(kmax, turns, i, a, -rp[P_MAX_LEAN])
        _turn(kmax, turns, i, a, max(least, min(most, kappa)), turn)
        torque = _lean_torque(balance, i, a, y, turn)
    rs[S_TORQUE] = max(-rp[P_MAX_TORQUE], min(rp[P_MAX_TORQUE], torque))
    rs[S_TARGET_LEAN] = turn[0]
    # holding a speed
    aim_v = target[T_SPEED] if not math.isnan(target[T_SPEED]) else rp[P_SPEED]
    rs[S_TARGET_SPEED] = aim_v
    rs[S_DRIVE] = 0.0
    rs[S_BRAKE] = 0.0
    if not math.isnan(aim_v):
        # PI on the speed, in accelerations (1/s, 1/s^2) times the
        # bicycle's inertia to forward motion at the rear wheel (kg m);
        # the integral stops while the torque is at its limit
        # In a lean the speed trades with height (lean and speed are
        # coupled): a stiff speed loop would fight that and shake the turn,
        # so its gains fall with the lean (halved at P_SPEED_LEAN)
        err = aim_v - v
        q = math.tan(y[core.LEAN]) / math.tan(rp[P_SPEED_LEAN])
        soft = 1.0 / (1.0 + q * q)
        # the resistances at the speed aimed at, fed forward (still air:
        # the PI takes the wind) so that the loop holds the speed without
        # an integral's long wind-up: the rear-wheel torque of
        # 0.5 rho CdA v^2 + sum Crr N + m g sin(a) (negative downhill:
        # the brakes hold the speed there)
        ahead = 0.0
        if aim_v > 0.0:
            ahead = rp[P_RR] * (rp[P_DRAG] * aim_v * aim_v + rp[P_ROLLING]
                                + rp[P_WEIGHT] * grade)
        drive = ahead + rp[P_INERTIA] * soft * (rp[P_KP_SPEED] * err
                                                + rp[P_KI_SPEED] * rs[S_INT_V])
        if -rp[P_MAX_BRAKE] < drive < rp[P_MAX_DRIVE] or drive * err < 0.0:
            rs[S_INT_V] += err * rp[P_TC]
        if drive >= 0.0:
            rs[S_DRIVE] = min(drive, rp[P_MAX_DRIVE])
        else:
            rs[S_BRAKE] = min(-drive, rp[P_MAX_BRAKE])


@njit(cache=True)
def _turn_residual(par, work, v, x, res):
    """Lean and steer accelerations and yaw rate of the state at lean
    x[0], steer x[1], no rates, speed v imposed, steer torque x[2]."""
    y = np.zeros(core.N_STATE)
    y[core.LEAN] = x[0]
    y[core.STEER] = x[1]
    y[core.REAR_WHEEL_RATE] = v / par[core.P_RR]
    if core.project(y, par, work) < 0:
        return False
    u = np.zeros(core.N_INPUT)
    u[core.IN_STEER_TORQUE] = x[2]
    u[core.IN_SPEED_MODE] = 1.0
    u[core.IN_SPEED] = v
    dy = np.zeros(core.N_STATE)
    out = np.zeros(core.N_OUT)
    if core.full_rhs(y, u, par, dy, out, np.bool_(True), work) != core.STATUS_OK:
        return False
    res[0] = dy[core.LEAN_RATE]
    res[1] = dy[core.STEER_RATE]
    res[2] = out[core.OUT_YAW_RATE]
    return True


@njit(cache=True)
def steady_turns(par, work, speeds, kmax, turns):
    """The nonlinear model's steady turns: for each speed and each of the
    curvatures -kmax..kmax, the lean, steer and steer torque with no lean
    or steer acceleration and a yaw rate of speed x curvature (Newton, by
    continuation outward from upright). Returns False if one would not
    solve (the table then holds the last one that did)."""
    nk = turns.shape[1]
    mid = (nk - 1) // 2
    ok = True
    x = np.zeros(3)
    f = np.zeros(3)
    g = np.zeros(3)
    J = np.zeros((3, 3))
    for i in range(speeds.shape[0]):
        v = speeds[i]
        for side in (1, -1):
            x[:] = 0.0
            for step in range(0, mid + 1):
                j = mid + side * step
                kappa = kmax[i] * (j / (0.5 * (nk - 1)) - 1.0)
                solved = False
                for _ in range(40):
                    if not _turn_residual(par, work, v, x, f):
                        break
                    f[2] -= v * kappa
                    if abs(f[0]) < 1e-10 and abs(f[1]) < 1e-10 and abs(f[2]) < 1e-12:
                        solved = True
                        break
                    for c in range(3):
                        h = 1e-7
                        x[c] += h
                        _turn_residual(par, work, v, x, g)
                        g[2] -= v * kappa
                        x[c] -= h
                        for r in range(3):
                            J[r, c] = (g[r] - f[r]) / h
                    dx = np.linalg.solve(J, -f)
                    for c in range(3):
                        x[c] += dx[c]
                if not solved or abs(x[1]) > 1.2:
                    ok = False
                    prev = j - side
                    for c in range(3):
                        x[c] = turns[i, prev, c]
                for c in range(3):
                    turns[i, j, c] = x[c]
    return ok


@njit(cache=True)
def rider_inputs(k, u, y, dt, targets, rp, rs, ring, balance, kmax, turns, path, preview,
                 px, py, pth, pk, extras, grade):
    """The rider's part of step k, shared by the flat and the terrain
    loops: a control update when due (delayed through the ring, lagged),
    its torques added to the input row u in place, extras[k] logged.
    grade as ``command``. Returns True at the end of the path (no step
    is then taken)."""
    every = int(rp[P_EVERY])
    if int(rs[S_PHASE]) == 0:
        command(rp, rs, y, targets[k], balance, kmax, turns, path, preview,
                px, py, pth, pk, grade)
        if rs[S_FINISHED] > 0.5:       # the end of the path: stop here
            return True
        # the reaction delay: a ring of the last commands
        pos = int(rs[S_RING])
        ring[pos, 0] = rs[S_TORQUE]
        ring[pos, 1] = rs[S_DRIVE]
        ring[pos, 2] = rs[S_BRAKE]
        late = (pos - int(rp[P_DELAY])) % ring.shape[0]
        rs[S_RING] = (pos + 1) % ring.shape[0]
        rs[S_TORQUE] = ring[late, 0]
        rs[S_DRIVE] = ring[late, 1]
        rs[S_BRAKE] = ring[late, 2]
    rs[S_PHASE] = (int(rs[S_PHASE]) + 1) % every
    lag = rp[P_LAG]
    if lag > 0.0:
        rs[S_APPLIED] += (rs[S_TORQUE] - rs[S_APPLIED]) * dt / (lag + dt)
    else:
        rs[S_APPLIED] = rs[S_TORQUE]
    u[core.IN_STEER_TORQUE] += rs[S_APPLIED]
    if not math.isnan(rs[S_TARGET_SPEED]) and u[core.IN_SPEED_MODE] < 0.5:
        u[core.IN_DRIVE_TORQUE] = rs[S_DRIVE]
        u[core.IN_BRAKE_FRONT] = rp[P_FRONT_SHARE] * rs[S_BRAKE]
        u[core.IN_BRAKE_REAR] = (1.0 - rp[P_FRONT_SHARE]) * rs[S_BRAKE]
    extras[k, X_PATH_ERROR] = rs[S_ERROR]
    extras[k, X_PATH_PROGRESS] = rs[S_PROGRESS]
    extras[k, X_TARGET_LEAN] = rs[S_TARGET_LEAN]
    extras[k, X_TARGET_SPEED] = rs[S_TARGET_SPEED]
    return False


@njit(**HOT)
def _physics_step(y, u, par, dt, out, work, method, want_out):
    """core.step compiled apart from the rider's loop: the loop needs
    numba's reference counting (command's small arrays), and core.step
    inlined into it was counted too, a view at a time (a ride's steps a
    quarter slower), and raised ZeroDivisionError where core.step returns
    STATUS_SINGULAR (numba's Python error model there)."""
    return core.step(y, u, par, dt, out, work, method, want_out)


@njit(cache=True)
def simulate_ridden(y, inputs, par, dt, states, outs, work, method, output_every, phase,
                    targets, rp, rs, ring, balance, kmax, turns, path, preview,
                    px, py, pth, pk, extras):
    """core.simulate with the rider in the loop; inputs[k] is changed to
    what was applied (the rider's torques added to the source's). Returns
    the steps completed: fewer than asked if a step failed or the path
    ended (rs[S_FINISHED]; states[k] is then the final state)."""
    n = inputs.shape[0]
    for k in range(n):
        u = inputs[k]
        if rider_inputs(k, u, y, dt, targets, rp, rs, ring, balance, kmax, turns, path,
                        preview, px, py, pth, pk, extras, 0.0):
            for i in range(y.shape[0]):
                states[k, i] = y[i]
            return k
        status = _physics_step(y, u, par, dt, outs[k], work, method,
                               (phase + k) % output_every == 0)
        for i in range(y.shape[0]):
            states[k, i] = work.y_start[i]
        if status != core.STATUS_OK:
            return k
    for i in range(y.shape[0]):
        states[n, i] = y[i]
    return n


def _compile_sample():
    """simulate_ridden on arguments of the types the rider uses."""
    from bikesim.physics import jit
    par, work, y, _, inputs, states, outs = jit.sample_arguments()
    rp, rs = np.zeros(N_P), np.zeros(N_S)
    rp[P_EVERY], rp[P_NS], rp[P_DV], rp[P_N_PATH], rp[P_DS] = 1, 3, 1.0, 1, 1.0
    rp[P_RR], rp[P_G], rp[P_SPEED], rp[P_SPEED_LEAN] = 0.3, 9.81, np.nan, 0.1
    table = np.zeros((3, 4))
    z = np.zeros(1)
    kmax, turns = np.full(3, 0.1), np.zeros((3, 5, 3))
    simulate_ridden(y, inputs, par, 1e-3, states, outs, work, core.RK4, 1, 0,
                    np.full((1, N_TARGETS), np.nan), rp, rs, np.zeros((1, 3)),
                    table, kmax, turns, np.zeros((3, 7)), np.zeros((3, 2)),
                    z, z, z, z, np.zeros((1, N_EXTRAS)))


def _compile_turns():
    """steady_turns on the rider's argument types."""
    from bikesim.physics import jit
    par, work = jit.sample_arguments()[:2]
    steady_turns(par, work, np.array([2.0, 3.0, 4.0]), np.full(3, 0.1), np.zeros((3, 5, 3)))


def _register():
    from bikesim.physics import jit
    jit.register("rider in the loop", simulate_ridden, _compile_sample)
    # a piece of its own (it links the outputs' path and optimises it
    # again, 2 s): it compiles beside the rider's loop
    jit.register("steady turns", steady_turns, _compile_turns,
                 needs=("outputs", "contact constraints"))


_register()
