"""Bicycle and rider parameters: the benchmark set, the rider, validation.

Bicycles are described by the 25 parameters of Meijaard et al. 2007 (Table 1),
in their axes (x forward, y right, z down, origin at the rear contact point in
the nominal configuration; heights are negative z; inertias about each body's
mass centre, Ixz the tensor component). The "rear frame" B there includes the
whole rider. bikesim splits it: the rider's upper body (``Rider``) is carved
out of B, so the rear frame that remains plus the upper body at zero lean
have exactly B's mass, mass centre and inertia.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields

import numpy as np

from bikesim._data.generated_eom.whipple import PARAMETER_NAMES

from bikesim.errors import InputError
from bikesim.physics import resistance as _resistance
from bikesim.physics.resistance import AIR_DENSITY, NO_RESISTANCE, Resistance


# after the generated ones in ModelParameters.as_array() (core.P_STEER_STOP)
EXTRA_PARAMETER_NAMES = ("steer_stop_angle", "steer_stop_stiffness", "steer_stop_damping",
                         # resistance.py (layout.P_ROLLING_REAR ...)
                         "rear_rolling_arm", "front_rolling_arm",
                         "drivetrain_efficiency", "max_drive_torque")


class ParameterError(InputError):
    """A parameter set that does not describe a physical bicycle."""


BENCHMARK_NAMES = (
    "w", "c", "lambda", "g", "rR", "mR", "IRxx", "IRyy",
    "xB", "zB", "mB", "IBxx", "IByy", "IBzz", "IBxz",
    "xH", "zH", "mH", "IHxx", "IHyy", "IHzz", "IHxz",
    "rF", "mF", "IFxx", "IFyy",
)

UNITS = {
    "w": "m", "c": "m", "lambda": "rad", "g": "m/s^2", "rR": "m", "rF": "m",
    "xB": "m", "zB": "m", "xH": "m", "zH": "m",
    "mR": "kg", "mB": "kg", "mH": "kg", "mF": "kg",
}


@dataclass(frozen=True)
class Bicycle:
    """Meijaard et al. 2007 benchmark parameters (SI units). Defaults: the
    benchmark bicycle of Table 1."""
    w: float = 1.02          # wheelbase
    c: float = 0.08          # trail
    lam: float = math.pi / 10  # steer axis tilt from vertical ("lambda")
    g: float = 9.81
    rR: float = 0.3
    mR: float = 2.0
    IRxx: float = 0.0603
    IRyy: float = 0.12
    xB: float = 0.3
    zB: float = -0.9
    mB: float = 85.0
    IBxx: float = 9.2
    IByy: float = 11.0
    IBzz: float = 2.8
    IBxz: float = 2.4
    xH: float = 0.9
    zH: float = -0.7
    mH: float = 4.0
    IHxx: float = 0.05892
    IHyy: float = 0.06
    IHzz: float = 0.00708
    IHxz: float = -0.00756
    rF: float = 0.35
    mF: float = 3.0
    IFxx: float = 0.1405
    IFyy: float = 0.28

    @classmethod
    def from_benchmark(cls, values: dict) -> "Bicycle":
        """From a mapping with the paper's symbols (``lambda`` included)."""
        kw = {("lam" if k == "lambda" else k): float(values[k])
              for k in BENCHMARK_NAMES}
        return cls(**kw)

    def as_benchmark(self) -> dict:
        return {("lambda" if f.name == "lam" else f.name): getattr(self, f.name)
                for f in fields(self)}

    def replace(self, **changes) -> "Bicycle":
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Rider:
    """The rider's upper body: a rigid body hinged to the rear frame about an
    axis parallel to the rear frame's forward axis through the hip point.
    Benchmark coordinates at zero relative lean; inertia about its own mass
    centre. ``mass = 0`` means no separate upper body (the bare benchmark)."""
    mass: float = 30.0
    x: float = 0.325
    z: float = -1.15
    Ixx: float = 0.74
    Iyy: float = 0.8
    Izz: float = 0.31
    Ixz: float = 0.18
    hip_x: float = 0.3
    hip_z: float = -0.9


NO_RIDER = Rider(mass=0.0, Ixx=0.0, Iyy=0.0, Izz=0.0, Ixz=0.0)


@dataclass(frozen=True)
class SteerStop:
    """The steering's mechanical limit: beyond +-angle (rad, relative to
    straight ahead) a stiff one-sided spring-damper on the steer axis,
    torque -(stiffness * (|steer| - angle) + damping * steer rate away from
    straight) when that is resisting, else 0, so the fork never spins round.
    It only pushes back (never pulls the steer into the stop) and acts in
    steer-torque mode (an imposed steer angle is kinematic). stiffness = 0
    turns it off. The spring's energy is not in the model's energy output."""
    angle: float = math.radians(60.0)     # rad
    stiffness: float = 5000.0             # N m/rad
    damping: float = 30.0                 # N m s/rad


