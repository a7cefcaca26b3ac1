"""``bikesim run``: a headless run of an input trace (or a rider on a path
or course), logged, optionally rendered to frames or a video.

Three steps: ``plan_run`` reads and checks every input and output from the
command line (nothing runs; an output that cannot be written is refused
before any work), ``execute`` runs the plan, ``report`` prints what
happened and gives the exit code.
"""

from __future__ import annotations

import pathlib
import sys
import time
from dataclasses import dataclass, field

from bikesim import files
from bikesim.cli.common import (EXIT_STOPPED, Settings, UserError, frame_size,
                                interrupted_code, interrupted_name, load_course, load_path,
                                make_rider, output, output_folder, path_start, rider_check,
                                rider_mode, setup, stop_summary, course_start,
                                course_surface, log_course)


def inputs_of(args, *extra):
    """The files a command reads (an output must never overwrite one)."""
    paths = [*extra, *args.config]
    if getattr(args, "bike", None):
        paths.append(args.bike)
    return [p for p in paths if p and pathlib.Path(p).is_file()]


def check_video(path, inputs=()):
    """A video output checked before any work: its folder, and an encoder
    for its format (a VideoError saying which is needed)."""
    from bikesim.render.offscreen import check_video_encoder
    output(path, "video", inputs, option="--video")
    check_video_encoder(path)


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


@dataclass
class Pictures:
    """Frames and/or a video of a run (size in pixels, fps per simulated
    second)."""
    frames: str | None
    video: str | None
    fps: float
    size: tuple
    camera: str
    hud: bool
    arrows: bool
    labels: bool


@dataclass
class RunPlan:
    """Everything ``bikesim run`` was asked for, read and checked."""
    settings: Settings
    source: object                  # a Trace, or a ZeroSource with no trace
    trace_file: str | None
    out: pathlib.Path
    fmt: str | None                 # None: log.format of the configuration decides
    course: object = None
    path: object = None
    rider: str | None = None
    duration: float | None = None   # None: worked out from the trace, path or course
    score_file: pathlib.Path | None = None
    pictures: Pictures | None = None
    progress: bool = False
    speed_option: str = "initial.speed"     # where the initial speed came from


def _check_what_to_ride(args, course):
    if not args.trace and not args.path and not (course and args.rider):
        raise UserError("run: give a TRACE file, or --path FILE --speed V to ride a path"
                        + (", or a --rider (path: along the course's road)" if course
                           else ""))
    if args.score and course is None:
        raise UserError("--score: give the --course NAME to score the ride on")


def _pictures_of(args, inputs):
    if not (args.frames or args.video):
        return None
    if args.frames:
        output_folder(args.frames, "frames folder", "--frames")
    if args.video:
        check_video(args.video, inputs)
    return Pictures(args.frames, args.video, args.fps, frame_size(args.size),
                    args.camera, args.hud, args.arrows, args.labels)


def plan_run(args) -> RunPlan:
    """The plan of ``bikesim run`` from its options: every file read and
    every output checked (nothing is written)."""
    from bikesim.loop.engine import ZeroSource
    from bikesim.loop.log import log_format
    from bikesim.loop.trace import Trace
    course = load_course(args)
    _check_what_to_ride(args, course)
    path = load_path(args)
    if path is None and course is not None and args.rider == "path":
        path = course.road
    inputs = inputs_of(args, args.trace, args.path)
    out = output(args.out, "log", inputs, option="--out")
    score_file = output(args.score, "score", inputs + [out], suffixes=(".json",),
                        option="--score") \
        if args.score else None
    fmt = log_format(args.out, args.format or "auto", "--format")
    if not args.format:
        fmt = None        # the suffix is checked; log.format is checked with the rest
    pictures = _pictures_of(args, inputs)
    settings = Settings.of(args)
    if args.trace:
        source = Trace.load(args.trace, trace_progress(args.trace))
        # a recorded ride carries the configuration it ran with; the
        # command line's own --set still wins
        settings.sets = list(source.settings)
        if (args.rider or path) and "steer_angle" in source.provides:
            raise UserError(f"{args.trace}: the trace imposes the steer angle (column "
                            "steer_angle), but a rider steers by torque: drop one of them")
    else:
        source = ZeroSource()
    settings.defaults.update(course_start(course, args.speed))
    if path is not None and not args.trace:
        settings.overrides.update(path_start(path, args.speed))
    elif args.speed is not None:
        settings.overrides["initial.speed"] = args.speed
    if args.realtime:
        settings.overrides["run.realtime"] = True
    return RunPlan(settings, source, args.trace, out, fmt, course, path,
                   rider_mode(args, path), args.duration, score_file, pictures,
                   args.progress if args.progress is not None else sys.stderr.isatty(),
                   "--speed" if args.speed is not None else "initial.speed")


def _duration(plan: RunPlan, cfg) -> float:
    """Seconds to run: as asked, else the trace's length, else long enough
    to reach the course's finish or the path's end."""
    duration = plan.duration if plan.duration is not None else plan.source.duration
    if duration is None and plan.path is None and plan.course is not None:
        # a rider on a course with no trace: long enough to reach the finish
        speed = abs(cfg["initial"]["speed"])
        if speed < 0.1:
            raise UserError("--course: give --speed V (m/s), or --duration")
        duration = min(plan.course.finish / speed * 1.5 + 5.0, 1e6)
    if duration is None:          # a path: to its end (once round a closed one)
        speed = abs(cfg["initial"]["speed"])
        if speed < 0.1:
            raise UserError("--path: give --speed V (m/s), or --duration")
        duration = min(plan.path.length / speed * (1.0 if plan.path.closed else 1.5) + 5.0,
                       1e6)
    if duration <= 0:
        raise UserError(f"{plan.trace_file}: the trace lasts {duration:g} s; give "
                        "--duration")
    return duration


