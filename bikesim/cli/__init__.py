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
import os
import sys

from bikesim.cli import hardware, riding, teaching, tools
from bikesim.cli.common import UserError

GROUPS = (riding, teaching, hardware, tools)


def build_parser():
    """The whole command line: options every command shares, then each
    group's subcommands."""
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
    for group in GROUPS:
        group.register(sub, common)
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
