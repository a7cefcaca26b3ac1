"""Controller design on the model's own linearisation: gain tables over
speed for the rider's controllers (``bikesim.rider.kernel`` applies them).

The linear model is Meijaard's, read off the nonlinear model
(``bikesim.physics.linear.canonical_matrices``) for the loaded bicycle and
rider (the upper body held upright):

    M q'' + v C1 q' + (g K0 + v^2 K2) q = [0, steer torque],  q = [lean, steer]

with the heading's kinematics psi' = (v steer + c steer') cos(lambda) / w.

* **Balance**: continuous-time LQR (``continuous_are``: scipy's
  ``solve_continuous_are``, by the Hamiltonian's eigenvectors where clean)
  on x = [lean, steer, lean rate, steer rate], steer torque as input.
* **Steady turns**: the nonlinear model's own steady turns (lean, steer and
  steer torque of a turn of each curvature at each speed, by Newton); the
  loops act on the departure from the turn they aim at, so a hard turn is
  held without an integrator winding up and the linear gains only see
  small departures.
* **Path**: Sharp's optimal preview control. The state adds the heading
  error and the lateral error of the rear contact from the path and the
  integral of the lateral error; the road ahead enters as its curvature,
  sampled every control period along the preview distance (speed x
  preview time). Discrete LQR (``solve_discrete_are``) of the sampled
  system gives the feedback gains; the preview gains follow from the same
  Riccati solution: K_j = (R + B'PB)^-1 B' (A_c')^j P E, A_c = A - B K.

Gains are tabulated on a uniform speed grid and interpolated at the
current speed. Units SI; weights are per unit of each state's SI unit.

A design takes 0.1-0.3 s, a tenth to a third of a ride's start, so the tables are
kept in the user's cache folder (``$XDG_CACHE_HOME/bikesim/gains``), named
by a digest of the bicycle's parameters, the tuning and the source of
everything that computes them: a changed bicycle, weight or line of code
designs afresh. A cache that cannot be read or written is passed by.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import pathlib
import tempfile
from dataclasses import astuple, dataclass, fields

import numpy as np
import scipy.linalg as sla

from bikesim import userdirs
from bikesim.errors import InputError
from bikesim.physics.linear import canonical_matrices


class DesignError(InputError):
    """No controller for these weights and this bicycle: the message says
    which settings to look at."""


@dataclass(frozen=True)
class Tuning:
    """Every gain, weight and limit of the rider (config section [rider])."""
    control_rate: float = 100.0        # Hz
    min_speed: float = 0.5             # m/s, the gain table's range
    max_speed: float = 12.0
    speed_step: float = 0.25
    max_steer_torque: float = 30.0     # N m, what a person's hands give
    # balance LQR weights: lean, steer (rad), lean rate, steer rate (rad/s), torque (N m)
    q_lean: float = 100.0
    q_steer: float = 10.0
    q_lean_rate: float = 1.0
    q_steer_rate: float = 0.1
    r_torque: float = 0.1
    # path-following weights (preview LQR)
    q_path_lean: float = 1.0
    q_path_lean_rate: float = 0.1
    q_path_steer_rate: float = 0.1
    q_heading_error: float = 10.0
    q_lateral_error: float = 100.0
    q_lateral_integral: float = 10.0
    r_path_torque: float = 0.01
    preview_time: float = 1.5          # s of road ahead
    # the steady-turn table: curvatures up to the smaller of these
    max_turn_accel: float = 6.0        # m/s^2 (lateral acceleration)
    max_turn_curvature: float = 0.4    # 1/m (a 2.5 m radius)
    turn_points: float = 25.0          # curvatures per speed (odd)
    # turning on command
    heading_gain: float = 1.0          # 1/s: yaw rate asked per rad of heading error
    heading_damping: float = 0.5       # s: the yaw rate now counts against the error
    max_lean: float = 0.6              # rad
    max_lateral_accel: float = 3.0     # m/s^2
    max_yaw_rate: float = 1.5          # rad/s
    max_steer: float = 0.3             # rad: the steer a commanded turn may take
    # holding a speed (free speed mode): drive and brake torques
    speed_gain: float = 4.0            # 1/s: acceleration asked per m/s of error
    speed_integral_gain: float = 4.0   # 1/s^2, on the error integrated
    speed_gain_lean: float = 0.1       # rad: the lean at which those gains are halved
    max_drive_torque: float = 60.0     # N m
    max_brake_torque: float = 100.0    # N m
    front_brake_share: float = 0.6     # of a braking torque, on the front wheel
    # a human-like rider
    reaction_delay: float = 0.0        # s, before a command acts
    neuromuscular_lag: float = 0.0     # s, first-order time constant of the output

    @classmethod
    def from_config(cls, table: dict) -> "Tuning":
        names = {f for f in cls.__dataclass_fields__}
        return cls(**{k: float(v) for k, v in table.items() if k in names})

    @property
    def preview_steps(self) -> int:
        return max(1, int(round(self.preview_time * self.control_rate)))


@dataclass(frozen=True)
class Gains:
    speeds: np.ndarray       # (ns,) uniform
    balance: np.ndarray      # (ns, 4): steer torque = -K x
    kmax: np.ndarray         # (ns,): the steady-turn table's curvature range, 1/m
    turns: np.ndarray        # (ns, nk, 3): lean, steer, torque of the steady turns
    path: np.ndarray         # (ns, 7): feedback on [lean, steer, rates, psi_e, y_e, int y_e]
    preview: np.ndarray      # (ns, N): on the curvature ahead, one per control period
    bicycle: tuple           # (w, c, lambda, g, rR)


def _state_space(M, C1, K0, K2, g, v):
    Minv = np.linalg.inv(M)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :2] = -Minv @ (g * K0 + v * v * K2)
    A[2:, 2:] = -Minv @ (v * C1)
    B = np.zeros((4, 1))
    B[2:, 0] = Minv[:, 1]
    return A, B


def balance_gain(matrices, g, v, t: Tuning) -> np.ndarray:
    A, B = _state_space(*matrices, g, v)
    Q = np.diag([t.q_lean, t.q_steer, t.q_lean_rate, t.q_steer_rate])
    R = np.array([[t.r_torque]])
    P = continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P).ravel()


CARE_RESIDUAL = 1e-10      # relative: what a Hamiltonian's eigenvector solution must meet


def continuous_are(A, B, Q, R):
    """The stabilising solution P of A'P + PA - P B R^-1 B'P + Q = 0, as
    ``scipy.linalg.solve_continuous_are`` gives it: from the stable
    eigenvectors of the Hamiltonian [[A, -B R^-1 B'], [-Q, -A']],
    P = U2 U1^-1. At 4 x 4 that is a twentieth of scipy's time (its checks,
    balancing and ordered QZ are most of a 0.8 ms call, 13 of them a
    design: a sixth of a sweep's ride). Where that solution is not clean
    (not n stable eigenvalues, U1 near singular, a residual over
    CARE_RESIDUAL relative to the largest of Q and P) scipy solves it."""
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    H = np.block([[A, -G], [-Q, -A.T]])
    w, V = np.linalg.eig(H)
    stable = w.real < 0.0
    if stable.sum() == n:
        U = V[:, stable]
        with np.errstate(all="ignore"):
            try:
                P = np.real(np.linalg.solve(U[:n].T, U[n:].T).T)
            except np.linalg.LinAlgError:
                P = None
        if P is not None and np.all(np.isfinite(P)):
            P = 0.5 * (P + P.T)
            residual = A.T @ P + P @ A - P @ G @ P + Q
            scale = max(np.abs(Q).max(), np.abs(P).max(), 1.0)
            if np.abs(residual).max() <= CARE_RESIDUAL * scale:
                return P
    return sla.solve_continuous_are(A, B, Q, R)


def steady_turns(model, speeds, t: "Tuning"):
    """(kmax (ns,), turns (ns, nk, 3)) of the nonlinear model."""
    from bikesim.physics import core
    from bikesim.rider import kernel
    nk = int(t.turn_points) | 1
    kmax = np.minimum(t.max_turn_curvature, t.max_turn_accel / np.maximum(speeds, 0.1) ** 2)
    turns = np.zeros((len(speeds), nk, 3))
    kernel.steady_turns(model.par, core.new_work(), np.asarray(speeds, float), kmax, turns)
    return kmax, turns


def path_gains(matrices, g, v, w, c, lam, t: Tuning):
    """(feedback (7,), preview (N,)) of the discrete preview LQR."""
    A4, B4 = _state_space(*matrices, g, v)
    cl = math.cos(lam)
    A = np.zeros((7, 7))
    A[:4, :4] = A4
    A[4, 1], A[4, 3] = v * cl / w, c * cl / w     # heading error
    A[5, 4] = v                                   # lateral error
    A[6, 5] = 1.0                                 # its integral
    B = np.zeros((7, 1))
    B[:4] = B4
    E = np.zeros((7, 1))
    E[4, 0] = -v                                  # the road's curvature turns the path
    dt = 1.0 / t.control_rate
    n = 7
    big = np.zeros((n + 2, n + 2))
    big[:n, :n], big[:n, n:n + 1], big[:n, n + 1:] = A, B, E
    ex = sla.expm(big * dt)                       # zero-order hold
    Ad, Bd, Ed = ex[:n, :n], ex[:n, n:n + 1], ex[:n, n + 1:]
    Q = np.diag([t.q_path_lean, 0.0, t.q_path_lean_rate, t.q_path_steer_rate,
                 t.q_heading_error, t.q_lateral_error, t.q_lateral_integral]) * dt
    R = np.array([[t.r_path_torque]]) * dt
    P = sla.solve_discrete_are(Ad, Bd, Q, R)
    S = R + Bd.T @ P @ Bd
    K = np.linalg.solve(S, Bd.T @ P @ Ad).ravel()
    Ac = Ad - Bd @ K[None, :]
    preview = np.zeros(t.preview_steps)
    G = P @ Ed
    for j in range(len(preview)):
        preview[j] = np.linalg.solve(S, Bd.T @ G).item()
        G = Ac.T @ G
    return K, preview


_CACHE: dict = {}
_SOURCES = ("rider/design.py", "physics/linear.py", "physics/model.py",
            "physics/core.py", "physics/layout.py", "physics/loads.py",
            "physics/trig.py", "physics/full_equations.py", "physics/parameters.py")


def cache_dir() -> pathlib.Path:
    """The gain tables' folder in the user's cache (bikesim.userdirs)."""
    return userdirs.cache_dir() / "gains"


@functools.cache
def _code_digest() -> bytes:
    package = pathlib.Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for name in _SOURCES:
        h.update((package / name).read_bytes())
    from bikesim._data.generated_eom import whipple
    h.update(pathlib.Path(whipple.__file__).read_bytes())
    return h.digest()


def _read_cached(file: pathlib.Path):
    try:
        with np.load(file, allow_pickle=False) as z:
            return Gains(**{f.name: (tuple(z[f.name].tolist()) if f.name == "bicycle"
                                     else z[f.name].copy()) for f in fields(Gains)})
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _write_cached(file: pathlib.Path, gains: "Gains") -> None:
    try:
        file.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=file.parent, suffix=".npz")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **{k.name: np.asarray(getattr(gains, k.name)) for k in fields(Gains)})
        os.replace(tmp, file)          # whole or not at all
    except OSError:
        pass


def design(model, tuning: Tuning, matrices=None, path=True, keep=True) -> Gains:
    """The gain tables for a model (its own linearisation, unless the
    canonical matrices are given: to check against the closed form).
    path=False leaves the path-following tables zero: half the design's
    time, which a balance or heading rider (the assists) need not wait for.
    keep=False neither looks in nor adds to the caches (a sweep's thousands
    of bicycles, each designed once, would only fill them)."""
    b = model.params.bicycle
    key = None
    if matrices is None and keep:
        key = hashlib.sha256(model.par.tobytes() + repr(astuple(tuning)).encode()
                             + bytes([path]) + _code_digest()).hexdigest()
        if key in _CACHE:
            return _CACHE[key]
        cached = _read_cached(cache_dir() / f"{key}.npz")
        if cached is not None:
            _CACHE[key] = cached
            return cached
    if matrices is None:
        matrices = canonical_matrices(model)
    speeds = np.arange(tuning.min_speed, tuning.max_speed + tuning.speed_step / 2,
                       tuning.speed_step)
    try:
        bal = np.array([balance_gain(matrices, b.g, v, tuning) for v in speeds])
        if path:
            feedback, preview = zip(*(path_gains(matrices, b.g, v, b.w, b.c, b.lam, tuning)
                                      for v in speeds))
        else:
            feedback = np.zeros((len(speeds), 7))
            preview = np.zeros((len(speeds), tuning.preview_steps))
    except (np.linalg.LinAlgError, ValueError) as e:
        raise DesignError(f"the rider's weights give no controller for this bicycle "
                          f"({e}): check the [rider] q_ and r_ weights") from None
    kmax, turns = steady_turns(model, speeds, tuning)
    gains = Gains(speeds, bal, kmax, turns, np.array(feedback), np.array(preview),
                  (b.w, b.c, b.lam, b.g, b.rR))
    if key is not None:
        _CACHE[key] = gains
        _write_cached(cache_dir() / f"{key}.npz", gains)
    return gains
