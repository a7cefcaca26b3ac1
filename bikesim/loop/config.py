"""Configuration: ``config/default.toml`` overridden by ``--config FILE`` and
``--set section.key=value``. Every key is checked where it enters: unknown
keys, wrong types, NaN, infinities and out-of-range values are errors naming
the key and the file (or the --set), and so are keys that disagree with each
other (a log rate above the physics rate). The bounds are stated beside each
key in ``SCHEMA`` (and beside it in ``config/default.toml``), read by
``bikesim.schema``."""

from __future__ import annotations

import copy
import pathlib
import tomllib

from bikesim import schema
from bikesim.errors import InputError
from bikesim.files import shown
from bikesim.resources import config_file

DEFAULT_FILE = config_file("default.toml")


class ConfigError(InputError):
    """A configuration that cannot be used; the message names file and key."""


def _n(doc, unit, low, high, default, low_open=False):
    return schema.number(doc, unit, low, high, default, low_open=low_open)


def _target_speed(v):
    if v in ("initial", "none"):
        return None
    return schema.problem(_SPEED, v) and "\"initial\", \"none\" or a number -50 to 50"


_SPEED = schema.number("", "m/s", -50.0, 50.0)
_WEIGHT = (0.0, 1e6)
# the benchmark parameters a configuration may override (validated with
# the bicycle): --set bicycle.c=0.02
BICYCLE_KEYS = ("w", "c", "lambda", "g", "rR", "mR", "IRxx", "IRyy", "xB", "zB", "mB",
                "IBxx", "IByy", "IBzz", "IBxz", "xH", "zH", "mH", "IHxx", "IHyy", "IHzz",
                "IHxz", "rF", "mF", "IFxx", "IFyy")

