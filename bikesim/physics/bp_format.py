"""BicycleParameters' plain-text benchmark format: one ``name = value`` or
``name = value+/-uncertainty`` per line, the 25 benchmark parameters plus g
(``lam`` is the steer axis tilt). Import, and export back exactly."""

from __future__ import annotations

import pathlib

from bikesim.errors import InputError
from bikesim.files import number, read_text
from bikesim.physics.parameters import BENCHMARK_NAMES, Bicycle

# the format's names for ours (lambda is "lam" there)
FILE_NAMES = {("lam" if n == "lambda" else n): n for n in BENCHMARK_NAMES}


class FormatError(InputError):
    """A malformed parameter file: the message names the file and line."""


def read(path):
    """(Bicycle, uncertainties dict) from a BicycleParameters file."""
    path = pathlib.Path(path)
    text = read_text(path, "parameter file", FormatError)
    values, unc = {}, {}
    for i, raw in enumerate(text.split("\n"), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if "=" not in line:
            raise FormatError(f"{path}:{i}: {raw.strip()!r}: expected "
                              "name = value or name = value+/-uncertainty")
        name, rhs = (x.strip() for x in line.split("=", 1))
        if name not in FILE_NAMES:
            raise FormatError(f"{path}:{i}: unknown parameter {name!r}: expected "
                              f"one of {', '.join(FILE_NAMES)}")
        if FILE_NAMES[name] in values:
            raise FormatError(f"{path}:{i}: {name} given twice")
        value_text, sep, unc_text = rhs.partition("+/-")
        value = number(value_text)
        u = number(unc_text) if sep else 0.0
        if value is None or u is None:
            raise FormatError(f"{path}:{i}: {name} = {rhs!r}: expected a number "
                              "(finite), optionally +/- an uncertainty (e.g. 0.08+/-0.001)")
        values[FILE_NAMES[name]] = value
        unc[FILE_NAMES[name]] = u
    missing = [n for n in BENCHMARK_NAMES if n not in values]
    if missing:
        raise FormatError(f"{path}: missing {', '.join(missing)}")
    return Bicycle.from_benchmark(values), unc


def write(path, bike: Bicycle, uncertainties=None) -> None:
    """Write in the same format (shortest exact float text, so a round trip
    gives the same numbers)."""
    uncertainties = uncertainties or {}
    values = bike.as_benchmark()
    lines = []
    for file_name, name in FILE_NAMES.items():
        u = uncertainties.get(name, 0.0)
        lines.append(f"{file_name} = {values[name]!r}+/-{u!r}")
    pathlib.Path(path).write_text("\n".join(lines) + "\n")