STEER_STOP_BOUNDS = {"angle": (0.1, math.pi, "rad"), "stiffness": (0.0, 1e5, "N m/rad"),
                     "damping": (0.0, 1e4, "N m s/rad")}


def _tensor(xx, yy, zz, xz):
    return np.array([[xx, 0.0, xz], [0.0, yy, 0.0], [xz, 0.0, zz]])


# Bounds of what a bicycle can be (SI units; lo, hi, what): beyond them a
# number is a typing error, not a design. Stated in config/bicycles/*.toml.
BOUNDS = {
    "w": (0.2, 5.0, "wheelbase"), "c": (-0.5, 0.5, "trail"),
    "g": (0.1, 30.0, "gravity"), "rR": (0.05, 1.5, "rear wheel radius"),
    "rF": (0.05, 1.5, "front wheel radius"),
    "mR": (0.01, 100.0, "rear wheel mass"), "mF": (0.01, 100.0, "front wheel mass"),
    "mB": (1.0, 1000.0, "rear frame and rider mass"),
    "mH": (0.01, 200.0, "front frame mass"),
    "xB": (-5.0, 5.0, "rear frame mass centre"), "zB": (-5.0, 0.0, "rear frame mass centre"),
    "xH": (-5.0, 5.0, "front frame mass centre"), "zH": (-5.0, 0.0, "front frame mass centre"),
}
INERTIA_LIMIT = 1000.0     # kg m^2, any component
PUSH_BOUNDS = {"push_x": (-5.0, 5.0), "push_z": (-5.0, 0.0)}
RIDER_BOUNDS = {"mass": (0.0, 500.0), "x": (-5.0, 5.0), "z": (-5.0, 0.0),
                "hip_x": (-5.0, 5.0), "hip_z": (-5.0, 0.0)}
UNIT = {"w": "m", "c": "m", "g": "m/s^2", "rR": "m", "rF": "m", "mR": "kg",
        "mF": "kg", "mB": "kg", "mH": "kg", "xB": "m", "zB": "m", "xH": "m",
        "zH": "m", "mass": "kg", "x": "m", "z": "m", "hip_x": "m",
        "hip_z": "m", "push_x": "m", "push_z": "m"}


def _within(name, value, lo, hi, what=""):
    if not lo <= value <= hi:
        unit = UNIT.get(name.split(".")[-1], "")
        above = " (z is down: heights are negative)" if hi == 0.0 and value > 0 else ""
        raise ParameterError(f"{name} = {value:g} {unit}: out of range"
                             f"{' for the ' + what if what else ''}: expected {lo:g} to "
                             f"{hi:g} {unit}{above}".replace(" :", ":"))


def _principal_moments(I: np.ndarray) -> np.ndarray:
    """The eigenvalues of a symmetric inertia tensor, ascending. Every
    tensor of a bicycle has y as a principal axis (the xz plane is its
    plane of symmetry): then in closed form (a sweep checks thousands),
    else numpy's."""
    if I[0, 1] == I[1, 0] == I[1, 2] == I[2, 1] == 0.0:
        mean, half = 0.5 * (I[0, 0] + I[2, 2]), 0.5 * (I[0, 0] - I[2, 2])
        spread = math.hypot(half, I[0, 2])
        return np.array(sorted((mean - spread, float(I[1, 1]), mean + spread)))
    return np.linalg.eigvalsh(I)


def _check_inertia(name: str, I: np.ndarray, allow_zero=False, tolerance=0.0,
                   warnings=None):
    """Positive definite, and the triangle inequality of the principal
    moments (largest <= sum of the others) up to ``tolerance`` (a fraction
    of that sum: measured data can break it within its errors), each such
    violation appended to ``warnings``."""
    ev = _principal_moments(I)
    if allow_zero and np.allclose(I, 0.0):
        return
    if np.max(np.abs(I)) > INERTIA_LIMIT:
        raise ParameterError(f"{name}: a component of {np.max(np.abs(I)):g} kg m^2: "
                             f"expected at most {INERTIA_LIMIT:g} kg m^2")
    tol = 1e-12 * max(1.0, float(np.max(np.abs(ev))))
    if np.min(ev) <= tol:
        raise ParameterError(
            f"{name}: inertia tensor is not positive definite "
            f"(principal moments {', '.join(f'{e:.6g}' for e in ev)} kg m^2)")
    a, b, c = sorted(ev)
    if c > a + b + tol:
        excess = c / (a + b) - 1.0
        text = (f"{name}: principal moments {a:.6g}, {b:.6g}, {c:.6g} kg m^2 "
                f"violate the triangle inequality (the largest is {excess:.1%} "
                "above the sum of the other two)")
        if excess > tolerance:
            raise ParameterError(
                text + (": no real mass distribution" if tolerance == 0 else
                        f", beyond the {tolerance:.1%} that measured data may "
                        "miss by (model.inertia_tolerance)"))
        if warnings is not None:
            warnings.append(text + ": within measurement error, loaded anyway "
                            "(--strict refuses it)")


