"""``bikesim info`` and ``bench``: what is installed and how fast it runs."""

from __future__ import annotations

import platform

from bikesim.cli.common import Settings, number, setup


def cmd_info(args) -> int:
    import numba
    import numpy

    import bikesim
    from bikesim.loop import config
    from bikesim.physics import jit
    from bikesim.physics.parameters import _carve
    before = jit.cache_report()
    cfg, model, compiled = setup(Settings.of(args))
    print(f"bikesim {bikesim.__version__}, Python {platform.python_version()}, "
          f"numpy {numpy.__version__}, numba {numba.__version__}", end="")
    try:
        import sympy
        print(f", sympy {sympy.__version__} (can regenerate generated_eom/)")
    except ImportError:
        print(" (sympy not installed: riding does not need it)")
    print(f"numba cache: {before['folder']}"
          + (f" (a fallback: {before['fallback']})" if before["fallback"] else ""))
    if compiled:
        print(f"  it held {len(before['cached'])} of the model's {before['total']} "
              f"compiled entry points; compiled the rest now in {compiled:.1f} s "
              "(cached for later runs)")
    else:
        print(f"  all {before['total']} compiled entry points were cached and "
              "current: loaded without compiling")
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


def cmd_bench(args) -> int:
    """The benchmarks the options ask for (bikesim.bench), after the
    model's compile (said as a step of its own)."""
    from bikesim import bench
    from bikesim.cli.common import load_course, say
    from bikesim.physics import jit
    plan = bench.BenchPlan(
        seconds=args.seconds, repeats=args.repeats, ride=args.ride, render=args.render,
        course=load_course(args) if args.render else None, batch=args.batch,
        accuracy=args.accuracy, ops=args.ops, gym=args.gym, sweep=args.sweep,
        soak=args.soak)
    jit.prepare(say)
    return bench.run(plan)


def register(sub, common) -> None:
    """Add this group's subcommands to the parser."""
    i = sub.add_parser("info", parents=[common], help="versions, configuration, "
                       "bicycle, numba cache")
    i.set_defaults(func=cmd_info)
    b = sub.add_parser("bench", help="the model's speed")
    b.add_argument("--seconds", type=number(0.0, 3600.0, lo_open=True, unit="s"),
                   default=20.0, help="simulated seconds per repeat")
    b.add_argument("--repeats", type=number(1, 1000, integer=True), default=5)
    b.add_argument("--ride", action="store_true", help="also a 60 s headless "
                   "ride through the engine with logging")
    b.add_argument("--render", action="store_true", help="also the 3D scene's "
                   "frame time at 1280x720")
    b.add_argument("--course", metavar="NAME", help="with --render: on a course (its "
                   "road, cones, scenery and minimap drawn)")
    b.add_argument("--accuracy", action="store_true", help="only the work-precision "
                   "table: rk4 and ab4 at 0.25 to 5 ms against a tight solution")
    b.add_argument("--batch", action="store_true", help="also many bicycles per call "
                   "(simulate_batch) for N = 1, 64, 1024")
    b.add_argument("--ops", action="store_true", help="only the arithmetic one RHS "
                   "evaluates, counted in the source")
    b.add_argument("--gym", action="store_true", help="only the Gymnasium vector "
                   "environments' steps per second for N = 1, 64, 1024 (needs the gym "
                   "extra)")
    b.add_argument("--sweep", action="store_true", help="only the sweeps: 10,000 "
                   "bicycles' linear stability and 1,000 ten-second rides, serial and on "
                   "2 workers (processes, Dask; needs the sweep extra)")
    b.add_argument("--soak", type=number(0.0, 86400.0, lo_open=True, unit="s"),
                   metavar="SECONDS", help="only a soak: the path rider on the figure "
                   "eight with a CSV log this long, memory reported as it goes")
    b.set_defaults(func=cmd_bench)
