"""``bikesim eig``, ``linear``, ``demo``, ``modes`` and ``compare``: the teaching tools."""

from __future__ import annotations

import argparse
import math
import sys

from bikesim import files
from bikesim.cli.common import (EXIT_STOPPED, Settings, UserError,
                                add_frames_options, add_picture_options, frame_size,
                                number, output, output_folder, path_start, setup)

PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _check_outputs(args, **kinds):
    """Check each output option (--csv, --plot, --json) before any work."""
    suffixes = {"csv": (".csv",), "plot": PLOT_SUFFIXES, "json": (".json",)}
    for option, what in kinds.items():
        path = getattr(args, option, None)
        if path:
            output(path, what, suffixes=suffixes[option], option=f"--{option}")


def _report(fn, *a):
    """Run an analysis that writes files: a failed write is the user's to
    fix (a missing plotter is a SetupError of its own)."""
    try:
        return fn(*a)
    except OSError as e:
        raise UserError(files.write_error(e.filename or "output", "output", e)) from None


def _frames_outputs(args):
    """Frames and video checked before any work; the frame size."""
    from bikesim.cli.run import check_video
    if args.frames:
        output_folder(args.frames, "frames folder", "--frames")
    if args.video:
        check_video(args.video)
    return frame_size(args.size)


def cmd_eig(args) -> int:
    from bikesim.teach import analysis
    try:
        speeds = analysis.parse_speeds(args.speeds)
        grade = None if args.grade is None else analysis.parse_grade(args.grade)
    except ValueError as e:      # the option's own text (not a reader's error)
        raise UserError(str(e)) from None
    _check_outputs(args, csv="table", plot="plot")
    _, model, _ = setup(Settings.of(args))
    print(_report(analysis.eig_report, model, speeds, args.csv, args.plot, grade))
    return 0


def cmd_linear(args) -> int:
    from bikesim.teach import analysis
    _check_outputs(args, json="JSON file")
    _, model, _ = setup(Settings.of(args))
    print(_report(analysis.linear_report, model, args.json))
    return 0


def cmd_demo(args) -> int:
    from bikesim.loop.engine import Engine
    from bikesim.teach import demos
    if args.list or not args.name:
        for d in demos.DEMOS.values():
            print(f"{d.name:16s} {d.title}")
        return 0
    if args.name not in demos.DEMOS:
        raise UserError(f"unknown demo {args.name!r}: expected one of "
                        f"{', '.join(demos.DEMOS)} (bikesim demo --list)")
    demo = demos.DEMOS[args.name]
    size = _frames_outputs(args) if (args.frames or args.video) else None
    settings = Settings.of(args)
    settings.sets = list(demo.sets)
    path = None
    if demo.path:
        from bikesim.world.path import load
        path = load(demo.path)
        settings.overrides.update(path_start(path))
    cfg, model, _ = setup(settings)
    rider = None
    if demo.rider:
        from bikesim.rider.rider import from_config
        rider = from_config(model, cfg, demo.rider, path)
    trace = demos.trace_of(demo)
    print(f"{demo.title} ({demo.duration:g} s)")
    recorder = demos.Recorder()
    listeners = [recorder, demos.CaptionPrinter(demo)]
    if args.window:
        from bikesim.render.app import App, NoDisplayError
        from bikesim.render.scene import RenderError
        try:
            app = App(model, cfg, source=trace, captions=demo, rider=rider,
                      arrows=args.arrows, slow_motion=args.slow_motion, labels=args.labels)
        except (NoDisplayError, RenderError) as e:    # says how to do without
            raise UserError(f"demo --window: no display ({e}); run it headless: "
                            f"bikesim demo {demo.name}") from None
        app.engine.listeners += listeners
        try:
            app.run(seconds=None, sim_seconds=demo.duration)
        finally:
            app.close()
    else:
        if args.frames or args.video:
            from bikesim.render.offscreen import FrameWriter
            listeners.append(FrameWriter(model.params, args.frames, args.video,
                                         args.fps, size, args.camera, captions=demo,
                                         hud=args.hud, arrows=args.arrows,
                                         slow_motion=args.slow_motion,
                                         labels=args.labels,
                                         events=cfg["events"]))
        engine = Engine(model, cfg, trace, listeners, rider=rider)
        try:
            engine.run(demo.duration)
        except OSError as e:
            raise UserError(files.write_error(e.filename or args.frames or args.video,
                                              "frames", e)) from None
        finally:
            try:
                engine.close()
            except OSError as e:
                raise UserError(files.write_error(args.video, "video", e)) from None
    ok, text = demo.check(*recorder.arrays())
    print(("shown: " if ok else "NOT shown: ") + text)
    return 0 if ok else EXIT_STOPPED


