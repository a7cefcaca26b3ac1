"""The Gymnasium environments (bikesim/gym): the checker, seeding, the
vector environment against single ones, the expert and random baselines,
the frames, and options that are refused by name."""

import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import gymnasium as gym          # the [gym] extra; the [test] extra pulls it in

import bikesim.gym  # noqa: F401  (registers the environments)
from bikesim.gym import tasks
from bikesim.gym.experts import BalanceExpert, PathExpert
from bikesim.physics import core

ROOT = pathlib.Path(__file__).resolve().parents[1]
IDS = ("bikesim/Balance-v0", "bikesim/PathFollow-v0")


CHECK = """
import sys, warnings
import gymnasium as gym, bikesim.gym
from gymnasium.utils.env_checker import check_env
warnings.simplefilter("error")      # any complaint of the checker fails
warnings.filterwarnings("ignore", ".*A Box observation space m")  # rates: unbounded
warnings.filterwarnings("ignore", ".*For Box action spaces, we recommend")  # N m, not [-1, 1]
env = gym.make(sys.argv[1], render_mode="rgb_array")
check_env(env.unwrapped)     # with the render check: a window for "human" too
env.reset(seed=0)
frame = env.render()
print(frame.shape, frame.dtype, frame.std() > 10)
"""


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    r = subprocess.run([sys.executable, "-c", CHECK, env_id], capture_output=True,
                       text=True, cwd=ROOT, env=env, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().splitlines()[-1] == "(360, 640, 3) uint8 True"


def test_made_by_module_and_id_without_importing_bikesim():
    code = ("import gymnasium as gym\n"
            "env = gym.make('bikesim.gym:bikesim/PathFollow-v0')\n"
            "obs, _ = env.reset(seed=0)\n"
            "print(obs.shape, env.spec.max_episode_steps)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=ROOT, check=True)
    assert r.stdout.split() == ["(27,)", "1000"]


def _roll(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    rows = [obs]
    for a in actions:
        obs, r, te, tr, _ = env.step(a)
        rows.append(obs)
        if te or tr:
            break
    return np.array(rows)


@pytest.mark.parametrize("env_id", IDS)
def test_seeding_makes_episodes_reproducible(env_id):
    env = gym.make(env_id)
    actions = np.random.default_rng(5).uniform(-3, 3, (200, 1)).astype(np.float32)
    a, b = _roll(env, 7, actions), _roll(env, 7, actions)
    c = _roll(env, 8, actions)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:5], c[:5])


@pytest.mark.parametrize("env_id", IDS)
def test_the_vector_env_is_single_envs_bit_for_bit_with_next_step_autoreset(env_id):
    from gymnasium.vector import AutoresetMode
    n, steps, seed = 4, 260, 11
    vec = gym.make_vec(env_id, num_envs=n, max_episode_steps=120)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vec.unwrapped.__class__.__name__.endswith("VectorEnv")   # the batch core
    rng = np.random.default_rng(3)
    actions = rng.uniform(-8, 8, (steps, n, 1)).astype(np.float32)
    v_obs, _ = vec.reset(seed=seed)
    v_rows = [v_obs]
    v_rew, v_done = [], []
    for k in range(steps):
        o, r, te, tr, _ = vec.step(actions[k])
        v_rows.append(o)
        v_rew.append(r)
        v_done.append(te | tr)
    ends = np.array(v_done).sum()
    assert ends >= n          # episodes ended (falls and the 120-step limit) and reset
    for i in range(n):
        env = gym.make(env_id, max_episode_steps=120)     # TimeLimit truncates
        obs, _ = env.reset(seed=seed + i)
        assert np.array_equal(obs, v_rows[0][i])
        pending = False
        for k in range(steps):
            if pending:              # NEXT_STEP: this step resets, reward 0
                obs, _ = env.reset()
                r, done = 0.0, False
            else:
                obs, r, te, tr, _ = env.step(actions[k, i])
                done = te or tr
            assert np.array_equal(obs, v_rows[k + 1][i]), (i, k)
            assert r == v_rew[k][i] and done == v_done[k][i], (i, k)
            pending = done


def _returns(env, policy, episodes, seed=0):
    out = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        env.action_space.seed(seed + ep)
        total, fell = 0.0, False
        while True:
            obs, r, te, tr, _ = env.step(policy(obs))
            total += r
            if te or tr:
                fell = te
                break
        out.append((total, fell))
    return out


def test_the_lqr_expert_scores_near_the_maximum_and_a_random_policy_falls():
    env = gym.make("bikesim/Balance-v0")
    best = env.spec.max_episode_steps          # 1 per step upright
    expert = _returns(env, BalanceExpert(env), 3)
    assert all(not fell and total > 0.99 * best for total, fell in expert), expert
    random = _returns(env, lambda obs: env.action_space.sample(), 3)
    assert all(fell and total < 0.3 * best for total, fell in random), random


def test_the_path_expert_follows_and_a_random_policy_falls():
    env = gym.make("bikesim/PathFollow-v0")
    best = env.spec.max_episode_steps
    expert = _returns(env, PathExpert(env), 3)
    assert all(not fell and total > 0.95 * best for total, fell in expert), expert
    random = _returns(env, lambda obs: env.action_space.sample(), 3)
    assert all(fell and total < 0.3 * best for total, fell in random), random


def test_path_errors_and_preview_are_in_the_bicycles_frame():
    """Right of the path is a positive lateral error; the path ahead of a
    bicycle right of it and yawed right lies ahead and to its left."""
    t = tasks.PathFollow(1)
    t.reset_one(0, np.random.default_rng(0))
    t.path_x[0] = np.arange(t.path_x.shape[1]) * t.DS       # a straight path along x
    t.path_y[0] = 0.0
    t.path_heading[0] = 0.0
    t.ys[0] = t.model.state(speed=4.0, x=2.0, y=0.5, yaw=0.1).vector
    t.index[0] = 0
    t._view(np.ones(1, bool))
    lateral, heading = t.errors[0]
    assert lateral == pytest.approx(0.5, abs=1e-9)
    assert heading == pytest.approx(0.1, abs=1e-12)
    ahead, right = t.preview[0, 0]
    # the point 1 m along the path from the nearest (x = 2): (1, -0.5) in ground axes
    c, s = math.cos(0.1), math.sin(0.1)
    assert ahead == pytest.approx(1.0 * c - 0.5 * s, abs=1e-9)
    assert right == pytest.approx(-1.0 * s - 0.5 * c, abs=1e-9)
    obs = t.observe()[0]
    assert obs[5] == pytest.approx(0.5) and obs[7] == pytest.approx(ahead)


def test_the_upper_body_action_moves_the_trunk_at_most_2_rad_s():
    env = gym.make("bikesim/Balance-v0", upper_body=True)
    assert env.action_space.shape == (2,)
    env.reset(seed=0)
    env.step(np.array([0.0, 0.3], np.float32))
    assert env.unwrapped.state[core.UPPER_LEAN] == pytest.approx(0.02, abs=1e-12)
    for _ in range(20):
        env.step(np.array([0.0, 0.3], np.float32))
    assert env.unwrapped.state[core.UPPER_LEAN] == pytest.approx(float(np.float32(0.3)), abs=1e-12)


@pytest.mark.parametrize("n", [1, 8])
def test_a_new_episode_forgets_the_run_the_last_one_carried(n):
    """Each bicycle's AB4 history goes from period to period (kernel:
    carry); a reset starts it anew, so an episode after a reset is the
    episode a new task draws from the same generator, step for step."""
    used, new = tasks.Balance(n, push_force=(0.0, 0.0)), tasks.Balance(n, push_force=(0.0, 0.0))
    everyone = np.ones(n, dtype=bool)
    for i in range(n):
        used.reset_one(i, np.random.default_rng(i))
    for _ in range(4):
        used.act(np.full((n, 1), 0.3), everyone)
    assert used.carry[:, core.C_HISTORY + core.H_AB4_ENTRIES].min() == 3.0
    for t in (used, new):
        for i in range(n):
            t.reset_one(i, np.random.default_rng(100 + i))
    assert not used.carry.any()
    for _ in range(4):
        for t in (used, new):
            t.act(np.full((n, 1), -0.2), everyone)
        np.testing.assert_array_equal(used.ys, new.ys)
        np.testing.assert_array_equal(used.carry, new.carry)


def test_pushes_come_within_their_range():
    t = tasks.Balance(1, push_interval=0.5, push_force=(40.0, 120.0))
    t.reset_one(0, np.random.default_rng(1))
    f = t.pushes[0]
    pushed = np.abs(f[f != 0])
    assert len(pushed) > 50 and pushed.min() >= 40 and pushed.max() <= 120
    assert (f > 0).any() and (f < 0).any()


@pytest.mark.parametrize("options, naming", [
    ({"speed_range": (5.0, 2.0)}, "speed_range"),
    ({"bicycle": "no_such_bicycle"}, "no_such_bicycle"),
    ({"physics_rate": 50.0}, "physics_rate"),
    ({"integrator": "euler"}, "integrator"),
    ({"render_mode": "ascii"}, "render_mode"),
])
def test_options_that_cannot_work_are_named(options, naming):
    with pytest.raises(tasks.TaskError, match=naming):
        gym.make("bikesim/Balance-v0", **options)


def test_human_mode_shows_a_window(tmp_path):
    code = ("import gymnasium as gym, bikesim.gym, bikesim.gym.env\n"
            "env = gym.make('bikesim/Balance-v0', render_mode='human')\n"
            "env.reset(seed=0)\n"
            "for _ in range(3): env.step(env.action_space.sample())\n"
            "print(tuple(bikesim.gym.env._WINDOW.size))\n"
            "env.close()")
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=ROOT, env=env, timeout=900)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "(640, 360)"


