"""The ``bikesim`` command.

Subcommands: ``ride`` (the 3D window with keyboard riding; ``--headless``:
a hands-free ride printed as a table), ``run`` (a headless run of an input
trace, logged, optionally rendered to frames or a video), ``snapshot`` (one
PNG of a state), ``info`` (versions, configuration, bicycle, numba cache)
and ``bench``. Exit codes: 0 done, 1 the run stopped early (a fall with
on_fall = "stop", or a failed constraint solve; the log is kept), 2 bad
usage or input (config, trace, bicycle), 130 interrupted (Ctrl-C; the log is
kept).
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import platform
import sys
import time


def _cache_files():
    here = pathlib.Path(__file__).resolve()
    dirs = [here.parent / "__pycache__", here.parents[1] / "generated_eom" / "__pycache__"]
    return [p for d in dirs for p in d.glob("*.nbi")]


def _cache_is_warm() -> bool:
    return any(p.name.startswith("_core.simulate-") for p in _cache_files())


def _stop_summary(result) -> str:
    """Why a run stopped, in words, with what came before it."""
    last = next((e for e in reversed(result.events)
                 if e.kind in ("fall", "solve_failed")), None)
    text = f"stopped at t = {last.time:.3f} s: {last.message}" if last else \
        f"stopped: {result.stopped}"
    lift = next((e for e in result.events if e.kind == "lift_off"), None)
    if result.stopped == "solve_failed" and lift is not None:
        text += (f" (the {lift.values['wheel']} wheel had lost contact at "
                 f"t = {lift.time:.3f} s: the bicycle was falling)")
    return text


CAMERAS = ("chase", "first_person", "orbit", "top_down")


class UserError(Exception):
    """A mistake in the user's input: printed without a traceback, exit 2."""


def _setup(args):
    """Configuration and model, or UserError with a message naming the
    file and key."""
    from bikesim import bicycles, config
    from bikesim.model import Model
    from bikesim.parameters import ParameterError
    try:
        cfg = config.load(args.config, args.set)
        params = bicycles.load_with_overrides(cfg["model"]["bicycle"], cfg["bicycle"])
    except (config.ConfigError, bicycles.BicycleFileError, ParameterError) as e:
        raise UserError(str(e)) from None
    if not _cache_is_warm():
        print("compiling the model, about 20 s, once (later runs load it from "
              "numba's cache)...", file=sys.stderr, flush=True)
    t = time.perf_counter()
    model = Model(params, integrator=cfg["physics"]["integrator"])
    return cfg, model, time.perf_counter() - t


def cmd_run(args) -> int:
    from bikesim.engine import Engine
    from bikesim.log import open_log
    from bikesim.progress import Progress
    from bikesim.trace import Trace, TraceError
    try:
        trace = Trace.load(args.trace)
    except TraceError as e:
        raise UserError(str(e)) from None
    if args.format:
        args.set.append(f"log.format={args.format}")
    if args.realtime:
        args.set.append("run.realtime=true")
    cfg, model, _ = _setup(args)
    out = pathlib.Path(args.out)
    if not out.parent.exists():
        raise UserError(f"--out {out}: folder {out.parent} does not exist")
    duration = args.duration if args.duration is not None else trace.duration
    if duration <= 0:
        raise UserError(f"{args.trace}: the trace lasts {duration:g} s; give "
                        "--duration")
    listeners = [open_log(out, cfg)]
    if args.frames or args.video:
        from bikesim.render.offscreen import FrameWriter, VideoError, parse_size
        from bikesim.render.scene import RenderError
        try:
            listeners.append(FrameWriter(model.params, args.frames, args.video,
                                         args.fps, parse_size(args.size),
                                         args.camera, trace.markers))
        except (VideoError, RenderError, ValueError) as e:
            listeners[0].close()
            raise UserError(str(e)) from None
    engine = Engine(model, cfg, trace, listeners)
    show = args.progress if args.progress is not None else sys.stderr.isatty()
    progress = Progress() if show else None
    t0 = time.perf_counter()
    try:
        result = engine.run(duration, progress=progress)
    except KeyboardInterrupt:
        engine.close()
        if progress:
            progress.close()
        print(f"\ninterrupted at t = {engine.t:.3f} s; the log {out} keeps "
              "what was run", file=sys.stderr)
        return 130
    finally:
        engine.close()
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
    if result.stopped:
        print(_stop_summary(result), file=sys.stderr)
        return 1
    return 0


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
        from bikesim import _core as core
        for k in range(len(batch.times)):
            t = batch.times[k]
            if t + 1e-9 < self.next:
                continue
            self._events_until(t)
            self.next += self.every
            y, o = batch.states[k], batch.outputs[k]
            print(f"{t:6.2f} {o[core.OUT_SPEED]:9.3f} "
                  f"{math.degrees(y[core.LEAN]):9.3f} "
                  f"{math.degrees(y[core.STEER]):9.3f} "
                  f"{math.degrees(y[core.YAW]):8.2f} {y[core.X]:7.2f} "
                  f"{y[core.Y]:7.2f} {o[core.OUT_REAR_NORMAL]:7.1f} "
                  f"{o[core.OUT_FRONT_NORMAL]:7.1f}", flush=True)
        self._events_until(batch.times[-1])

    def close(self):
        self._events_until(float("inf"))


