"""``bikesim ride``, ``replay`` and ``snapshot`` (and the parser of ``run``,
which lives in ``bikesim.cli.run``): riding, headless or in the window."""

from __future__ import annotations

import math
import pathlib
import sys
from dataclasses import dataclass, field

from bikesim import files
from bikesim.cli.common import (EXIT_STOPPED, SECONDS, Settings, UserError,
                                add_camera_option, add_frames_options, add_picture_options,
                                add_rider_options, add_window_options, course_start,
                                course_surface, on_terrain, course_of_log, log_course,
                                frame_size, interrupted_code, interrupted_name, load_course,
                                load_path, make_rider, number, output, path_start, rider_check,
                                rider_mode, setup, stop_summary)
from bikesim.cli.run import cmd_run, inputs_of

HEADLESS_SECONDS = 8.0      # s: a hands-free ride's length unless --seconds says


class _Printer:
    """The ride's display: a table row every `every` seconds, with the
    events in time order between the rows."""

    def __init__(self, every):
        self.every = every
        self.next = 0.0
        self.pending = []

    def on_event(self, event):
        if event.kind != "reset":
            self.pending.append(event)

    def _events_until(self, t):
        while self.pending and self.pending[0].time <= t + 1e-9:
            print(self.pending.pop(0), flush=True)

    def on_batch(self, batch):
        from bikesim.physics import core
        for k in range(len(batch.times)):
            t = batch.times[k]
            if t + 1e-9 < self.next:
                continue
            self._events_until(t)
            self.next += self.every
            y, o = batch.states[k], batch.output_at(k)
            print(f"{t:6.2f} {o[core.OUT_SPEED]:9.3f} "
                  f"{math.degrees(y[core.LEAN]):9.3f} "
                  f"{math.degrees(y[core.STEER]):9.3f} "
                  f"{math.degrees(y[core.YAW]):8.2f} {y[core.X]:7.2f} "
                  f"{y[core.Y]:7.2f} {o[core.OUT_REAR_NORMAL]:7.1f} "
                  f"{o[core.OUT_FRONT_NORMAL]:7.1f}", flush=True)
        self._events_until(batch.times[-1])

    def close(self):
        self._events_until(float("inf"))


@dataclass
class RidePlan:
    """Everything ``bikesim ride`` was asked for, read and checked."""
    settings: Settings
    course: object = None
    path: object = None             # the path a path rider follows
    rider: str | None = None        # "balance", "heading", "path" or None
    record: str | None = None       # the trace file the ride is recorded to
    log: str | None = None
    headless: bool = False
    window: dict = field(default_factory=dict)   # App's keyword arguments
    push: tuple = (50.0, 1.0, 0.2)  # N, from s, for s
    seconds: float | None = None    # simulated s (headless: 8 if not given)
    print_every: float = 0.5        # headless: s between table rows
    fast: bool = False              # headless: not paced to real time
    speed_option: str = "initial.speed"     # where the initial speed came from


def _check_ride_outputs(args):
    """--record and --log, checked before the ride (one must not overwrite
    the other, or a file the ride reads)."""
    from bikesim.loop.log import log_format
    inputs = inputs_of(args, getattr(args, "path", None))
    if args.record:
        output(args.record, "recording", inputs, suffixes=(".csv",),
               option="--record")
    if args.log:
        output(args.log, "log", inputs + ([args.record] if args.record else []),
               option="--log")
        if args.record and pathlib.Path(args.log).resolve() == pathlib.Path(args.record).resolve():
            raise UserError(f"--log {args.log} and --record {args.record}: the same file")
        log_format(args.log, "auto", "--log")


def _window_options(args) -> dict:
    return dict(size=frame_size(args.size), msaa=args.msaa, camera=args.camera,
                fullscreen=args.fullscreen, device=args.device, profile=args.profile,
                imu=args.imu, force_feedback=args.force_feedback, assist=args.assist,
                arrows=args.arrows, labels=args.labels)


