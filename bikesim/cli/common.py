"""What every command shares: the user-error path, loading the
configuration and the model, the numba cache's state, stop summaries."""

from __future__ import annotations

import pathlib
import sys
import time

CAMERAS = ("chase", "first_person", "orbit", "top_down")


class UserError(Exception):
    """A mistake in the user's input: printed without a traceback, exit 2."""


def cache_files():
    """numba's cache files of the compiled model."""
    import bikesim
    root = pathlib.Path(bikesim.__file__).resolve().parent
    dirs = [root / "physics" / "__pycache__", root / "loop" / "__pycache__",
            root.parent / "generated_eom" / "__pycache__"]
    return [p for d in dirs for p in d.glob("*.nbi")]


def cache_is_warm() -> bool:
    return any(p.name.startswith("core.simulate-") for p in cache_files())


def stop_summary(result) -> str:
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


def setup(args):
    """Configuration and model, or UserError with a message naming the
    file and key."""
    from bikesim.loop import config
    from bikesim.physics import bicycles
    from bikesim.physics.model import Model
    from bikesim.physics.parameters import ParameterError
    try:
        cfg = config.load(args.config, args.set)
        params = bicycles.load_with_overrides(cfg["model"]["bicycle"], cfg["bicycle"])
    except (config.ConfigError, bicycles.BicycleFileError, ParameterError) as e:
        raise UserError(str(e)) from None
    if not cache_is_warm():
        print("compiling the model, about 20 s, once (later runs load it from "
              "numba's cache)...", file=sys.stderr, flush=True)
    t = time.perf_counter()
    model = Model(params, integrator=cfg["physics"]["integrator"])
    return cfg, model, time.perf_counter() - t


def bike_option(args):
    if getattr(args, "bike", None):
        args.set.append(f'model.bicycle="{args.bike}"')