def cmd_ride(args) -> int:
    if args.speed is not None:
        args.set.append(f"initial.speed={args.speed}")
    if args.imposed_speed:
        args.set.append('modes.speed="imposed"')
    if args.headless:
        return _ride_headless(args)
    from bikesim.render.app import App, NoDisplayError
    from bikesim.render.offscreen import parse_size
    from bikesim.render.scene import RenderError
    try:
        size = parse_size(args.size)
    except ValueError as e:
        raise UserError(str(e)) from None
    cfg, model, _ = _setup(args)
    try:
        app = App(model, cfg, size, args.msaa, args.camera, args.fullscreen,
                  device=args.device, profile=args.profile, imu=args.imu,
                  force_feedback=args.force_feedback)
    except ValueError as e:
        raise UserError(f"ride: {e}") from None
    except (NoDisplayError, RenderError) as e:
        print(f"bikesim ride: no display to open the 3D window on ({e}).\n"
              "Riding headless instead (bikesim ride --headless does this "
              "directly; bikesim run config/traces/coast_push.csv --out "
              "ride.csv --frames frames/ renders a ride to pictures).\n",
              file=sys.stderr, flush=True)
        return _ride_headless(args)
    print("riding: arrow keys steer and pedal, A/D lean, H for all keys, Esc quits")
    try:
        app.run()
    except KeyboardInterrupt:
        pass
    finally:
        app.close()
    return 0


def _ride_headless(args) -> int:
    from bikesim.engine import Engine, ZeroSource
    cfg, model, _ = _setup(args)
    source = ZeroSource(args.push, args.push_at, args.push_duration)
    printer = _Printer(args.print_every)
    engine = Engine(model, cfg, source, [printer])
    print(f"bicycle {cfg['model']['bicycle']!r}, "
          f"{cfg['initial']['speed']:g} m/s ({cfg['modes']['speed']} speed), "
          f"hands free; a {args.push:g} N push to the right at "
          f"{args.push_at:g} s for {args.push_duration:g} s; "
          f"{cfg['physics']['integrator']} at {cfg['physics']['rate']:g} Hz"
          f"{'' if args.fast else ', in real time'}")
    print(f"{'t s':>6} {'speed m/s':>9} {'lean deg':>9} {'steer deg':>9} "
          f"{'yaw deg':>8} {'x m':>7} {'y m':>7} {'N_rear':>7} {'N_front':>7}")
    try:
        result = engine.run(args.seconds, realtime=not args.fast)
    except KeyboardInterrupt:
        print(f"\ninterrupted at t = {engine.t:.2f} s")
        return 130
    finally:
        printer.close()
    if result.stopped:
        print(_stop_summary(result))
        return 1
    lean = math.degrees(engine.state.lean)
    verdict = ("recovered hands-free" if abs(lean) < 1.0 else
               "still leaning" if abs(lean) < 30 else "falling")
    print(f"{verdict}: lean {lean:.2f} deg after {args.seconds:g} s")
    return 0


