"""Bad input, end to end through the bikesim command: a corpus of nasty
files for every file a user gives, bad outputs, bad numbers, unphysical
bicycles. Each ends in one line naming the file, key or option and exit 2
(never a traceback, never exit 70); files that are merely unusual (a BOM,
CRLF line ends, an upper-case suffix) work."""
import os
import pathlib
import re

import pytest

from bikesim import files
from bikesim.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
TRACE = "time,steer_torque,lateral_force:hold\n0,0,0\n0.02,0.1,5\n0.05,0,0\n"
CONFIG = "[initial]\nspeed = 4.0\n\n[log]\nrate = 100.0\n"
BIKE = (ROOT / "config" / "bicycles" / "benchmark.toml").read_text()
BP = "".join(f"{k} = {v!r}+/-0.001\n" for k, v in (
    ("w", 1.02), ("c", 0.08), ("lam", 0.3141592653589793), ("g", 9.81), ("rR", 0.3),
    ("mR", 2.0), ("IRxx", 0.0603), ("IRyy", 0.12), ("xB", 0.3), ("zB", -0.9),
    ("mB", 85.0), ("IBxx", 9.2), ("IByy", 11.0), ("IBzz", 2.8), ("IBxz", 2.4),
    ("xH", 0.9), ("zH", -0.7), ("mH", 4.0), ("IHxx", 0.05892), ("IHyy", 0.06),
    ("IHzz", 0.00708), ("IHxz", -0.00756), ("rF", 0.35), ("mF", 3.0),
    ("IFxx", 0.1405), ("IFyy", 0.28)))


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code != 70 and "Traceback" not in err, err
    return code, out, err


def refused(capsys, *argv, naming):
    code, out, err = run(capsys, *argv)
    assert code == 2, (argv, out, err)
    line = err.strip()
    assert "\n" not in line and line.startswith("bikesim"), err
    assert str(naming) in line, (naming, line)
    return line


# --- the corpus: each file kind, made nasty in each way
def variants(good: str, suffix: str, empty_works=False):
    """(name, bytes or None for a folder, works?)"""
    return [
        ("empty", b"", empty_works),
        ("binary", bytes(range(256)) * 8, False),
        ("utf16", good.encode("utf-16"), False),
        ("latin1", (good + "# caf\xe9\n").encode("latin-1"), False),
        ("bom", b"\xef\xbb\xbf" + good.encode(), True),
        ("crlf", good.replace("\n", "\r\n").encode(), True),
        ("huge", re.sub(r"(?<![\w.])\d+\.\d+", "1e308", good).encode(), False),
        ("folder", None, False),
        ("missing", "missing", False),
        ("too_large", ("# padding\n" * 500_000 + good).encode(), suffix == ".csv"),
    ]


SURFACES = {
    # kind: (good text, suffix, argv given the file and a folder for outputs)
    "trace": (TRACE, ".csv", lambda f, d: ["run", f, "--out", d / "o.csv", "--no-progress"]),
    "config": (CONFIG, ".toml", lambda f, d: ["linear", "--config", f]),
    "bicycle": (BIKE, ".toml", lambda f, d: ["linear", "--bike", f]),
    "bicycleparameters": (BP, ".txt", lambda f, d: ["linear", "--bike", f]),
}
# an empty configuration file changes nothing: fine
CASES = [(kind, *v) for kind, (good, suffix, _) in SURFACES.items()
         for v in variants(good, suffix, empty_works=kind == "config")]