# what only a window ride uses: a headless ride reads no devices and draws
# nothing, so each is refused there rather than ignored
WINDOW_ONLY = ("device", "profile", "imu", "force_feedback", "fullscreen", "msaa", "assist")


def _check_headless_options(args):
    if not args.headless:
        return
    for name in WINDOW_ONLY:
        if getattr(args, name, None) not in (None, False):
            option = "--" + name.replace("_", "-")
            raise UserError(f"{option} with --headless: a ride with no window reads no "
                            "devices and draws nothing (it rides hands-free, or with "
                            f"--rider); drop {option} or --headless")


def plan_ride(args) -> RidePlan:
    """The plan of ``bikesim ride`` from its options (files read, outputs
    checked, nothing written)."""
    _check_headless_options(args)
    course = load_course(args)
    settings = Settings.of(args)
    settings.defaults.update(course_start(course))
    if args.speed is not None:
        settings.overrides["initial.speed"] = args.speed
    if args.imposed_speed:
        settings.overrides["modes.speed"] = "imposed"
    plan = RidePlan(settings, course, record=args.record, log=args.log,
                    headless=args.headless,
                    push=(args.push, args.push_at, args.push_duration),
                    seconds=args.seconds, print_every=args.print_every, fast=args.fast,
                    speed_option="--speed" if args.speed is not None else "initial.speed")
    if not args.headless:
        plan.window = _window_options(args)
    path_file = load_path(args)
    _check_ride_outputs(args)       # after the reads, to name what they would destroy
    if path_file is not None and (args.headless or course is None):
        settings.overrides.update(path_start(path_file))
    plan.path = path_file
    if path_file is None and course is not None and getattr(args, "rider", None) == "path":
        plan.path = course.road
    plan.rider = rider_mode(args, plan.path)
    return plan


def _ride_listeners(plan, cfg):
    """The recorder and log a ride writes to (the log without a rider's
    extra columns, so that a replay of the recording, which needs no rider,
    gives the same file)."""
    from bikesim.loop.log import open_log
    from bikesim.loop.record import TraceRecorder
    listeners = []
    try:
        if plan.record:
            listeners.append(TraceRecorder(plan.record, cfg, 1.0 / cfg["physics"]["rate"]))
        if plan.log:
            listeners.append(open_log(plan.log, cfg, terrain=on_terrain(plan.course),
                                      course=log_course(plan.course)))
    except OSError as e:
        for listener in listeners:
            listener.close()
        raise UserError(files.write_error(plan.record if not listeners else plan.log,
                                          "recording" if not listeners else "log", e)) from None
    return listeners


def cmd_ride(args) -> int:
    plan = plan_ride(args)
    # a window ride opens its window as the compile starts, if it must
    # compile, and shows its progress there (the ride's window takes it over)
    splash = None
    if not plan.headless:
        from bikesim.render.splash import CompileSplash
        splash = CompileSplash(plan.window["size"], plan.window["fullscreen"])
    # a window ride may turn an assist on (B): it needs the rider's loop
    cfg, model, _ = setup(plan.settings, rider=plan.rider is not None or not plan.headless,
                          check=rider_check(plan.rider, plan.speed_option),
                          surface=course_surface(plan.course),
                          tick=splash.tick if splash else None)
    if plan.headless:
        return _ride_headless(plan, cfg, model)
    return _ride_window(plan, cfg, model)


def _open_app(plan, cfg, model, rider):
    """The window's app, or None where there is no display to open it on."""
    from bikesim.render.app import App, NoDisplayError
    from bikesim.render.scene import RenderError
    w = plan.window
    try:
        return App(model, cfg, w["size"], w["msaa"], w["camera"], w["fullscreen"],
                   device=w["device"], profile=w["profile"], imu=w["imu"],
                   force_feedback=w["force_feedback"], rider=rider, assist=w["assist"],
                   course=plan.course, arrows=w["arrows"], labels=w["labels"])
    except ValueError as e:
        raise UserError(f"ride: {e}") from None
    except (NoDisplayError, RenderError) as e:
        print(f"bikesim ride: no display to open the 3D window on ({e}).\n"
              "Riding headless instead (bikesim ride --headless does this "
              "directly; bikesim run config/traces/coast_push.csv --out "
              "ride.csv --frames frames/ renders a ride to pictures).\n",
              file=sys.stderr, flush=True)
        return None