def cmd_snapshot(args) -> int:
    from bikesim.engine import Engine, ZeroSource
    from bikesim.render.offscreen import Offscreen, parse_size, save_png
    from bikesim.render.scene import RenderError
    try:
        size = parse_size(args.size)
    except ValueError as e:
        raise UserError(str(e)) from None
    cfg, model, _ = _setup(args)
    y = Engine(model, cfg, ZeroSource()).state.vector
    try:
        off = Offscreen(model.params, size, args.camera)
    except RenderError as e:
        raise UserError(str(e)) from None
    out = pathlib.Path(args.out)
    if not out.parent.exists():
        raise UserError(f"--out {out}: folder {out.parent} does not exist")
    save_png(off.image(y), out)
    print(f"{out}: {size[0]}x{size[1]}, camera {args.camera}")
    return 0


def cmd_info(args) -> int:
    import numba
    import numpy

    import bikesim
    from bikesim import config
    from bikesim.parameters import _carve
    cfg, model, load_time = _setup(args)
    print(f"bikesim {bikesim.__version__}, Python {platform.python_version()}, "
          f"numpy {numpy.__version__}, numba {numba.__version__}", end="")
    try:
        import sympy
        print(f", sympy {sympy.__version__} (can regenerate generated_eom/)")
    except ImportError:
        print(" (sympy not installed: riding does not need it)")
    files = _cache_files()
    print(f"numba cache: {len(files)} compiled functions cached "
          f"({'warm' if _cache_is_warm() else 'cold: the next run compiles'}); "
          f"model loaded in {load_time:.2f} s")
    print("\nconfiguration in force:\n")
    print(config.dumps(cfg))
    p = model.params
    print(f"bicycle {cfg['model']['bicycle']!r} (Meijaard 2007 parameters, SI):")
    for name, value in p.bicycle.as_benchmark().items():
        print(f"  {name:7s} = {value:.10g}")
    r = p.rider
    print(f"rider's upper body: mass {r.mass:g} kg at ({r.x:g}, {r.z:g}) m, "
          f"hip ({r.hip_x:g}, {r.hip_z:g}) m, inertia Ixx {r.Ixx:g} Iyy "
          f"{r.Iyy:g} Izz {r.Izz:g} Ixz {r.Ixz:g} kg m^2")
    if r.mass > 0:
        m, x, z, _ = _carve(p.bicycle, r)
        print(f"rear frame without it: {m:g} kg at ({x:.4g}, {z:.4g}) m")
    return 0


def _bike_option(args):
    if getattr(args, "bike", None):
        args.set.append(f'model.bicycle="{args.bike}"')


def cmd_eig(args) -> int:
    from bikesim import analysis
    _bike_option(args)
    try:
        speeds = analysis.parse_speeds(args.speeds)
    except ValueError as e:
        raise UserError(str(e)) from None
    _, model, _ = _setup(args)
    try:
        print(analysis.eig_report(model, speeds, args.csv, args.plot))
    except analysis.PlotUnavailable as e:
        raise UserError(str(e)) from None
    return 0


def cmd_linear(args) -> int:
    from bikesim import analysis
    _bike_option(args)
    _, model, _ = _setup(args)
    print(analysis.linear_report(model, args.json))
    return 0


def cmd_demo(args) -> int:
    from bikesim import demos
    from bikesim.engine import Engine
    if args.list or not args.name:
        for d in demos.DEMOS.values():
            print(f"{d.name:16s} {d.title}")
        return 0
    if args.name not in demos.DEMOS:
        raise UserError(f"unknown demo {args.name!r}: expected one of "
                        f"{', '.join(demos.DEMOS)} (bikesim demo --list)")
    demo = demos.DEMOS[args.name]
    args.set[:0] = list(demo.sets)
    cfg, model, _ = _setup(args)
    trace = demos.trace_of(demo)
    print(f"{demo.title} ({demo.duration:g} s)")
    recorder = demos.Recorder()
    listeners = [recorder, demos.CaptionPrinter(demo)]
    if args.window:
        from bikesim.render.app import App, NoDisplayError
        from bikesim.render.scene import RenderError
        try:
            app = App(model, cfg, source=trace, captions=demo)
        except (NoDisplayError, RenderError) as e:
            raise UserError(f"demo --window: no display ({e}); run it headless: "
                            f"bikesim demo {demo.name}") from None
        app.engine.listeners += listeners
        try:
            app.run(seconds=None, sim_seconds=demo.duration)
        finally:
            app.close()
    else:
        if args.frames or args.video:
            from bikesim.render.offscreen import FrameWriter, VideoError, parse_size
            from bikesim.render.scene import RenderError
            try:
                listeners.append(FrameWriter(model.params, args.frames, args.video,
                                             args.fps, parse_size(args.size),
                                             args.camera, captions=demo))
            except (VideoError, RenderError, ValueError) as e:
                raise UserError(str(e)) from None
        engine = Engine(model, cfg, trace, listeners)
        try:
            engine.run(demo.duration)
        finally:
            engine.close()
    ok, text = demo.check(*recorder.arrays())
    print(("shown: " if ok else "NOT shown: ") + text)
    return 0 if ok else 1


