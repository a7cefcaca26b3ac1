"""A sweep's specification: ``bikesim sweep SPEC.toml``.

    description = "..."        # one line, said when it starts (optional)
    bicycle = "benchmark"      # a bicycle file by name (config/bicycles) or path
    task = "linear"            # or "ride"
    samples = 1000             # optional: random samples instead of grids
    seed = 1                   # with samples (default 0)

    [vary.c]                   # any bicycle-file parameter by its name: the
    from = 0.0                 # [bicycle] keys (w, c, lambda, mB, IBxx, ...),
    to = 0.2                   # rider.mass, rider.x, ..., push.x, push.z,
    steps = 21                 # steer_stop.angle, ...; and head_angle, in
                               # degrees from the ground (lambda = 90 deg - it)
    [speeds]                   # task "linear": the speeds swept, m/s
    from = 0.0                 # (default 0 to 10 at 0.1)
    to = 10.0
    step = 0.1

    [ride]                     # task "ride": one nonlinear run per bicycle
    seconds = 10.0             # s (default 10)
    speed = 4.0                # m/s at the start, held by the rider (default 4)
    rider = "balance"          # "none", "balance", "heading" or "path"
    path = "lane_change"       # with rider = "path": config/paths name or CSV
    trace = "FILE.csv"         # instead of a rider: an input trace
    push = 50.0                # N to the right (default 0), at push_at s
    push_at = 1.0              # for push_duration s
    push_duration = 0.2

Grids combine as every combination (the first parameter varies slowest);
with ``samples``, each parameter is drawn uniformly from [from, to] (no
``steps``) by numpy's default generator with ``seed``. Bicycles are
numbered in that order: the results keep it, whatever the workers. SI
units throughout (head_angle aside); every mistake names the file and key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
import pathlib
import tomllib
from dataclasses import dataclass, field

import numpy as np

from bikesim.errors import InputError
from bikesim.files import read_text, toml_number, toml_table
from bikesim.physics import bicycles
from bikesim.physics.parameters import BENCHMARK_NAMES, ModelParameters, ParameterError
from bikesim.resources import config_file

SWEEP_DIR = config_file("sweeps")
TASKS = ("linear", "ride")
RIDERS = ("none", "balance", "heading", "path")
MAX_BICYCLES = 10_000_000
SECTIONS = {"rider": ("mass", "x", "z", "Ixx", "Iyy", "Izz", "Ixz", "hip_x", "hip_z"),
            "push": ("x", "z"),
            "steer_stop": ("angle", "stiffness", "damping")}


class SpecError(InputError):
    """A sweep that cannot run: the message names the file and key."""


@dataclass(frozen=True)
class Param:
    name: str                 # as written: "c", "rider.mass", "head_angle"
    lo: float
    hi: float
    steps: int | None         # None: random samples


@dataclass(frozen=True)
class Ride:
    seconds: float = 10.0
    speed: float = 4.0
    rider: str = "balance"
    path: str | None = None
    trace: str | None = None
    push: float = 0.0
    push_at: float = 1.0
    push_duration: float = 0.2


@dataclass(frozen=True)
class Spec:
    file: str
    text: str
    description: str
    bicycle: str
    task: str
    params: tuple
    samples: int | None
    seed: int
    speeds: tuple = (0.0, 10.0, 0.1)
    ride: Ride = field(default_factory=Ride)

    @property
    def digest(self) -> str:
        """Names what was asked: a journal of another spec is not resumed."""
        return hashlib.sha256(self.text.encode()).hexdigest()[:16]

    @property
    def names(self) -> list:
        return [p.name for p in self.params]

    def count(self) -> int:
        if self.samples is not None:
            return self.samples
        return math.prod(p.steps for p in self.params)

    def points(self) -> np.ndarray:
        """(count x parameters): every bicycle's varied values, in order."""
        if self.samples is not None:
            rng = np.random.default_rng(self.seed)
            lo = np.array([p.lo for p in self.params])
            hi = np.array([p.hi for p in self.params])
            return lo + (hi - lo) * rng.random((self.samples, len(self.params)))
        axes = [np.linspace(p.lo, p.hi, p.steps) for p in self.params]
        return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(axes))

    def speed_grid(self) -> np.ndarray:
        lo, hi, step = self.speeds
        return lo + step * np.arange(int(round((hi - lo) / step)) + 1)

    def base(self) -> ModelParameters:
        return bicycles.load(self.bicycle)


