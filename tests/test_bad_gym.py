"""Bad input to the Gymnasium environments (issue 21): options at make
time, seeds and options at reset, actions at step. Each is refused with a
ValueError or TypeError naming the option or the action and what it must
be, or gives a valid result: a finite observation of the space's shape and
a finite reward; never another exception, never a NaN.

The property tests build the environments of the actions once for the
module (the numba kernels are compiled already, by conftest)."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import gymnasium as gym

import bikesim.gym  # noqa: F401  (registers the environments)
from bikesim.errors import InputError
from bikesim.gym import env as single, inputs, tasks, vector

# --- what a user might pass anywhere: right, wrong and nasty values
NASTY = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), st.integers(-2 ** 70, 2 ** 70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=6),
    st.binary(max_size=4), st.complex_numbers(max_magnitude=10),
    st.lists(st.floats(-20, 20), max_size=3), st.dictionaries(st.text(max_size=3),
                                                              st.integers(), max_size=2),
    st.frozensets(st.integers(0, 3), max_size=3), st.sets(st.floats(0, 9), max_size=3),
    st.sampled_from([np.int64(3), np.float32(2.5), np.nan, math.inf, "no", "True", (1, 2, 3),
                     np.array([1.0, 2.0]), object()]),
)

NUMBER_OPTIONS = {   # option: values that make sense, for the valid half of the draws
    "speed_range": st.tuples(st.floats(0.5, 8), st.floats(8, 15)),
    "push_interval": st.floats(1e-9, 1e6), "push_force": st.tuples(st.floats(0, 50),
                                                                   st.floats(50, 2000)),
    "push_duration": st.floats(1e-12, 10), "fall_lean": st.floats(0.01, 1.5),
    "max_steer_torque": st.floats(0.1, 1000), "max_upper_lean": st.floats(0.01, 1),
    "control_rate": st.floats(10, 1000), "physics_rate": st.floats(100, 100000),
    "max_episode_steps": st.integers(-2, 3000), "upper_body": st.booleans(),
    "integrator": st.sampled_from(["ab4", "rk4", "euler"]),
    "bicycle": st.sampled_from(["benchmark", "city", "no_such_bicycle", "", "a\0b",
                                "/no/such/file.toml", 5, None, b"benchmark"]),
    "n_preview": st.integers(-1, 120), "preview_spacing": st.floats(0.01, 60),
    "max_path_error": st.floats(0.01, 200),
    "num_envs": st.one_of(st.integers(-2, 6), st.sampled_from([10 ** 9, 2.5, "3", True])),
    "render_mode": st.sampled_from([None, None, "rgb_array", "ascii", 3, ["human"]]),
    "no_such_option": st.integers(),
}
MAKERS = {
    "Balance": single.BalanceEnv, "PathFollow": single.PathFollowEnv,
    "Balance vector": vector.BalanceVectorEnv, "PathFollow vector": vector.PathFollowVectorEnv,
}


def _half(good, bad):
    """good or bad, even odds (one_of would weigh each of bad's branches as one)."""
    return st.booleans().flatmap(lambda ok: good if ok else bad)


def _options():
    def one(name):
        return _half(NUMBER_OPTIONS[name], NASTY) if name != "num_envs" \
            else NUMBER_OPTIONS[name]
    return st.lists(st.sampled_from(sorted(NUMBER_OPTIONS)), max_size=3, unique=True).flatmap(
        lambda names: st.fixed_dictionaries({n: one(n) for n in names}))


def _valid(env, obs, reward=0.0):
    space = env.observation_space
    assert obs.shape == space.shape and obs.dtype == np.float32
    assert np.isfinite(obs).all(), obs
    assert np.isfinite(reward).all()


def _named(error, names):
    """The refusal is a ValueError/TypeError that names what was wrong."""
    assert isinstance(error, (ValueError, TypeError)), repr(error)
    text = str(error)
    assert any(n in text for n in names), (text, names)
    assert "Traceback" not in text


@given(kind=st.sampled_from(sorted(MAKERS)), options=_options())
def test_options_are_refused_by_name_or_make_a_valid_environment(kind, options):
    options = dict(options)
    if "vector" not in kind:
        options.pop("num_envs", None)
    if kind.startswith("Balance"):
        for name in ("n_preview", "preview_spacing", "max_path_error"):
            options.pop(name, None)
    try:
        env = MAKERS[kind](**options)
    except (ValueError, TypeError) as e:
        _named(e, [*options, "num_envs"])
        assert isinstance(e, InputError), repr(e)     # the CLI's kind, shown as one line
        event("refused")
        return
    event("built")
    assert set(options) <= set(single.task_options(env.TASK)) | {"num_envs", "render_mode"}
    obs, _ = env.reset(seed=0)
    _valid(env, obs)
    obs, reward, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    _valid(env, obs, reward)
    env.close()


# --- actions: the environments built once for the module
ENVS = {
    "Balance": single.BalanceEnv(),
    "Balance upper body": single.BalanceEnv(upper_body=True),
    "PathFollow": single.PathFollowEnv(),
    "Balance vector": vector.BalanceVectorEnv(num_envs=4),
    "PathFollow vector upper body": vector.PathFollowVectorEnv(num_envs=3, upper_body=True),
}
for _env in ENVS.values():
    _env.reset(seed=0)

SHAPES = st.sampled_from([(), (0,), (1,), (2,), (3,), (1, 1), (3, 1), (4, 1), (4, 2), (3, 2),
                          (4,), (2, 2, 1)])
ACTIONS = st.one_of(
    hnp.arrays(st.sampled_from([np.float32, np.float64, np.int64, np.int8, np.bool_,
                                np.complex128, np.uint16]), SHAPES,
               elements={"allow_nan": True, "allow_infinity": True}),
    hnp.arrays(np.float64, SHAPES, elements=st.floats(-40, 40)),
    NASTY, st.lists(st.one_of(st.floats(), st.text(max_size=2), st.none()), max_size=4),
    st.lists(st.lists(st.floats(-40, 40), min_size=1, max_size=2), max_size=4),
)


def _of_shape(env):
    """Actions of the space's shape: within the bounds, beyond them
    (clipped), and now and then a NaN or an infinity."""
    shape = env.action_space.shape
    return st.one_of(
        hnp.arrays(st.sampled_from([np.float32, np.float64]), shape,
                   elements=st.floats(-50, 50, width=32)),
        hnp.arrays(np.int64, shape, elements=st.integers(-100, 100)),
        hnp.arrays(np.float64, shape, elements={"allow_nan": True, "allow_infinity": True}),
        hnp.arrays(np.float32, shape, elements=st.floats(-30, 30, width=32)).map(np.ndarray.tolist))


@given(which=st.sampled_from(sorted(ENVS)), data=st.data())
def test_actions_are_refused_by_name_or_step_to_a_valid_result(which, data):
    env = ENVS[which]
    action = data.draw(_half(_of_shape(env), ACTIONS), label="action")
    before = env.task.ys.copy()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # the clipping warning
            obs, reward, terminated, truncated, _ = env.step(action)
    except (ValueError, TypeError) as e:
        _named(e, ["action"])
        assert isinstance(e, inputs.ActionError), repr(e)
        assert str(env.action_space.shape) in str(e)          # what it must be
        assert np.array_equal(env.task.ys, before)           # nothing stepped
        event("refused")
        return
    event("stepped")
    _valid(env, obs, reward)
    if np.any(terminated) or np.any(truncated):
        if "vector" not in which:
            env.reset()


@given(which=st.sampled_from(sorted(ENVS)),
       seed=_half(st.one_of(st.none(), st.integers(0, 2 ** 80), st.lists(st.one_of(
           st.none(), st.integers(-3, 2 ** 40)), min_size=3, max_size=4)),
           st.one_of(NASTY, st.lists(st.one_of(st.none(), st.floats(), st.text(max_size=1)),
                                     min_size=3, max_size=4))),
       options=_half(st.sampled_from([None, {}]), NASTY))
def test_reset_refuses_bad_seeds_and_options_by_name(which, seed, options):
    env = ENVS[which]
    try:
        obs, info = env.reset(seed=seed, options=options)
    except (ValueError, TypeError) as e:
        _named(e, ["seed", "reset options"])
        assert isinstance(e, InputError), repr(e)
        event("refused")
        return
    event("reset")
    _valid(env, obs)


# --- the examples and more of their kinds, through gym.make
def _make(env_id, **kw):
    return gym.make(env_id, **kw)


def _make_vec(env_id, **kw):
    return gym.make_vec(env_id, **kw)


BAD_OPTIONS = [
    (_make, "bikesim/Balance-v0", {"bicycle": 5}, TypeError, "bicycle = 5"),
    (_make, "bikesim/Balance-v0", {"bicycle": b"benchmark"}, TypeError, "bicycle"),
    (_make, "bikesim/Balance-v0", {"bicycle": "/no/such/bicycle.toml"}, ValueError, "bicycle"),
    (_make, "bikesim/Balance-v0", {"upper_body": "no"}, TypeError, "upper_body = 'no'"),
    (_make, "bikesim/PathFollow-v0", {"upper_body": 1}, TypeError, "upper_body"),
    (_make, "bikesim/Balance-v0", {"speed_range": (math.nan, 3.0)}, ValueError, "speed_range"),
    (_make, "bikesim/Balance-v0", {"speed_range": "fast"}, TypeError, "speed_range"),
    (_make, "bikesim/Balance-v0", {"speed_range": {2.0, 5.0}}, TypeError, "speed_range"),
    (_make, "bikesim/Balance-v0", {"push_force": np.zeros((2, 2))}, TypeError, "push_force"),
    (_make, "bikesim/Balance-v0", {"max_steer_torque": "30"}, TypeError, "max_steer_torque"),
    (_make, "bikesim/Balance-v0", {"fall_lean": math.inf}, ValueError, "fall_lean"),
    (_make, "bikesim/Balance-v0", {"integrator": []}, TypeError, "integrator"),
    (_make, "bikesim/Balance-v0", {"control_rate": 1e-300}, ValueError, "control_rate"),
    (_make, "bikesim/Balance-v0", {"n_preview": 3}, TypeError, "n_preview"),
    (_make, "bikesim/PathFollow-v0", {"n_preview": 2.5}, TypeError, "n_preview"),
    # (gym.make itself fails on a render mode that is no string: the class)
    (lambda _, **kw: single.BalanceEnv(**kw), "", {"render_mode": ["human"]}, TypeError,
     "render_mode"),
    (lambda _, **kw: vector.BalanceVectorEnv(**kw), "", {"render_mode": "human"}, ValueError,
     "render_mode"),
    (_make_vec, "bikesim/Balance-v0", {"num_envs": 2.5}, TypeError, "num_envs = 2.5"),
    (_make_vec, "bikesim/Balance-v0", {"num_envs": "3"}, TypeError, "num_envs"),
    (_make_vec, "bikesim/Balance-v0", {"num_envs": 0}, ValueError, "num_envs = 0"),
    (_make_vec, "bikesim/PathFollow-v0", {"num_envs": -4}, ValueError, "num_envs"),
    (_make_vec, "bikesim/Balance-v0", {"num_envs": 10 ** 9}, ValueError, "bytes"),
    (_make_vec, "bikesim/PathFollow-v0", {"num_envs": 10 ** 9}, ValueError, "GiB"),
    (_make_vec, "bikesim/Balance-v0", {"num_envs": 2, "max_episode_steps": 10 ** 12},
     ValueError, "max_episode_steps"),
    (_make_vec, "bikesim/PathFollow-v0", {"num_envs": 2, "max_episode_steps": 900_000,
                                        "speed_range": (3.0, 15.0)},
     ValueError, "km"),
]


@pytest.mark.parametrize("maker, env_id, options, kind, naming", BAD_OPTIONS)
def test_bad_options_are_refused_naming_the_option(maker, env_id, options, kind, naming):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # gymnasium's own render-mode warning
        with pytest.raises(kind, match=naming.replace("(", r"\(")) as caught:
            maker(env_id, **options)
    assert isinstance(caught.value, InputError)


def test_num_envs_limit_states_the_bytes_per_environment_and_holds():
    with pytest.raises(tasks.TaskError) as caught:
        vector.BalanceVectorEnv(num_envs=10 ** 9)
    text = str(caught.value)
    each = int(text.split("holds ")[1].split(" bytes")[0].replace(",", ""))
    most = int(text.split("at most ")[1].split(" ")[0].replace(",", ""))
    assert most * each <= inputs.MAX_TASK_BYTES < (most + 1) * each
    env = tasks.Balance(2)
    assert env.bytes_per_bicycle() == each
    # what the task holds per bicycle is what the limit counts
    held = sum(a.nbytes for a in (env.pars, env.ys, env.carry, env.speed, env.steps, env.u0,
                                  env.pushes, env.status, env.normals, env.fell,
                                  env.episodes)) / 2
    assert held + inputs.GENERATOR_BYTES == each


SINGLE_ACTIONS = [[], [1.0, 2.0, 3.0], "left", None, {"torque": 1.0}, 1 + 2j, [1 + 0j],
                  math.nan, [math.nan], [math.inf], [-math.inf], 5.0, [[1.0]], [True],
                  ["1.0"], [None], [[1.0], [2.0, 3.0]]]


@pytest.mark.parametrize("action", SINGLE_ACTIONS, ids=repr)
@pytest.mark.parametrize("env_id", ["bikesim/Balance-v0", "bikesim/PathFollow-v0"])
def test_bad_actions_are_refused_naming_the_action_and_the_space(env_id, action):
    env = gym.make(env_id)
    env.reset(seed=0)
    state = env.unwrapped.state.copy()
    with pytest.raises((inputs.ActionError, inputs.ActionTypeError)) as caught:
        env.step(action)
    text = str(caught.value)
    assert text.startswith("action = ") and "(1,)" in text and "[-30, 30]" in text
    assert np.array_equal(env.unwrapped.state, state)     # not stepped, not a fall
    assert not env.unwrapped.task.fell[0]


def test_a_nan_action_is_refused_not_scored_as_a_fall():
    env = gym.make("bikesim/Balance-v0")
    env.reset(seed=3)
    with pytest.raises(ValueError, match=r"action\[0\] is nan"):
        env.step(np.array([np.nan], np.float32))
    obs, reward, terminated, *_ = env.step(np.zeros(1, np.float32))   # goes on as before
    assert not terminated and reward > 0.9


def test_with_upper_body_a_one_value_action_is_an_error():
    env = gym.make("bikesim/Balance-v0", upper_body=True)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\).*\[-30, 30\] x \[-0\.3, 0\.3\]"):
        env.step(np.zeros(1, np.float32))
    env.step(np.zeros(2, np.float32))


