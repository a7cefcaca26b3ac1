"""The world's resistances: air drag (with wind), rolling resistance and the
drivetrain that turns pedalling power into rear-wheel torque.

The forces themselves are in the generated equations (derive.py,
``Derivation._resistance_power``): the air's force acts at a centre of
pressure fixed in the rear frame, ``-|v_air| (k_fwd va1, k_side va2)`` with
``k = 0.5 rho CdA`` and ``v_air`` the point's horizontal velocity less the
wind's, in heading-frame comps; each wheel's normal force acts ``Crr r``
ahead of its contact (a couple against its rolling, faded in below
ROLLING_SLIP_RATE so that a stopped bicycle stays stopped).

Normal forces: each rolling couple is ``k N`` with ``k = Crr r fade`` (the
parameter slots hold the arms ``Crr r``) and ``N`` the wheel's
instantaneous normal force, which itself depends on the accelerations, so
the two are solved together, exactly (physics/rolling.py). On flat ground
the hot path takes the generated ``reduced_rolling`` terms (derive_rolling.py)
and couples them in scalars (rolling_flat.py); the outputs' path solves the
coupling on its own from the multipliers (full_equations._couple_rolling).
Load transfer under braking, pedalling and drag is therefore in; upright on
level ground the two normal forces sum to the weight, so with one Crr for
both tyres the total is ``Crr m g``. ``static_normal_forces`` (each wheel's
share at rest) remains as a reference. The tilted-gravity reference
(physics/tilted.py) has no rolling resistance.

Sources of the defaults (also in config/bicycles/*.toml): air density
1.225 kg/m^3 (ISA, sea level, 15 C); Crr 0.004 for a road tyre on smooth
asphalt (0.002-0.005: Wilson, Bicycling Science, 3rd ed. 2004, table 6.2;
Martin et al. 1998 measured 0.0032); CdA 0.5-0.6 m^2 upright on a city
bicycle, 0.3-0.4 on the drops of a road bicycle (Wilson 2004, table 5.1;
Martin et al. 1998: 0.269 m^2 in an aero position); drivetrain efficiency
0.976 (Martin et al. 1998, chain efficiency 97.698 %).

Martin, J. C., Milliken, D. L., Cobb, J. E., McFadden, K. L. and Coggan,
A. R. (1998). Validation of a mathematical model for road cycling power.
J. Appl. Biomech. 14, 276-291.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

AIR_DENSITY = 1.225          # kg/m^3, ISA sea level


@dataclass(frozen=True)
class Resistance:
    """What pushes back and what the drivetrain loses (SI units).

    Attributes
    ----------
    CdA : float
        Drag area, head on (m^2).
    CdA_side : float
        Drag area for the air's lateral component (m^2), heading frame.
    cp_x, cp_z : float
        Centre of pressure, benchmark coordinates of the rear frame (m;
        z down, so heights are negative).
    Crr_front, Crr_rear : float
        Rolling resistance coefficients (-).
    drivetrain_efficiency : float
        Fraction of the pedalling power that reaches the rear wheel (-).
    max_drive_torque : float
        The largest rear-wheel torque pedalling power gives (N m): the
        torque at low speed and from standstill.

    The defaults are no resistance (today's frictionless model) and
    Martin et al.'s drivetrain.
    """
    CdA: float = 0.0
    CdA_side: float = 0.0
    cp_x: float = 0.3
    cp_z: float = -1.1
    Crr_front: float = 0.0
    Crr_rear: float = 0.0
    drivetrain_efficiency: float = 0.976
    max_drive_torque: float = 60.0


NO_RESISTANCE = Resistance()

# (lowest, highest, unit, what) of each value: beyond them a number is a
# typing error, not a bicycle (the schema and the parameters both check)
BOUNDS = {
    "CdA": (0.0, 5.0, "m^2", "drag area, head on"),
    "CdA_side": (0.0, 10.0, "m^2", "drag area, sideways"),
    "cp_x": (-5.0, 5.0, "m", "centre of pressure, forward"),
    "cp_z": (-5.0, 0.0, "m", "centre of pressure, down (negative: above the ground)"),
    "Crr_front": (0.0, 0.2, "", "rolling resistance coefficient, front tyre"),
    "Crr_rear": (0.0, 0.2, "", "rolling resistance coefficient, rear tyre"),
    "drivetrain_efficiency": (0.01, 1.0, "", "fraction of the pedalling power at the wheel"),
    "max_drive_torque": (0.1, 10000.0, "N m", "rear-wheel torque limit of pedalling power"),
}
AIR_DENSITY_BOUNDS = (0.0, 5.0)      # kg/m^3


def check(resistance: Resistance, air_density: float, error) -> None:
    """Raise ``error`` naming the first value out of BOUNDS."""
    for name, (lo, hi, unit, what) in BOUNDS.items():
        v = getattr(resistance, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
            raise error(f"resistance.{name} = {v!r} {unit}: out of range for the {what}: "
                        f"expected {lo:g} to {hi:g} {unit}".replace("  ", " "))
    lo, hi = AIR_DENSITY_BOUNDS
    if not (isinstance(air_density, (int, float)) and math.isfinite(air_density)
            and lo <= air_density <= hi):
        raise error(f"air_density = {air_density!r} kg/m^3: expected {lo:g} to {hi:g} kg/m^3")


def static_normal_forces(bicycle) -> tuple[float, float]:
    """Each wheel's share of the weight at rest in the nominal configuration
    (N, rear then front), from the benchmark parameters: the mass centre's
    distance from the rear contact over the wheelbase."""
    b = bicycle
    m = b.mR + b.mB + b.mH + b.mF
    x = (b.mB * b.xB + b.mH * b.xH + b.mF * b.w) / m
    front = m * b.g * x / b.w
    return m * b.g - front, front


def parameter_values(bicycle, resistance: Resistance, air_density: float) -> dict:
    """The model's parameter slots of the resistances: the generated ones
    (x_cp, z_cp, drag_forward, drag_side: 0.5 rho CdA in kg/m) and the
    core's (rolling arms Crr r, m: physics/rolling.py puts the couples at
    the dynamic normal forces; drivetrain)."""
    r = resistance
    return dict(
        x_cp=r.cp_x, z_cp=r.cp_z,
        drag_forward=0.5 * air_density * r.CdA, drag_side=0.5 * air_density * r.CdA_side,
        rear_rolling_arm=r.Crr_rear * bicycle.rR,
        front_rolling_arm=r.Crr_front * bicycle.rF,
        drivetrain_efficiency=r.drivetrain_efficiency,
        max_drive_torque=r.max_drive_torque)


def martin_speed(power, mass, CdA, Crr, grade=0.0, air_density=AIR_DENSITY,
                 efficiency=0.976, g=9.81, wind=0.0):
    """Steady speed (m/s) at constant pedalling power by Martin et al.
    (1998)'s road-cycling model at steady state (no kinetic term; their
    wheel-bearing term left out):

        efficiency * P = v (0.5 rho CdA (v + wind)^2
                            + Crr m g cos(atan G) + m g sin(atan G))

    Parameters
    ----------
    power : float
        At the pedals (W).
    mass : float
        Bicycle and rider (kg).
    CdA, Crr : float
        Drag area (m^2), rolling resistance coefficient (-).
    grade : float
        Rise over run (0.06 = 6 %).
    air_density, efficiency, g : float
        kg/m^3, -, m/s^2.
    wind : float
        Head wind (m/s, positive against the rider).

    Returns
    -------
    float
        The speed, by bisection to round-off (the power balance rises
        with speed wherever it matters: the root above any descent's
        free-wheeling speed).
    """
    angle = math.atan(grade)
    k = 0.5 * air_density * CdA

    def balance(v):
        air = v + wind
        return (v * (k * air * abs(air) + Crr * mass * g * math.cos(angle)
                     + mass * g * math.sin(angle)) - efficiency * power)
    lo, hi = 0.0, 1.0
    while balance(hi) < 0.0:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if balance(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