def _ride_window(plan, cfg, model) -> int:
    rider = make_rider(plan.rider, cfg, model, plan.path)
    if rider is not None and plan.window["assist"] not in (None, "off"):
        raise UserError(f"--assist {plan.window['assist']} with --rider/--path: the rider "
                        "controller already steers; drop one of them")
    app = _open_app(plan, cfg, model, rider)
    if app is None:
        return _ride_headless(plan, cfg, model)
    listeners = _ride_listeners(plan, cfg)
    app.engine.listeners += listeners
    if plan.window["force_feedback"] and plan.window["device"] is None:
        print("--force-feedback: the keyboard has no motor: a wheel or pad connected "
              "while riding gets the force", file=sys.stderr)
    print("riding: arrow keys steer and pedal, A/D lean, B assist, H for all keys, Esc quits")
    if plan.course is not None:
        print(f"course {plan.course.name}: {plan.course.description}")
    try:
        # --seconds ends a window ride too (a kiosk, a scripted demo): at that
        # simulated time, or by the wall clock if the ride stops advancing
        # (paused, fallen and waiting for a reset)
        app.run(sim_seconds=plan.seconds, stalled_after=plan.seconds)
    except KeyboardInterrupt as e:
        return interrupted_code(e)
    finally:
        app.controller.close()     # the force to zero before anything else
        for listener in listeners:
            listener.close()
        app.close()
        _said_saved(plan)
        if app.scorer is not None:
            print(app.scorer.summary())
    return 0


def _said_saved(plan):
    for what, path in (("recording", plan.record), ("log", plan.log)):
        if path:
            print(f"{what}: {path}", file=sys.stderr)


def _headless_heading(plan, cfg, rider):
    push, push_at, push_duration = plan.push
    who = f"the {rider.mode} rider" if rider else "hands free"
    print(f"bicycle {cfg['model']['bicycle']!r}, "
          f"{cfg['initial']['speed']:g} m/s ({cfg['modes']['speed']} speed), "
          f"{who}; a {push:g} N push to the right at "
          f"{push_at:g} s for {push_duration:g} s; "
          f"{cfg['physics']['integrator']} at {cfg['physics']['rate']:g} Hz"
          f"{'' if plan.fast else ', in real time'}")
    print(f"{'t s':>6} {'speed m/s':>9} {'lean deg':>9} {'steer deg':>9} "
          f"{'yaw deg':>8} {'x m':>7} {'y m':>7} {'N_rear':>7} {'N_front':>7}")


def _headless_seconds(plan) -> float:
    """A hands-free ride needs an end: --seconds, or 8 s."""
    return HEADLESS_SECONDS if plan.seconds is None else plan.seconds


def _ride_headless(plan, cfg, model) -> int:
    from bikesim.loop.engine import Engine, ZeroSource
    source = ZeroSource(*plan.push)
    printer = _Printer(plan.print_every)
    rider = make_rider(plan.rider, cfg, model, plan.path)
    listeners = _ride_listeners(plan, cfg)
    scorer = None
    if plan.course is not None:
        from bikesim.world.score import Scorer
        scorer = Scorer(plan.course, model)
        listeners.append(scorer)
    engine = Engine(model, cfg, source, [printer] + listeners, rider=rider)
    _headless_heading(plan, cfg, rider)
    try:
        result = engine.run(_headless_seconds(plan), realtime=not plan.fast)
    except KeyboardInterrupt as e:
        print(f"\ninterrupted ({interrupted_name(e)}) at t = {engine.t:.2f} s")
        return interrupted_code(e)
    finally:
        printer.close()
        for listener in listeners:
            listener.close()
        _said_saved(plan)
    if scorer is not None:
        print(scorer.summary())
    if result.stopped:
        print(stop_summary(result))
        return EXIT_STOPPED
    lean = math.degrees(engine.state.lean)
    verdict = (("recovered hands-free" if rider is None else f"kept up by the {rider.mode} "
                "rider") if abs(lean) < 1.0 else
               "still leaning" if abs(lean) < 30 else "falling")
    print(f"{verdict}: lean {lean:.2f} deg after {_headless_seconds(plan):g} s")
    return 0


