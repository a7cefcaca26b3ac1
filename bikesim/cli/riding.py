"""``bikesim run``, ``ride`` and ``snapshot``: riding, headless or in the window."""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

from bikesim import files
from bikesim.cli.common import (CAMERAS, EXIT_STOPPED, FPS, SECONDS, UserError,
                                add_rider_options, interrupted_code, interrupted_name,
                                load_path, make_rider, number, output, output_folder,
                                setup, start_on, stop_summary, load_course, course_start)


def _inputs_of(args, *extra):
    """The files this run reads (an output must never overwrite one)."""
    paths = [*extra, *args.config]
    if getattr(args, "bike", None):
        paths.append(args.bike)
    return [p for p in paths if p and pathlib.Path(p).is_file()]


def check_video(path, inputs=()):
    from bikesim.render.offscreen import VideoError, check_video_encoder
    output(path, "video", inputs)
    try:
        check_video_encoder(path)
    except VideoError as e:
        raise UserError(str(e)) from None


def trace_progress(path):
    """A progress callback for reading a large trace on a terminal."""
    size = pathlib.Path(path).stat().st_size if pathlib.Path(path).is_file() else 0
    if size < 20e6 or not sys.stderr.isatty():
        return None

    def show(done, total):
        sys.stderr.write(f"\rreading {path}: {done / 1e6:.0f} / {total / 1e6:.0f} MB")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()
    return show


