"""Bicycle files: ``config/bicycles/NAME.toml`` (see benchmark.toml).

The keys are declared in ``SCHEMA`` and read by ``bikesim.schema``: errors
name the file, the key and the line, and say what was expected."""

from __future__ import annotations

import dataclasses
import pathlib

from bikesim import schema
from bikesim.errors import InputError
from bikesim.physics.parameters import (BENCHMARK_NAMES, NO_RIDER, Bicycle,
                                        ModelParameters, ParameterError, Rider, SteerStop)
from bikesim.physics.resistance import BOUNDS as RESISTANCE_BOUNDS, Resistance
from bikesim.resources import config_file

BICYCLE_DIR = config_file("bicycles")


class BicycleFileError(InputError):
    """A bicycle file that cannot be used; the message names file and key."""


def available() -> list[str]:
    return sorted(p.stem for p in BICYCLE_DIR.glob("*.toml"))


def resolve(name_or_path: str) -> pathlib.Path:
    p = pathlib.Path(name_or_path)
    if p.suffix.lower() == ".toml" or p.exists() or "/" in str(name_or_path):
        if not p.exists():
            raise BicycleFileError(f"{p}: no such bicycle file")
        if p.is_dir():
            raise BicycleFileError(f"{p}: is a folder, expected a bicycle file "
                                   "(.toml, or a BicycleParameters .txt)")
        return p
    p = BICYCLE_DIR / f"{name_or_path}.toml"
    if not p.exists():
        raise BicycleFileError(
            f"unknown bicycle {name_or_path!r}: expected one of "
            f"{', '.join(available())} or a path to a .toml file")
    return p


_UNITS = {"w": ("m", "wheelbase"), "c": ("m", "trail"),
          "lambda": ("rad", "steer axis tilt from vertical"), "g": ("m/s^2", "gravity"),
          "rR": ("m", "rear wheel radius"), "mR": ("kg", "rear wheel mass"),
          "xB": ("m", "rear frame mass centre, forward"),
          "zB": ("m", "rear frame mass centre, down"), "mB": ("kg", "rear frame mass"),
          "xH": ("m", "front frame mass centre, forward"),
          "zH": ("m", "front frame mass centre, down"), "mH": ("kg", "front frame mass"),
          "rF": ("m", "front wheel radius"), "mF": ("kg", "front wheel mass")}
_BODIES = {"R": "rear wheel", "B": "rear frame", "H": "front frame", "F": "front wheel"}


def _benchmark_key(name: str) -> schema.Key:
    unit, doc = _UNITS.get(name) or ("kg m^2", f"{_BODIES[name[1]]} inertia {name[2:]}")
    return schema.number(doc, unit, default=schema.REQUIRED)


_RIDER_DOCS = {"mass": ("kg", "upper body mass (0: none)"),
               "x": ("m", "upper body mass centre, forward"),
               "z": ("m", "upper body mass centre, down"),
               "Ixx": ("kg m^2", "upper body inertia xx"), "Iyy": ("kg m^2", "upper body inertia yy"),
               "Izz": ("kg m^2", "upper body inertia zz"), "Ixz": ("kg m^2", "upper body inertia xz"),
               "hip_x": ("m", "hip point, forward"), "hip_z": ("m", "hip point, down")}
_STOP_DOCS = {"angle": ("rad", "the stop, from straight ahead"),
              "stiffness": ("N m/rad", "spring of the stop (0: no stop)"),
              "damping": ("N m s/rad", "damper of the stop")}

# the bounds of each number (physical sense) are checked by
# bikesim.physics.parameters with the whole bicycle
SCHEMA = {
    "name": schema.text("the bicycle's name", default_doc="the file's stem"),
    "bicycle": schema.table("the 25 benchmark parameters of Meijaard et al. (2007), and g",
                            {n: _benchmark_key(n) for n in BENCHMARK_NAMES},
                            default=schema.REQUIRED),
    "rider": schema.table("the rider's upper body, carved out of the rear frame", {
        f.name: schema.number(_RIDER_DOCS[f.name][1], _RIDER_DOCS[f.name][0],
                              default_doc=f"{f.default:g}")
        for f in dataclasses.fields(Rider)}, default_doc="none"),
    "push": schema.table("where a lateral push acts", {
        "x": schema.number("push point, forward", "m", default=0.3),
        "z": schema.number("push point, down", "m", default=-0.9)}),
    "resistance": schema.table(
        "air drag, rolling resistance and the drivetrain (physics/resistance.py; sources "
        "in config/bicycles/city.toml); absent keys: no resistance", {
            f.name: schema.number(RESISTANCE_BOUNDS[f.name][3], RESISTANCE_BOUNDS[f.name][2],
                                  RESISTANCE_BOUNDS[f.name][0], RESISTANCE_BOUNDS[f.name][1],
                                  default=f.default)
            for f in dataclasses.fields(Resistance)}),
    "steer_stop": schema.table("the steering's mechanical stop", {
        f.name: schema.number(_STOP_DOCS[f.name][1], _STOP_DOCS[f.name][0], default=f.default)
        for f in dataclasses.fields(SteerStop)}),
}


def load_with_overrides(name_or_path: str, overrides: dict,
                        tolerance: float = 0.0) -> ModelParameters:
    """A bicycle file with some benchmark parameters replaced (config
    section [bicycle]); an unphysical result names the parameter.
    tolerance: see ModelParameters.inertia_tolerance."""
    params = load(name_or_path, tolerance)
    if not overrides:
        return params
    changes = {("lam" if k == "lambda" else k): float(v) for k, v in overrides.items()}
    try:
        return dataclasses.replace(params, bicycle=params.bicycle.replace(**changes))
    except ParameterError as e:
        raise BicycleFileError(f"{name_or_path} with "
                               f"{', '.join(f'bicycle.{k}={v:g}' for k, v in overrides.items())}: {e}") from None


def load(name_or_path: str = "benchmark", tolerance: float = 0.0) -> ModelParameters:
    """Model parameters from a bicycle file (by name or path): bikesim's
    .toml, or a BicycleParameters benchmark-format .txt (no separate upper
    body then). tolerance: see ModelParameters.inertia_tolerance."""
    if str(name_or_path).lower().endswith(".txt"):
        from bikesim.physics import bp_format
        try:
            bike, _ = bp_format.read(name_or_path)
            return ModelParameters(bicycle=bike, rider=NO_RIDER,
                                   inertia_tolerance=tolerance)
        except (bp_format.FormatError, ParameterError) as e:
            raise BicycleFileError(f"{name_or_path}: {e}" if isinstance(
                e, ParameterError) else str(e)) from None
    path = resolve(name_or_path)
    data, _ = schema.read(path, SCHEMA, "bicycle file", BicycleFileError)
    try:
        # no [rider] (or an empty one): no separate upper body
        rider = Rider(**data["rider"]) if data["rider"] else NO_RIDER
        return ModelParameters(bicycle=Bicycle.from_benchmark(data["bicycle"]), rider=rider,
                               push_x=data["push"]["x"], push_z=data["push"]["z"],
                               steer_stop=SteerStop(**data["steer_stop"]),
                               resistance=Resistance(**data["resistance"]),
                               inertia_tolerance=tolerance)
    except ParameterError as e:
        raise BicycleFileError(f"{path}: {e}") from None