@pytest.mark.parametrize("actions, naming", [
    (np.zeros((3, 1)), r"shape \(3, 1\)"), (np.zeros(4), r"shape \(4,\)"),
    (0.0, r"shape \(\)"), (np.zeros((4, 2)), r"shape \(4, 2\)"),
    (np.full((4, 1), np.nan), r"actions\[0, 0\] is nan"),
    (np.array([[0.0], [0.0], [np.inf], [0.0]]), r"actions\[2, 0\] is inf"),
    (np.array([["a"]] * 4), "dtype"), ([None] * 4, "dtype"),
])
def test_bad_vector_actions_are_refused_naming_the_shape(actions, naming):
    envs = gym.make_vec("bikesim/Balance-v0", num_envs=4)
    envs.reset(seed=0)
    state = envs.unwrapped.task.ys.copy()
    with pytest.raises((ValueError, TypeError), match=naming) as caught:
        envs.step(actions)
    assert "(4, 1)" in str(caught.value)
    assert np.array_equal(envs.unwrapped.task.ys, state)


@pytest.mark.parametrize("env_id", ["bikesim/Balance-v0", "bikesim/PathFollow-v0"])
def test_out_of_bounds_actions_are_clipped_with_one_warning(env_id):
    """The documented choice (Pendulum's and MountainCarContinuous's): a
    finite action outside the bounds acts as the bound, said once."""
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=1)
    b.reset(seed=1)
    with pytest.warns(UserWarning, match="clipped") as said:
        obs_a = [a.step(np.array([500.0], np.float32))[0] for _ in range(3)]
    obs_b = [b.step(np.array([30.0], np.float32))[0] for _ in range(3)]
    assert sum("clipped" in str(w.message) for w in said) == 1
    assert all(np.array_equal(x, y) for x, y in zip(obs_a, obs_b))
    assert "clipped" in single.BikeEnv.step.__doc__
    with pytest.warns(UserWarning, match="clipped"):      # a new environment: said again
        c = gym.make(env_id)
        c.reset(seed=1)
        assert np.array_equal(c.step([2 ** 70])[0], obs_b[0])   # a Python int past int64