def test_the_example_search_climbs_from_falling():
    from bikesim.gym.example import random_search
    lines = []
    best, scores = random_search(iterations=3, n_envs=16, seed=0, horizon=500,
                                 out=lines.append)
    assert len(lines) == 3 and "incumbent" in lines[0]
    # the incumbent of the first round is no control at all: below the
    # weave speed it falls; the search finds gains that stay up
    assert float(lines[0].split("incumbent ")[1].split(")")[0]) < 0.6
    assert scores[-1] > 0.95 and best[0] < 0        # steer into the lean


def _road_pixels(frame):
    """Pixels of the road's grey (render/meshes.py ROAD, lit): the grass is
    green, the sky blue."""
    f = frame.astype(int)
    grey = (np.abs(f[..., 0] - f[..., 2]) < 16) & (np.abs(f[..., 1] - f[..., 2]) < 16)
    return int((grey & (f[..., 0] > 50) & (f[..., 0] < 130)).sum())


def test_pathfollow_frames_draw_each_bicycles_path_as_a_road():
    vec = gym.make_vec("bikesim/PathFollow-v0", num_envs=2, render_mode="rgb_array")
    vec.reset(seed=0)
    a, b = vec.render()
    assert _road_pixels(a) > 5000 and _road_pixels(b) > 5000
    assert (a != b).any()                      # two paths, not one drawn twice
    env = gym.make("bikesim/Balance-v0", render_mode="rgb_array")
    env.reset(seed=0)
    assert _road_pixels(env.render()) < 500    # no path to follow: no road


