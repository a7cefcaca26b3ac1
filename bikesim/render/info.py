"""What the HUD shows, as one value (HudInfo), built in one place
(hud_info) for the window, the replay, frames and videos, the teaching
animations and the benchmark."""

from __future__ import annotations

import dataclasses
import math

from bikesim.physics import core


@dataclasses.dataclass(frozen=True)
class HudInfo:
    """The HUD's text for one frame (bikesim.render.hud.Hud.overlays).

    Parameters
    ----------
    steer_mode : str
        "torque" or "angle" (the readout says "applied" or "required").
    speed_mode : str
        "free" or "imposed".
    t : float
        Time shown (s).
    time_scale : float
        Simulated seconds per real second.
    fps : float
        Frames per second.
    camera : str
        The camera's name, as shown ("first person").
    assist : str
        What helps the rider ("balance", "rider path", "(replay)").
    warnings : tuple of str
        Shown top centre, in red.
    paused : bool
        Show the PAUSED banner with ``pause_hint``.
    pause_hint : str
        The banner's second line while paused.
    stopped : str or None
        What ended the ride: the red banner.
    finished : tuple of str or None
        A course's (headline, details) banner.
    course_lines : tuple of str
        A course's lines under the readout.
    minimap : tuple or None
        (course, x m, y m, yaw rad): the course map with the bicycle.
    hint : bool
        Show "H: help" (not on pictures: they have no keys).
    keep_clear : tuple or None
        (x, y, w, h) px of an open panel that the banner and warnings avoid.
    feedback_torque : float or None
        N m, signed (positive turns the wheel right): the torque the wheel's
        motor gives now. None: no force feedback.
    feedback_limit : float or None
        N m: the most it may give (the profile's max_torque). None: no force
        feedback.
    power : float or None
        W: the rider's drive torque on the rear wheel times its rate (the
        rear brake's torque not counted: ``pedalling_power``); at imposed
        speed the power it takes (negative: held back). None: not shown.
    grade : float or None
        The ground's slope along the heading at the rear contact (0.06:
        climbing 6 %). None: no ground known (not shown).
    """

    steer_mode: str = "torque"
    speed_mode: str = "free"
    t: float = 0.0
    time_scale: float = 1.0
    fps: float = 0.0
    camera: str = ""
    assist: str = "off"
    warnings: tuple = ()
    paused: bool = False
    pause_hint: str = "Space to go on, N one step"
    stopped: str | None = None
    finished: tuple | None = None
    course_lines: tuple = ()
    minimap: tuple | None = None
    hint: bool = True
    keep_clear: tuple | None = None
    feedback_torque: float | None = None
    feedback_limit: float | None = None
    power: float | None = None
    grade: float | None = None

    def replace(self, **changes) -> HudInfo:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)


def as_info(info) -> HudInfo:
    """A HudInfo from a HudInfo or a dict of its fields."""
    return info if isinstance(info, HudInfo) else HudInfo(**info)


def warnings_for(out, friction, fall_lean, y, fallen=False):
    """Warning texts for one step's outputs (the fall itself is a banner).

    Parameters
    ----------
    out : ndarray
        The step's outputs (core.OUT_*; forces in N).
    friction : float
        The tyres' friction coefficient (events.friction).
    fall_lean : float
        The lean (rad) at which the ride falls (events.fall_lean).
    y : ndarray
        The state (lean in rad).
    fallen : bool
        Already fallen: no lean warning.
    """
    warn = []
    for wheel, n_idx, l_idx in (("rear", core.OUT_REAR_NORMAL, core.OUT_REAR_LATERAL),
                                ("front", core.OUT_FRONT_NORMAL, core.OUT_FRONT_LATERAL)):
        normal, lateral = out[n_idx], out[l_idx]
        if normal < 0:
            warn.append(f"{wheel} wheel lifting off!")
        elif abs(lateral) > 0.8 * friction * normal:
            warn.append(f"{wheel} wheel: skid risk ({abs(lateral) / normal:.2f})")
    if not fallen and abs(y[core.LEAN]) > 0.8 * fall_lean:
        warn.append("leaning too far!")
    return warn


