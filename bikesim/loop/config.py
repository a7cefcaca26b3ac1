"""Configuration: ``config/default.toml`` overridden by ``--config FILE`` and
``--set section.key=value``. Every key is checked where it enters: unknown
keys, wrong types, NaN, infinities and out-of-range values are errors naming
the key and the file (or the --set), and so are keys that disagree with each
other (a log rate above the physics rate). The bounds are stated beside each
key in ``config/default.toml``."""

from __future__ import annotations

import copy
import math
import pathlib
import tomllib

from bikesim.errors import InputError
from bikesim.files import read_text, shown
from bikesim.resources import config_file

DEFAULT_FILE = config_file("default.toml")


class ConfigError(InputError):
    """A configuration that cannot be used; the message names file and key."""


def _num(lo=None, hi=None, lo_open=False):
    def check(v):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return "a number"
        if not math.isfinite(v):
            return "a finite number"
        if lo is not None and (v <= lo if lo_open else v < lo):
            return f"a number {'>' if lo_open else '>='} {lo}"
        if hi is not None and v > hi:
            return f"a number <= {hi}"
        return None
    return check


def _choice(*options):
    def check(v):
        return None if v in options else "one of " + ", ".join(
            repr(o) for o in options)
    return check


def _bool(v):
    return None if isinstance(v, bool) else "true or false"


def _str(v):
    return None if isinstance(v, str) and v else "a non-empty string"


# section -> key -> check (returns None when valid, else what was expected)
SCHEMA = {
    "physics": {"rate": _num(10.0, 100000.0), "integrator": _choice("rk4", "ab4")},
    "model": {"bicycle": _str, "inertia_tolerance": _num(0.0, 0.5),
              "strict": _bool},
    # overrides of the chosen bicycle's benchmark parameters (SI units;
    # validated with the bicycle): --set bicycle.c=0.02
    "bicycle": {name: _num() for name in (
        "w", "c", "lambda", "g", "rR", "mR", "IRxx", "IRyy", "xB", "zB", "mB",
        "IBxx", "IByy", "IBzz", "IBxz", "xH", "zH", "mH", "IHxx", "IHyy", "IHzz",
        "IHxz", "rF", "mF", "IFxx", "IFyy")},
    "initial": {"speed": _num(-50.0, 50.0), "lean": _num(-1.5, 1.5),
                "steer": _num(-1.5, 1.5), "heading": _num(-100.0, 100.0),
                "x": _num(-1e6, 1e6), "y": _num(-1e6, 1e6),
                "lean_rate": _num(-20.0, 20.0), "steer_rate": _num(-50.0, 50.0)},
    "modes": {"steer": _choice("torque", "angle"),
              "speed": _choice("free", "imposed")},
    "events": {"fall_lean": _num(0.0, 1.5707963267948966, lo_open=True),
               "friction": _num(0.0, 10.0, lo_open=True),
               "lift_off_time": _num(0.0, 1.0, lo_open=True),
               "check_rate": _num(1.0, 100000.0),
               "on_fall": _choice("stop", "reset")},
    "log": {"rate": _num(0.0, 100000.0, lo_open=True),
            "format": _choice("auto", "csv", "npz"),
            "flush_interval": _num(0.0, 3600.0)},
    "run": {"realtime": _bool, "time_scale": _num(0.1, 10.0),
            "max_catch_up": _num(0.0, 10.0, lo_open=True)},
    "rider": {
        "control_rate": _num(10.0, 1000.0), "min_speed": _num(0.1, 5.0),
        "max_speed": _num(1.0, 50.0), "speed_step": _num(0.05, 2.0),
        "max_steer_torque": _num(0.0, 1000.0, lo_open=True),
        **{k: _num(0.0, 1e6) for k in (
            "q_lean", "q_steer", "q_lean_rate", "q_steer_rate", "q_path_lean",
            "q_path_lean_rate", "q_path_steer_rate", "q_heading_error",
            "q_lateral_error")},
        "q_lateral_integral": _num(0.0, 1e6, lo_open=True),
        "r_torque": _num(0.0, 1e6, lo_open=True),
        "r_path_torque": _num(0.0, 1e6, lo_open=True),
        "preview_time": _num(0.0, 10.0, lo_open=True),
        "max_turn_accel": _num(0.5, 20.0), "max_turn_curvature": _num(0.05, 2.0),
        "turn_points": _num(5.0, 201.0),
        "heading_gain": _num(0.0, 100.0), "heading_damping": _num(0.0, 10.0), "max_lean": _num(0.0, 1.4, lo_open=True),
        "max_lateral_accel": _num(0.0, 20.0, lo_open=True),
        "max_yaw_rate": _num(0.0, 10.0, lo_open=True),
        "target_speed": lambda v: None if v in ("initial", "none") else (
            _num(-50.0, 50.0)(v) and "\"initial\", \"none\" or a number -50 to 50"),
        "max_steer": _num(0.0, 1.0, lo_open=True),
        "speed_gain": _num(0.0, 100.0), "speed_integral_gain": _num(0.0, 100.0),
        "speed_gain_lean": _num(0.01, 1.5),
        "max_drive_torque": _num(0.0, 10000.0), "max_brake_torque": _num(0.0, 10000.0),
        "front_brake_share": _num(0.0, 1.0),
        "reaction_delay": _num(0.0, 2.0), "neuromuscular_lag": _num(0.0, 2.0),
    },
}