def with_values(base: ModelParameters, names, values) -> ModelParameters:
    """base with the named parameters set (ParameterError if unphysical)."""
    bike, rider, stop, other = {}, {}, {}, {}
    for name, value in zip(names, values):
        value = float(value)
        if name == "head_angle":
            bike["lam"] = math.radians(90.0 - value)
        elif name.startswith("rider."):
            rider[name[6:]] = value
        elif name.startswith("steer_stop."):
            stop[name[11:]] = value
        elif name.startswith("push."):
            other["push_" + name[5:]] = value
        else:
            key = name[8:] if name.startswith("bicycle.") else name
            bike["lam" if key == "lambda" else key] = value
    return dataclasses.replace(
        base, bicycle=base.bicycle.replace(**bike),
        rider=dataclasses.replace(base.rider, **rider),
        steer_stop=dataclasses.replace(base.steer_stop, **stop), **other)


def _known(name: str) -> bool:
    if name == "head_angle":
        return True
    section, _, key = name.rpartition(".")
    if section in ("", "bicycle"):
        return key in BENCHMARK_NAMES
    return key in SECTIONS.get(section, ())


def _number(file, key, value, lo=-math.inf, hi=math.inf, integer=False):
    return toml_number(file, key, value, lo, hi, error=SpecError, integer=integer)


def _table(file, key, value, allowed):
    return toml_table(file, key, value, allowed, SpecError)


def resolve(name_or_path) -> pathlib.Path:
    from bikesim.resources import named
    path, shipped = named(name_or_path, SWEEP_DIR, ".toml")
    if path is None:
        raise SpecError(f"unknown sweep {name_or_path!r}: expected a TOML file or one "
                        f"of {', '.join(shipped) or '(none shipped)'}")
    return path


