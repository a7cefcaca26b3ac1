"""The reduced equations on a block of bicycles at once (generated
reduced_block, reduced_rolling_block; derive_lanes.py): each lane's result
is the scalar function's bit for bit, whatever the other lanes hold."""

import dataclasses

import numpy as np
import pytest

from bikesim._data.generated_eom import whipple as gen
from bikesim.physics import bicycles, derive_lanes
from bikesim.physics.resistance import Resistance

LANES = gen.BLOCK_LANES


def _lanes(seed):
    """LANES bicycles (three bicycle files, with and without rolling
    resistance) in random states under random loads: per lane (trig, wi,
    loads, par)."""
    rng = np.random.default_rng(seed)
    bikes = []
    for name in ("benchmark", "city", "two_mass_skate"):
        p = bicycles.load(name)
        bikes.append(p.as_array())
        rolled = dataclasses.replace(p, resistance=Resistance(CdA=0.5, CdA_side=1.0,
                                                               Crr_rear=0.004, Crr_front=0.005))
        bikes.append(rolled.as_array())
    lanes = []
    for k in range(LANES):
        angles = rng.uniform(-0.6, 0.6, len(gen.TRIG_NAMES) // 2)
        trig = np.concatenate([np.sin(angles), np.cos(angles)])
        wi = rng.normal(0.0, [1.0, 2.0, 15.0, 0.5])
        loads = rng.normal(0.0, 5.0, len(gen.LOAD_NAMES))
        par = bikes[k % len(bikes)].copy()
        par.flags.writeable = False
        lanes.append((trig, wi, loads, par))
    return lanes


def _block(lanes):
    S = np.zeros(gen.BLOCK_ROWS * LANES)
    rows = S.reshape(gen.BLOCK_ROWS, LANES)
    for l, (trig, wi, loads, par) in enumerate(lanes):
        for first, values in ((gen.BLOCK_TRIG, trig), (gen.BLOCK_WI, wi),
                              (gen.BLOCK_LOADS, loads), (gen.BLOCK_PAR, par)):
            rows[first:first + len(values), l] = values
    return S, rows


@pytest.mark.parametrize("scalar, block, n_out", [
    (gen.reduced, gen.reduced_block, 24),
    (gen.reduced_rolling, gen.reduced_rolling_block, 46)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_lane_is_the_scalar_function_bit_for_bit(scalar, block, n_out, seed):
    lanes = _lanes(seed)
    S, rows = _block(lanes)
    block(S)
    for l, (trig, wi, loads, par) in enumerate(lanes):
        out = np.full(n_out, np.nan)
        scalar(trig, wi, loads, par, out)
        got = rows[gen.BLOCK_OUT:gen.BLOCK_OUT + n_out, l]
        written = ~np.isnan(out)        # all but the upper lean's row (out[9], out[13])
        assert list(np.flatnonzero(~written)) == [9, 13]
        assert np.array_equal(got[written], out[written]), \
            (l, np.max(np.abs(got[written] - out[written])))


def test_a_lane_does_not_depend_on_the_others():
    a, b = _lanes(3), _lanes(4)
    mixed = [a[0]] + b[1:]
    Sa, ra = _block(a)
    Sm, rm = _block(mixed)
    gen.reduced_rolling_block(Sa)
    gen.reduced_rolling_block(Sm)
    assert np.array_equal(ra[gen.BLOCK_OUT:, 0], rm[gen.BLOCK_OUT:, 0])


def test_the_block_layout_holds_every_array():
    sizes = {"trig": len(gen.TRIG_NAMES), "wi": len(gen.INDEPENDENT_NAMES),
             "loads": len(gen.LOAD_NAMES), "par": len(gen.PARAMETER_NAMES), "out": 46}
    first, rows = derive_lanes.layout(sizes)
    assert (gen.BLOCK_TRIG, gen.BLOCK_WI, gen.BLOCK_LOADS, gen.BLOCK_PAR, gen.BLOCK_OUT) == \
        tuple(first[a] for a in derive_lanes.ARRAYS)
    assert gen.BLOCK_ROWS == rows
