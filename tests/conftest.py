import json
import pathlib

import pytest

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