@pytest.mark.parametrize("seed, naming", [
    (1.5, "seed = 1.5"), ("x", "seed = 'x'"), (-1, "seed = -1"), ([1, 2], "seed = \\[1, 2\\]"),
    (True, "seed = True"),
])
def test_bad_seeds_are_refused_by_name(seed, naming):
    env = gym.make("bikesim/Balance-v0")
    with pytest.raises((ValueError, TypeError), match=naming):
        env.reset(seed=seed)
    obs, _ = env.reset(seed=np.int64(4))          # a numpy integer is an integer
    assert np.array_equal(obs, env.reset(seed=4)[0])


@pytest.mark.parametrize("seed, naming", [
    ("abc", "seed = 'abc'"), ([1, 2], "2 seeds for 3"), ([0, 1, -2], r"seed\[2\] = -2"),
    ([0, 1.5, 2], r"seed\[1\] = 1.5"), (2.0, "seed = 2.0"), ({0, 1, 2}, "seed = "),
])
def test_bad_vector_seeds_are_refused_by_name(seed, naming):
    envs = gym.make_vec("bikesim/PathFollow-v0", num_envs=3)
    with pytest.raises((ValueError, TypeError), match=naming):
        envs.reset(seed=seed)
    obs, _ = envs.reset(seed=np.int64(7))
    assert np.array_equal(obs, envs.reset(seed=7)[0])


