"""Gymnasium environments on the full nonlinear bicycle (extra: ``pip
install 'bikesim[gym]'``).

Importing this package registers them::

    import gymnasium as gym
    import bikesim.gym  # noqa: F401  (registers bikesim/Balance-v0, bikesim/PathFollow-v0)
    env = gym.make("bikesim/Balance-v0", render_mode="rgb_array")
    envs = gym.make_vec("bikesim/Balance-v0", num_envs=1024)   # the batch core

or without the import, in Gymnasium's own "module:id" form:
``gym.make("bikesim.gym:bikesim/Balance-v0")``. (Gymnasium 1.0 dropped the
plugin entry points that registered installed packages' environments on
``import gymnasium``; a package's own import, or the module:id form, is how
1.x finds them.)

Tasks, spaces, rewards and terminations: ``bikesim.gym.tasks``; single
environments: ``env``; vector environments: ``vector``; the LQR experts
that serve as baselines: ``experts``.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as e:          # said once, with what to do
    raise ImportError("bikesim.gym needs gymnasium: pip install 'bikesim[gym]'") from e

MAX_EPISODE_STEPS = 1000          # 10 s at the default 100 Hz control rate
IDS = ("bikesim/Balance-v0", "bikesim/PathFollow-v0")


def register_envs() -> None:
    """Register both environments (and their vector entry points) once."""
    for name in ("Balance", "PathFollow"):
        env_id = f"bikesim/{name}-v0"
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=f"bikesim.gym.env:{name}Env",
            vector_entry_point=f"bikesim.gym.vector:{name}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )


register_envs()
