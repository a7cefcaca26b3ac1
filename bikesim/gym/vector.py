"""Vector environments on the batch core: N bicycles stepped by one
compiled call across the cores (kernel.py), not N Python copies.

``gymnasium.make_vec("bikesim/Balance-v0", num_envs=N)`` makes one (the
registered ``vector_entry_point``). Autoreset is Gymnasium's default,
``AutoresetMode.NEXT_STEP``: the step after an episode ends resets that
bicycle (its action is ignored) and returns the new episode's first
observation with reward 0 and neither flag set. ``reset(seed=s)`` seeds
bicycle i with s + i, as SyncVectorEnv does, so bicycle i's episodes are
those of a single environment reset with seed s + i.
"""

from __future__ import annotations

import numpy as np

import gymnasium as gym
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from bikesim.gym import tasks


class BikeVectorEnv(VectorEnv):
    TASK = tasks.Balance
    metadata = {"render_modes": ["rgb_array"], "render_fps": 100,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs=1, render_mode=None, max_episode_steps=1000, **options):
        if render_mode not in (None, "rgb_array"):
            raise tasks.TaskError(f"render_mode = {render_mode!r}: a vector environment "
                                  "renders 'rgb_array' frames (or None)")
        self.task = self.TASK(num_envs, max_episode_steps=max_episode_steps, **options)
        self.num_envs = self.task.n
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=int(round(self.task.control_rate)))
        lo, hi = self.task.action_bounds
        self.single_action_space = spaces.Box(lo, hi, dtype=np.float32)
        lo, hi = self.task.observation_bounds()
        self.single_observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs = [None] * self.num_envs
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._views = None

    def reset(self, *, seed=None, options=None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = gym.utils.seeding.np_random(s)
            self.task.reset_one(i, self._rngs[i])
        self._needs_reset[:] = False
        return self.task.observe(), {}

    def step(self, actions):
        active = ~self._needs_reset
        reward, terminated, truncated = self.task.act(actions, active)
        for i in np.flatnonzero(self._needs_reset):
            self.task.reset_one(int(i), self._rngs[i])
        reward = np.where(active, reward, 0.0)
        terminated = terminated & active
        truncated = truncated & active
        self._needs_reset = terminated | truncated
        return self.task.observe(), reward, terminated, truncated, {}

    def render(self):
        """The frames of every bicycle (a tuple of H x W x 3 arrays)."""
        if self.render_mode is None:
            return None
        if self._views is None:
            from bikesim.gym.env import _View
            from bikesim.render.camera import Camera
            view = _View(self.task.params, "rgb_array", self.metadata["render_fps"])
            self._views = (view, [Camera(self.task.params, "chase")
                                  for _ in range(self.num_envs)])
        view, cameras = self._views
        frames = []
        for i, camera in enumerate(cameras):      # one context, a camera each
            view.off.camera = camera
            frames.append(view.frame(self.task.ys[i], self.task, i))
        return tuple(frames)

    def close_extras(self, **kwargs):
        self._views = None


class BalanceVectorEnv(BikeVectorEnv):
    TASK = tasks.Balance


class PathFollowVectorEnv(BikeVectorEnv):
    TASK = tasks.PathFollow