def cmd_replay(args) -> int:
    """A logged ride played back in the window (no physics runs), on the
    bicycle and settings the log names (--bike and --set over them)."""
    from bikesim.loop.log import read_log
    from bikesim.render.app import NoDisplayError
    from bikesim.render.replay import LogPlayer
    from bikesim.render.scene import RenderError
    size = frame_size(args.size)
    log = read_log(args.log)
    settings = Settings.of(args)
    settings.sets = list(log.settings)
    _, model, _ = setup(settings)
    course = course_of_log(log)
    try:
        on_course = {} if course is None else {"course": course}
        player = LogPlayer(log, model.params, size, args.msaa, args.camera,
                           args.fullscreen, **on_course)
    except (NoDisplayError, RenderError) as e:
        raise UserError(f"replay: no display to open the window on ({e}); "
                        "bikesim run RIDE.csv --out LOG.csv --video ride.mp4 renders "
                        "a recorded ride to a video instead") from None
    if course is not None:
        print(f"course {course.name}: {course.description}")
    print(f"replaying {args.log}: {log.times[0]:.2f} to {log.times[-1]:.2f} s, "
          f"{len(log.times)} rows; Space pauses, Left/Right scrub, [ ] speed, "
          "C camera, H for all keys, Esc quits")
    try:
        player.run()
    except KeyboardInterrupt as e:
        return interrupted_code(e)
    finally:
        player.close()
    return 0


def cmd_snapshot(args) -> int:
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.render.offscreen import Offscreen, save_png
    size = frame_size(args.size)
    out = output(args.out, "picture", inputs_of(args), suffixes=(".png",),
                 option="--out")
    course = load_course(args)
    settings = Settings.of(args)
    settings.defaults.update(course_start(course))
    cfg, model, _ = setup(settings, surface=course_surface(course))
    y = Engine(model, cfg, ZeroSource()).state.vector
    off = Offscreen(model.params, size, args.camera, course=course)
    try:
        save_png(off.image(y), out)
    except OSError as e:
        raise UserError(files.write_error(out, "picture", e)) from None
    print(f"{out}: {size[0]}x{size[1]}, camera {args.camera}")
    return 0


def register(sub, common) -> None:
    """Add this group's subcommands to the parser."""
    _register_run(sub, common)
    _register_ride(sub, common)
    rp = sub.add_parser("replay", parents=[common], help="play a logged ride in "
                        "the 3D window", description="Play a ride's log (from ride "
                        "--log or run --out) in the 3D window: pause, scrub, slow "
                        "motion, cameras, on the bicycle the log names (--bike "
                        "overrides it). H shows the keys.")
    rp.add_argument("log", help="a bikesim log, .csv or .npz")
    add_window_options(rp)
    rp.set_defaults(func=cmd_replay)

    sn = sub.add_parser("snapshot", parents=[common], help="one PNG of a state",
                        description="Render the configured initial state "
                        "(--set initial.lean=0.3 ...) to a PNG, offscreen.")
    sn.add_argument("--out", required=True, help="PNG file")
    sn.add_argument("--size", default="1280x720")
    add_camera_option(sn)
    sn.add_argument("--course", metavar="NAME", help="at the start of a course, "
                    "drawn with its road, cones and scenery")
    sn.set_defaults(func=cmd_snapshot)