def _mode_hud(hud, y, t, args, off):
    """The HUD on a mode's animation frame: its lean and steer, the strip
    chart of them, the speed it is at; time in the slowed animation."""
    import numpy as np

    from bikesim.physics import core
    hud.record(t, y[core.LEAN], y[core.STEER])
    out = np.zeros(core.N_OUT)
    out[core.OUT_SPEED] = args.speed
    from bikesim.render.info import hud_info
    info = hud_info(y, out, None, t, None, steer_mode="torque", speed_mode="imposed",
                    time_scale=1.0 / args.slow, fps=args.fps, hint=False,
                    camera=off.camera.mode, assist=f"the {args.animate} mode")
    return hud.overlays(y, out, info, off.size)


def cmd_modes(args) -> int:
    from bikesim.teach import analysis
    _check_outputs(args, plot="plot")
    if args.animate and not (args.frames or args.video or args.window):
        raise UserError("--animate needs --frames DIR, --video FILE or --window")
    size = _frames_outputs(args) if (args.frames or args.video) else None
    cfg, model, _ = setup(Settings.of(args))
    print(_report(analysis.modes_report, model, args.speed, args.plot))
    if not args.animate:
        return 0
    try:
        states, omega = analysis.mode_animation_states(
            model, args.speed, args.animate, args.seconds, args.fps, args.slow)
    except ValueError as e:      # a mode that is not there (not a reader's error)
        raise UserError(str(e)) from None
    caption = (f"{args.animate} at {args.speed:g} m/s, slowed {args.slow:g}x"
               + (f" ({omega / (2 * math.pi):.2f} Hz)" if omega else "")
               + ", growth removed")
    if args.window:
        return _animate_window(model, states, caption, args)
    return _animate_frames(model, states, caption, size, args)


def _animate_frames(model, states, caption, size, args):
    from bikesim.render.hud import Hud
    from bikesim.render.offscreen import FrameWriter
    writer = FrameWriter(model.params, args.frames, args.video, args.fps,
                         size, args.camera)
    hud = Hud()
    show = sys.stderr.isatty()
    try:
        for k, y in enumerate(states):
            overlays = []
            if args.hud:
                overlays = _mode_hud(hud, y, k / args.fps, args, writer.off)
            overlays.append(hud.caption(caption, writer.off.size, alone=not args.hud))
            img = writer.off.image(y, hud=overlays, dt=1.0 / args.fps, tracks=False)
            writer._write(img)
            writer.count += 1
            if show and k % 10 == 0:
                print(f"\rframe {k + 1} / {len(states)}", end="", file=sys.stderr,
                      flush=True)
        writer.close()
    except OSError as e:
        raise UserError(files.write_error(e.filename or args.frames or args.video,
                                          "frames", e)) from None
    if show:
        print(file=sys.stderr)
    print(f"{writer.count} frames of the {args.animate} mode")
    return 0


def _animate_window(model, states, caption, args):
    import time as _time

    from bikesim.render.app import NoDisplayError, open_window
    from bikesim.render.camera import Camera
    from bikesim.render.hud import Hud
    from bikesim.render.scene import Renderer, RenderError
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
                        hud=[hud.caption(caption + "  (C camera, Esc quit)", size, alone=True)],
                        tracks=False)
        pygame.display.flip()
        _time.sleep(1.0 / args.fps)
        k += 1
    pygame.display.quit()
    return 0