# rates that can be at most once per physics step: one the user did not
# set follows a slower physics.rate down (every step), one they did set
# above it is refused
PER_STEP_RATES = (("rider", "control_rate"), ("events", "check_rate"), ("log", "rate"))


def _check_together(cfg: dict, given: dict) -> None:
    """Keys that must agree with each other. given: "section.key" -> the
    file or --set that set it (the defaults are not in it)."""
    def source(*keys):
        named = list(dict.fromkeys(given[k] for k in keys if k in given))
        return " and ".join(named) or str(DEFAULT_FILE)
    rider = cfg["rider"]
    if rider["min_speed"] + 2 * rider["speed_step"] > rider["max_speed"]:
        raise ConfigError(f"{source('rider.min_speed', 'rider.max_speed', 'rider.speed_step')}: "
                          f"rider.min_speed = {rider['min_speed']:g} and "
                          f"rider.max_speed = {rider['max_speed']:g} m/s: the gain table "
                          "needs at least three speeds (see rider.speed_step)")
    physics_rate = cfg["physics"]["rate"]
    for section, key in PER_STEP_RATES:
        name = f"{section}.{key}"
        if cfg[section][key] <= physics_rate:
            continue
        if name not in given:
            cfg[section][key] = physics_rate
            continue
        why = (": a log cannot sample more often than the physics steps" if section == "log"
               else ": it acts at most once per physics step")
        raise ConfigError(f"{source(name, 'physics.rate')}: {name} = {cfg[section][key]:g} Hz "
                          f"is above physics.rate = {physics_rate:g} Hz{why}")


def _read(path: pathlib.Path) -> dict:
    text = read_text(path, "configuration file", ConfigError)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None


def _merge(base: dict, extra: dict, source: str) -> None:
    for section, table in extra.items():
        if section not in SCHEMA:
            raise ConfigError(f"{source}: unknown section [{section}]: "
                              f"expected one of {', '.join(SCHEMA)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: {section} must be a table "
                              f"[{section}]")
        for key, value in table.items():
            if key not in SCHEMA[section]:
                raise ConfigError(
                    f"{source}: unknown key {section}.{key}: expected one of "
                    f"{', '.join(section + '.' + k for k in SCHEMA[section])}")
            expected = SCHEMA[section][key](value)
            if expected:
                raise ConfigError(f"{source}: {section}.{key} = {value!r}: "
                                  f"expected {expected}")
            if isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            base[section][key] = value


def _parse_set(item: str) -> tuple[str, str, object]:
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise ConfigError(f"--set {shown(item)}: expected section.key=value")
    name, text = item.split("=", 1)
    section, key = name.strip().split(".", 1)
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()          # a bare word: a string
    return section, key, value


def load(config_files=(), sets=(), overrides: dict | None = None) -> dict:
    """The configuration in force: defaults, then each file, then each
    --set (later ones win), then overrides ("section.key" -> a Python
    value, checked as a --set is)."""
    cfg = {s: {} for s in SCHEMA}
    _merge(cfg, _read(DEFAULT_FILE), str(DEFAULT_FILE))
    missing = [f"{s}.{k}" for s in SCHEMA for k in SCHEMA[s]
               if k not in cfg[s] and s != "bicycle"]
    if missing:
        raise ConfigError(f"{DEFAULT_FILE}: missing {', '.join(missing)}")
    given = {}
    for f in config_files:
        data = _read(pathlib.Path(f))
        _merge(cfg, data, str(f))
        given.update({f"{s}.{k}": str(f) for s, t in data.items() for k in t})
    for item in sets:
        section, key, value = _parse_set(item)
        _merge(cfg, {section: {key: value}}, f"--set {shown(item)}")
        given[f"{section}.{key}"] = f"--set {shown(item)}"
    for name, value in (overrides or {}).items():
        section, _, key = name.partition(".")
        _merge(cfg, {section: {key: value}}, "overrides")
        given[name] = f"the override {name} = {value!r}"
    _check_together(cfg, given)
    return copy.deepcopy(cfg)


def dumps(cfg: dict) -> str:
    """TOML text of a configuration (for ``bikesim info``)."""
    lines = []
    for section, table in cfg.items():
        lines.append(f"[{section}]")
        for key, value in table.items():
            if isinstance(value, bool):
                text = "true" if value else "false"
            elif isinstance(value, str):
                text = f'"{value}"'
            else:
                text = repr(value)
            lines.append(f"{key} = {text}")
        lines.append("")
    return "\n".join(lines)