def cmd_run(args) -> int:
    from bikesim.loop.engine import Engine, ZeroSource
    from bikesim.loop.log import LogError, log_format, open_log
    from bikesim.loop.progress import Progress
    from bikesim.loop.trace import Trace, TraceError
    from bikesim.render.offscreen import parse_size
    # every output checked before any work (a run never fails at its end
    # for a folder that does not exist)
    course = load_course(args)
    if not args.trace and not args.path and not (course and args.rider):
        raise UserError("run: give a TRACE file, or --path FILE --speed V to ride a path"
                        + (", or a --rider (path: along the course's road)" if course
                           else ""))
    if args.score and course is None:
        raise UserError("--score: give the --course NAME to score the ride on")
    path = load_path(args)
    if path is None and course is not None and args.rider == "path":
        path = course.road
    inputs = _inputs_of(args, args.trace, args.path)
    out = output(args.out, "log", inputs)
    score_file = output(args.score, "score", inputs + [out], suffixes=(".json",)) \
        if args.score else None
    try:
        fmt = log_format(args.out, args.format or "auto", "--format")
    except LogError as e:
        raise UserError(str(e)) from None
    if args.frames:
        output_folder(args.frames, "frames folder")
    if args.video:
        check_video(args.video, inputs)
    if args.frames or args.video:
        try:
            size = parse_size(args.size)
        except ValueError as e:
            raise UserError(f"--size: {e}") from None
    if args.trace:
        try:
            trace = Trace.load(args.trace, trace_progress(args.trace))
        except TraceError as e:
            raise UserError(str(e)) from None
        # a recorded ride carries the configuration it ran with; the
        # command line's own --set still wins
        args.set[:0] = trace.settings + course_start(course, args.speed)
    else:
        trace = ZeroSource()
        args.set[:0] = course_start(course, args.speed)
    if args.trace and (args.rider or path) and "steer_angle" in trace.provides:
        raise UserError(f"{args.trace}: the trace imposes the steer angle (column "
                        "steer_angle), but a rider steers by torque: drop one of them")
    if path is not None and not args.trace:
        start_on(args, path, args.speed)
    elif args.speed is not None:
        args.set.append(f"initial.speed={args.speed!r}")
    if args.realtime:
        args.set.append("run.realtime=true")
    cfg, model, _ = setup(args)
    rider = make_rider(args, cfg, model, path)
    if not args.format:
        try:
            fmt = log_format(args.out, cfg["log"]["format"])
        except LogError as e:
            raise UserError(str(e)) from None
    duration = args.duration if args.duration is not None else trace.duration
    if duration is None and path is None and course is not None:
        # a rider on a course with no trace: long enough to reach the finish
        speed = abs(cfg["initial"]["speed"])
        if speed < 0.1:
            raise UserError("--course: give --speed V (m/s), or --duration")
        duration = min(course.finish / speed * 1.5 + 5.0, 1e6)
    if duration is None:          # a path: to its end (once round a closed one)
        speed = abs(cfg["initial"]["speed"])
        if speed < 0.1:
            raise UserError("--path: give --speed V (m/s), or --duration")
        duration = min(path.length / speed * (1.0 if path.closed else 1.5) + 5.0, 1e6)
    if duration <= 0:
        raise UserError(f"{args.trace}: the trace lasts {duration:g} s; give "
                        "--duration")
    try:
        listeners = [open_log(out, cfg, fmt, rider.extras if rider else ())]
    except OSError as e:
        raise UserError(files.write_error(out, "log", e)) from None
    if args.frames or args.video:
        from bikesim.render.offscreen import FrameWriter
        from bikesim.render.scene import RenderError
        try:
            listeners.append(FrameWriter(model.params, args.frames, args.video,
                                         args.fps, size, args.camera, trace.markers,
                                         course=course, hud=args.hud,
                                         arrows=args.arrows, labels=args.labels,
                                         events=cfg["events"]))
        except RenderError as e:
            listeners[0].close()
            raise UserError(str(e)) from None
    errors = _PathErrors() if path is not None else None
    scorer = None
    if course is not None:
        from bikesim.world.score import Scorer
        scorer = Scorer(course, model)
    engine = Engine(model, cfg, trace, listeners + ([errors] if errors else [])
                    + ([scorer] if scorer else []), rider=rider)
    show = args.progress if args.progress is not None else sys.stderr.isatty()
    progress = Progress() if show else None
    t0 = time.perf_counter()
    try:
        result = engine.run(duration, progress=progress)
    except KeyboardInterrupt as e:
        if progress:
            progress.close()
        _close(engine, out)
        print(f"\ninterrupted ({interrupted_name(e)}) at t = {engine.t:.3f} s; "
              f"the log {out} keeps what was run", file=sys.stderr)
        return interrupted_code(e)
    except OSError as e:
        if progress:
            progress.close()
        _close(engine, out)
        raise UserError(files.write_error(getattr(e, "filename", None) or out,
                                          "output", e)
                        + f" at t = {engine.t:.3f} s; the log keeps what was "
                        "written before") from None
    _close(engine, out)
    if progress:
        progress.update(result.sim_time, duration, result.wall_time, force=True)
        progress.close()
    wall = time.perf_counter() - t0
    for e in result.events:
        print(e)
    speedup = result.sim_time / wall if wall > 0 else float("inf")
    print(f"{result.sim_time:.3f} s simulated in {wall:.2f} s "
          f"({speedup:.0f}x real time); log: {out}")
    for listener in listeners[1:]:
        if args.frames:
            print(f"{listener.count} frames in {args.frames}")
        if args.video:
            print(f"video: {args.video}")
    if result.dropped_time > 0:
        print(f"the machine could not keep up: {result.dropped_time:.3f} s of "
              "real time dropped (physics time is never dropped)")
    if errors is not None and errors.count:
        print(errors.summary(path, engine.finished))
    if scorer is not None:
        print(scorer.summary())
        if score_file is not None:
            from bikesim.world.score import write_score
            try:
                write_score(scorer.result(), score_file)
            except OSError as e:
                raise UserError(files.write_error(score_file, "score", e)) from None
            print(f"score: {score_file}")
    if result.stopped:
        print(stop_summary(result), file=sys.stderr)
        return EXIT_STOPPED
    return 0


class _PathErrors:
    """Max and rms of a path rider's lateral error, for the run's summary."""

    def __init__(self):
        self.max = self.sum2 = self.progress = 0.0
        self.count = 0

    def on_batch(self, batch):
        e = batch.extras.get("path_error")
        if e is not None and len(e):
            self.max = max(self.max, float(abs(e).max()))
            self.sum2 += float((e * e).sum())
            self.count += len(e)
            self.progress = float(batch.extras["path_progress"][-1])

    def on_event(self, event):
        pass

    def close(self):
        pass

    def summary(self, path, finished):
        rms = (self.sum2 / self.count) ** 0.5
        where = "to the end of the path" if finished else f"{self.progress:.1f} m along it"
        return (f"path {path.name}: max |error| {self.max:.3f} m, rms {rms:.3f} m, "
                f"ridden {where}")


def _close(engine, out):
    """Close the listeners (the NPZ is written here); a failure to write
    is the user's environment (a full disk), said as such."""
    try:
        engine.close()
    except OSError as e:
        raise UserError(files.write_error(getattr(e, "filename", None) or out,
                                          "log", e)) from None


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