def hud_info(y, out, inputs, t, events=None, *, camera="", fallen=False, warnings=(),
             feedback=None, surface=None, **fields) -> HudInfo:
    """The HUD's info for one step: the one place it is built.

    Parameters
    ----------
    y : ndarray
        The state shown (core.N_STATE; angles in rad).
    out : ndarray
        Its outputs (core.N_OUT).
    inputs : ndarray or None
        Its inputs (core.N_INPUT): the steer and speed modes. None: give
        ``steer_mode``/``speed_mode`` in fields.
    t : float
        Time shown (s).
    events : dict, optional
        The configuration's ``events`` table (``friction``, ``fall_lean`` in
        rad): the wheels' and the lean's warnings follow it. None: no
        physics warnings (a replay shows the log's events instead).
    camera : str
        The camera's mode ("first_person"), shown with spaces.
    fallen : bool
        The ride has fallen (the banner says so; no lean warning).
    warnings : sequence of str
        More warnings, after the physics' ones.
    feedback : tuple of float, optional
        (sent, limit) in N m: the torque the wheel's motor gives (signed)
        and the most it may give; None while force feedback is off.
    surface : numpy.ndarray, optional
        The ground's surface array (a course's ``surface``): the grade
        under the rear contact is shown. None: no grade.
    **fields
        Any other HudInfo field (time_scale, fps, assist, paused, ...).
    """
    found = [] if events is None else warnings_for(out, events["friction"],
                                                   events["fall_lean"], y, fallen)
    if inputs is not None:
        fields.setdefault("steer_mode", "angle" if inputs[core.IN_STEER_MODE] > 0.5
                          else "torque")
        fields.setdefault("speed_mode", "imposed" if inputs[core.IN_SPEED_MODE] > 0.5
                          else "free")
    for name in ("course_lines", "finished"):
        if fields.get(name) is not None:
            fields[name] = tuple(fields[name])
    if feedback is not None:
        fields["feedback_torque"], fields["feedback_limit"] = map(float, feedback)
    fields.setdefault("power", pedalling_power(y, out, inputs))
    if surface is not None:
        from bikesim.render import terrain
        fields.setdefault("grade", terrain.grade(surface, y[core.X], y[core.Y], y[core.YAW]))
    return HudInfo(t=t, camera=camera.replace("_", " "),
                   warnings=tuple(found) + tuple(warnings), **fields)


def pedalling_power(y, out, inputs) -> float:
    """The power (W) the rider's drive puts into the rear wheel: its drive
    torque times its rate. In free speed the outputs' drive torque is the
    drive less the rear brake's torque (``physics.loads``), and the brake's
    work is not pedalling: it is added back, so braking down a hill shows
    the power pedalled (0 when coasting), not minus kilowatts. Imposed
    speed: the power the imposed speed takes (negative: braking needed)."""
    from bikesim.physics.loads import BRAKE_SLIP_RATE
    rate = float(y[core.REAR_WHEEL_RATE])
    torque = float(out[core.OUT_DRIVE_TORQUE])
    if inputs is not None and inputs[core.IN_SPEED_MODE] <= 0.5:
        torque += float(inputs[core.IN_BRAKE_REAR]) * min(max(rate / BRAKE_SLIP_RATE,
                                                               -1.0), 1.0)
    return torque * rate


def readout_lines(y, out, info) -> list:
    """The HUD's readout (top left), line by line.

    Parameters
    ----------
    y, out : ndarray
        The state (angles in rad) and its outputs (torques in N m).
    info : HudInfo
        The frame's text; with ``feedback_torque`` and ``feedback_limit``
        set, a line with the wheel's torque and its limit (N m).
    """
    lines = [
        f"lean {math.degrees(y[core.LEAN]):6.1f} deg   steer "
        f"{math.degrees(y[core.STEER]):6.1f} deg",
        f"steer torque {out[core.OUT_STEER_TORQUE]:6.2f} N m "
        f"({'required' if info.steer_mode == 'angle' else 'applied'})",
    ]
    if info.feedback_torque is not None and info.feedback_limit is not None:
        lines.append(f"wheel {info.feedback_torque:6.2f} / {info.feedback_limit:.2f} N m")
    lines += [
        f"modes: steer {info.steer_mode}, speed {info.speed_mode}",
        f"assist: {info.assist}",
        f"t {info.t:7.2f} s   time x{info.time_scale:g}",
        f"{info.fps:4.0f} fps   camera {info.camera}",
    ]
    ride = []
    if info.power is not None and math.isfinite(info.power):
        ride.append(f"power {info.power:6.0f} W")
    if info.grade is not None and math.isfinite(info.grade):
        ride.append(f"grade {100 * info.grade:5.1f} %")
    if ride:
        lines.append("   ".join(ride))
    return lines + list(info.course_lines)
