"""Engines in lockstep (rider.lockstep, the ride sweep's stepping): each
engine ends bit for bit as its own Engine.run would, whatever the block
holds: riders that fall at different times, a path rider that reaches
the end of its path while the others ride on, bicycles with and without
rolling resistance side by side, both integrators, lanes with no rider;
and the engines the block cannot step go alone, to the same end."""

import dataclasses

import numpy as np
import pytest

from bikesim.loop import config
from bikesim.loop.engine import Engine, ZeroSource
from bikesim.physics.model import Model
from bikesim.physics.parameters import Bicycle, ModelParameters
from bikesim.physics.resistance import Resistance
from bikesim.rider import lockstep
from bikesim.rider.design import Tuning
from bikesim.rider.rider import Rider
from bikesim.world.path import Path

SECONDS = 2.5
ROLLING = Resistance(CdA=0.5, CdA_side=1.0, Crr_rear=0.004, Crr_front=0.005)


class Recorder:
    """A listener keeping copies of everything the engine publishes."""

    def __init__(self):
        self.batches, self.events = [], []

    def on_batch(self, batch):
        self.batches.append((batch.times.copy(), batch.states.copy(), batch.inputs.copy(),
                             batch.outputs.copy(), batch.output_steps.copy(),
                             {k: v.copy() for k, v in batch.extras.items()}))

    def on_event(self, event):
        self.events.append((event.time, event.kind, event.message, dict(event.values)))

    def close(self):
        pass


def _params(k):
    bike = dataclasses.replace(Bicycle(), c=0.06 + 0.012 * (k % 4), mB=75.0 + 4.0 * k)
    params = ModelParameters(bicycle=bike)
    return dataclasses.replace(params, resistance=ROLLING) if k % 3 == 1 else params


def _engines(count, integrator="rk4", rider="balance", push=0.0, path=None, sets=(),
             speed=4.0):
    """count engines of varied bicycles (and a recorder on each), each
    built afresh (the same arguments give the same rides)."""
    sets = [f"physics.integrator={integrator}", "events.on_fall=stop",
            f"initial.speed={speed!r}", *sets]
    if path is not None:
        x, y, heading = path.start
        sets += [f"initial.x={x!r}", f"initial.y={y!r}", f"initial.heading={heading!r}"]
    cfg = config.load(sets=sets)
    out = []
    for k in range(count):
        model = Model(_params(k), integrator)
        r = None
        if rider is not None:
            r = Rider(model, rider, _tuning_for(cfg), path, speed=speed, keep_design=True)
        rec = Recorder()
        # each bicycle pushed a little harder: the weak ones fall, at their own times
        source = ZeroSource(push * (1.0 + 0.15 * k), 0.5, 0.2)
        out.append((Engine(model, cfg, source, [rec], rider=r), rec))
    return out


def _tuning_for(cfg):
    return dataclasses.replace(Tuning.from_config(cfg["rider"]), min_speed=2.0,
                               max_speed=6.0)


def _same(a, b):
    """Two engines and their recorders ended alike, bit for bit."""
    (ea, ra), (eb, rb) = a, b
    assert ra.events == rb.events
    assert ea.steps == eb.steps and ea.t == eb.t and ea.stopped == eb.stopped
    assert ea.finished == eb.finished
    np.testing.assert_array_equal(ea.state.vector, eb.state.vector)
    assert ea.state.t == eb.state.t
    assert len(ra.batches) == len(rb.batches)
    for x, y in zip(ra.batches, rb.batches):
        for p, q in zip(x[:5], y[:5]):
            np.testing.assert_array_equal(p, q)
        assert x[5].keys() == y[5].keys()
        for key in x[5]:
            np.testing.assert_array_equal(x[5][key], y[5][key])
    if ea.rider is not None:
        np.testing.assert_array_equal(ea.rider.rs, eb.rider.rs)
        np.testing.assert_array_equal(ea.rider.ring, eb.rider.ring)
    np.testing.assert_array_equal(ea.data.work.history, eb.data.work.history)


