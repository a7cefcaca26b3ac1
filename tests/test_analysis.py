"""Teaching analysis: bikesim eig against Meijaard Table 2 with labels,
closed-form vs numerically linearised matrices, BicycleParameters files."""
import dataclasses
import math
import re

import numpy as np
import pytest
from conftest import load_reference

from bikesim.cli import main
from bikesim.physics import bp_format
from bikesim.physics.bicycles import BicycleFileError, available, load
from bikesim.physics.closed_form import canonical_matrices as closed_form
from bikesim.physics.linear import canonical_matrices
from bikesim.physics.model import Model
from bikesim.physics.parameters import Bicycle, ModelParameters, Rider

REF = load_reference("benchmark_linear.json")


def test_eig_command_matches_table2_with_labels(tmp_path, capsys):
    csv = tmp_path / "eig.csv"
    assert main(["eig", "--speeds", "0:10:1", "--csv", str(csv)]) == 0
    printed = capsys.readouterr().out
    data = np.genfromtxt(csv, delimiter=",", names=True)
    for row, ref in zip(data, REF["eigenvalues_table2"]):
        assert row["v"] == ref["v"]
        assert abs(row["capsize"] - ref["capsize"]) < 1e-8
        assert abs(row["castor"] - ref["castor"]) < 1e-8
        if ref["weave_re"] is None:            # below the weave bifurcation
            assert math.isnan(row["weave_re"])
            np.testing.assert_allclose([row["weave_real_1"], row["weave_real_2"]],
                                       ref["weave_real_roots"], atol=1e-8)
        else:
            assert abs(row["weave_re"] - ref["weave_re"]) < 1e-8
            assert abs(row["weave_im"] - ref["weave_im"]) < 1e-8
    pub = REF["critical_speeds"]["published"]
    for label, key in (("weave bifurcation speed", "weave_bifurcation_speed_vd"),
                       ("weave speed", "weave_speed_vw"),
                       ("capsize speed", "capsize_speed_vc")):
        m = re.search(label + r"[^:]*:\s+([0-9.]+) m/s", printed)
        assert m, label
        assert abs(float(m.group(1)) - pub[key]["value"]) < 1e-8, label


def test_labels_survive_the_merge_into_the_weave_pair():
    from bikesim.teach.analysis import linear_of
    lin = linear_of(Model())
    vd = lin.weave_bifurcation_speed()
    table = lin.sweep(np.linspace(0.0, 2.0, 201))
    below, above = table[table[:, 0] < vd], table[table[:, 0] > vd]
    assert np.all(np.isnan(below[:, 1])) and np.all(~np.isnan(below[:, 5]))
    assert np.all(~np.isnan(above[:, 1])) and np.all(above[:, 2] > 0)
    # capsize and castor are continuous through it
    for col in (3, 4):
        assert np.abs(np.diff(table[:, col])).max() < 0.1
    assert np.all(np.isnan(table[:, 7]))      # the benchmark's stay real


def bicycles_to_check():
    yield "benchmark", load("benchmark")
    b = Bicycle()
    yield "longer, slacker", ModelParameters(bicycle=dataclasses.replace(
        b, w=1.15, c=0.06, lam=math.radians(22.0)), rider=Rider())
    yield "small wheels, heavy front", ModelParameters(bicycle=dataclasses.replace(
        b, rR=0.25, rF=0.22, mH=8.0, xH=0.95, zH=-0.6), rider=Rider())
    for name in available():
        yield name, load(name)


@pytest.mark.parametrize("name, params", list(bicycles_to_check()),
                         ids=lambda x: x if isinstance(x, str) else "")
def test_closed_form_and_numerical_linearisation_agree(name, params):
    numeric = canonical_matrices(Model(params))
    exact = closed_form(params.bicycle)
    for a, b in zip(numeric, exact):
        scale = np.where(b != 0, np.abs(b), np.abs(b).max())
        assert (np.abs(a - b) / scale).max() < 1e-8, name