@pytest.mark.parametrize("make", [lambda: gym.make("bikesim/Balance-v0"),
                                  lambda: gym.make_vec("bikesim/Balance-v0", num_envs=2)])
def test_reset_options_the_environments_do_not_take_are_refused(make):
    env = make()
    with pytest.raises(ValueError, match="reset options 'speed'"):
        env.reset(options={"speed": 4.0})
    with pytest.raises(TypeError, match="reset options"):
        env.reset(options=["speed"])
    env.reset(options={})


@pytest.mark.parametrize("cls", [single.BalanceEnv, vector.PathFollowVectorEnv])
def test_step_before_reset_is_refused(cls):
    env = cls()
    with pytest.raises(inputs.ResetNeeded, match=r"reset\(\) first"):
        env.step(np.zeros(env.action_space.shape, np.float32))


def test_unknown_options_are_named_with_those_the_task_takes():
    with pytest.raises(TypeError, match="unknown option 'speed'.*speed_range"):
        single.BalanceEnv(speed=4.0)


def test_tiny_pushes_end_the_schedule_and_last_a_period():
    """push_duration 1e-12 s looped without end (t advanced by nothing)."""
    t = tasks.Balance(1, push_interval=1e-9, push_duration=1e-12)
    t.reset_one(0, np.random.default_rng(0))
    assert (t.pushes[0] != 0).mean() > 0.99        # pushed every period


def test_a_pathfollow_reset_views_only_its_own_bicycle():
    """A vector's reset was quadratic in N: every bicycle's reset searched
    every path again."""
    t = tasks.PathFollow(3)
    for i in range(3):
        t.reset_one(i, np.random.default_rng(i))
    t.index[1] = 5                                     # another bicycle's own state
    t.reset_one(0, np.random.default_rng(9))
    assert t.index[1] == 5


def test_the_experts_refuse_another_environment_and_observation_by_name():
    from bikesim.gym.experts import BalanceExpert, PathExpert
    with pytest.raises(TypeError, match="PathFollow environment"):
        PathExpert(ENVS["Balance"])
    with pytest.raises(TypeError, match="Balance environment"):
        BalanceExpert(gym.make("CartPole-v1"))
    expert = BalanceExpert(ENVS["Balance"])
    with pytest.raises(ValueError, match=r"observation of shape \(3,\): expected \(5,\)"):
        expert(np.zeros(3, np.float32))
    assert expert(np.zeros(5, np.float32)).shape == (1,)
