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

import gc
import os
import sys
import traceback

from bikesim import files
from bikesim.cli import hardware, riding, sweeps, teaching, tools
from bikesim.cli.common import (EXIT_BUG, EXIT_USAGE, Parser,
                                add_common_options, install_signal_handlers,
                                interrupted_code, interrupted_name, join_negative_values)
from bikesim.errors import InputError, SetupError
# no folder for numba's cache: the user's too, but jitcache imports nothing of
# the project (not even errors.py), so it keeps a class of its own
from bikesim.jitcache import CacheUnavailable

GROUPS = (riding, teaching, sweeps, hardware, tools)


def build_parser():
    """The whole command line: options every command shares, then each
    group's subcommands."""
    common = Parser(add_help=False)
    add_common_options(common)
    ap = Parser(
        prog="bikesim",
        description="A real-time bicycle riding simulator: the nonlinear "
        "Carvallo-Whipple bicycle with a leaning rider. Start with `bikesim "
        "ride` (keys: H) or `bikesim demo --list`.",
        epilog="Exit codes: 0 done, 1 a run stopped early (fall, failed solve) "
        "or a demo's claim did not hold, 2 a mistake in the input (the message "
        "names the file, key or option), 70 a bug in bikesim (please report "
        "it), 130/143/129 interrupted by Ctrl-C/SIGTERM/SIGHUP (logs kept). "
        "Each subcommand has --help.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in GROUPS:
        group.register(sub, common)
    return ap


def run() -> int:
    """The program's entry (the ``bikesim`` command, ``python -m bikesim``):
    main(), after which the interpreter's objects are frozen out of the
    garbage collector, whose passes over everything numba loaded made up
    a third of a second of every exit (everything is still torn down,
    exit handlers and files as usual)."""
    code = main()
    gc.freeze()
    return code


def main(argv=None) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")   # the app, not a library
    # joystick events keep coming while the window is not focused (and
    # always with no window): SDL reads this at pygame.init()
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    install_signal_handlers()
    try:
        parser = build_parser()
        args = parser.parse_args(join_negative_values(
            parser, sys.argv[1:] if argv is None else argv))
        # every file the command reads and every output it claims, in one
        # ledger: an output that is an input is refused, in either order
        with files.run_scope(InputError):
            return args.func(args)
    except (InputError, SetupError, CacheUnavailable) as e:   # the user's to fix
        print(f"bikesim: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as e:       # Ctrl-C, SIGTERM, SIGHUP
        print(f"\nbikesim: interrupted ({interrupted_name(e)})", file=sys.stderr)
        return interrupted_code(e)
    except BrokenPipeError:          # output piped into head, say
        sys.stderr.close()
        return 0
    except SystemExit as e:          # argparse: usage mistakes (2), --help (0)
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    except Exception:
        traceback.print_exc()
        print("bikesim: internal error: this is a bug in bikesim, not a mistake "
              "of yours. Please report it with the command line and the text "
              "above.", file=sys.stderr)
        return EXIT_BUG


if __name__ == "__main__":
    sys.exit(main())