def cmd_compare(args) -> int:
    from bikesim.teach import analysis
    _check_outputs(args, csv="table", plot="plot")
    _, model, _ = setup(Settings.of(args))
    print(_report(analysis.compare_report, model, args.speed, args.lean_rate,
                  args.seconds, args.csv, args.plot))
    return 0


def register(sub, common) -> None:
    """Add this group's subcommands to the parser."""
    e = sub.add_parser("eig", parents=[common], help="eigenvalues against speed",
                       description="Eigenvalues of the nonlinear model "
                       "linearised about upright straight running, against speed, "
                       "labelled weave, capsize, castor; the weave bifurcation, "
                       "weave and capsize speeds.")
    e.add_argument("--speeds", default="0:10:0.5", help="START:STOP:STEP, m/s")
    e.add_argument("--grade", metavar="PERCENT",
                   help="linearise about straight running on an incline of this "
                   "grade instead (percent, -100 to 100; negative: downhill), the "
                   "speed held; adds the heading mode")
    e.add_argument("--csv", help="write the table as CSV (.csv)")
    e.add_argument("--plot", help="write a plot (.png, .pdf or .svg; needs matplotlib)")
    e.set_defaults(func=cmd_eig)

    li = sub.add_parser("linear", parents=[common], help="the linear matrices "
                        "M, C1, K0, K2", description="M, C1, K0, K2 of the "
                        "linearised model, numerically from the nonlinear model "
                        "and in closed form (Meijaard et al. 2007).")
    li.add_argument("--json", help="export both as JSON")
    li.set_defaults(func=cmd_linear)

    dm = sub.add_parser("demo", parents=[common], help="classroom demonstrations",
                        description="A short scripted scene with captions whose "
                        "claim is checked on its log. bikesim demo --list.")
    dm.add_argument("name", nargs="?", help="the demo (see --list)")
    dm.add_argument("--list", action="store_true")
    dm.add_argument("--window", action="store_true", help="in the 3D window")
    dm.add_argument("--slow-motion", action=argparse.BooleanOptionalAction, default=True,
                    help="show the demo's key moment (the push, the countersteer) at a "
                    "quarter speed, in the window and on frames (default: on)")
    add_picture_options(dm)
    add_frames_options(dm, hud=True, what="the demo")
    dm.set_defaults(func=cmd_demo)

    mo = sub.add_parser("modes", parents=[common], help="mode shapes at a speed",
                        description="Each mode's eigenvector at one speed: lean, "
                        "steer and yaw as magnitude and phase; a polar plot; and "
                        "the bicycle moving in one mode, slowed, in the 3D scene.")
    mo.add_argument("--speed", type=number(-50.0, 50.0, unit="m/s"), default=5.0,
                    help="m/s")
    mo.add_argument("--plot", help="write a polar plot (PNG; needs matplotlib)")
    mo.add_argument("--animate", metavar="MODE", help="weave, capsize, castor, ...")
    mo.add_argument("--slow", type=number(0.0, 100.0, lo_open=True), default=4.0,
                    help="slow motion factor")
    mo.add_argument("--seconds", type=number(0.0, 600.0, lo_open=True, unit="s"),
                    default=6.0, help="animation length")
    add_frames_options(mo, hud=True, what="the mode")
    mo.add_argument("--window", action="store_true")
    mo.set_defaults(func=cmd_modes)

    co = sub.add_parser("compare", parents=[common], help="linear vs nonlinear",
                        description="The same perturbation through the linear and "
                        "the nonlinear model, and where they part.")
    co.add_argument("--speed", type=number(-50.0, 50.0, unit="m/s"), default=4.0,
                    help="m/s")
    co.add_argument("--lean-rate", type=number(-20.0, 20.0, unit="rad/s"), default=0.5,
                    help="rad/s, initial")
    co.add_argument("--seconds", type=number(0.0, 600.0, lo_open=True, unit="s"),
                    default=5.0)
    co.add_argument("--csv", help="write the two runs as CSV (.csv)")
    co.add_argument("--plot", help="write a plot (.png, .pdf or .svg; needs matplotlib)")
    co.set_defaults(func=cmd_compare)
