"""The bikesim command and bicycle files."""
import dataclasses

import pytest

from bikesim.cli import main
from bikesim.physics import bicycles
from bikesim.physics.parameters import Bicycle, ModelParameters, Rider


def test_shipped_benchmark_file_is_the_benchmark_with_default_rider():
    # the bicycle and rider are the benchmark's; the file adds the world's
    # resistances (issue 22), which the default parameters leave out
    p = bicycles.load("benchmark")
    assert p.resistance.CdA > 0
    assert dataclasses.replace(p, resistance=ModelParameters().resistance) == ModelParameters()
    assert p.bicycle == Bicycle() and p.rider == Rider()


@pytest.mark.parametrize("text, message", [
    ("[bicycle]\nw = 1.0\n", "missing c"),
    ("[bicycle]\nwheelbase = 1.0\n", "unknown key bicycle.wheelbase"),
    ("[bike]\n", "unknown key 'bike'"),
    ("[bicycle\n", "not valid TOML"),
    ("name = 'x'\n", "missing table \\[bicycle\\]"),
])
def test_bad_bicycle_file_names_file_and_key(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(bicycles.BicycleFileError, match=message) as e:
        bicycles.load(str(f))
    assert str(f) in str(e.value)


def test_unphysical_value_in_file_names_file_and_parameter(tmp_path):
    text = bicycles.resolve("benchmark").read_text().replace(
        "mH = 4.0", "mH = -4.0")
    f = tmp_path / "neg.toml"
    f.write_text(text)
    with pytest.raises(bicycles.BicycleFileError, match="neg.toml: mH"):
        bicycles.load(str(f))
    f.write_text(text.replace("mH = -4.0", 'mH = "heavy"'))
    with pytest.raises(bicycles.BicycleFileError, match="mH = 'heavy': expected a number"):
        bicycles.load(str(f))


def test_headless_ride_recovers_at_5_m_s(capsys):
    assert main(["ride", "--headless", "--fast", "--seconds", "6"]) == 0
    out = capsys.readouterr().out
    assert "recovered hands-free" in out


def test_headless_ride_below_weave_speed_falls(capsys):
    assert main(["ride", "--headless", "--fast", "--speed", "3", "--seconds", "6"]) == 1
    out = capsys.readouterr().out
    assert "lift_off" in out and "stopped" in out


def test_info_shows_versions_config_bicycle_and_cache(capsys):
    assert main(["info", "--set", "initial.speed=4"]) == 0
    out = capsys.readouterr().out
    assert "numba" in out and "numba cache:" in out
    assert "speed = 4.0" in out           # the configuration in force
    assert "IBxz    = 2.4" in out         # the bicycle
    assert "rider's upper body: mass 30 kg" in out


def test_help_on_every_subcommand(run_cli):
    for cmd in ("run", "ride", "info", "bench"):
        code, out, _ = run_cli(cmd, "--help")
        assert code == 0 and "usage: bikesim " + cmd in out


def test_bad_bicycle_name_is_a_clear_error_and_exit_2(run_cli):
    code, _, err = run_cli("ride", "--headless", "--fast", "--set", "model.bicycle=nosuchbike")
    assert code == 2
    assert "unknown bicycle 'nosuchbike'" in err
    assert "Traceback" not in err


def test_the_program_entry_returns_mains_code_with_the_collector_frozen(monkeypatch):
    # bikesim (the console script) and python -m bikesim go through run():
    # main's exit code, then everything frozen out of the garbage
    # collector's passes for the interpreter's teardown
    import gc

    import bikesim.cli as cli
    monkeypatch.setattr(cli, "main", lambda: 3)
    try:
        assert cli.run() == 3
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
    import tomllib
    import pathlib
    project = tomllib.loads((pathlib.Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert project["project"]["scripts"]["bikesim"] == "bikesim.cli:run"
