"""The two tasks on N bicycles at once: what an episode draws at its start,
what the agent sees, what it is paid, and when it ends. The single and the
vector environments (env.py, vector.py) both drive these, so that a vector
of N is N single environments, bit for bit.

Both tasks ride the full nonlinear model (the bicycle file's bicycle and
rider) at an imposed speed (the rear wheel turns at speed / rR), physics at
``physics_rate`` (default 1 kHz), the agent acting every 1 / ``control_rate``
s (default 100 Hz). The integrator is ``"ab4"`` by default: Adams-Bashforth
restarted with RK4 steps whenever the held inputs change, so three RK4 steps
and seven AB4 steps a period, 1.6-1.9 times faster than ``"rk4"``
throughout and within 2e-10 of it over a 10 s ride (bikesim bench
--accuracy). SI
units, the model's conventions (bikesim/physics/derive.py): lean, steer and
yaw positive to the right; ground x forward, y right.

**Balance**: keep the bicycle up at a speed drawn from ``speed_range`` while
random lateral pushes (at the rider's push point; intervals exponential
with mean ``push_interval``, strength uniform in ``push_force``, either
side, ``push_duration`` long) try to knock it over.

* action: ``[steer_torque]`` in N m, within +-``max_steer_torque``; with
  ``upper_body=True`` also the upper-body lean to aim at (rad, within
  +-``max_upper_lean``; the trunk moves there at up to 2 rad/s).
* observation (float32): lean (rad), steer (rad), lean rate, steer rate
  (rad/s), speed (m/s).
* reward per step: 1 - (lean / fall_lean)^2, so 1 upright and 0 fallen;
  the maximum return is the episode's number of steps.
* terminated: a fall, |lean| > ``fall_lean`` (default 45 degrees), a wheel
  pulled off the ground (normal force < 0) or a failed constraint solve;
  truncated: ``max_episode_steps`` control steps (default 1000, 10 s).

**PathFollow**: ride along a random smooth path (curvature a sum of three
sines of wavelengths 20-60 m, straight for its first 5 m, no tighter than
a lateral acceleration of 2 m/s^2 or a 10 m radius) at a target speed from
``speed_range``, no pushes.

* action: as Balance.
* observation: Balance's five, then the lateral error (m, positive right
  of the path) and heading error (rad, yaw minus the path's heading) of the
  rear contact point, then ``n_preview`` points of the path ahead, every
  ``preview_spacing`` m beyond the nearest point, as (ahead, right) in the
  bicycle's frame (m).
* reward per step: 1 - min(1, (lateral error / 1 m)^2) - (lean / fall_lean)^2,
  at least 0.
* terminated: a fall, or more than ``max_path_error`` (2 m) off the path;
  truncated as Balance.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.gym import inputs, kernel
from bikesim.gym.inputs import TaskError
from bikesim.physics import bicycles, core, jit
from bikesim.physics.model import Model

__all__ = ["Balance", "PathFollow", "TaskError", "random_path"]


def _pair(name, value, lo, hi):
    a, b = inputs.pair(name, value)
    if not (lo <= a <= b <= hi):
        raise TaskError(f"{name} = {value!r}: expected {lo:g} <= low <= high <= {hi:g}")
    return a, b


def _positive(name, value, hi):
    v = inputs.number(name, value)
    if not (0.0 < v <= hi):
        raise TaskError(f"{name} = {value!r}: expected more than 0 and at most {hi:g}")
    return v


class Balance:
    """Balance on n bicycles; arrays are per bicycle (first axis n).

    Every option is checked before anything is allocated (bikesim.gym.inputs):
    a wrong type raises ``inputs.OptionTypeError`` (a ``TypeError`` too),
    a wrong value ``TaskError``, each naming the option. n is at most what
    keeps the task's arrays under ``inputs.MAX_TASK_BYTES`` (the message
    gives the bytes a bicycle holds with these options).
    """

    name = "Balance"
    # the control period on blocks of 8 bicycles (kernel.control_period_blocks,
    # the same results bit for bit); False: a bicycle at a time (a benchmark's
    # comparison)
    vectorised = True
    observation_names = ("lean", "steer", "lean_rate", "steer_rate", "speed")
    observation_units = ("rad", "rad", "rad/s", "rad/s", "m/s")

    def __init__(self, n, bicycle="benchmark", speed_range=(2.0, 8.0), upper_body=False,
                 push_interval=2.0, push_force=(40.0, 120.0), push_duration=0.2,
                 fall_lean=math.pi / 4, max_steer_torque=30.0, max_upper_lean=0.3,
                 control_rate=100.0, physics_rate=1000.0, max_episode_steps=1000,
                 integrator="ab4"):
        self._options(n, bicycle, speed_range, upper_body, push_interval, push_force,
                      push_duration, fall_lean, max_steer_torque, max_upper_lean,
                      control_rate, physics_rate, max_episode_steps, integrator)
        self._check_size()
        kernel.register_for(n, self.vectorised)
        jit.prepare()       # a first environment compiles the model side by side
        self._arrays()

    def _options(self, n, bicycle, speed_range, upper_body, push_interval, push_force,
                 push_duration, fall_lean, max_steer_torque, max_upper_lean, control_rate,
                 physics_rate, max_episode_steps, integrator):
        # the cheap checks first: a bad num_envs is named before a bicycle loads
        self.n = inputs.integer("num_envs", n, 1, None)     # its upper limit: _check_size
        self.max_steps = inputs.integer(
            "max_episode_steps", max_episode_steps, 1, inputs.MAX_EPISODE_STEPS,
            "each bicycle holds its episode's push schedule, 8 bytes a control step")
        inputs.choice("integrator", integrator, tuple(core.INTEGRATORS))
        self.upper_body = inputs.flag("upper_body", upper_body)
        self.speed_range = _pair("speed_range", speed_range, 0.5, 15.0)
        self.push_interval = _positive("push_interval", push_interval, 1e6)
        self.push_force = _pair("push_force", push_force, 0.0, 2000.0)
        self.push_duration = _positive("push_duration", push_duration, 10.0)
        self.fall_lean = _positive("fall_lean", fall_lean, math.pi / 2)
        self.max_steer_torque = _positive("max_steer_torque", max_steer_torque, 1000.0)
        self.max_upper_lean = _positive("max_upper_lean", max_upper_lean, 1.0)
        self.control_rate = _positive("control_rate", control_rate, 1000.0)
        physics_rate = _positive("physics_rate", physics_rate, 100000.0)
        ratio = physics_rate / self.control_rate
        if ratio > inputs.MAX_SUBSTEPS + 0.5:
            raise TaskError(f"physics_rate / control_rate = {physics_rate:g} / "
                            f"{self.control_rate:g} Hz: expected at most "
                            f"{inputs.MAX_SUBSTEPS:,} physics steps a control period "
                            "(each step of the environment computes them all)")
        self.substeps = max(1, int(round(ratio)))
        self.dt = 1.0 / (self.control_rate * self.substeps)
        inputs.bicycle(bicycle)
        try:
            self.params = bicycles.load(bicycle)
        except (bicycles.BicycleFileError, OSError, ValueError) as e:
            raise TaskError(f"bicycle = {bicycle!r}: {e}") from None
        self.model = Model(self.params, integrator)
        try:
            self.model.check_step(self.dt)
        except ValueError as e:
            # both named: the step follows from the two (a whole number of
            # physics steps a control period), and either may be a default
            raise TaskError(f"physics_rate = {physics_rate:g} Hz with control_rate = "
                            f"{self.control_rate:g} Hz ({self.substeps} physics "
                            f"step{'s' if self.substeps > 1 else ''} a period): {e}") from None
        self.method = core.INTEGRATORS[integrator]

    def bytes_per_bicycle(self) -> int:
        """What one bicycle holds (bytes): its rows of the task's arrays,
        and the generator a vector environment keeps for it."""
        floats = (len(self.model.par) + core.N_STATE + core.N_INPUT + (self.max_steps + 1)
                  + 1 + 2 + core.N_CARRY)          # speed, normals, the run's carry
        return 8 * floats + 8 * 3 + 1 + inputs.GENERATOR_BYTES   # steps, status, episodes, fell

    def _check_size(self):
        each = self.bytes_per_bicycle()
        most = inputs.MAX_TASK_BYTES // each
        if self.n > most:
            raise TaskError(
                f"num_envs = {self.n:,}: expected at most {most:,} with these options "
                f"(each environment holds {each:,} bytes; the limit keeps the task's "
                f"arrays under {inputs.MAX_TASK_BYTES / 2 ** 30:g} GiB of memory)")

    def _arrays(self):
        pars = np.ascontiguousarray(np.broadcast_to(self.model.par, (self.n, len(self.model.par))))
        pars.flags.writeable = False         # the type the core is compiled for
        self.pars = pars
        self.ys = np.zeros((self.n, core.N_STATE))
        # each bicycle's run between control periods (kernel: the AB4
        # history); zeros where ys[i] is set anew
        self.carry = np.zeros((self.n, core.N_CARRY))
        self.speed = np.zeros(self.n)
        self.steps = np.zeros(self.n, dtype=np.int64)
        self.u0 = np.zeros((self.n, core.N_INPUT))
        self.u0[:, core.IN_SPEED_MODE] = 1.0
        self.pushes = np.zeros((self.n, self.max_steps + 1))
        self.status = np.zeros(self.n, dtype=np.int64)
        self.normals = np.zeros((self.n, 2))
        self.fell = np.zeros(self.n, dtype=bool)
        self.episodes = np.zeros(self.n, dtype=np.int64)     # started, per bicycle

    # --- spaces (bounds; the environments wrap them in gymnasium Boxes)
    @property
    def action_bounds(self):
        hi = [self.max_steer_torque] + ([self.max_upper_lean] if self.upper_body else [])
        hi = np.array(hi, dtype=np.float32)
        return -hi, hi

    @property
    def observation_size(self):
        return len(self.observation_names)

    # --- episodes
    def reset_one(self, i, rng):
        """A new episode for bicycle i, drawn from rng (numpy Generator)."""
        v = float(rng.uniform(*self.speed_range))
        lean = float(rng.uniform(-0.05, 0.05))
        lean_rate = float(rng.uniform(-0.2, 0.2))
        self._start(i, rng, v, lean, lean_rate)
        # from a generator of its own, so that the draws from rng do not
        # depend on the episode's length
        pushes = np.random.default_rng(int(rng.integers(2 ** 63)))
        self.pushes[i] = self._push_schedule(pushes) if self.push_force[1] > 0 else 0.0

    def _start(self, i, rng, v, lean, lean_rate):
        self.ys[i] = self.model.state(speed=v, lean=lean, lean_rate=lean_rate).vector
        self.carry[i] = 0.0
        self.speed[i] = v
        self.u0[i, core.IN_SPEED] = v
        self.steps[i] = 0
        self.fell[i] = False
        self.episodes[i] += 1

    def _push_schedule(self, rng):
        """The lateral force (N) of each control step of an episode."""
        f = np.zeros(self.max_steps + 1)
        period = 1.0 / self.control_rate
        t = float(rng.exponential(self.push_interval))
        width = max(1, int(round(self.push_duration / period)))
        while t < self.max_steps * period:
            k = int(t / period)
            strength = float(rng.uniform(*self.push_force)) * (1.0 if rng.random() < 0.5 else -1.0)
            f[k:k + width] = strength
            # at least a period on: a push lasts at least one (width), and
            # a shorter step would loop without end (push_duration=1e-12)
            t += max(self.push_duration, period) + float(rng.exponential(self.push_interval))
        return f

    # --- one control period
    def act(self, actions, active):
        """Apply actions (n x action size) to the active bicycles for one
        control period; returns (reward, terminated, truncated) per bicycle
        (meaningful where active)."""
        a = np.asarray(actions, dtype=np.float64).reshape(self.n, -1)
        lo, hi = self.action_bounds
        a = np.clip(a, lo, hi)
        torque = np.ascontiguousarray(a[:, 0])
        aim = np.ascontiguousarray(a[:, 1]) if self.upper_body else np.zeros(self.n)
        k = np.minimum(self.steps, self.max_steps)
        force = np.ascontiguousarray(self.pushes[np.arange(self.n), k])
        active = np.ascontiguousarray(active, dtype=np.bool_)
        period = kernel.period_kernel(self.n, self.vectorised)
        period(self.ys, self.pars, self.u0, active, torque, force, aim, self.dt, self.substeps,
               self.method, self.status, self.normals, self.carry,
               kernel.shares(self.n, self.vectorised))
        self.steps[active] += 1
        self.after_period(active)
        lean = self.ys[:, core.LEAN]
        fell = ((np.abs(lean) > self.fall_lean) | (self.status != core.STATUS_OK)
                | (self.normals < 0.0).any(axis=1) | ~np.isfinite(lean))
        self.fell = fell & active
        terminated = self.fell | self.terminated_extra()
        reward = np.where(terminated & self.fell, 0.0, self.reward())
        truncated = (self.steps >= self.max_steps) & ~terminated
        return reward, terminated, truncated

    def after_period(self, active):
        """Task-specific bookkeeping after the physics (PathFollow: where on
        the path)."""

    def terminated_extra(self):
        return np.zeros(self.n, dtype=bool)

    def reward(self):
        lean = np.nan_to_num(self.ys[:, core.LEAN], nan=self.fall_lean)
        return np.clip(1.0 - (lean / self.fall_lean) ** 2, 0.0, 1.0)

    def observe(self):
        obs = np.empty((self.n, self.observation_size), dtype=np.float32)
        self._observe_bicycle(obs)
        return obs

    def _observe_bicycle(self, obs):
        y = self.ys
        obs[:, 0] = y[:, core.LEAN]
        obs[:, 1] = y[:, core.STEER]
        obs[:, 2] = y[:, core.LEAN_RATE]
        obs[:, 3] = y[:, core.STEER_RATE]
        obs[:, 4] = self.speed

    def observation_bounds(self):
        hi = np.full(self.observation_size, np.inf, dtype=np.float32)
        hi[0] = math.pi / 2
        hi[1] = math.pi
        lo = -hi
        lo[4], hi[4] = 0.0, self.speed_range[1]
        return lo, hi


def random_path(rng, length, speed, ds=0.1):
    """(x, y, heading) every ds m of a random smooth path from the origin,
    heading along x: curvature a sum of three sines (wavelengths 20-60 m),
    straight for the first 5 m, its peak no tighter than a lateral
    acceleration of 2 m/s^2 at speed (or a 10 m radius)."""
    n = int(math.ceil(length / ds)) + 1
    s = np.arange(n) * ds
    kappa = np.zeros(n)
    total = 0.0
    for _ in range(3):
        wavelength = rng.uniform(20.0, 60.0)
        amplitude = rng.uniform(-1.0, 1.0)
        total += abs(amplitude)
        kappa += amplitude * np.sin(2 * math.pi * s / wavelength + rng.uniform(0, 2 * math.pi))
    # scaled by the sum of the amplitudes (a bound on the peak, whatever
    # the length), so that a path's start does not depend on its length
    limit = min(0.1, 2.0 / max(speed, 1e-3) ** 2)
    kappa *= limit / total if total > 0 else 0.0
    kappa *= np.clip((s - 5.0) / 5.0, 0.0, 1.0)            # straight, then eased in
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)])
    x = np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(heading[1:]) + np.cos(heading[:-1])) * ds)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(heading[1:]) + np.sin(heading[:-1])) * ds)])
    return x, y, heading


class PathFollow(Balance):
    """Follow a random path at a target speed (see the module's docstring)."""

    name = "PathFollow"
    DS = 0.1               # m between path points

    def __init__(self, n, bicycle="benchmark", speed_range=(3.0, 6.0), upper_body=False,
                 n_preview=10, preview_spacing=1.0, max_path_error=2.0,
                 fall_lean=math.pi / 4, max_steer_torque=30.0, max_upper_lean=0.3,
                 control_rate=100.0, physics_rate=1000.0, max_episode_steps=1000,
                 integrator="ab4"):
        self._options(n, bicycle, speed_range, upper_body, push_interval=1.0,
                      push_force=(0.0, 0.0), push_duration=0.2, fall_lean=fall_lean,
                      max_steer_torque=max_steer_torque, max_upper_lean=max_upper_lean,
                      control_rate=control_rate, physics_rate=physics_rate,
                      max_episode_steps=max_episode_steps, integrator=integrator)
        self.n_preview = inputs.integer("n_preview", n_preview, 1, 100)
        self.preview_spacing = _positive("preview_spacing", preview_spacing, 50.0)
        self.max_path_error = _positive("max_path_error", max_path_error, 100.0)
        self.observation_names = Balance.observation_names + ("lateral_error", "heading_error") \
            + tuple(f"preview_{k + 1}_{axis}" for k in range(self.n_preview)
                    for axis in ("ahead", "right"))
        self.observation_units = Balance.observation_units + ("m", "rad") \
            + ("m",) * (2 * self.n_preview)
        ride = self.speed_range[1] * self.max_steps / self.control_rate
        length = ride * 1.05 + self.n_preview * self.preview_spacing + 10.0
        if length > inputs.MAX_PATH_LENGTH:
            raise TaskError(
                f"max_episode_steps = {self.max_steps:,}: an episode rides up to "
                f"{ride / 1000:,.1f} km (speed_range's high {self.speed_range[1]:g} m/s for "
                f"{self.max_steps:,} steps at control_rate {self.control_rate:g} Hz); its "
                f"random path may be at most {inputs.MAX_PATH_LENGTH / 1000:g} km (10 points "
                "a metre, 24 bytes each, drawn again at every reset)")
        self._length = length
        self._points = int(math.ceil(length / self.DS)) + 1
        self._check_size()
        kernel.register_for(n, self.vectorised)
        kernel.register_paths()
        jit.prepare()       # a first environment compiles the model side by side
        self._arrays()
        self.path_x = np.zeros((self.n, self._points))
        self.path_y = np.zeros((self.n, self._points))
        self.path_heading = np.zeros((self.n, self._points))
        self.index = np.zeros(self.n, dtype=np.int64)
        self.errors = np.zeros((self.n, 2))
        self.preview = np.zeros((self.n, self.n_preview, 2))

    def bytes_per_bicycle(self) -> int:
        """Balance's, and the path, the nearest point, the errors and the
        preview (bytes)."""
        return (super().bytes_per_bicycle()
                + 8 * (3 * self._points + 1 + 2 + 2 * self.n_preview))

    def course(self, i):
        """Bicycle i's path as a course to draw: a road 2 m wide, whose
        edges are where the reward reaches zero (1 m off the path)."""
        from bikesim.world.course import Course
        from bikesim.world.path import Path
        x, y, th = self.path_x[i], self.path_y[i], self.path_heading[i]
        s = np.arange(len(x)) * self.DS
        road = Path(s, x.copy(), y.copy(), th.copy(), np.gradient(th, self.DS), False,
                    "random path")
        return Course("PathFollow", None, "a random path", float(self.speed[i]), "farthest",
                      road, 2.0, road.length)

    def reset_one(self, i, rng):
        v = float(rng.uniform(*self.speed_range))
        x, y, th = random_path(rng, self._length, v, self.DS)
        m = self.path_x.shape[1]
        self.path_x[i], self.path_y[i], self.path_heading[i] = x[:m], y[:m], th[:m]
        self._start(i, rng, v, 0.0, 0.0)
        self.pushes[i] = 0.0
        self.index[i] = 0
        # bicycle i's rows alone (C-contiguous views: the compiled types):
        # the other bicycles' views are theirs, and a vector's reset stays
        # linear in N
        r = slice(i, i + 1)
        kernel.path_view(self.ys[r], self.path_x[r], self.path_y[r], self.path_heading[r],
                         self.index[r], self.DS, self.preview_spacing, self.n_preview,
                         self.errors[r], self.preview[r])

    def _view(self, which):
        if not which.any():
            return
        kernel.path_view(self.ys, self.path_x, self.path_y, self.path_heading, self.index,
                         self.DS, self.preview_spacing, self.n_preview, self.errors,
                         self.preview)

    def after_period(self, active):
        self._view(active)

    def terminated_extra(self):
        return np.abs(self.errors[:, 0]) > self.max_path_error

    def reward(self):
        e = self.errors[:, 0]
        return np.clip(1.0 - np.minimum(1.0, e * e) - (1.0 - super().reward()), 0.0, 1.0)

    def observe(self):
        obs = np.empty((self.n, self.observation_size), dtype=np.float32)
        self._observe_bicycle(obs)
        obs[:, 5:7] = self.errors
        obs[:, 7:] = self.preview.reshape(self.n, -1)
        return obs

    def observation_bounds(self):
        lo, hi = (b[:5] for b in super().observation_bounds())
        rest = np.full(self.observation_size - 5, np.inf, dtype=np.float32)
        rest[1] = math.pi
        return (np.concatenate([lo, -rest]).astype(np.float32),
                np.concatenate([hi, rest]).astype(np.float32))