def _ride_outputs(args):
    """--record and --log, checked before the ride (one must not overwrite
    the other, or a file the ride reads)."""
    inputs = _inputs_of(args, getattr(args, "path", None))
    if args.record:
        output(args.record, "recording", inputs, suffixes=(".csv",))
    if args.log:
        output(args.log, "log", inputs + ([args.record] if args.record else []))
        if args.record and pathlib.Path(args.log).resolve() == pathlib.Path(args.record).resolve():
            raise UserError(f"--log {args.log} and --record {args.record}: the same file")
        from bikesim.loop.log import LogError, log_format
        try:
            log_format(args.log, "auto", "--log")
        except LogError as e:
            raise UserError(str(e)) from None


def _ride_listeners(args, cfg, model):
    """The recorder and log a ride writes to (the log without a rider's
    extra columns, so that a replay of the recording, which needs no rider,
    gives the same file)."""
    from bikesim.loop.log import open_log
    from bikesim.loop.record import TraceRecorder
    listeners = []
    try:
        if args.record:
            listeners.append(TraceRecorder(args.record, cfg, 1.0 / cfg["physics"]["rate"]))
        if args.log:
            listeners.append(open_log(args.log, cfg))
    except OSError as e:
        for listener in listeners:
            listener.close()
        raise UserError(files.write_error(args.record if not listeners else args.log,
                                          "recording" if not listeners else "log", e)) from None
    return listeners


def cmd_ride(args) -> int:
    _ride_outputs(args)
    course = load_course(args)
    args.set[:0] = course_start(course)
    if args.speed is not None:
        args.set.append(f"initial.speed={args.speed}")
    if args.imposed_speed:
        args.set.append('modes.speed="imposed"')
    if args.headless:
        path = load_path(args)
        if path is not None:
            start_on(args, path)
        return _ride_headless(args, *setup(args)[:2], course=course)
    from bikesim.render.app import App, NoDisplayError
    from bikesim.render.offscreen import parse_size
    from bikesim.render.scene import RenderError
    try:
        size = parse_size(args.size)
    except ValueError as e:
        raise UserError(f"--size: {e}") from None
    path = _ride_path(args, course)
    if path is not None and course is None:
        start_on(args, path)
    cfg, model, _ = setup(args)
    rider = make_rider(args, cfg, model, path)
    if rider is not None and args.assist not in (None, "off"):
        raise UserError(f"--assist {args.assist} with --rider/--path: the rider "
                        "controller already steers; drop one of them")
    try:
        app = App(model, cfg, size, args.msaa, args.camera, args.fullscreen,
                  device=args.device, profile=args.profile, imu=args.imu,
                  force_feedback=args.force_feedback, rider=rider, assist=args.assist,
                  course=course, arrows=args.arrows, labels=args.labels)
    except ValueError as e:
        raise UserError(f"ride: {e}") from None
    except (NoDisplayError, RenderError) as e:
        print(f"bikesim ride: no display to open the 3D window on ({e}).\n"
              "Riding headless instead (bikesim ride --headless does this "
              "directly; bikesim run config/traces/coast_push.csv --out "
              "ride.csv --frames frames/ renders a ride to pictures).\n",
              file=sys.stderr, flush=True)
        return _ride_headless(args, cfg, model, course=course)
    listeners = _ride_listeners(args, cfg, model)
    app.engine.listeners += listeners
    print("riding: arrow keys steer and pedal, A/D lean, B assist, H for all keys, Esc quits")
    if course is not None:
        print(f"course {course.name}: {course.description}")
    try:
        app.run()
    except KeyboardInterrupt as e:
        return interrupted_code(e)
    finally:
        for listener in listeners:
            listener.close()
        app.close()
        _said_saved(args)
        if app.scorer is not None:
            print(app.scorer.summary())
    return 0


def _ride_path(args, course):
    """--path's path, or the course's road for --rider path on a course."""
    path = load_path(args)
    if path is None and course is not None and getattr(args, "rider", None) == "path":
        return course.road
    return path


def _said_saved(args):
    for what, path in (("recording", args.record), ("log", args.log)):
        if path:
            print(f"{what}: {path}", file=sys.stderr)