def _finite(name, value):
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{name} = {value!r}: expected a finite number")


def validate(bike: Bicycle, rider: Rider = NO_RIDER, tolerance: float = 0.0) -> list:
    """Raise ParameterError naming the first parameter that is not physical;
    returns the warnings (inertias that break the triangle inequality by at
    most ``tolerance``)."""
    warnings = []
    b = bike
    for f in fields(b):
        _finite(f.name if f.name != "lam" else "lambda", getattr(b, f.name))
    for f in fields(rider):
        _finite("rider." + f.name, getattr(rider, f.name))
    for name in ("rR", "rF"):
        if getattr(b, name) <= 0:
            raise ParameterError(f"{name} = {getattr(b, name)} m: wheel radius "
                                 "must be > 0")
    for name in ("mR", "mB", "mH", "mF"):
        if getattr(b, name) <= 0:
            raise ParameterError(f"{name} = {getattr(b, name)} kg: mass must "
                                 "be > 0")
    if b.g <= 0:
        raise ParameterError(f"g = {b.g} m/s^2: gravity must be > 0")
    if b.w <= 0:
        raise ParameterError(f"w = {b.w} m: wheelbase must be > 0")
    if not -math.pi / 2 < b.lam < math.pi / 2:
        raise ParameterError(f"lambda = {b.lam} rad: steer axis tilt must be "
                             "between -pi/2 and pi/2")
    if b.zB >= 0 or b.zH >= 0:
        raise ParameterError(
            f"{'zB' if b.zB >= 0 else 'zH'}: mass centre must be above the "
            "ground (z < 0, z axis down)")
    for name, (lo, hi, what) in BOUNDS.items():
        _within(name, getattr(b, name), lo, hi, what)
    # The front wheel stands on the ground at (w, 0) beside the rear one at
    # (0, 0): the two wheels may not overlap (the front wheel would have to
    # pass through the rear one to touch the ground there).
    centre_distance = math.hypot(b.w, b.rR - b.rF)
    if centre_distance <= b.rR + b.rF:
        raise ParameterError(
            f"w = {b.w} m with rR = {b.rR} m, rF = {b.rF} m: the wheels "
            f"overlap (centres {centre_distance:.4g} m apart, radii sum "
            f"{b.rR + b.rF:.4g} m): the front wheel cannot touch the ground "
            "in front of the rear wheel")
    for name in ("IRxx", "IRyy", "IFxx", "IFyy"):
        if getattr(b, name) <= 0:
            raise ParameterError(f"{name} = {getattr(b, name)} kg m^2: must be > 0")
    check = dict(tolerance=tolerance, warnings=warnings)
    _check_inertia("IR (IRxx, IRyy)", _tensor(b.IRxx, b.IRyy, b.IRxx, 0.0), **check)
    _check_inertia("IF (IFxx, IFyy)", _tensor(b.IFxx, b.IFyy, b.IFxx, 0.0), **check)
    _check_inertia("IB (IBxx, IByy, IBzz, IBxz)",
                   _tensor(b.IBxx, b.IByy, b.IBzz, b.IBxz), **check)
    _check_inertia("IH (IHxx, IHyy, IHzz, IHxz)",
                   _tensor(b.IHxx, b.IHyy, b.IHzz, b.IHxz), **check)
    if rider.mass < 0:
        raise ParameterError(f"rider.mass = {rider.mass} kg: must be >= 0")
    if rider.mass > 0:
        for name, (lo, hi) in RIDER_BOUNDS.items():
            _within("rider." + name, getattr(rider, name), lo, hi)
        if rider.mass >= b.mB:
            raise ParameterError(
                f"rider.mass = {rider.mass} kg: the upper body must be lighter "
                f"than the whole rear frame with rider (mB = {b.mB} kg)")
        _check_inertia("rider inertia (Ixx, Iyy, Izz, Ixz)",
                       _tensor(rider.Ixx, rider.Iyy, rider.Izz, rider.Ixz), **check)
        remainder = _carve(b, rider)
        _check_inertia(
            "rear frame without the rider's upper body (IB minus the rider "
            "inertia: the rider parameters do not fit inside the rear frame)",
            remainder[3], **check)
    return warnings