FORK_AFTER_VECTOR = """
import numpy as np
import gymnasium as gym, bikesim.gym
from gymnasium.vector import AsyncVectorEnv
vec = gym.make_vec("bikesim/Balance-v0", num_envs=2)      # the parallel kernel runs
vec.reset(seed=0)
for _ in range(3):
    vec.step(np.zeros((2, 1), np.float32))
vec.close()
envs = AsyncVectorEnv([lambda: gym.make("bikesim/Balance-v0")] * 2)   # fork on Linux
obs, _ = envs.reset(seed=1)
for _ in range(5):
    obs, r, te, tr, _ = envs.step(np.full((2, 1), 0.5, np.float32))
envs.close()
print("stepped", obs.shape, bool(np.isfinite(obs).all()))
"""


def test_forked_workers_survive_a_vector_env_run_before_them():
    """After the parallel kernel has run in a process, its forks still
    work: numba's threading layer is fork-safe (GNU OpenMP's is not: the
    workers of an AsyncVectorEnv died with EOFError). The process and its
    forks are the point here, so it runs in one of its own."""
    r = subprocess.run([sys.executable, "-c", FORK_AFTER_VECTOR], capture_output=True,
                       text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "fork() called from a process already using GNU OpenMP" not in r.stderr
    assert r.stdout.strip().splitlines()[-1] == "stepped (2, 5) True"
