"""Check 7: bad parameters raise a clear error naming the parameter."""
import dataclasses

import numpy as np
import pytest
from conftest import load_reference

from bikesim.physics.model import Model
from bikesim.physics.parameters import Bicycle, ModelParameters, ParameterError, Rider


def test_benchmark_defaults_equal_the_reference_table():
    ref = load_reference("benchmark_parameters.json")["values"]
    assert Bicycle().as_benchmark() == ref
    assert Bicycle.from_benchmark(ref) == Bicycle()


@pytest.mark.parametrize("change, name", [
    (dict(mB=-1.0), "mB"),
    (dict(mH=0.0), "mH"),
    (dict(rR=0.0), "rR"),
    (dict(rF=-0.35), "rF"),
    (dict(IBxz=20.0), "IB"),                 # not positive definite
    (dict(IHxx=0.0001, IHyy=0.06, IHzz=0.00708, IHxz=0.0), "IH"),  # triangle
    (dict(w=0.5), "front wheel cannot touch the ground"),  # wheels overlap
    (dict(lam=1.7), "lambda"),
    (dict(zB=0.2), "zB"),
    (dict(c=float("nan")), "c"),
])
def test_bad_bicycle_parameter_is_named(change, name):
    bike = dataclasses.replace(Bicycle(), **change)
    with pytest.raises(ParameterError, match=name):
        ModelParameters(bicycle=bike)


def test_bad_rider_is_named():
    with pytest.raises(ParameterError, match="rider.mass"):
        ModelParameters(rider=Rider(mass=-2.0))
    with pytest.raises(ParameterError, match="rider inertia"):
        ModelParameters(rider=Rider(Ixz=5.0))
    # a rider too big to be carved out of the benchmark rear frame
    with pytest.raises(ParameterError, match="rear frame without the rider"):
        ModelParameters(rider=Rider(Ixx=5.0, Iyy=5.0, Izz=4.0, Ixz=0.0))


def test_valid_other_bicycle_builds():
    bike = dataclasses.replace(Bicycle(), rF=0.4, rR=0.4, w=1.1)
    Model(ModelParameters(bicycle=bike))


def test_the_closed_form_principal_moments_are_numpys():
    """An inertia tensor with y principal (every bicycle's: xz is its plane
    of symmetry) in closed form; any other through numpy's eigvalsh."""
    from bikesim.physics.parameters import _principal_moments
    rng = np.random.default_rng(2)
    for _ in range(500):
        xx, yy, zz = rng.random(3) * 10
        xz = rng.normal() * 3
        planar = np.array([[xx, 0.0, xz], [0.0, yy, 0.0], [xz, 0.0, zz]])
        np.testing.assert_allclose(_principal_moments(planar), np.linalg.eigvalsh(planar),
                                   rtol=1e-13, atol=1e-13 * np.abs(planar).max())
    general = planar + np.array([[0.0, 0.5, 0.0], [0.5, 0.0, 0.2], [0.0, 0.2, 0.0]])
    np.testing.assert_array_equal(_principal_moments(general), np.linalg.eigvalsh(general))