def _ride_headless(args, cfg, model, course=None) -> int:
    from bikesim.loop.engine import Engine, ZeroSource
    source = ZeroSource(args.push, args.push_at, args.push_duration)
    printer = _Printer(args.print_every)
    rider = make_rider(args, cfg, model, _ride_path(args, course))
    listeners = _ride_listeners(args, cfg, model)
    scorer = None
    if course is not None:
        from bikesim.world.score import Scorer
        scorer = Scorer(course, model)
        listeners.append(scorer)
    engine = Engine(model, cfg, source, [printer] + listeners, rider=rider)
    who = f"the {rider.mode} rider" if rider else "hands free"
    print(f"bicycle {cfg['model']['bicycle']!r}, "
          f"{cfg['initial']['speed']:g} m/s ({cfg['modes']['speed']} speed), "
          f"{who}; a {args.push:g} N push to the right at "
          f"{args.push_at:g} s for {args.push_duration:g} s; "
          f"{cfg['physics']['integrator']} at {cfg['physics']['rate']:g} Hz"
          f"{'' if args.fast else ', in real time'}")
    print(f"{'t s':>6} {'speed m/s':>9} {'lean deg':>9} {'steer deg':>9} "
          f"{'yaw deg':>8} {'x m':>7} {'y m':>7} {'N_rear':>7} {'N_front':>7}")
    try:
        result = engine.run(args.seconds, realtime=not args.fast)
    except KeyboardInterrupt as e:
        print(f"\ninterrupted ({interrupted_name(e)}) at t = {engine.t:.2f} s")
        return interrupted_code(e)
    finally:
        printer.close()
        for listener in listeners:
            listener.close()
        _said_saved(args)
    if scorer is not None:
        print(scorer.summary())
    if result.stopped:
        print(stop_summary(result))
        return EXIT_STOPPED
    lean = math.degrees(engine.state.lean)
    verdict = (("recovered hands-free" if rider is None else f"kept up by the {rider.mode} "
                "rider") if abs(lean) < 1.0 else
               "still leaning" if abs(lean) < 30 else "falling")
    print(f"{verdict}: lean {lean:.2f} deg after {args.seconds:g} s")
    return 0


def cmd_replay(args) -> int:
    """A logged ride played back in the window (no physics runs)."""
    from bikesim.loop.log import LogReadError, read_log
    from bikesim.render.app import NoDisplayError
    from bikesim.render.offscreen import parse_size
    from bikesim.render.replay import LogPlayer
    from bikesim.render.scene import RenderError
    try:
        size = parse_size(args.size)
    except ValueError as e:
        raise UserError(f"--size: {e}") from None
    try:
        log = read_log(args.log)
    except LogReadError as e:
        raise UserError(str(e)) from None
    _, model, _ = setup(args)
    try:
        player = LogPlayer(log, model.params, size, args.msaa, args.camera,
                           args.fullscreen)
    except (NoDisplayError, RenderError) as e:
        raise UserError(f"replay: no display to open the window on ({e}); "
                        "bikesim run RIDE.csv --out LOG.csv --video ride.mp4 renders "
                        "a recorded ride to a video instead") from None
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
    from bikesim.render.offscreen import Offscreen, parse_size, save_png
    from bikesim.render.scene import RenderError
    try:
        size = parse_size(args.size)
    except ValueError as e:
        raise UserError(f"--size: {e}") from None
    out = output(args.out, "picture", _inputs_of(args), suffixes=(".png",))
    course = load_course(args)
    args.set[:0] = course_start(course)
    cfg, model, _ = setup(args)
    y = Engine(model, cfg, ZeroSource()).state.vector
    try:
        off = Offscreen(model.params, size, args.camera, course=course)
    except RenderError as e:
        raise UserError(str(e)) from None
    try:
        save_png(off.image(y), out)
    except OSError as e:
        raise UserError(files.write_error(out, "picture", e)) from None
    print(f"{out}: {size[0]}x{size[1]}, camera {args.camera}")
    return 0