def cmd_modes(args) -> int:
    from bikesim import analysis
    _bike_option(args)
    cfg, model, _ = _setup(args)
    try:
        print(analysis.modes_report(model, args.speed, args.plot))
    except analysis.PlotUnavailable as e:
        raise UserError(str(e)) from None
    if not args.animate:
        return 0
    try:
        states, omega = analysis.mode_animation_states(
            model, args.speed, args.animate, args.seconds, args.fps, args.slow)
    except ValueError as e:
        raise UserError(str(e)) from None
    caption = (f"{args.animate} at {args.speed:g} m/s, slowed {args.slow:g}x"
               + (f" ({omega / (2 * math.pi):.2f} Hz)" if omega else "")
               + ", growth removed")
    from bikesim.render.hud import Hud
    from bikesim.render.scene import RenderError
    if args.window:
        return _animate_window(model, states, caption, args)
    from bikesim.render.offscreen import FrameWriter, VideoError, parse_size
    try:
        writer = FrameWriter(model.params, args.frames, args.video, args.fps,
                             parse_size(args.size), args.camera)
    except (VideoError, RenderError, ValueError) as e:
        raise UserError(str(e)) from None
    if not (args.frames or args.video):
        raise UserError("--animate needs --frames DIR, --video FILE or --window")
    hud = Hud()
    for k, y in enumerate(states):
        img = writer.off.image(y, hud=[hud.caption(caption, writer.off.size)],
                               dt=1.0 / args.fps, tracks=False)
        writer._write(img)
        writer.count += 1
    writer.close()
    print(f"{writer.count} frames of the {args.animate} mode")
    return 0


def _animate_window(model, states, caption, args):
    import time as _time

    from bikesim.render.app import NoDisplayError, open_window
    from bikesim.render.camera import Camera
    from bikesim.render.hud import Hud
    from bikesim.render.scene import RenderError, Renderer
    try:
        ctx, _ = open_window((1280, 720))
    except (NoDisplayError, RenderError) as e:
        raise UserError(f"modes --window: no display ({e}); use --frames DIR") from None
    import pygame
    size = pygame.display.get_window_size()
    renderer, camera, hud = Renderer(ctx, model.params, size), Camera(model.params, args.camera), Hud()
    k, running = 0, True
    while running:
        for ev in pygame.event.get():
            if ev.type == pygame.QUIT or (ev.type == pygame.KEYDOWN and ev.key == pygame.K_ESCAPE):
                running = False
            elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_c:
                camera.cycle()
        renderer.render(states[k % len(states)], camera, ctx.screen,
                        hud=[hud.caption(caption + "  (C camera, Esc quit)", size)],
                        tracks=False)
        pygame.display.flip()
        _time.sleep(1.0 / args.fps)
        k += 1
    pygame.display.quit()
    return 0


def cmd_compare(args) -> int:
    from bikesim import analysis
    _bike_option(args)
    _, model, _ = _setup(args)
    try:
        print(analysis.compare_report(model, args.speed, args.lean_rate,
                                      args.seconds, args.csv, args.plot))
    except analysis.PlotUnavailable as e:
        raise UserError(str(e)) from None
    return 0


