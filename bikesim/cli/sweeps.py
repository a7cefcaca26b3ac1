"""``bikesim sweep``: many bicycles, on every core or a Dask cluster."""

from __future__ import annotations

import math

from bikesim import files
from bikesim.cli.common import UserError, interrupted_code, interrupted_name, number, output

RESULT_SUFFIXES = (".csv", ".parquet")
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _summary(spec, rows_file) -> list:
    from bikesim.sweep.runner import read_results
    t = read_results(rows_file)
    n = len(t[spec.names[0]])
    problems = sum(1 for p in t["problem"] if p)
    lines = []
    if spec.task == "linear":
        widths = [(b - a, i) for i, (a, b) in enumerate(zip(t["self_stable_min"],
                                                             t["self_stable_max"]))
                  if a is not None and b is not None]
        lines.append(f"self-stable somewhere in {spec.speeds[0]:g}-{spec.speeds[1]:g} m/s: "
                     f"{len(widths):,} of {n:,} bicycles")
        if widths:
            w, i = max(widths)
            at = ", ".join(f"{name} = {t[name][i]:.4g}" for name in spec.names)
            beyond = " and beyond" if t["stable_at_top"][i] else ""
            lines.append(f"widest band: {w:.3f} m/s ({t['self_stable_min'][i]:.3f} to "
                         f"{t['self_stable_max'][i]:.3f}{beyond}) at {at}")
    else:
        fell = sum(1 for f in t["fell"] if f)
        lines.append(f"fell: {fell:,} of {n:,} rides")
    if problems:
        first = next(p for p in t["problem"] if p)
        lines.append(f"{problems:,} parameter sets are not bicycles (their rows say why; "
                     f"the first: {first})")
    return lines


def cmd_sweep(args) -> int:
    from bikesim.sweep import runner
    from bikesim.sweep.spec import SpecError, load
    try:
        spec = load(args.spec)
    except SpecError as e:
        raise UserError(str(e)) from None
    out = output(args.out, "results", [spec.file], suffixes=RESULT_SUFFIXES)
    plot = output(args.plot, "plot", [spec.file, args.out],
                  suffixes=PLOT_SUFFIXES) if args.plot else None
    if str(args.out).lower().endswith(".parquet"):
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UserError("--out *.parquet needs pyarrow: pip install 'bikesim[sweep]' "
                            "(or write .csv)") from None
    if args.plot and len(spec.names) != 2:
        raise UserError(f"--plot draws a map over two varied parameters; {spec.file} "
                        f"varies {len(spec.names)} ({', '.join(spec.names)})")
    journal = runner.journal_path(out)
    if args.resume and not journal.exists():
        raise UserError(f"--resume: no {journal} (the journal an interrupted sweep leaves "
                        "beside its results): run without --resume")
    if not args.resume and journal.exists():
        raise UserError(f"{journal} is the journal of an interrupted sweep: --resume "
                        "to finish it, or remove it to start afresh")
    if args.scheduler and args.backend == "processes":
        raise UserError("--scheduler is a Dask scheduler's address: it goes with "
                        "--backend dask")
    if spec.description:
        print(spec.description)
    workers = args.workers or None
    print(f"{spec.count():,} bicycles ({spec.task}: "
          + (f"{spec.speeds[0]:g} to {spec.speeds[1]:g} m/s every {spec.speeds[2]:g}"
             if spec.task == "linear" else
             f"{spec.ride.seconds:g} s at {spec.ride.speed:g} m/s, "
             + (f"the trace {spec.ride.trace}" if spec.ride.trace else
                f"rider {spec.ride.rider}")) + ") varying " + ", ".join(spec.names)
          + (f", on {args.scheduler}" if args.scheduler else ""))
    if spec.task == "ride":         # compiled once here, not in every worker at once
        from bikesim.cli.common import say
        from bikesim.physics import jit
        jit.prepare(say)
    from bikesim.loop.progress import Progress
    progress = Progress() if args.progress else None
    bar = (lambda done, total, wall: progress.count(done, total, wall, "bicycles")) \
        if progress else None
    try:
        result = runner.run(spec, out, workers=workers, backend=args.backend,
                            scheduler=args.scheduler, resume=args.resume, progress=bar)
    except KeyboardInterrupt as e:
        if progress:
            progress.close()
        done = len(runner.read_journal(spec, out)) if journal.exists() else 0
        print(f"\ninterrupted ({interrupted_name(e)}): {done:,} of {spec.count():,} "
              f"bicycles done, in {out}; `--resume` goes on from there")
        return interrupted_code(e)
    except runner.SweepError as e:
        raise UserError(str(e)) from None
    except OSError as e:
        raise UserError(files.write_error(e.filename or str(out), "results", e)) from None
    finally:
        if progress:
            progress.close()
    rate = result["ran"] / result["seconds"] if result["seconds"] > 0 else math.inf
    resumed = f"{result['ran']:,} of them now, " if result["ran"] != result["rows"] else ""
    print(f"{result['rows']:,} rows in {out} ({resumed}{result['seconds']:.1f} s, {rate:,.0f} "
          f"bicycles/s, {result['backend']}, {result['workers']} worker"
          f"{'s' if result['workers'] != 1 else ''})")
    for line in _summary(spec, out):
        print(line)
    if plot:
        from bikesim.sweep.plot import PlotError, stability_map
        try:
            stability_map(spec, runner.read_results(out), plot)
        except PlotError as e:
            raise UserError(str(e)) from None
        except OSError as e:
            raise UserError(files.write_error(e.filename or str(plot), "plot", e)) from None
        print(f"plot: {plot}")
    return 0


def register(sub, common) -> None:
    s = sub.add_parser(
        "sweep", help="many bicycles: stability maps, rides of each",
        description="Run a sweep over bicycle parameters (SPEC: a TOML file or a name "
        "in config/sweeps): the linear stability of each bicycle over a speed range, or "
        "a nonlinear ride of each. Results in the bicycles' order as CSV or Parquet.")
    s.add_argument("spec", metavar="SPEC", help="the sweep (.toml file, or a name in "
                   "config/sweeps, e.g. trail_vs_head_angle)")
    s.add_argument("--out", required=True, metavar="RESULTS",
                   help="results file: .csv or .parquet (needs pyarrow)")
    s.add_argument("--plot", metavar="FILE", help="a stability map over the two varied "
                   "parameters (.png, .pdf or .svg; needs matplotlib)")
    s.add_argument("--workers", type=number(1, 4096, integer=True), metavar="N",
                   help="worker processes (default: one per core)")
    s.add_argument("--backend", choices=("dask", "processes"),
                   help="local workers as a concurrent.futures process pool "
                   "(the default: faster here) or a dask.distributed LocalCluster "
                   "(the default with --scheduler)")
    s.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on an existing "
                   "Dask cluster (its workers need bikesim installed)")
    s.add_argument("--resume", action="store_true", help="finish an interrupted sweep "
                   "(from the journal beside RESULTS)")
    s.add_argument("--no-progress", dest="progress", action="store_false",
                   help="no progress bar")
    s.set_defaults(func=cmd_sweep)