def test_linear_command_prints_and_exports_both(tmp_path, capsys):
    out = tmp_path / "m.json"
    assert main(["linear", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    diff = float(re.search(r"largest relative difference: (\S+)", text).group(1))
    assert diff < 1e-8
    import json
    data = json.loads(out.read_text())
    np.testing.assert_allclose(data["closed_form"]["K2"], REF["matrices"]["K2"], atol=1e-12)


def test_bicycleparameters_file_round_trips_exactly(tmp_path):
    src = tmp_path / "Benchmark.txt"
    src.write_text("# measured\n" + "\n".join(
        f"{'lam' if k == 'lambda' else k} = {v!r}+/-0.001"
        for k, v in Bicycle().as_benchmark().items()) + "\n")
    bike, unc = bp_format.read(src)
    assert bike == Bicycle() and unc["w"] == 0.001
    out = tmp_path / "out.txt"
    bp_format.write(out, bike, unc)
    bike2, unc2 = bp_format.read(out)
    assert bike2 == bike and unc2 == unc
    bp_format.write(tmp_path / "again.txt", bike2, unc2)
    assert (tmp_path / "again.txt").read_text() == out.read_text()
    # and it rides: usable as --bike
    p = load(str(out))
    assert p.bicycle == Bicycle() and p.rider.mass == 0.0


@pytest.mark.parametrize("text, message", [
    ("w = 1.02\nc 0.08\n", r"bad.txt:2: 'c 0.08': expected name = value"),
    ("w = 1.02\nc = 0.08+/-x\n", r"bad.txt:2: c = '0.08\+/-x': expected a number"),
    ("w = 1.02\nwheelbase = 1\n", r"bad.txt:2: unknown parameter 'wheelbase'"),
    ("w = 1.02\nw = 1.03\n", r"bad.txt:2: w given twice"),
    ("w = 1.02\n", r"bad.txt: missing c, lambda"),
])
def test_malformed_bicycleparameters_file_names_the_line(tmp_path, text, message):
    p = tmp_path / "bad.txt"
    p.write_text(text)
    with pytest.raises(bp_format.FormatError, match=message):
        bp_format.read(p)
    with pytest.raises(BicycleFileError, match=message):
        load(str(p))


def test_eig_bad_speeds_and_missing_plotter_are_clear(capsys, monkeypatch):
    assert main(["eig", "--speeds", "0:10"]) == 2
    assert "START:STOP:STEP" in capsys.readouterr().err
    import builtins
    real_import = builtins.__import__

    def no_matplotlib(name, *a, **k):
        if name.startswith("matplotlib"):
            raise ImportError(name)
        return real_import(name, *a, **k)
    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    assert main(["eig", "--speeds", "4:5:1", "--plot", "/tmp/x.png"]) == 2
    assert "needs matplotlib" in capsys.readouterr().err


def test_eig_plot_is_written(tmp_path):
    out = tmp_path / "eig.png"
    assert main(["eig", "--speeds", "0:10:0.1", "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10000


def test_shipped_bicycles_behave_as_their_files_say(capsys):
    from bikesim.teach.analysis import linear_of, stable_band
    assert {"benchmark", "city", "two_mass_skate"} <= set(available())
    tms = load("two_mass_skate")
    b = tms.bicycle
    assert b.c < 0                                   # negative trail
    assert b.IRyy / b.rR < 1e-4 and b.IFyy / b.rF < 1e-4   # no gyroscopic effect
    lin = linear_of(Model(tms))
    assert stable_band(lin, np.arange(0, 10.01, 0.5)) == [(2.5, 10.0)]
    city = linear_of(Model(load("city")))
    assert city.weave_speed() == pytest.approx(5.2165, abs=1e-3)
    assert city.capsize_speed() == pytest.approx(7.5743, abs=1e-3)
    assert main(["eig", "--bike", "two_mass_skate", "--speeds", "0:8:1"]) == 0
    out = capsys.readouterr().out
    assert "capsize-castor pair" in out and "2 to 8 m/s" not in out
    assert "3 to 8 m/s" in out


def test_mode_shapes_match_the_nonlinear_motion():
    """Started along the weave eigenvector (tiny amplitude), the nonlinear
    model moves as the mode shape says: lean, steer and yaw with their
    magnitudes and phases."""
    from bikesim.physics import core
    from bikesim.physics.model import Inputs
    from bikesim.teach.analysis import linear_of, mode_shapes
    m = Model()
    v = 5.0
    lin = linear_of(m)
    (label, s, comp), = [x for x in mode_shapes(lin, v, m.params.bicycle)
                         if x[0] == "weave"]
    eps = 1e-3
    lean0, steer0 = eps * comp["lean"], eps * comp["steer"]
    st = m.state(speed=v, lean=lean0.real, steer=steer0.real,
                 lean_rate=(s * lean0).real, steer_rate=(s * steer0).real,
                 yaw=(eps * comp["yaw"]).real)
    n = 2000
    states, _, done = m.simulate(st, np.tile(Inputs(speed=v, speed_mode="imposed")
                                             .as_array(), (n, 1)), 1e-3)
    t = np.arange(n + 1) * 1e-3
    for name, idx in (("lean", core.LEAN), ("steer", core.STEER), ("yaw", core.YAW)):
        predicted = (eps * comp[name] * np.exp(s * t)).real
        err = np.abs(states[:, idx] - predicted).max()
        assert err < 0.01 * np.abs(predicted).max(), name


def test_modes_command_and_plot(tmp_path, capsys):
    out = tmp_path / "modes.png"
    assert main(["modes", "--speed", "5", "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "weave" in text and "capsize" in text and "castor" in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    frames = tmp_path / "anim"
    assert main(["modes", "--speed", "5", "--animate", "weave", "--frames",
                 str(frames), "--seconds", "1", "--fps", "10", "--size", "160x90"]) == 0
    assert len(list(frames.glob("*.png"))) == 10
    assert main(["modes", "--speed", "5", "--animate", "wobble", "--frames",
                 str(frames)]) == 2


def test_mode_frames_carry_the_hud_unless_asked_not_to(tmp_path):
    import pygame
    imgs = {}
    for hud in ("--hud", "--no-hud"):
        frames = tmp_path / hud
        assert main(["modes", "--speed", "3", "--animate", "weave", "--frames", str(frames),
                     "--seconds", "1", "--fps", "4", "--size", "480x270", hud]) == 0
        files = sorted(frames.glob("*.png"))
        imgs[hud] = pygame.surfarray.array3d(pygame.image.load(str(files[-1]))).swapaxes(0, 1)
    differ = np.abs(imgs["--hud"].astype(int) - imgs["--no-hud"]).max(axis=2) > 30
    assert differ[10:50, 10:110].mean() > 0.5          # the readout
    assert differ[-60:, -150:].mean() > 0.3            # the strip chart


def test_compare_linear_and_nonlinear(tmp_path, capsys):
    from bikesim.teach.analysis import compare
    m = Model()
    # small: the linear model describes the bicycle
    t, ll, sl, ln, sn, parting = compare(m, 5.0, 0.05, 4.0)
    assert parting is None
    assert np.abs(ln - ll).max() < 0.02 * np.abs(ll).max()
    # large, below the weave speed: the linear weave grows without bound,
    # the nonlinear one saturates
    t, ll, sl, ln, sn, parting = compare(m, 4.0, 0.5, 5.0)
    assert parting is not None and 0.2 < parting < 3.0
    assert np.abs(ll[t > 4]).max() > 3 * np.abs(ln[t > 4]).max()
    assert main(["compare", "--speed", "4", "--plot", str(tmp_path / "c.png"),
                 "--csv", str(tmp_path / "c.csv")]) == 0
    assert "they part at" in capsys.readouterr().out
    assert (tmp_path / "c.png").stat().st_size > 10000