def _carve(b: Bicycle, rider: Rider):
    """Rear frame without the upper body: (mass, x, z, inertia about own
    mass centre) such that it plus the upper body equals benchmark B."""
    m = b.mB - rider.mass
    rB = np.array([b.xB, 0.0, b.zB])
    rU = np.array([rider.x, 0.0, rider.z])
    r = (b.mB * rB - rider.mass * rU) / m

    def shift(I, mass, d):   # inertia about a point offset by -d from the com
        return I + mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

    IB = _tensor(b.IBxx, b.IByy, b.IBzz, b.IBxz)
    IU = _tensor(rider.Ixx, rider.Iyy, rider.Izz, rider.Ixz)
    I_origin = shift(IB, b.mB, rB) - shift(IU, rider.mass, rU)
    I_own = I_origin - m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return m, r[0], r[2], I_own


@dataclass(frozen=True)
class ModelParameters:
    """Immutable model constants: bicycle, rider and the point where a
    lateral push acts (benchmark coordinates of the rear frame), the
    resistances (resistance.Resistance: none by default) and the air's
    density (kg/m^3).

    ``inertia_tolerance``: the fraction by which an inertia may break the
    triangle inequality (measured data; 0, exact, by default); ``warnings``
    lists each such violation (both are left out of comparisons)."""
    bicycle: Bicycle = field(default_factory=Bicycle)
    rider: Rider = field(default_factory=Rider)
    push_x: float = 0.3
    push_z: float = -0.9
    steer_stop: SteerStop = field(default_factory=SteerStop)
    resistance: Resistance = NO_RESISTANCE
    air_density: float = AIR_DENSITY
    inertia_tolerance: float = field(default=0.0, compare=False)
    warnings: tuple = field(default=(), init=False, compare=False)

    def __post_init__(self):
        _finite("inertia_tolerance", self.inertia_tolerance)
        warnings = validate(self.bicycle, self.rider, self.inertia_tolerance)
        _finite("push_x", self.push_x)
        _finite("push_z", self.push_z)
        for name, (lo, hi) in PUSH_BOUNDS.items():
            _within(name, getattr(self, name), lo, hi,
                    "push point" + (" (above the ground)" if name == "push_z" else ""))
        for name, (lo, hi, unit) in STEER_STOP_BOUNDS.items():
            value = getattr(self.steer_stop, name)
            _finite("steer_stop." + name, value)
            if not lo <= value <= hi:
                raise ParameterError(f"steer_stop.{name} = {value:g} {unit}: out of range: "
                                     f"expected {lo:g} to {hi:g} {unit}")
        _resistance.check(self.resistance, self.air_density, ParameterError)
        object.__setattr__(self, "warnings", tuple(warnings))

    def as_array(self) -> np.ndarray:
        """Flat array: generated_eom.whipple.PARAMETER_NAMES in order, then
        EXTRA_PARAMETER_NAMES (what only the numeric core uses)."""
        b, u = self.bicycle, self.rider
        if u.mass > 0:
            m_rf, x_rf, z_rf, I = _carve(b, u)
        else:
            m_rf, x_rf, z_rf = b.mB, b.xB, b.zB
            I = _tensor(b.IBxx, b.IByy, b.IBzz, b.IBxz)
        v = dict(
            rR=b.rR, rF=b.rF, wheelbase=b.w, trail=b.c, steer_tilt=b.lam, g=b.g,
            m_rw=b.mR, Ixx_rw=b.IRxx, Iyy_rw=b.IRyy,
            m_rf=m_rf, x_rf=x_rf, z_rf=z_rf, Ixx_rf=I[0, 0], Iyy_rf=I[1, 1],
            Izz_rf=I[2, 2], Ixz_rf=I[0, 2],
            m_ub=u.mass, x_ub=u.x, z_ub=u.z, Ixx_ub=u.Ixx, Iyy_ub=u.Iyy,
            Izz_ub=u.Izz, Ixz_ub=u.Ixz, x_hip=u.hip_x, z_hip=u.hip_z,
            m_ff=b.mH, x_ff=b.xH, z_ff=b.zH, Ixx_ff=b.IHxx, Iyy_ff=b.IHyy,
            Izz_ff=b.IHzz, Ixz_ff=b.IHxz,
            m_fw=b.mF, Ixx_fw=b.IFxx, Iyy_fw=b.IFyy,
            x_push=self.push_x, z_push=self.push_z,
            sin_tilt=math.sin(b.lam), cos_tilt=math.cos(b.lam))
        stop = self.steer_stop
        v.update(steer_stop_angle=stop.angle, steer_stop_stiffness=stop.stiffness,
                 steer_stop_damping=stop.damping)
        v.update(_resistance.parameter_values(b, self.resistance, self.air_density))
        arr = np.array([v[n] for n in PARAMETER_NAMES + EXTRA_PARAMETER_NAMES],
                       dtype=np.float64)
        arr.flags.writeable = False
        return arr
