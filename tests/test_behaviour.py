"""Check 4: the benchmark bicycle's hands-free behaviour at imposed speed."""
import numpy as np

from bikesim.physics import core
from bikesim.physics.model import Inputs


def perturbed_ride(model, v, seconds, lean_rate=0.5):
    st = model.state(speed=v, lean_rate=lean_rate)
    n = int(seconds / 1e-3)
    u = np.tile(Inputs(speed=v, speed_mode="imposed").as_array(), (n, 1))
    states, outs, done = model.simulate(st, u, 1e-3)
    return states[:done + 1], outs[:done]


def test_self_stable_at_5_m_s(model):
    states, _ = perturbed_ride(model, 5.0, 10.0)
    lean = states[:, core.LEAN]
    assert len(lean) == 10001
    assert np.abs(lean[-1000:]).max() < 0.1 * np.abs(lean).max()
    assert np.abs(states[-1000:, core.LEAN_RATE]).max() < 0.01


def test_weave_grows_oscillating_at_3_m_s(model):
    states, _ = perturbed_ride(model, 3.0, 4.0, lean_rate=0.05)
    lean = states[:, core.LEAN]
    t = np.arange(len(lean)) * 1e-3
    early = np.abs(lean[t < 1.0]).max()
    late = np.abs(lean[(t > 2.5) & (t < 4.0)]).max()
    assert late > 3 * early
    # oscillation: the lean changes sign repeatedly (weave period ~2.7 s)
    crossings = np.count_nonzero(np.diff(np.sign(lean[10:])) != 0)
    assert crossings >= 2


def test_capsize_grows_without_oscillation_at_8_m_s(model):
    states, _ = perturbed_ride(model, 8.0, 10.0, lean_rate=0.1)
    lean = states[:, core.LEAN]
    t = np.arange(len(lean)) * 1e-3
    after = lean[t > 2.0]      # once the weave transient has died out
    assert np.all(np.sign(after) == np.sign(after[-1]))
    assert np.all(np.diff(np.abs(after)) > 0)   # monotonic growth
    assert abs(after[-1]) > 2 * abs(after[0])
    # growth rate matches the linear capsize eigenvalue (~0.04 1/s at 8 m/s)
    rate = np.log(abs(lean[-1]) / abs(lean[-3001])) / 3.0
    assert 0.0 < rate < 0.2