def _check(make, count):
    together = make()
    results = lockstep.run([e for e, _ in together], SECONDS)
    for k in range(count):
        alone = make()[k]
        result = alone[0].run(SECONDS, realtime=False)
        _same(together[k], alone)
        assert results[k].steps == result.steps and results[k].stopped == result.stopped
        assert [(e.time, e.kind) for e in results[k].events] == \
            [(e.time, e.kind) for e in result.events]
    return together


@pytest.mark.parametrize("integrator", ["rk4", "ab4"])
def test_riders_in_lockstep_fall_as_each_alone(integrator):
    # eleven: a block of eight and one of three; pushes that fell some
    together = _check(lambda: _engines(11, integrator, push=800.0), 11)
    stopped = [e.stopped for e, _ in together]
    assert "fall" in stopped and None in stopped          # the block held both
    times = {e.steps for e, _ in together if e.stopped}
    assert len(times) > 1                                 # at steps of their own


def test_a_path_rider_that_reaches_its_end_leaves_the_block():
    path = Path.from_points([(0.0, 0.0), (2.0, 0.0), (4.0, 0.2), (6.0, 0.6)])
    together = _check(lambda: _engines(3, path=path, rider="path", speed=3.0), 3)
    assert all(e.finished for e, _ in together)


def test_two_engines_ride_alone_as_a_block_of_two_would_cost_more(monkeypatch):
    assert lockstep.MIN_LANES == 3

    def no_block(*args):
        raise AssertionError("stepped in a block")
    monkeypatch.setattr(lockstep, "_run_block", no_block)
    _check(lambda: _engines(2), 2)
    with pytest.raises(AssertionError, match="stepped in a block"):
        lockstep.run([e for e, _ in _engines(3)], SECONDS)


def test_a_ride_that_ends_early_leaves_the_others_going():
    # a bicycle at 2 m/s with no rider falls; the one at 5 m/s rides on
    def make():
        slow = _engines(1, rider=None, speed=2.0, sets=["initial.lean_rate=0.5"])
        fast = _engines(2, rider=None, speed=5.0)
        return slow + fast
    together = _check(make, 3)
    assert together[0][0].stopped == "fall" and together[1][0].stopped is None


def test_engines_the_block_cannot_step_go_alone_to_the_same_end():
    def make():
        return _engines(3, push=1400.0, sets=["events.on_fall=reset"])
    assert lockstep.alone_because(make()[0][0]) == "a fall resets it"
    together = _check(make, 3)
    assert any(kind == "reset" for _, kind, _, _ in together[0][1].events)


def test_the_sweeps_rides_in_blocks_give_each_bicycles_figures():
    from bikesim.sweep.ride import Rides
    from bikesim.sweep.spec import Ride
    rides = Rides(Ride(seconds=2.0, speed=4.0, rider="balance", push=1200.0, push_at=0.5))
    bikes = [_params(k) for k in range(5)]
    not_a_bicycle = object()            # its row gets the error its ride raises alone
    with pytest.raises(Exception) as alone_error:
        rides.run(not_a_bicycle)
    many = rides.run_many(bikes[:2] + [not_a_bicycle] + bikes[2:])
    assert type(many[2]) is alone_error.type and str(many[2]) == str(alone_error.value)
    alone = [rides.run(p) for p in bikes]
    assert many[:2] + many[3:] == alone
    assert any(r["fell"] for r in alone) and not all(r["fell"] for r in alone)


def test_a_ride_sweeps_chunks_fill_the_blocks():
    from bikesim.rider.block_kernel import LANES
    from bikesim.sweep import runner
    assert runner.RIDE_BLOCK == LANES


def test_a_block_that_fails_leaves_each_ride_to_itself(monkeypatch):
    from bikesim.sweep.ride import Rides
    from bikesim.sweep.spec import Ride
    rides = Rides(Ride(seconds=1.0, speed=4.0, rider="balance"))
    bikes = [_params(k) for k in range(3)]

    def broken(*args, **kwargs):
        raise RuntimeError("the block could not step")
    monkeypatch.setattr(lockstep, "run", broken)
    assert rides.run_many(bikes) == [rides.run(p) for p in bikes]