@pytest.mark.parametrize("kind, variant, data, works", CASES,
                         ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_nasty_files(kind, variant, data, works, tmp_path, capsys):
    good, suffix, argv = SURFACES[kind]
    path = tmp_path / f"{kind}{suffix}"
    if data is None:
        path.mkdir()
    elif data != "missing":
        path.write_bytes(data)
    if works:
        code, out, err = run(capsys, *argv(path, tmp_path))
        assert code == 0, err
    else:
        refused(capsys, *argv(path, tmp_path), naming=path)


def test_a_device_profile_corpus(tmp_path):
    from bikesim.devices.profiles import ProfileError, load_profile
    good = (ROOT / "config" / "devices" / "g29.toml").read_text()
    for variant, data, works in variants(good, ".toml"):
        path = tmp_path / f"{variant}.toml"
        if data is None:
            path.mkdir()
        elif data != "missing":
            path.write_bytes(data)
        if works:
            assert load_profile(path).axes
        else:
            with pytest.raises(ProfileError, match=str(path)):
                load_profile(path)


@pytest.mark.parametrize("text, key", [
    ("axes = 5\n", "axes = 5"),
    ("[axes.steer_angle]\naxis = 0\nrange = nan\n", "axes.steer_angle.range"),
    ("[axes.steer_angle]\naxis = 0\nrange = 0\n", "axes.steer_angle.range"),
    ("[axes]\nsteer_angle = 3\n", "axes.steer_angle"),
    ("[hats]\npause = [true, 'up']\n", "hats.pause"),
    ("[imu]\nsign = 0.5\n", "imu.sign"),
    ("name = 3\n", "name"),
])
def test_bad_profile_values_are_named(tmp_path, text, key):
    from bikesim.devices.profiles import ProfileError, load_profile
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(ProfileError) as e:
        load_profile(path)
    assert str(path) in str(e.value) and key in str(e.value)


def test_a_broken_profile_does_not_block_other_devices(tmp_path, monkeypatch, capsys):
    from bikesim.devices import profiles
    (tmp_path / "bikesim" / "devices").mkdir(parents=True)
    broken = tmp_path / "bikesim" / "devices" / "mine.toml"
    broken.write_text("axes = 5\n")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    chosen = profiles.choose_profile("Logitech G29 Driving Force Racing Wheel", 6)
    assert chosen is not None and "G29" in chosen.name
    assert "skipped a device profile" in capsys.readouterr().err


# --- outputs
@pytest.fixture
def trace(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text(TRACE)
    return p


@pytest.mark.parametrize("out, naming", [
    ("missing/o.csv", "does not exist"),
    ("sub", "is a folder"),
    ("o.xyz", "must end in .csv or .npz"),
    ("t.csv", "own input"),
])
def test_bad_log_outputs(tmp_path, trace, capsys, out, naming):
    (tmp_path / "sub").mkdir()
    line = refused(capsys, "run", trace, "--out", tmp_path / out, naming=naming)
    assert str(tmp_path / out) in line


def test_the_log_format_follows_the_suffix_and_format_must_agree(tmp_path, trace, capsys):
    import numpy as np
    code, _, _ = run(capsys, "run", trace, "--out", tmp_path / "o.NPZ", "--no-progress")
    assert code == 0 and "time" in np.load(tmp_path / "o.NPZ").files
    refused(capsys, "run", trace, "--out", tmp_path / "a.csv", "--format", "npz",
            naming="--format npz disagrees")
    refused(capsys, "run", trace, "--out", tmp_path / "a.npz", "--set", 'log.format="csv"',
            naming="disagrees")


def test_a_full_disk_is_a_clear_error(tmp_path, trace, capsys):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    (tmp_path / "full.csv").symlink_to("/dev/full")
    refused(capsys, "run", trace, "--out", tmp_path / "full.csv", naming="No space left")
    (tmp_path / "full.png").symlink_to("/dev/full")
    refused(capsys, "snapshot", "--out", tmp_path / "full.png", "--size", "64x64",
            naming="No space left")


def test_a_read_only_output_is_refused_before_any_work(tmp_path, trace, capsys, monkeypatch):
    out = tmp_path / "ro.csv"
    out.write_text("keep me\n")
    real = os.access
    monkeypatch.setattr(files.os, "access", lambda p, m: False if
                        pathlib.Path(p) == out and m & os.W_OK else real(p, m))
    refused(capsys, "run", trace, "--out", out, naming="permission denied")
    assert out.read_text() == "keep me\n"


@pytest.mark.parametrize("argv, naming", [
    (["snapshot", "--out", "{d}/missing/s.png"], "does not exist"),
    (["snapshot", "--out", "{d}/s.jpg"], "must end in .png"),
    (["run", "{t}", "--out", "{d}/o.csv", "--frames", "{t}"], "is a file, expected a folder"),
    (["run", "{t}", "--out", "{d}/o.csv", "--video", "{d}/missing/v.gif"], "does not exist"),
    (["run", "{t}", "--out", "{d}/o.csv", "--video", "{d}/v.avi"], "unknown video type"),
    (["eig", "--csv", "{d}/missing/e.csv"], "does not exist"),
    (["eig", "--plot", "{d}/e.txt"], "must end in .png or .pdf or .svg"),
    (["linear", "--json", "{d}/m.txt"], "must end in .json"),
    (["compare", "--csv", "{d}/sub"], "is a folder"),
    (["modes", "--animate", "weave", "--frames", "{t}"], "is a file"),
    (["calibrate", "--out", "{d}/missing/p.toml"], "does not exist"),
])
def test_bad_outputs_of_every_command(tmp_path, trace, capsys, argv, naming):
    (tmp_path / "sub").mkdir()
    argv = [a.format(d=tmp_path, t=trace) for a in argv]
    refused(capsys, *argv, naming=naming)


# --- numbers and values
@pytest.mark.parametrize("argv, naming", [
    (["run", "{t}", "--out", "{d}/o.csv", "--duration", "inf"], "--duration"),
    (["ride", "--headless", "--seconds", "inf"], "--seconds"),
    (["run", "{t}", "--out", "{d}/o.csv", "--fps", "0", "--frames", "{d}/f"], "--fps"),
    (["run", "{t}", "--out", "{d}/o.csv", "--fps", "-5"], "--fps"),
    (["run", "{t}", "--out", "{d}/o.csv", "--fps", "nan"], "--fps"),
    (["modes", "--slow", "0"], "--slow"),
    (["modes", "--speed", "nan"], "--speed"),
    (["compare", "--lean-rate", "nan"], "--lean-rate"),
    (["ride", "--headless", "--push", "nan"], "--push"),
    (["bench", "--repeats", "0"], "--repeats"),
    (["linear", "--set", "physics.rate=nan"], "physics.rate"),
    (["linear", "--set", "run.time_scale=nan"], "run.time_scale"),
    (["linear", "--set", "initial.steer=nan"], "initial.steer"),
    (["linear", "--set", "initial.speed=nan"], "initial.speed"),
    (["linear", "--set", "initial.heading=inf"], "initial.heading"),
    (["linear", "--set", "events.friction=nan"], "events.friction"),
    (["linear", "--set", "initial.x=1e308"], "initial.x"),
    (["linear", "--set", "log.rate=2000"], "log.rate = 2000 Hz is above physics.rate"),
    (["linear", "--set", "bicycle.c=5"], "c = 5 m: out of range for the trail"),
    (["linear", "--set", "bicycle.c=nan"], "bicycle.c"),
    (["eig", "--speeds", "0:nan:1"], "--speeds"),
])
def test_bad_numbers_are_refused_naming_the_option_or_key(tmp_path, trace, capsys,
                                                          argv, naming):
    argv = [a.format(d=tmp_path, t=trace) for a in argv]
    refused(capsys, *argv, naming=naming)


@pytest.mark.parametrize("text, naming", [
    ("time,steer_torque\n0,0\n1e300,0\n", "expected a time of 0 to 1e+06 s"),
    ("time,steer_torque\n0,0\n1,1_000\n", "'1_000' is not a number"),
    ("time,steer_torque\n0,0\n1,5000\n", "expected -1000 to 1000 N m"),
    ("\ufefftime ,steer_torque\n0,x\n", "t.csv:2: column 'steer_torque'"),
])
def test_bad_trace_values(tmp_path, capsys, text, naming):
    (tmp_path / "t.csv").write_text(text)
    refused(capsys, "run", tmp_path / "t.csv", "--out", tmp_path / "o.csv", naming=naming)


def test_negative_speeds_are_allowed_where_they_mean_something(capsys):
    code, out, _ = run(capsys, "eig", "--speeds", "-2:2:1")
    assert code == 0 and "-2" in out


def test_a_push_point_below_the_ground_is_refused(tmp_path, capsys):
    f = tmp_path / "b.toml"
    f.write_text(BIKE.replace("[push]            # where a lateral_force acts on the rear "
                              "frame, m\nx = 0.3\nz = -0.9", "[push]\nx = 0.3\nz = 0.2"))
    refused(capsys, "linear", "--bike", f, naming="push_z")


def test_bicycleparameters_uncertainty_must_be_a_number(tmp_path, capsys):
    f = tmp_path / "b.txt"
    f.write_text(BP.replace("c = 0.08+/-0.001", "c = 0.08+/-"))
    refused(capsys, "linear", "--bike", f, naming=f"{f}:2: c")


# Measured data: BicycleParameters' Batavus Browser (Moore's measurements,
# data/bicycles/Browser/Parameters/BrowserBenchmark.txt): its rear frame's
# IByy is 2.3 % above the sum of its other two principal moments.
BROWSER = """IBxx = 0.52962890621+/-0.00247550148476
IBxz = -0.116285607878+/-0.00114783359707
IByy = 1.3163960125+/-0.00400774617153
IBzz = 0.756786895402+/-0.00330394515109
IFxx = 0.0883826870796+/-0.00035969731805
IFyy = 0.149221207336+/-0.00151585483097
IHxx = 0.25335539588+/-0.00126852786611
IHxz = -0.0720217263293+/-0.000790281755242
IHyy = 0.245827908036+/-0.00299166644562
IHzz = 0.0955686343473+/-0.000737521114809
IRxx = 0.0904114316323+/-0.000367953786506
IRyy = 0.152391250767+/-0.00113908424669
c = 0.0685808540382+/-0.00169464113488
g = 9.81+/-0.01
lam = 0.399680398707+/-0.00349065850399
mB = 9.86+/-0.02
mF = 2.02+/-0.02
mH = 3.22+/-0.02
mR = 3.11+/-0.02
rF = 0.34352982332+/-0.000122426879301
rR = 0.340958858855+/-0.000122426879301
w = 1.121+/-0.002
xB = 0.275951285677+/-0.00309782583552
xH = 0.866949640247+/-0.003842300035
zB = -0.537842424305+/-0.00265022978777
zH = -0.748236400835+/-0.00263543623177
"""


def test_measured_inertias_slightly_off_load_with_a_warning(tmp_path, capsys):
    f = tmp_path / "Browser.txt"
    f.write_text(BROWSER)
    code, out, err = run(capsys, "eig", "--bike", f, "--speeds", "0:6:1")
    assert code == 0 and "weave" in out
    assert "warning" in err and "IB" in err and "2.3%" in err
    refused(capsys, "eig", "--bike", f, "--strict", naming="IB")
    # beyond the tolerance it is refused, with the key that sets it
    refused(capsys, "eig", "--bike", f, "--set", "model.inertia_tolerance=0.01",
            naming="model.inertia_tolerance")
