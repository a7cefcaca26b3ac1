"""Configuration: defaults, files and --set; every error names key and file."""
import pytest

from bikesim.cli import main
from bikesim.loop import config


def test_defaults():
    cfg = config.load()
    assert cfg["physics"]["rate"] == 1000.0
    assert cfg["events"]["friction"] == 0.8
    assert cfg["initial"]["speed"] == 5.0


def test_file_then_set_override(tmp_path):
    f = tmp_path / "my.toml"
    f.write_text("[initial]\nspeed = 3\n[physics]\nintegrator = 'ab4'\n")
    cfg = config.load([f], ["initial.speed=4.5", 'modes.steer="angle"', "modes.speed=imposed"])
    assert cfg["initial"]["speed"] == 4.5 and cfg["physics"]["integrator"] == "ab4"
    assert cfg["modes"]["steer"] == "angle" and cfg["modes"]["speed"] == "imposed"


@pytest.mark.parametrize("text, message", [
    ("[physic]\nrate = 1\n", "my.toml: unknown section \\[physic\\]"),
    ("[physics]\nratee = 1\n", "my.toml: unknown key physics.ratee"),
    ("[physics]\nrate = 'fast'\n", "my.toml: physics.rate = 'fast': expected a number"),
    ("[physics]\nrate = 1\n", "my.toml: physics.rate = 1: expected a number >= 10.0"),
    ("[events]\nfriction = 0\n", "events.friction = 0: expected a number > 0.0"),
    ("[run]\ntime_scale = 50\n", "run.time_scale = 50: expected a number <= 10.0"),
    ("[events]\non_fall = 'explode'\n", "events.on_fall = 'explode': expected one of 'stop', 'reset'"),
    ("[run]\nrealtime = 'yes'\n", "run.realtime = 'yes': expected true or false"),
    ("physics = 3\n", "physics = 3: expected a table"),
    ("[physics\n", "my.toml: not valid TOML"),
])
def test_bad_config_file_names_file_and_key(tmp_path, text, message):
    f = tmp_path / "my.toml"
    f.write_text(text)
    with pytest.raises(config.ConfigError, match=message):
        config.load([f])


def test_bad_set_names_the_key():
    with pytest.raises(config.ConfigError, match="--set initial.speedy=3: unknown key initial.speedy"):
        config.load(sets=["initial.speedy=3"])
    with pytest.raises(config.ConfigError, match="expected section.key=value"):
        config.load(sets=["speed"])
    with pytest.raises(config.ConfigError, match="no such configuration file"):
        config.load(["/nonexistent.toml"])


def test_bad_config_on_the_command_line_is_exit_2(capsys, tmp_path):
    assert main(["ride", "--headless", "--fast", "--set", "physics.rate=-5"]) == 2
    err = capsys.readouterr().err
    assert "physics.rate = -5" in err and "Traceback" not in err
    assert main(["info", "--set", "model.bicycle=nosuch"]) == 2
    assert "unknown bicycle 'nosuch'" in capsys.readouterr().err


def test_a_slower_physics_rate_takes_the_per_step_rates_down_with_it():
    cfg = config.load(sets=["physics.rate=100"])
    assert cfg["events"]["check_rate"] == 100.0 and cfg["log"]["rate"] == 100.0
    assert cfg["rider"]["control_rate"] <= 100.0


def test_a_per_step_rate_set_above_physics_is_refused_naming_only_what_clashes():
    with pytest.raises(config.ConfigError) as e:
        config.load(sets=["initial.speed=3", "physics.rate=100", "log.rate=200"])
    text = str(e.value)
    assert text.startswith("--set log.rate=200 and --set physics.rate=100: log.rate = 200 Hz")
    assert "initial.speed" not in text