@dataclass
class Ran:
    """What ``execute`` leaves for the report."""
    result: object = None           # the engine's RunResult (None if interrupted)
    engine: object = None
    wall: float = 0.0
    frames: object = None           # the FrameWriter, if any
    path_errors: object = None
    scorer: object = None
    interrupted: KeyboardInterrupt | None = None
    listeners: list = field(default_factory=list)


def _listeners(plan: RunPlan, fmt, cfg, model, rider):
    """The log, the frames, a path rider's errors and a course's scorer."""
    from bikesim.loop.log import open_log
    try:
        log = open_log(plan.out, cfg, fmt, rider.extras if rider else (),
                       terrain=getattr(model, "on_terrain", False),
                       course=log_course(plan.course))
    except OSError as e:
        raise UserError(files.write_error(plan.out, "log", e)) from None
    ran = Ran(listeners=[log])
    p = plan.pictures
    if p is not None:
        from bikesim.render.offscreen import FrameWriter
        markers = plan.source.markers if plan.trace_file else ()
        try:
            ran.frames = FrameWriter(model.params, p.frames, p.video, p.fps, p.size,
                                     p.camera, markers, course=plan.course, hud=p.hud,
                                     arrows=p.arrows, labels=p.labels,
                                     events=cfg["events"])
        except BaseException:
            log.close()
            raise
        ran.listeners.append(ran.frames)
    if plan.path is not None:
        ran.path_errors = PathErrors()
        ran.listeners.append(ran.path_errors)
    if plan.course is not None:
        from bikesim.world.score import Scorer
        ran.scorer = Scorer(plan.course, model)
        ran.listeners.append(ran.scorer)
    return ran


def execute(plan: RunPlan) -> Ran:
    """Run the plan: configuration, model, rider, listeners, the engine."""
    from bikesim.loop.engine import Engine
    from bikesim.loop.log import log_format
    from bikesim.loop.progress import Progress
    cfg, model, _ = setup(plan.settings, rider=plan.rider is not None,
                          check=rider_check(plan.rider, plan.speed_option),
                          surface=course_surface(plan.course))
    rider = make_rider(plan.rider, cfg, model, plan.path)
    fmt = plan.fmt or log_format(plan.out, cfg["log"]["format"])
    duration = _duration(plan, cfg)
    ran = _listeners(plan, fmt, cfg, model, rider)
    ran.engine = engine = Engine(model, cfg, plan.source, ran.listeners, rider=rider)
    progress = Progress() if plan.progress else None
    t0 = time.perf_counter()
    try:
        ran.result = engine.run(duration, progress=progress)
    except KeyboardInterrupt as e:
        ran.interrupted = e
    except OSError as e:
        if progress:
            progress.close()
        _close(engine, plan.out)
        raise UserError(files.write_error(getattr(e, "filename", None) or plan.out,
                                          "output", e)
                        + f" at t = {engine.t:.3f} s; the log keeps what was "
                        "written before") from None
    if progress and ran.interrupted:
        progress.close()
    _close(engine, plan.out)
    if progress and not ran.interrupted:
        progress.update(ran.result.sim_time, duration, ran.result.wall_time, force=True)
        progress.close()
    ran.wall = time.perf_counter() - t0
    return ran


def report(plan: RunPlan, ran: Ran) -> int:
    """What the run did, printed; the exit code."""
    if ran.interrupted is not None:
        print(f"\ninterrupted ({interrupted_name(ran.interrupted)}) at t = "
              f"{ran.engine.t:.3f} s; the log {plan.out} keeps what was run", file=sys.stderr)
        return interrupted_code(ran.interrupted)
    result = ran.result
    for e in result.events:
        print(e)
    speedup = result.sim_time / ran.wall if ran.wall > 0 else float("inf")
    print(f"{result.sim_time:.3f} s simulated in {ran.wall:.2f} s "
          f"({speedup:.0f}x real time); log: {plan.out}")
    if ran.frames is not None:
        if plan.pictures.frames:
            print(f"{ran.frames.count} frames in {plan.pictures.frames}")
        if plan.pictures.video:
            print(f"video: {plan.pictures.video}")
    if result.dropped_time > 0:
        print(f"the machine could not keep up: {result.dropped_time:.3f} s of "
              "real time dropped (physics time is never dropped)")
    if ran.path_errors is not None and ran.path_errors.count:
        print(ran.path_errors.summary(plan.path, ran.engine.finished))
    if ran.scorer is not None:
        _report_score(plan, ran.scorer)
    if result.stopped:
        print(stop_summary(result), file=sys.stderr)
        return EXIT_STOPPED
    return 0


def _report_score(plan, scorer):
    print(scorer.summary())
    if plan.score_file is not None:
        from bikesim.world.score import write_score
        try:
            write_score(scorer.result(), plan.score_file)
        except OSError as e:
            raise UserError(files.write_error(plan.score_file, "score", e)) from None
        print(f"score: {plan.score_file}")


def cmd_run(args) -> int:
    plan = plan_run(args)
    return report(plan, execute(plan))


class PathErrors:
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