def register(sub, common) -> None:
    """Add this group's subcommands to the parser."""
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
    r.add_argument("--frames", metavar="DIR", help="write PNG frames of the ride here")
    r.add_argument("--video", metavar="FILE", help="write a video: .gif (Pillow) "
                   "or .mp4/.webm (ffmpeg)")
    r.add_argument("--fps", type=FPS, default=30.0, help="frames per simulated "
                   "second (default 30)")
    r.add_argument("--size", default="640x360", help="frame size (default 640x360)")
    r.add_argument("--camera", default="chase", choices=CAMERAS)
    r.add_argument("--hud", action=argparse.BooleanOptionalAction, default=False,
                   help="frames and video carry the HUD: readout, gauges, strip chart, "
                   "warnings (default: off)")
    r.add_argument("--labels", action="store_true", help="name the parts (wheels, "
                   "contacts, frames, steer axis, upper body) on the frames")
    r.add_argument("--arrows", action="store_true", help="frames and video show the "
                   "contact forces, the hands' steer torque and pushes as arrows")
    add_rider_options(r)
    r.add_argument("--speed", type=number(-50.0, 50.0, unit="m/s"), help="m/s: the "
                   "initial speed, which the rider holds")
    r.add_argument("--course", metavar="NAME", help="ride on a course (config/courses, "
                   "or a .toml file): start at its start, score the ride")
    r.add_argument("--score", metavar="FILE.json", help="write the course's score "
                   "(time, gates, cones, distance from the centre, falls) as JSON")
    r.set_defaults(func=cmd_run)

    d = sub.add_parser("ride", parents=[common], help="ride in a 3D window "
                       "(keyboard), or --headless",
                       description="Ride in a 3D window with the keyboard "
                       "(H shows the keys). With --headless: hands free, no "
                       "screen, printed as a table: push the bicycle sideways "
                       "and watch it recover, or not, below the weave speed.")
    d.add_argument("--headless", action="store_true", help="no window: a "
                   "hands-free ride printed as a table")
    d.add_argument("--size", default="1280x720", help="window size")
    d.add_argument("--msaa", type=int, choices=(0, 2, 4, 8, 16), help="MSAA "
                   "samples (default: 4 on a GPU, none on a software renderer)")
    d.add_argument("--camera", default="chase", choices=CAMERAS)
    d.add_argument("--fullscreen", action="store_true")
    d.add_argument("--labels", action="store_true", help="name the parts of the "
                   "bicycle on the picture (L toggles them)")
    d.add_argument("--arrows", action="store_true", help="show the contact forces, the "
                   "hands' steer torque and pushes as arrows (F toggles them)")
    d.add_argument("--device", help="ride with a wheel/joystick/pad (index or name; "
                   "bikesim devices lists them)")
    d.add_argument("--profile", help="device profile file (default: matched by name)")
    d.add_argument("--imu", help="game controller (index or name) whose gyro and "
                   "accelerometer lean the upper body")
    d.add_argument("--force-feedback", action="store_true", help="send the steer "
                   "torque to the device as rumble")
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
    d.add_argument("--seconds", type=SECONDS, default=8.0)
    d.add_argument("--print-every", type=SECONDS, default=0.5, help="s")
    d.add_argument("--fast", action="store_true", help="headless: as fast as "
                   "possible, not in real time")
    add_rider_options(d)
    d.set_defaults(func=cmd_ride)

    rp = sub.add_parser("replay", parents=[common], help="play a logged ride in "
                        "the 3D window", description="Play a ride's log (from ride "
                        "--log or run --out) in the 3D window: pause, scrub, slow "
                        "motion, cameras. Give the bicycle it was ridden on with "
                        "--bike (default: the configured one). H shows the keys.")
    rp.add_argument("log", help="a bikesim log, .csv or .npz")
    rp.add_argument("--size", default="1280x720", help="window size")
    rp.add_argument("--msaa", type=int, choices=(0, 2, 4, 8, 16), help="MSAA "
                    "samples (default: 4 on a GPU, none on a software renderer)")
    rp.add_argument("--camera", default="chase", choices=CAMERAS)
    rp.add_argument("--fullscreen", action="store_true")
    rp.set_defaults(func=cmd_replay)

    sn = sub.add_parser("snapshot", parents=[common], help="one PNG of a state",
                        description="Render the configured initial state "
                        "(--set initial.lean=0.3 ...) to a PNG, offscreen.")
    sn.add_argument("--out", required=True, help="PNG file")
    sn.add_argument("--size", default="1280x720")
    sn.add_argument("--camera", default="chase", choices=CAMERAS)
    sn.add_argument("--course", metavar="NAME", help="at the start of a course, "
                    "drawn with its road, cones and scenery")
    sn.set_defaults(func=cmd_snapshot)