def load(name_or_path) -> Spec:
    path = resolve(name_or_path)
    text = read_text(path, "sweep file", SpecError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{path}: not valid TOML: {e}") from None
    allowed = ("description", "bicycle", "task", "samples", "seed", "vary", "speeds", "ride")
    for k in data:
        if k not in allowed:
            raise SpecError(f"{path}: unknown key {k!r}: expected {', '.join(allowed)}")
    task = data.get("task", "linear")
    if task not in TASKS:
        raise SpecError(f"{path}: task = {task!r}: expected {' or '.join(TASKS)}")
    bicycle = data.get("bicycle", "benchmark")
    if not isinstance(bicycle, str):
        raise SpecError(f"{path}: bicycle = {bicycle!r}: expected a bicycle file name")
    if (path.parent / bicycle).is_file():          # a file beside the spec
        bicycle = str(path.parent / bicycle)
    try:
        base = bicycles.load(bicycle)
    except (bicycles.BicycleFileError, ParameterError) as e:
        raise SpecError(f"{path}: bicycle = {bicycle!r}: {e}") from None
    samples = data.get("samples")
    if samples is not None:
        samples = _number(path, "samples", samples, 1, MAX_BICYCLES, integer=True)
    seed = _number(path, "seed", data.get("seed", 0), 0, 2 ** 63 - 1, integer=True)
    vary = _table(path, "vary", data.get("vary", {}), tuple(data.get("vary", {})))
    if not vary:
        raise SpecError(f"{path}: nothing to vary: add a [vary.NAME] table "
                        "(NAME a bicycle-file parameter, e.g. [vary.c] for the trail)")
    params = []
    for name, table in vary.items():
        key = f"vary.{name}"
        if not _known(name):
            raise SpecError(f"{path}: [{key}]: {name!r} is not a bicycle parameter: "
                            f"expected one of {', '.join(BENCHMARK_NAMES)}, head_angle, "
                            + ", ".join(f"{s}.{k}" for s, ks in SECTIONS.items() for k in ks))
        _table(path, key, table, ("from", "to") + (() if samples else ("steps",)))
        for need in ("from", "to") + (() if samples else ("steps",)):
            if need not in table:
                raise SpecError(f"{path}: [{key}] needs {need}" + (
                    "" if samples else " (or give samples = N for random draws)"))
        lo = _number(path, f"{key}.from", table["from"])
        hi = _number(path, f"{key}.to", table["to"])
        steps = None
        if not samples:
            steps = _number(path, f"{key}.steps", table["steps"], 1, MAX_BICYCLES, integer=True)
        if hi < lo:
            raise SpecError(f"{path}: [{key}]: to = {hi:g} is below from = {lo:g}")
        params.append(Param(name, float(lo), float(hi), steps))
    names = [p.name for p in params]
    if "head_angle" in names and ("lambda" in names or "bicycle.lambda" in names):
        raise SpecError(f"{path}: vary head_angle or lambda, not both (the same angle)")
    speeds = (0.0, 10.0, 0.1)
    if "speeds" in data:
        t = _table(path, "speeds", data["speeds"], ("from", "to", "step"))
        speeds = (_number(path, "speeds.from", t.get("from", 0.0), 0.0, 50.0),
                  _number(path, "speeds.to", t.get("to", 10.0), 0.0, 50.0),
                  _number(path, "speeds.step", t.get("step", 0.1), 1e-4, 50.0))
        if speeds[1] <= speeds[0]:
            raise SpecError(f"{path}: speeds.to must be above speeds.from")
    ride = Ride()
    if "ride" in data:
        t = _table(path, "ride", data["ride"], tuple(f.name for f in dataclasses.fields(Ride)))
        kw = {}
        for k, lo, hi in (("seconds", 0.01, 3600.0), ("speed", 0.0, 30.0),
                          ("push", -5000.0, 5000.0), ("push_at", 0.0, 3600.0),
                          ("push_duration", 0.0, 3600.0)):
            if k in t:
                kw[k] = float(_number(path, f"ride.{k}", t[k], lo, hi))
        for k in ("rider", "path", "trace"):
            if k in t:
                if not isinstance(t[k], str):
                    raise SpecError(f"{path}: ride.{k} = {t[k]!r}: expected a name")
                kw[k] = t[k]
        if "trace" in kw and "rider" not in kw:
            kw["rider"] = "none"
        ride = Ride(**kw)
        if ride.rider not in RIDERS:
            raise SpecError(f"{path}: ride.rider = {ride.rider!r}: expected one of "
                            f"{', '.join(RIDERS)}")
        if ride.rider == "path" and not ride.path:
            raise SpecError(f"{path}: ride.rider = \"path\" needs ride.path")
        for k in ("path", "trace"):
            v = getattr(ride, k)
            if v and not pathlib.Path(v).is_absolute() and (path.parent / v).exists():
                ride = dataclasses.replace(ride, **{k: str(path.parent / v)})
    spec = Spec(str(path), text, str(data.get("description", "")), bicycle, task,
                tuple(params), samples, seed, speeds, ride)
    if spec.count() > MAX_BICYCLES:
        raise SpecError(f"{path}: {spec.count():,} bicycles: at most {MAX_BICYCLES:,}")
    # every corner of the ranges must be a bicycle at all (a single bad
    # point inside is reported in its row instead)
    for corner in itertools.product(*[(p.lo, p.hi) for p in params]):
        try:
            with_values(base, names, corner)
        except (ParameterError, TypeError) as e:
            raise SpecError(f"{path}: the bicycle at " + ", ".join(
                f"{n} = {v:g}" for n, v in zip(names, corner)) + f" is not one: {e}") from None
    return spec