def _register_run(sub, common):
    r = sub.add_parser("run", parents=[common], help="headless run of an input trace",
                       description="Run an input trace (CSV, see the README) "
                       "headless and log the ride.")
    r.add_argument("trace", nargs="?", help="input trace, CSV (or ride --path)")
    r.add_argument("--out", required=True, help="log file: .csv or .npz (the "
                   "suffix decides the format)")
    r.add_argument("--format", choices=("csv", "npz"), help="log format; must "
                   "agree with the --out suffix")
    r.add_argument("--duration", type=SECONDS, help="seconds to run (default: "
                   "to the trace's last time)")
    r.add_argument("--realtime", action="store_true", help="pace to real time")
    r.add_argument("--progress", dest="progress", action="store_true",
                   default=None, help="show a progress bar (default: on a terminal)")
    r.add_argument("--no-progress", dest="progress", action="store_false")
    add_frames_options(r, hud=False)
    add_picture_options(r, "on the frames and video")
    add_rider_options(r)
    r.add_argument("--speed", type=number(-50.0, 50.0, unit="m/s"), help="m/s: the "
                   "initial speed, which the rider holds")
    r.add_argument("--course", metavar="NAME", help="ride on a course (config/courses, "
                   "or a .toml file): start at its start, score the ride")
    r.add_argument("--score", metavar="FILE.json", help="write the course's score "
                   "(time, gates, cones, distance from the centre, falls) as JSON")
    r.set_defaults(func=cmd_run)


def _register_ride(sub, common):
    d = sub.add_parser("ride", parents=[common], help="ride in a 3D window "
                       "(keyboard), or --headless",
                       description="Ride in a 3D window with the keyboard "
                       "(H shows the keys). With --headless: hands free, no "
                       "screen, printed as a table: push the bicycle sideways "
                       "and watch it recover, or not, below the weave speed.")
    d.add_argument("--headless", action="store_true", help="no window: a "
                   "hands-free ride printed as a table")
    add_window_options(d)
    add_picture_options(d, "on the picture", keys=True)
    d.add_argument("--device", help="ride with a wheel/joystick/pad (index or name; "
                   "bikesim devices lists them)")
    d.add_argument("--profile", help="device profile file (default: matched by name)")
    d.add_argument("--imu", help="game controller (index or name) whose gyro and "
                   "accelerometer lean the upper body")
    d.add_argument("--force-feedback", action="store_true", help="a wheel's motor pulls "
                   "with the model's steer torque (profile [force_feedback]); a pad rumbles")
    d.add_argument("--record", metavar="RIDE.csv", help="write what the bicycle was "
                   "given, step by step, as a trace: bikesim run RIDE.csv --out LOG2.csv "
                   "replays it to the same log")
    d.add_argument("--log", metavar="LOG.csv", help="log the ride (.csv or .npz)")
    d.add_argument("--assist", choices=("off", "balance", "heading"),
                   help="help from a controller (B cycles it while riding): off, raw "
                   "physics; balance, it keeps the bicycle up and your steer torque "
                   "adds to it; heading, Left/Right (or the stick) turn the heading "
                   "and it steers (default: balance on the keyboard, off with --device)")
    d.add_argument("--speed", type=number(-50.0, 50.0, unit="m/s"),
                   help="m/s (default: initial.speed, 5, or the course's)")
    d.add_argument("--course", metavar="NAME", help="ride a course (config/courses: "
                   "lane_change, slalom, figure_eight, town_loop, slow_race, plank; or a "
                   ".toml file): a road, cones and scenery, scored, with a minimap")
    d.add_argument("--imposed-speed", action="store_true", help="hold the speed")
    d.add_argument("--push", type=number(-1e5, 1e5, unit="N"), default=50.0,
                   help="lateral push, N")
    d.add_argument("--push-at", type=number(0.0, 1e6, unit="s"), default=1.0, help="s")
    d.add_argument("--push-duration", type=number(0.0, 1e6, unit="s"), default=0.2,
                   help="s")
    d.add_argument("--seconds", type=SECONDS, help="s: how long the ride lasts "
                   f"(headless: default {HEADLESS_SECONDS:g}; in a window: until Esc, "
                   "or this long, then the window closes)")
    d.add_argument("--print-every", type=SECONDS, default=0.5, help="s")
    d.add_argument("--fast", action="store_true", help="headless: as fast as "
                   "possible, not in real time")
    add_rider_options(d)
    d.set_defaults(func=cmd_ride)
