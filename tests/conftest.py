import json
import os
import pathlib

import pytest
from hypothesis import HealthCheck, settings

# property tests: 300 generated cases per surface in CI; a longer run on
# demand: BIKESIM_HYPOTHESIS=long python -m pytest tests/test_properties.py
settings.register_profile("ci", max_examples=300, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("BIKESIM_HYPOTHESIS", "ci"))

ROOT = pathlib.Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "reference"


def load_reference(name):
    path = REFERENCE / name
    if not path.exists():
        pytest.fail(f"reference data missing: {path} (the tests need "
                    "../shared/reference beside the project)")
    return json.loads(path.read_text())


@pytest.fixture(scope="session", params=["rk4", "ab4"])
def model(request):
    """The benchmark bicycle with the default rider, once per integrator."""
    from bikesim.physics.model import Model
    return Model(integrator=request.param)


@pytest.fixture(scope="session")
def bare_model():
    """The benchmark bicycle without a separate upper body."""
    from bikesim.physics.model import Model
    from bikesim.physics.parameters import NO_RIDER, ModelParameters
    return Model(ModelParameters(rider=NO_RIDER))


def pytest_configure(config):
    """Compile the model, the riders' and the terrain's loops and the gym's
    kernels once, here, before any test
    (and before pytest-xdist starts its workers): in a fresh clone every
    worker and every test's subprocess would otherwise compile them at the
    same time, each for a minute or more. Cached, this takes a second."""
    if hasattr(config, "workerinput"):        # an xdist worker: done already
        return
    import numpy as np

    from bikesim.gym import tasks
    from bikesim.physics import ground, jit, terrain_geometry
    # every loop the suite rides, in one compile step side by side: the
    # rider's and the riders' blocks (importing them registers them), the
    # terrain's (registered by the commands that ride it); compiled where
    # a test first needs one, two workers would compile it at once
    from bikesim.rider import block_kernel, kernel, terrain_kernel  # noqa: F401
    ground.register_compile()
    terrain_geometry.register_compile()
    terrain_kernel.register_compile()
    jit.prepare()
    for task in (tasks.Balance, tasks.PathFollow):
        t = task(1)
        t.reset_one(0, np.random.default_rng(0))
        t.act(np.zeros((1, 1)), np.ones(1, dtype=bool))


def _handlers():
    import signal
    return {s: signal.getsignal(s) for s in (signal.SIGTERM, getattr(signal, "SIGHUP", None))
            if s is not None}


@pytest.fixture(autouse=True)
def _signal_handlers_restored():
    """cli.main installs SIGTERM/SIGHUP handlers that raise in the main
    thread (to keep a run's log): after a test that called it in-process,
    the test process's own are put back, so that a SIGTERM to pytest (a
    timeout, xdist shutting a worker down) ends pytest as it should."""
    import signal
    saved = _handlers()
    yield
    for s, handler in saved.items():
        if signal.getsignal(s) is not handler:
            signal.signal(s, handler)


@pytest.fixture
def run_cli(capfd):
    """``run_cli(*argv) -> (code, stdout, stderr)``: the ``bikesim`` command
    in this process (no interpreter start, no imports again, the compiled
    model already loaded), its output captured at the file descriptors so
    that what numba or SDL write is caught too. What ``main`` changes in
    the process is put back after the test: the environment variables it
    sets by default and the cwd (its signal handlers: see above)."""
    environ, cwd = dict(os.environ), os.getcwd()

    def run(*argv):
        from bikesim.cli import main
        capfd.readouterr()                      # what came before is not this command's
        code = main([str(a) for a in argv])
        out, err = capfd.readouterr()
        return code, out, err

    yield run
    for key in set(os.environ) - set(environ):    # main's setdefaults
        del os.environ[key]
    os.environ.update(environ)
    os.chdir(cwd)


@pytest.fixture(scope="module")
def pygame_sdl():
    """pygame with SDL's joystick layer up (no window): SDL virtual
    joysticks and haptic lookups (test_haptic, test_ff_check)."""
    import pygame
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    pygame.display.init()
    pygame.joystick.init()
    return pygame