# section -> key -> declaration; the defaults are config/default.toml's (a
# test keeps them equal)
SCHEMA = {
    "physics": schema.table("the integrator", {
        "rate": _n("physics steps per second", "Hz", 10.0, 100000.0, 1000.0),
        "integrator": schema.choice("rk4: 4 RHS per step; ab4: 1 RHS per step, for real time",
                                    ("rk4", "ab4"), "rk4"),
        "air_density": _n("the air's density for the drag (1.225: ISA sea level, 15 C)",
                          "kg/m^3", 0.0, 5.0, 1.225),
        "resistance": schema.flag("false: leave out the bicycle's [resistance] (no drag, no "
                                  "rolling resistance: the frictionless model)", True)}),
    "model": schema.table("the bicycle", {
        "bicycle": schema.text("a name in config/bicycles/, a .toml file or a "
                               "BicycleParameters .txt file", "benchmark",
                               check=lambda v: None if v else "a non-empty string"),
        "inertia_tolerance": _n("measured inertias may break the triangle inequality by "
                                "this fraction (loaded with a warning)", "", 0.0, 0.5, 0.05),
        "strict": schema.flag("true: refuse any violation (--strict)", False)}),
    "bicycle": schema.table("overrides of the bicycle's benchmark parameters (SI units, "
                            "checked with the bicycle)", {
        name: schema.number(f"the benchmark parameter {name}") for name in BICYCLE_KEYS}),
    "initial": schema.table("the initial condition", {
        "speed": _n("forward speed of the rear wheel", "m/s", -50.0, 50.0, 5.0),
        "lean": _n("lean, positive right", "rad", -1.5, 1.5, 0.0),
        "steer": _n("steer, positive right", "rad", -1.5, 1.5, 0.0),
        "heading": _n("heading, positive turning right", "rad", -100.0, 100.0, 0.0),
        "x": _n("rear contact point, forward", "m", -1e6, 1e6, 0.0),
        "y": _n("rear contact point, right of the start heading", "m", -1e6, 1e6, 0.0),
        "lean_rate": _n("lean rate", "rad/s", -20.0, 20.0, 0.0),
        "steer_rate": _n("steer rate", "rad/s", -50.0, 50.0, 0.0)}),
    "modes": schema.table("what the inputs drive", {
        "steer": schema.choice("torque: steer free; angle: steer imposed",
                               ("torque", "angle"), "torque"),
        "speed": schema.choice("free: drive/brake torques; imposed: speed held",
                               ("free", "imposed"), "free")}),
    "events": schema.table("when a ride ends", {
        "fall_lean": _n("beyond this lean the bicycle has fallen", "rad", 0.0,
                        1.5707963267948966, 1.0471975511965976, low_open=True),
        "friction": _n("lateral/normal contact force above this: skid", "", 0.0, 10.0, 0.8,
                       low_open=True),
        "lift_off_time": _n("a wheel off the ground this long ends the ride as a fall",
                            "s", 0.0, 1.0, 0.02, low_open=True),
        "check_rate": _n("contact forces checked for lift-off and skid this often "
                         "(at most physics.rate)", "Hz", 1.0, 100000.0, 500.0),
        "on_fall": schema.choice("stop the run, or reset to the initial condition and go on",
                                 ("stop", "reset"), "stop")}),
    "log": schema.table("the log", {
        "rate": _n("rows per simulated second (at most physics.rate)", "Hz", 0.0, 100000.0,
                   100.0, low_open=True),
        "format": schema.choice("auto: from the log file's suffix; csv or npz must agree "
                                "with it", ("auto", "csv", "npz"), "auto"),
        "flush_interval": _n("wall time between flushes", "s", 0.0, 3600.0, 0.5)}),
    "run": schema.table("pacing of headless runs", {
        "realtime": schema.flag("paced to real time, or as fast as possible", False),
        "time_scale": _n("simulated seconds per real second when paced", "", 0.1, 10.0, 1.0),
        "max_catch_up": _n("simulated time a late frame may catch up (beyond it real time "
                           "is dropped)", "s", 0.0, 10.0, 0.25, low_open=True)}),
    "rider": schema.table("the rider controllers (--rider, --path)", {
        "control_rate": _n("how often the rider decides (at most physics.rate)", "Hz",
                           10.0, 1000.0, 100.0),
        "min_speed": _n("the gains are tabulated from this speed...", "m/s", 0.1, 5.0, 0.5),
        "max_speed": _n("...to this one...", "m/s", 1.0, 50.0, 12.0),
        "speed_step": _n("...every this much, and interpolated", "m/s", 0.05, 2.0, 0.25),
        "max_steer_torque": _n("what a person's hands give", "N m", 0.0, 1000.0, 30.0,
                               low_open=True),
        "q_lean": _n("balance LQR weight on the lean", "", *_WEIGHT, 100.0),
        "q_steer": _n("balance LQR weight on the steer", "", *_WEIGHT, 10.0),
        "q_lean_rate": _n("balance LQR weight on the lean rate", "", *_WEIGHT, 1.0),
        "q_steer_rate": _n("balance LQR weight on the steer rate", "", *_WEIGHT, 0.1),
        "q_path_lean": _n("path preview weight on the lean", "", *_WEIGHT, 1.0),
        "q_path_lean_rate": _n("path preview weight on the lean rate", "", *_WEIGHT, 0.1),
        "q_path_steer_rate": _n("path preview weight on the steer rate", "", *_WEIGHT, 0.1),
        "q_heading_error": _n("path preview weight on the heading error", "", *_WEIGHT, 10.0),
        "q_lateral_error": _n("path preview weight on the lateral error", "", *_WEIGHT, 100.0),
        "q_lateral_integral": _n("path preview weight on the integrated lateral error", "",
                                 *_WEIGHT, 10.0, low_open=True),
        "r_torque": _n("balance LQR weight on the steer torque: larger is gentler", "",
                       *_WEIGHT, 0.1, low_open=True),
        "r_path_torque": _n("path preview weight on the steer torque", "", *_WEIGHT, 0.01,
                            low_open=True),
        "preview_time": _n("how far ahead on the road it looks", "s", 0.0, 10.0, 1.5,
                           low_open=True),
        "max_turn_accel": _n("steady turns tabulated up to this lateral acceleration...",
                             "m/s^2", 0.5, 20.0, 6.0),
        "max_turn_curvature": _n("...and this curvature", "1/m", 0.05, 2.0, 0.4),
        "turn_points": _n("curvatures per speed", "", 5.0, 201.0, 25.0),
        "heading_gain": _n("yaw rate asked per rad of heading error", "1/s", 0.0, 100.0, 1.0),
        "heading_damping": _n("the yaw rate now, counted against the heading error", "s",
                              0.0, 10.0, 0.5),
        "max_lean": _n("the most lean a commanded turn takes", "rad", 0.0, 1.4, 0.6,
                       low_open=True),
        "max_lateral_accel": _n("limits the yaw rate asked at speed", "m/s^2", 0.0, 20.0, 3.0,
                                low_open=True),
        "max_yaw_rate": _n("the most yaw rate asked", "rad/s", 0.0, 10.0, 1.5, low_open=True),
        "target_speed": schema.value("the speed held: initial (the initial speed), none, or "
                                     "m/s", _target_speed,
                                     '"initial", "none" or a number -50 to 50', "initial",
                                     unit="m/s"),
        "max_steer": _n("the steer a commanded turn may take", "rad", 0.0, 1.0, 0.3,
                        low_open=True),
        "speed_gain": _n("acceleration asked per m/s of speed error", "1/s", 0.0, 100.0, 4.0),
        "speed_integral_gain": _n("on the speed error integrated", "1/s^2", 0.0, 100.0, 4.0),
        "speed_gain_lean": _n("the speed gains are halved at this lean", "rad", 0.01, 1.5, 0.1),
        "max_drive_torque": _n("the most drive torque", "N m", 0.0, 10000.0, 60.0),
        "max_brake_torque": _n("the most brake torque", "N m", 0.0, 10000.0, 100.0),
        "front_brake_share": _n("of a braking torque, on the front wheel", "", 0.0, 1.0, 0.6),
        "reaction_delay": _n("the rider's commands act this late", "s", 0.0, 2.0, 0.0),
        "neuromuscular_lag": _n("first-order time constant of the steer torque", "s",
                                0.0, 2.0, 0.0),
    }),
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


def _merge(base: dict, extra: dict, source: str, text: str = "") -> None:
    """extra (a file's tables, or one --set) checked and laid over base."""
    checked = schema.check(extra, SCHEMA, source, ConfigError, text, defaults=False)
    for section, table in checked.items():
        base[section].update(table)


class SetText(str):
    """A ``section.key=value`` text that says where it was written (a
    file's ``# set:`` line), so that a mistake in it names that place, not
    ``--set``.

    Parameters
    ----------
    text : str
        The ``section.key=value`` text.
    where : str
        Its place as a message names it: ``"ride.csv:3: # set: log.rate=1e9"``.
    """

    def __new__(cls, text: str, where: str):
        obj = super().__new__(cls, text)
        obj.where = where
        return obj

    def __reduce__(self):           # to sweep workers and back, place and all
        return (SetText, (str(self), self.where))


def _set_source(item: str) -> str:
    """What a message calls a set: its file and line, else ``--set ...``."""
    return getattr(item, "where", None) or f"--set {_short(item)}"


def _parse_set(item: str) -> tuple[str, str, object]:
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise ConfigError(f"{_set_source(item)}: expected section.key=value")
    name, text = item.split("=", 1)
    section, key = name.strip().split(".", 1)
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except ValueError:                # not TOML (a bare word: a string), or an
        value = text.strip()          # integer of more than 4300 digits
    return section, key, value


def _short(item: str) -> str:
    """A --set as a message names it: on one line, at most 80 characters."""
    text = shown(item)
    return text if len(text) <= 80 else text[:70] + "..."


def _split(name: str, source: str) -> tuple[str, str]:
    if not isinstance(name, str) or "." not in name:
        raise ConfigError(f"{source}: expected a key section.key")
    section, key = name.split(".", 1)
    return section, key


def load(config_files=(), sets=(), overrides: dict | None = None,
         overrides_name: str = "--set", sources: dict | None = None) -> dict:
    """The configuration in force.

    Parameters
    ----------
    config_files : sequence of path
        TOML files laid over ``config/default.toml`` in order (any subset
        of its keys).
    sets : sequence of str
        ``section.key=value`` texts (``--set``), TOML values or bare words;
        a ``SetText`` is named by its file and line in a message.
    overrides : dict, optional
        ``"section.key"`` -> a Python value (``{"initial.lean": 0.3}``, rad),
        applied last; checked as a file's keys are, a mistake named as
        ``overrides_name KEY`` (``--set initial.lean``).
    sources : dict, optional
        Filled with ``"section.key"`` -> where the value in force was given
        (a file, ``FILE:LINE: # set: ...``, ``--set ...``), for the keys
        not left at their defaults: a later check of a value (the bicycle
        it names) can blame that place.

    Returns
    -------
    dict
        section -> key -> value (numbers as float, SI units as in
        ``SCHEMA``). Later sources win.

    Raises
    ------
    ConfigError
        Naming the file (and line), the ``--set`` or the override, and the
        key, for an unknown key, a wrong type or a value out of bounds.
    """
    cfg = {s: {} for s in SCHEMA}
    data, text = schema.parse(DEFAULT_FILE, "configuration file", ConfigError)
    _merge(cfg, data, str(DEFAULT_FILE), text)
    missing = [f"{s}.{k}" for s in SCHEMA for k in SCHEMA[s].keys
               if k not in cfg[s] and s != "bicycle"]
    if missing:
        raise ConfigError(f"{DEFAULT_FILE}: missing {', '.join(missing)}")
    given = {}
    for f in config_files:
        data, text = schema.parse(pathlib.Path(f), "configuration file", ConfigError)
        _merge(cfg, data, str(f), text)
        given.update({f"{s}.{k}": str(f) for s, t in data.items() for k in t})
    changes = [(_set_source(item), *_parse_set(item)) for item in sets]
    for name, value in (overrides or {}).items():
        source = f"{overrides_name} {shown(str(name))}"
        changes.append((source, *_split(name, source), value))
    for source, section, key, value in changes:
        _merge(cfg, {section: {key: value}}, source)
        given[f"{section}.{key}"] = source
    _check_together(cfg, given)
    if sources is not None:
        sources.update(given)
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
