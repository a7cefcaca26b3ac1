"""The ``bikesim`` command.

``bikesim ride`` runs a headless ride (no screen needed) and prints how the
bicycle moves; ``bikesim bench`` prints the model's speed. Exit codes: 0 ok,
1 the ride ended early (a fall or a failed solve), 2 bad usage or input.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

FALL_LEAN = math.radians(60.0)


def _cache_is_warm() -> bool:
    cache = pathlib.Path(__file__).resolve().parent / "__pycache__"
    return any(cache.glob("_core.step-*.nbi"))


def _model(args):
    from bikesim.bicycles import BicycleFileError, load
    from bikesim.model import Model
    if not _cache_is_warm():
        print("compiling the model (first run only, about 20 s)...",
              flush=True)
    try:
        params = load(args.bike)
    except BicycleFileError as e:
        print(f"bikesim: {e}", file=sys.stderr)
        raise SystemExit(2)
    return Model(params, integrator=args.integrator)


def ride(args) -> int:
    import numpy as np

    from bikesim import _core as core
    from bikesim.model import Inputs, SolveError
    t0 = time.perf_counter()
    model = _model(args)
    dt = 1.0 / args.rate
    state = model.state(speed=args.speed, lean=math.radians(args.lean))
    speed_mode = "imposed" if args.imposed_speed else "free"
    steps = int(round(args.seconds / dt))
    every = max(1, int(round(args.print_every / dt)))
    push_start, push_end = args.push_at, args.push_at + args.push_duration
    print(f"bicycle {args.bike!r}, {args.speed:g} m/s ({speed_mode} speed), hands "
          f"free; a {args.push:g} N push to the right at "
          f"{args.push_at:g}-{push_end:g} s; {args.integrator} at "
          f"{args.rate:g} Hz")
    print(f"{'t s':>6} {'speed m/s':>9} {'lean deg':>9} {'steer deg':>9} "
          f"{'yaw deg':>8} {'x m':>7} {'y m':>7} {'N_rear':>7} {'N_front':>7}")
    fell = None
    for k in range(steps + 1):
        t = k * dt
        push = args.push if push_start <= t < push_end else 0.0
        inputs = Inputs(lateral_force=push, speed=args.speed,
                        speed_mode=speed_mode)
        y = state.vector.copy()          # the step's outputs describe this
        try:
            out = (model.step(state, inputs, dt) if k < steps
                   else model.evaluate(state, inputs)[1])
        except SolveError as e:
            fell = f"the model could not go on at t = {t:.3f} s: {e}"
            break
        if k % every == 0 or k == steps:
            print(f"{t:6.2f} {out[core.OUT_SPEED]:9.3f} "
                  f"{math.degrees(y[core.LEAN]):9.3f} "
                  f"{math.degrees(y[core.STEER]):9.3f} "
                  f"{math.degrees(y[core.YAW]):8.2f} {y[core.X]:7.2f} "
                  f"{y[core.Y]:7.2f} {out[core.OUT_REAR_NORMAL]:7.1f} "
                  f"{out[core.OUT_FRONT_NORMAL]:7.1f}")
        if abs(y[core.LEAN]) > FALL_LEAN:
            fell = f"fell: lean passed 60 degrees at t = {t:.3f} s"
            break
        lifted = [w for w, k_ in (("rear", core.OUT_REAR_NORMAL),
                                  ("front", core.OUT_FRONT_NORMAL))
                  if out[k_] < 0]
        if lifted:
            fell = (f"fell: the {lifted[0]} wheel would lift off at t = "
                    f"{t:.3f} s (normal force < 0; the rolling-contact model "
                    "ends there)")
            break
    wall = time.perf_counter() - t0
    if fell:
        print(fell)
        return 1
    final = abs(math.degrees(state.lean))
    verdict = ("recovered hands-free" if final < 1.0 else
               "still leaning" if final < 30 else "falling")
    print(f"{verdict}: lean {math.degrees(state.lean):.2f} deg after "
          f"{args.seconds:g} s ({wall:.2f} s wall time, model included)")
    return 0


def bench(args) -> int:
    from bikesim import bench as b
    return b.main(["--seconds", str(args.seconds), "--repeats",
                   str(args.repeats)])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bikesim", description=__doc__.split(
        "\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("ride", help="a headless ride, printed as a table",
                       description="Ride the bicycle hands-free without a "
                       "screen: push it sideways and watch it recover (or "
                       "not, below the weave speed).")
    r.add_argument("--bike", default="benchmark",
                   help="bicycle name in config/bicycles or a .toml path")
    r.add_argument("--speed", type=float, default=5.0, help="m/s (default 5)")
    r.add_argument("--lean", type=float, default=0.0,
                   help="initial lean, degrees (positive right)")
    r.add_argument("--imposed-speed", action="store_true",
                   help="hold the speed (otherwise the bicycle coasts)")
    r.add_argument("--push", type=float, default=50.0,
                   help="lateral push on the saddle, N (default 50)")
    r.add_argument("--push-at", type=float, default=1.0, help="s")
    r.add_argument("--push-duration", type=float, default=0.2, help="s")
    r.add_argument("--seconds", type=float, default=8.0)
    r.add_argument("--rate", type=float, default=1000.0,
                   help="physics rate, Hz (default 1000)")
    r.add_argument("--integrator", choices=("rk4", "ab4"), default="rk4")
    r.add_argument("--print-every", type=float, default=0.5, help="s")
    r.set_defaults(func=ride)
    b = sub.add_parser("bench", help="the model's speed (python -m bikesim.bench)")
    b.add_argument("--seconds", type=float, default=20.0)
    b.add_argument("--repeats", type=int, default=5)
    b.set_defaults(func=bench)
    args = ap.parse_args(argv)
    if getattr(args, "rate", 1.0) <= 0 or getattr(args, "seconds", 1.0) <= 0:
        ap.error("--rate and --seconds must be > 0")
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