def _joysticks():
    """pygame with its joystick layer up (and SDL events, without a window:
    the dummy video driver unless one was chosen)."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy") if not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) else None
    import pygame
    pygame.display.init()
    pygame.joystick.init()
    pygame.event.pump()
    return pygame


def cmd_devices(args) -> int:
    import time as _time

    from bikesim import devices
    from bikesim.devices import ProfileError
    pygame = _joysticks()
    try:
        rows = devices.describe(pygame)
    except ProfileError as e:
        raise UserError(str(e)) from None
    if not rows:
        print("no joysticks, wheels, pads or IMUs connected (SDL sees none)")
        return 0
    for i, name, guid, na, nb, nh, prof in rows:
        print(f"{i}: {name}  guid {guid}  {na} axes, {nb} buttons, {nh} hats  "
              f"-> profile {prof}")
    if args.watch:
        try:
            js, profile = devices.open_device(pygame, args.device)
            src = devices.DeviceSource(js, profile)
        except (ValueError, ProfileError) as e:
            raise UserError(str(e)) from None
        print(f"watching {js.get_name()} with profile {profile.name} "
              f"(Ctrl-C stops): raw axes | mapped inputs")
        end = _time.monotonic() + args.watch
        try:
            while _time.monotonic() < end:
                pygame.event.pump()
                src.poll(0.05)
                raw = " ".join(f"{js.get_axis(a):+.2f}" for a in range(js.get_numaxes()))
                mapped = " ".join(f"{k}={v:+.3f}" for k, v in src.values.items())
                buttons = "".join(str(int(js.get_button(b))) for b in range(js.get_numbuttons()))
                print(f"\r{raw} | {mapped} | buttons {buttons}   ", end="", flush=True)
                _time.sleep(0.05)
        except KeyboardInterrupt:
            pass
        print()
    return 0


def cmd_calibrate(args) -> int:
    from bikesim import devices
    from bikesim.devices import ProfileError
    pygame = _joysticks()
    try:
        js, _ = devices.open_device(pygame, args.device)
    except (ValueError, ProfileError) as e:
        raise UserError(str(e)) from None
    print(f"calibrating {js.get_name()} ({js.get_numaxes()} axes, "
          f"{js.get_numbuttons()} buttons)")
    sensors = None
    if args.imu:
        try:
            sensors = devices.ControllerSensors(js.get_id())
        except (RuntimeError, OSError) as e:
            raise UserError(f"calibrate --imu: {e}") from None
    cal = devices.Calibration(js, steer=args.steer, sensors=sensors)
    while not cal.done:
        try:
            input(cal.prompt + " ")
        except EOFError:
            raise UserError("calibrate: input ended before the last step") from None
        pygame.event.pump()
        cal.capture()
    try:
        profile = cal.profile()
    except ValueError as e:
        raise UserError(str(e)) from None
    out = pathlib.Path(args.out) if args.out else devices.user_profile_dir() / (
        "".join(c if c.isalnum() else "_" for c in js.get_name().lower()) + ".toml")
    devices.write_profile(out, profile)
    for target, m in profile.axes.items():
        print(f"  {target}: axis {m.axis}{' inverted' if m.invert else ''}"
              f"{f', rests at {m.rest:+.0f}' if m.rest is not None else ''}")
    if profile.imu:
        print(f"  imu: gyro bias {profile.imu['bias']:+.4f} rad/s, upright zero "
              f"{math.degrees(profile.imu['zero']):+.2f} deg, direction "
              f"{'as mounted' if profile.imu['sign'] > 0 else 'reversed'}")
    print(f"profile written: {out} (bikesim uses it for this device from now on)")
    return 0


def cmd_bench(args) -> int:
    from bikesim import bench as b
    return b.main(["--seconds", str(args.seconds), "--repeats", str(args.repeats)]
                  + (["--ride"] if args.ride else [])
                  + (["--render"] if args.render else []))


def build_parser():
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", action="append", default=[],
                        metavar="FILE", help="configuration file(s) over "
                        "config/default.toml")
    common.add_argument("--set", action="append", default=[],
                        metavar="KEY=VALUE", help="override one key, e.g. "
                        "--set initial.speed=4 (repeatable)")
    ap = argparse.ArgumentParser(
        prog="bikesim",
        description="A real-time bicycle riding simulator: the nonlinear "
        "Carvallo-Whipple bicycle with a leaning rider. Start with `bikesim "
        "ride` (keys: H) or `bikesim demo --list`.",
        epilog="Exit codes: 0 done, 1 a run stopped early (fall, failed solve) "
        "or a demo's claim did not hold, 2 bad input, 130 interrupted. Each "
        "subcommand has --help.")
    sub = ap.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", parents=[common], help="headless run of an input trace",
                       description="Run an input trace (CSV, see the README) "
                       "headless and log the ride.")
    r.add_argument("trace", help="input trace, CSV")
    r.add_argument("--out", required=True, help="log file (.csv, or .npz)")
    r.add_argument("--format", choices=("csv", "npz"), help="log format "
                   "(default: from the --out suffix, else the config)")
    r.add_argument("--duration", type=float, help="seconds to run (default: "
                   "to the trace's last time)")
    r.add_argument("--realtime", action="store_true", help="pace to real time")
    r.add_argument("--progress", dest="progress", action="store_true",
                   default=None, help="show a progress bar (default: on a terminal)")
    r.add_argument("--no-progress", dest="progress", action="store_false")
    r.add_argument("--frames", metavar="DIR", help="write PNG frames of the ride here")
    r.add_argument("--video", metavar="FILE", help="write a video: .gif (Pillow) "
                   "or .mp4/.webm (ffmpeg)")
    r.add_argument("--fps", type=float, default=30.0, help="frames per simulated "
                   "second (default 30)")
    r.add_argument("--size", default="640x360", help="frame size (default 640x360)")
    r.add_argument("--camera", default="chase", choices=CAMERAS)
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
    d.add_argument("--msaa", type=int, help="MSAA samples (default: 4 on a GPU, "
                   "none on a software renderer)")
    d.add_argument("--camera", default="chase", choices=CAMERAS)
    d.add_argument("--fullscreen", action="store_true")
    d.add_argument("--device", help="ride with a wheel/joystick/pad (index or name; "
                   "bikesim devices lists them)")
    d.add_argument("--profile", help="device profile file (default: matched by name)")
    d.add_argument("--imu", help="game controller (index or name) whose gyro and "
                   "accelerometer lean the upper body")
    d.add_argument("--force-feedback", action="store_true", help="send the steer "
                   "torque to the device as rumble")
    d.add_argument("--speed", type=float, help="m/s (default: initial.speed, 5)")
    d.add_argument("--imposed-speed", action="store_true", help="hold the speed")
    d.add_argument("--push", type=float, default=50.0, help="lateral push, N")
    d.add_argument("--push-at", type=float, default=1.0, help="s")
    d.add_argument("--push-duration", type=float, default=0.2, help="s")
    d.add_argument("--seconds", type=float, default=8.0)
    d.add_argument("--print-every", type=float, default=0.5, help="s")
    d.add_argument("--fast", action="store_true", help="headless: as fast as "
                   "possible, not in real time")
    d.set_defaults(func=cmd_ride)

    sn = sub.add_parser("snapshot", parents=[common], help="one PNG of a state",
                        description="Render the configured initial state "
                        "(--set initial.lean=0.3 ...) to a PNG, offscreen.")
    sn.add_argument("--out", required=True, help="PNG file")
    sn.add_argument("--size", default="1280x720")
    sn.add_argument("--camera", default="chase", choices=CAMERAS)
    sn.set_defaults(func=cmd_snapshot)

    i = sub.add_parser("info", parents=[common], help="versions, configuration, "
                       "bicycle, numba cache")
    i.set_defaults(func=cmd_info)

    e = sub.add_parser("eig", parents=[common], help="eigenvalues against speed",
                       description="Eigenvalues of the nonlinear model "
                       "linearised about upright straight running, against speed, "
                       "labelled weave, capsize, castor; the weave bifurcation, "
                       "weave and capsize speeds.")
    e.add_argument("--bike", help="bicycle name in config/bicycles, a .toml file "
                   "or a BicycleParameters .txt file")
    e.add_argument("--speeds", default="0:10:0.5", help="START:STOP:STEP, m/s")
    e.add_argument("--csv", help="write the table as CSV")
    e.add_argument("--plot", help="write a plot (PNG; needs matplotlib)")
    e.set_defaults(func=cmd_eig)

    li = sub.add_parser("linear", parents=[common], help="the linear matrices "
                        "M, C1, K0, K2", description="M, C1, K0, K2 of the "
                        "linearised model, numerically from the nonlinear model "
                        "and in closed form (Meijaard et al. 2007).")
    li.add_argument("--bike")
    li.add_argument("--json", help="export both as JSON")
    li.set_defaults(func=cmd_linear)

    dm = sub.add_parser("demo", parents=[common], help="classroom demonstrations",
                        description="A short scripted scene with captions whose "
                        "claim is checked on its log. bikesim demo --list.")
    dm.add_argument("name", nargs="?", help="the demo (see --list)")
    dm.add_argument("--list", action="store_true")
    dm.add_argument("--window", action="store_true", help="in the 3D window")
    dm.add_argument("--frames", metavar="DIR")
    dm.add_argument("--video", metavar="FILE")
    dm.add_argument("--fps", type=float, default=30.0)
    dm.add_argument("--size", default="640x360")
    dm.add_argument("--camera", default="chase", choices=CAMERAS)
    dm.set_defaults(func=cmd_demo)

    mo = sub.add_parser("modes", parents=[common], help="mode shapes at a speed",
                        description="Each mode's eigenvector at one speed: lean, "
                        "steer and yaw as magnitude and phase; a polar plot; and "
                        "the bicycle moving in one mode, slowed, in the 3D scene.")
    mo.add_argument("--bike")
    mo.add_argument("--speed", type=float, default=5.0, help="m/s")
    mo.add_argument("--plot", help="write a polar plot (PNG; needs matplotlib)")
    mo.add_argument("--animate", metavar="MODE", help="weave, capsize, castor, ...")
    mo.add_argument("--slow", type=float, default=4.0, help="slow motion factor")
    mo.add_argument("--seconds", type=float, default=6.0, help="animation length")
    mo.add_argument("--fps", type=float, default=30.0)
    mo.add_argument("--size", default="640x360")
    mo.add_argument("--camera", default="chase", choices=CAMERAS)
    mo.add_argument("--frames", metavar="DIR")
    mo.add_argument("--video", metavar="FILE")
    mo.add_argument("--window", action="store_true")
    mo.set_defaults(func=cmd_modes)

    co = sub.add_parser("compare", parents=[common], help="linear vs nonlinear",
                        description="The same perturbation through the linear and "
                        "the nonlinear model, and where they part.")
    co.add_argument("--bike")
    co.add_argument("--speed", type=float, default=4.0, help="m/s")
    co.add_argument("--lean-rate", type=float, default=0.5, help="rad/s, initial")
    co.add_argument("--seconds", type=float, default=5.0)
    co.add_argument("--csv")
    co.add_argument("--plot")
    co.set_defaults(func=cmd_compare)

    dv = sub.add_parser("devices", help="connected wheels, joysticks, pads",
                        description="Lists connected devices (index, name, GUID, "
                        "axes/buttons/hats, matching profile); --watch shows live "
                        "raw and mapped values.")
    dv.add_argument("--watch", type=float, metavar="SECONDS", help="watch live values")
    dv.add_argument("--device", help="which device to watch (index or name)")
    dv.set_defaults(func=cmd_devices)

    ca = sub.add_parser("calibrate", help="calibrate a device, write a profile",
                        description="Walks through centre, full left/right and the "
                        "pedals, and writes a user profile (~/.config/bikesim/devices).")
    ca.add_argument("--device", help="index or name (default: the first)")
    ca.add_argument("--steer", choices=("angle", "torque"), default="angle",
                    help="the wheel imposes the steer angle, or gives steer torque")
    ca.add_argument("--out", help="profile file to write")
    ca.add_argument("--imu", action="store_true", help="also calibrate the "
                    "controller's motion sensors (upright, then tilted right)")
    ca.set_defaults(func=cmd_calibrate)

    b = sub.add_parser("bench", help="the model's speed")
    b.add_argument("--seconds", type=float, default=20.0)
    b.add_argument("--repeats", type=int, default=5)
    b.add_argument("--ride", action="store_true", help="also a 60 s headless "
                   "ride through the engine with logging")
    b.add_argument("--render", action="store_true", help="also the 3D scene's "
                   "frame time at 1280x720")
    b.set_defaults(func=cmd_bench)
    return ap


def main(argv=None) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")   # the app, not a library
    # joystick events keep coming while the window is not focused (and
    # always with no window): SDL reads this at pygame.init()
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    args = build_parser().parse_args(argv)
    for name in ("seconds", "duration", "print_every"):
        v = getattr(args, name, None)
        if v is not None and not v > 0:
            print(f"bikesim: --{name.replace('_', '-')} {v}: expected > 0",
                  file=sys.stderr)
            return 2
    try:
        return args.func(args)
    except UserError as e:
        print(f"bikesim: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:          # output piped into head, say
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
