"""What every command shares: one error path (a user's mistake is one line
naming the file, key or option, exit 2), numbers checked where they enter,
signals handled like Ctrl-C, loading the configuration and the model with
the first-run compile as a step of its own, stop summaries."""

from __future__ import annotations

import argparse
import dataclasses
import re
import signal
import sys
from dataclasses import dataclass, field

from bikesim import files
from bikesim.errors import InputError

CAMERAS = ("chase", "first_person", "orbit", "top_down")
MAX_SECONDS = 1e6       # s of simulated time a command may be asked to run
EXIT_USAGE, EXIT_STOPPED, EXIT_BUG = 2, 1, 70


class UserError(InputError):
    """A mistake in the command line itself (an option's value): the CLI's
    own kind of ``InputError``."""


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP: handled like Ctrl-C (logs kept), exit 128 + signal."""

    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def interrupted_code(e: KeyboardInterrupt) -> int:
    return 128 + (e.signum if isinstance(e, Terminated) else signal.SIGINT)


def interrupted_name(e: KeyboardInterrupt) -> str:
    return signal.Signals(e.signum).name if isinstance(e, Terminated) else "Ctrl-C"


def install_signal_handlers() -> None:
    def handler(signum, frame):
        raise Terminated(signum)
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None:
            signal.signal(sig, handler)


class Parser(argparse.ArgumentParser):
    """argparse, with a usage mistake said in one line (and where to look)."""

    def error(self, message):
        print(f"{self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)

    def _get_values(self, action, arg_strings):
        # argparse drops a '--' given as an option's value (--duration=--)
        # and hands the option an empty list, past its type check
        if action.option_strings and action.nargs is None and arg_strings == ["--"]:
            self.error(f"argument {'/'.join(action.option_strings)}: '--' is not a value: "
                       "expected one after the =")
        return super()._get_values(action, arg_strings)


def number(lo=None, hi=None, lo_open=False, integer=False, unit=""):
    """An argparse type: a finite decimal number (an integer if asked) within
    [lo, hi] (lo excluded if lo_open)."""
    def parse(text):
        if integer:
            v = int(text) if re.fullmatch(r"[+-]?\d+", text.strip()) else None
        else:
            v = files.number(text)
        if v is None:
            raise argparse.ArgumentTypeError(
                f"{text!r}: expected {'an integer' if integer else 'a finite number'}")
        if (lo is not None and (v <= lo if lo_open else v < lo)) or (
                hi is not None and v > hi):
            bounds = (f"> {lo:g}" if lo_open else f">= {lo:g}") if lo is not None else ""
            if hi is not None:
                bounds = (f"{bounds} and <= {hi:g}" if bounds else f"<= {hi:g}")
            raise argparse.ArgumentTypeError(f"{text}: expected a number {bounds}"
                                             + (f" {unit}" if unit else ""))
        return v
    parse.__name__ = "number"
    return parse


SECONDS = number(0.0, MAX_SECONDS, lo_open=True, unit="s")
FPS = number(0.0, 1000.0, lo_open=True, unit="frames per second")


def join_negative_values(parser, argv):
    """`--speeds -10:10:1`: argparse takes a value starting with '-' for an
    option unless it is a plain negative number; join such values to their
    option (`--speeds=-10:10:1`)."""
    takes_value = set()
    stack = [parser]
    while stack:
        p = stack.pop()
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                stack += list(a.choices.values())
            elif a.option_strings and a.nargs is None:
                takes_value |= set(a.option_strings)
    out = []
    argv = list(argv)
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (tok in takes_value and i + 1 < len(argv) and argv[i + 1].startswith("-")
                and argv[i + 1] not in takes_value and re.match(r"-[\d.]", argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def stop_summary(result) -> str:
    """Why a run stopped, in words, with what came before it."""
    last = next((e for e in reversed(result.events)
                 if e.kind in ("fall", "solve_failed")), None)
    text = f"stopped at t = {last.time:.3f} s: {last.kind}: {last.message}" if last else \
        f"stopped: {result.stopped}"
    lift = next((e for e in result.events if e.kind == "lift_off"), None)
    if result.stopped == "solve_failed" and lift is not None:
        text += (f" (the {lift.values['wheel']} wheel had lost contact at "
                 f"t = {lift.time:.3f} s: the bicycle was falling)")
    return text


def say(text, end="\n"):
    print(text, end=end, file=sys.stderr, flush=True)


@dataclass
class Settings:
    """What configures a command's model, as a plan: configuration files,
    ``section.key=value`` texts as the user wrote them (``--set``, a
    trace's or a demo's ``# set:`` lines) and values the command itself
    chose (``--speed``, a course's start, ``--bike``), which are never
    turned back into text.

    Later wins: files, then ``sets``, then ``user_sets`` (the ``--set``
    options), then ``overrides``. ``defaults`` are values below the
    user's ``--set``: they give way to a ``--set`` of the same key.
    """
    files: list = field(default_factory=list)
    sets: list = field(default_factory=list)
    user_sets: list = field(default_factory=list)
    defaults: dict = field(default_factory=dict)
    overrides: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)     # key -> where given (load fills it)

    @classmethod
    def of(cls, args) -> "Settings":
        """The common options (--config, --set, --bike, --strict)."""
        s = cls(files=list(getattr(args, "config", [])),
                user_sets=list(getattr(args, "set", [])))
        if getattr(args, "bike", None):
            s.overrides["model.bicycle"] = args.bike
        if getattr(args, "strict", False):
            s.overrides["model.strict"] = True
        return s

    def load(self) -> dict:
        """The configuration in force (ConfigError naming file and key)."""
        from bikesim.loop import config
        named = {item.split("=", 1)[0].strip() for item in self.user_sets}
        values = {k: v for k, v in self.defaults.items() if k not in named}
        # a command's own values win over a default of the same key
        values.update(self.overrides)
        self.sources = {}
        return config.load(self.files, self.sets + self.user_sets, values,
                           sources=self.sources)


def setup(settings: Settings, rider: bool = True, check=None, surface=None, tick=None):
    """Configuration and model (an InputError naming the file and key if
    either cannot be used; the initial state checked, see
    ``check_initial_state``). The model's compile (first run only) happens
    here, said once, before any command starts its clocks. ``rider=False``:
    the command puts no rider controller in the loop, so the rider's loop
    (a third of a first run's compile) is not compiled. ``check(cfg)``: a
    command's own rules on the configuration, before the compile (a
    mistake is said at once, not a minute later). ``surface``: the ground
    (a course's ``Course.surface``): on any but FLAT the model steps the
    terrain kernel (``physics.ground.model_on``). ``tick``: the compile's
    progress hook (``jit.prepare``; a window's render.splash). Returns
    (cfg, model, seconds spent compiling)."""
    if rider:
        import bikesim.rider.kernel  # noqa: F401  (its loop joins the compile step)
    from bikesim.physics import bicycles, jit
    from bikesim.physics.ground import model_on
    from bikesim.physics.parameters import ParameterError
    cfg = settings.load()
    if check is not None:
        check(cfg)
    tolerance = 0.0 if cfg["model"]["strict"] else cfg["model"]["inertia_tolerance"]
    try:
        params = bicycles.load_with_overrides(cfg["model"]["bicycle"], cfg["bicycle"],
                                              tolerance)
    except InputError as e:
        # a bicycle named in a file or a log's # set: line: say where
        where = settings.sources.get("model.bicycle", "")
        if where and not where.startswith("--"):
            key = "" if "# set:" in where else " model.bicycle:"
            raise type(e)(f"{where}:{key} {e}") from None
        raise
    params = dataclasses.replace(params, air_density=cfg["physics"]["air_density"])
    if not cfg["physics"]["resistance"]:
        from bikesim.physics.resistance import NO_RESISTANCE
        params = dataclasses.replace(params, resistance=NO_RESISTANCE)
    for w in params.warnings:
        say(f"bikesim: warning: {cfg['model']['bicycle']}: {w}")
    if surface is not None and int(round(float(surface[0]))) != 0:    # not FLAT
        from bikesim.physics import terrain_geometry
        from bikesim.physics.ground import register_compile
        register_compile()
        terrain_geometry.register_compile()
        if rider:
            from bikesim.rider import terrain_kernel
            terrain_kernel.register_compile()
    compiled = jit.prepare(say, tick=tick)
    try:
        model = model_on(params, cfg["physics"]["integrator"], surface)
        model.check_step(1.0 / cfg["physics"]["rate"])
    except ParameterError as e:     # adds the bicycle's name
        raise UserError(f"{cfg['model']['bicycle']}: {e}") from None
    except ValueError as e:          # a physics rate too slow for the bicycle
        raise UserError(f"{cfg['model']['bicycle']} at physics.rate = "
                        f"{cfg['physics']['rate']:g} Hz: {e}") from None
    from bikesim.loop.initial import check_initial_state
    check_initial_state(model, cfg)
    return cfg, model, compiled


def add_common_options(parser) -> None:
    """The options of every command that loads a model."""
    parser.add_argument("--config", action="append", default=[], metavar="FILE",
                        help="configuration file(s) over config/default.toml")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one key, e.g. --set initial.speed=4 (repeatable)")
    parser.add_argument("--bike", help="the bicycle: a name in config/bicycles, a "
                        ".toml file or a BicycleParameters .txt file")
    parser.add_argument("--strict", action="store_true", help="refuse measured "
                        "inertias that break the triangle inequality at all")


def output(path, what, inputs=(), suffixes=None, option=None, update=False):
    """An output path checked before any work (UserError if unusable, or
    if the run reads it: see ``files.check_output``); ``option`` names it."""
    return files.check_output(path, what, UserError, inputs, suffixes, option, update)


def output_folder(path, what, option=None):
    """A folder of frames checked (and claimed) before any work."""
    return files.check_output_folder(path, what, UserError, option)




RIDERS = ("balance", "heading", "path")


def add_rider_options(parser, speed=False) -> None:
    parser.add_argument("--rider", choices=RIDERS, help="a rider controller in the loop: "
                        "balance (LQR), heading (turns on command), path (follows --path)")
    parser.add_argument("--path", metavar="FILE", help="a path to follow (CSV of x,y "
                        "points, or a name in config/paths): implies --rider path")


def load_path(args):
    """The --path option's path (a PathError naming the file and line)."""
    if not getattr(args, "path", None):
        return None
    from bikesim.world.path import load
    return load(args.path)


def course_surface(course):
    """A course's ground surface array, or None (no course: flat ground)."""
    return None if course is None else course.surface


def on_terrain(course) -> bool:
    """Does a ride on this course (or None) step the terrain model (its
    states and logs then carry xi_rear)?"""
    from bikesim.physics.surface import FLAT
    surface = course_surface(course)
    return surface is not None and int(round(float(surface[0]))) != FLAT


def log_course(course):
    """How a log names a course (or None): see
    ``bikesim.world.course.reference``."""
    if course is None:
        return None
    from bikesim.world.course import reference
    return reference(course)


def course_of_log(log):
    """The course a log was ridden on, loaded, or None: a log that names
    none (one from before logs named their course) replays on flat ground,
    and so does one whose course cannot be read now (said on stderr)."""
    if not log.course:
        return None
    from bikesim.world.course import load
    try:
        return load(log.course)
    except InputError as e:
        print(f"{log.path}: its course cannot be read ({e}); replayed on flat "
              "ground", file=sys.stderr)
        return None


def load_course(args):
    """The --course option's course, or None (a CourseError naming the
    file and key)."""
    if not getattr(args, "course", None):
        return None
    from bikesim.world.course import load
    return load(args.course)


def course_start(course, speed=None) -> dict:
    """Configuration values that start a ride at a course's start (x, y in
    m, heading in rad), at its speed (or the given one, m/s)."""
    if course is None:
        return {}
    x, y, heading = course.start
    return {"initial.x": x, "initial.y": y, "initial.heading": heading,
            "initial.speed": speed if speed is not None else course.speed}


def path_start(path, speed=None) -> dict:
    """Configuration values that start on a path's first point, heading
    along it (and at a speed, m/s)."""
    x, y, heading = path.start
    values = {"initial.x": x, "initial.y": y, "initial.heading": heading}
    if speed is not None:
        values["initial.speed"] = speed
    return values


def make_rider(mode, cfg, model, path):
    """The rider a command asks for (mode: "balance", "heading", "path" or
    None), or None."""
    if mode is None:
        return None
    from bikesim.rider.rider import from_config
    if mode == "path" and path is None:
        raise UserError("--rider path needs --path FILE (a CSV of x,y points)")
    return from_config(model, cfg, mode, path if mode == "path" else None)


def rider_check(mode, speed_option="initial.speed"):
    """``setup``'s check for a command with a rider of this mode: a path
    rider rides forwards (the follower measures progress along the path,
    so riding it backwards would report negative metres and no error).
    ``speed_option`` names where the initial speed came from (``--speed``)."""
    if mode != "path":
        return None

    def check(cfg):
        from bikesim.rider.rider import held_speed
        for name, speed in ((speed_option, cfg["initial"]["speed"]),
                            ("rider.target_speed", held_speed(cfg))):
            if speed is not None and not speed > 0.0:
                said = f"{name} {speed:g}" if name.startswith("--") else f"{name} = {speed:g}"
                raise UserError(f"{said} m/s with a path rider: it rides "
                                "forwards along the path; expected a speed > 0 m/s")
    return check


def rider_mode(args, path):
    """--rider, or "path" when only --path is given."""
    return getattr(args, "rider", None) or ("path" if path is not None else None)


def frame_size(text: str) -> tuple:
    """--size WIDTHxHEIGHT as (width, height) pixels (UserError if not)."""
    from bikesim.render.offscreen import parse_size
    try:
        return parse_size(text)
    except ValueError as e:
        raise UserError(f"--size: {e}") from None


# --- option groups shared by several commands (declared once)

def add_camera_option(parser) -> None:
    parser.add_argument("--camera", default="chase", choices=CAMERAS)


def add_window_options(parser) -> None:
    """A 3D window: --size, --msaa, --camera, --fullscreen."""
    parser.add_argument("--size", default="1280x720", help="window size")
    parser.add_argument("--msaa", type=int, choices=(0, 2, 4, 8, 16), help="MSAA "
                        "samples (default: 4 on a GPU, none on a software renderer)")
    add_camera_option(parser)
    parser.add_argument("--fullscreen", action="store_true")


def add_frames_options(parser, hud: bool, what="the ride") -> None:
    """Pictures of a run: --frames, --video, --fps, --size, --camera, --hud."""
    parser.add_argument("--frames", metavar="DIR", help=f"write PNG frames of {what} here")
    parser.add_argument("--video", metavar="FILE", help="write a video: .gif (Pillow) "
                        "or .mp4/.webm (ffmpeg)")
    parser.add_argument("--fps", type=FPS, default=30.0, help="frames per simulated "
                        "second (default 30)")
    parser.add_argument("--size", default="640x360", help="frame size (default 640x360)")
    add_camera_option(parser)
    parser.add_argument("--hud", action=argparse.BooleanOptionalAction, default=hud,
                        help="frames and video carry the HUD: readout, gauges, strip "
                        f"chart, warnings (default: {'on' if hud else 'off'})")


def add_picture_options(parser, where="on the frames", keys=False) -> None:
    """--labels and --arrows on the 3D picture (keys: the window's L and F
    toggle them)."""
    parser.add_argument("--labels", action="store_true", help="name the parts (wheels, "
                        f"contacts, frames, steer axis, upper body) {where}"
                        + (" (L toggles them)" if keys else ""))
    parser.add_argument("--arrows", action="store_true", help="show the contact forces, "
                        f"the hands' steer torque and pushes as arrows {where}"
                        + (" (F toggles them)" if keys else ""))
