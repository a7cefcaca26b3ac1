"""Bicycle files: ``config/bicycles/NAME.toml`` (see benchmark.toml).

Errors name the file and the key, and say what was expected."""

from __future__ import annotations

import dataclasses
import math
import pathlib
import tomllib

from bikesim.errors import InputError
from bikesim.files import read_text
from bikesim.physics.parameters import (BENCHMARK_NAMES, NO_RIDER, Bicycle,
                                        ModelParameters, ParameterError, Rider, SteerStop)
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


def _numbers(path, table_name, table, allowed):
    out = {}
    for key, value in table.items():
        if key not in allowed:
            raise BicycleFileError(
                f"{path}: [{table_name}] unknown key {key!r}: expected one of "
                f"{', '.join(allowed)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise BicycleFileError(
                f"{path}: [{table_name}] {key} = {value!r}: expected a number")
        if not math.isfinite(value):
            raise BicycleFileError(
                f"{path}: [{table_name}] {key} = {value!r}: expected a finite number")
        out[key] = float(value)
    return out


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
    text = read_text(path, "bicycle file", BicycleFileError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise BicycleFileError(f"{path}: not valid TOML: {e}") from None
    for key, value in data.items():
        if key not in ("name", "bicycle", "rider", "push", "steer_stop"):
            raise BicycleFileError(f"{path}: unknown key {key!r}: expected "
                                   "name, [bicycle], [rider], [push], [steer_stop]")
        if key != "name" and not isinstance(value, dict):
            raise BicycleFileError(f"{path}: {key} = {value!r}: expected a table [{key}]")
    if "bicycle" not in data:
        raise BicycleFileError(f"{path}: missing table [bicycle]")
    b = _numbers(path, "bicycle", data["bicycle"], BENCHMARK_NAMES)
    missing = [k for k in BENCHMARK_NAMES if k not in b]
    if missing:
        raise BicycleFileError(f"{path}: [bicycle] missing {', '.join(missing)}")
    rider_keys = [f.name for f in dataclasses.fields(Rider)]
    r = _numbers(path, "rider", data.get("rider", {}), rider_keys)
    push = _numbers(path, "push", data.get("push", {}), ("x", "z"))
    stop = _numbers(path, "steer_stop", data.get("steer_stop", {}),
                    [f.name for f in dataclasses.fields(SteerStop)])
    try:
        rider = Rider(**r) if r else NO_RIDER
        return ModelParameters(bicycle=Bicycle.from_benchmark(b), rider=rider,
                               push_x=push.get("x", 0.3),
                               push_z=push.get("z", -0.9),
                               steer_stop=SteerStop(**stop),
                               inertia_tolerance=tolerance)
    except ParameterError as e:
        raise BicycleFileError(f"{path}: {e}") from None
