"""``bikesim sweep``: many bicycles, on every core or a Dask cluster."""

from __future__ import annotations

import math
import pathlib
import re
from dataclasses import dataclass

from bikesim import files
from bikesim.cli.common import (UserError, interrupted_code, interrupted_name, number,
                                output, say)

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
        lines.append(f"{problems:,} parameter sets are not bicycles or failed their run "
                     f"(their rows' problem says why; "
                     f"the first: {first})")
    return lines


@dataclass
class SweepPlan:
    """Everything ``bikesim sweep`` was asked for, read and checked."""
    spec: object                     # bikesim.sweep.spec.Spec
    out: pathlib.Path
    plot: pathlib.Path | None
    journal: pathlib.Path            # beside out: what an interrupted sweep leaves
    workers: int | None              # None: one per core
    backend: str | None
    scheduler: str | None
    resume: bool
    progress: bool


# a Dask scheduler's address as Client() takes it: [tcp:// or tls://]HOST:PORT
_ADDRESS = re.compile(r"(?:(?:tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+):(\d{1,5})")


def check_scheduler_address(address: str) -> None:
    """--scheduler checked before any work (distributed's own parser raises
    a bare ValueError from inside the connection)."""
    m = _ADDRESS.fullmatch(address)
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise UserError(f"--scheduler {files.shown(address)}: expected a Dask scheduler's "
                        "address, tcp://HOST:PORT (port 1 to 65535; dask scheduler "
                        "prints it)")


def plan_sweep(args) -> SweepPlan:
    """The plan of ``bikesim sweep`` from its options: the spec read, the
    outputs and the journal checked (nothing runs)."""
    from bikesim.sweep import runner
    from bikesim.sweep.spec import load
    spec = load(args.spec)
    _note_named(spec)
    out = output(args.out, "results", [spec.file], suffixes=RESULT_SUFFIXES,
                 option="--out")
    # what the runner writes beside the results: the journal (read back
    # and appended to on --resume) and the results before their rename
    journal = runner.journal_path(out)
    output(journal, runner.JOURNAL, option="--out", update=True)
    files.claim_output(out.with_name(out.name + ".part"), "results", UserError, "--out")
    plot = output(args.plot, "plot", [spec.file, args.out], suffixes=PLOT_SUFFIXES,
                  option="--plot") if args.plot else None
    if str(args.out).lower().endswith(".parquet"):
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UserError("--out *.parquet needs pyarrow: pip install 'bikesim[sweep]' "
                            "(or write .csv)") from None
    if args.plot and len(spec.names) != 2:
        raise UserError(f"--plot draws a map over two varied parameters; {spec.file} "
                        f"varies {len(spec.names)} ({', '.join(spec.names)})")
    if args.resume and not journal.exists():
        raise UserError(f"--resume: no {journal} (the journal an interrupted sweep leaves "
                        "beside its results): run without --resume")
    if not args.resume and journal.exists():
        raise UserError(f"{journal} is the journal of an interrupted sweep: --resume "
                        f"to finish it, or delete {journal} to start afresh")
    if args.resume:
        runner.read_journal(spec, out)          # a journal that cannot be resumed: now
    if args.scheduler is not None and args.backend == "processes":
        raise UserError("--scheduler is a Dask scheduler's address: it goes with "
                        "--backend dask")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    return SweepPlan(spec, out, plot, journal, args.workers or None, args.backend,
                     args.scheduler, args.resume, args.progress)


def _note_named(spec):
    """The trace or path a ride spec names, read in the workers (another
    process, another ledger), noted here as read by this run."""
    ride = getattr(spec, "ride", None)
    if spec.task != "ride" or ride is None:
        return
    with files.reading_as(f"the trace of sweep {spec.file}"):
        if ride.trace:
            files.note_read(ride.trace, "trace file", UserError)
    if ride.rider == "path" and ride.path:
        from bikesim.world import path as world_path
        try:
            named = world_path.resolve(ride.path)
        except world_path.PathError:
            return                  # the spec's own check says what is wrong
        with files.reading_as(f"the path of sweep {spec.file}"):
            files.note_read(named, "path file", UserError)


def _say_what(plan):
    spec = plan.spec
    if spec.description:
        print(spec.description)
    print(f"{spec.count():,} bicycles ({spec.task}: "
          + (f"{spec.speeds[0]:g} to {spec.speeds[1]:g} m/s every {spec.speeds[2]:g}"
             if spec.task == "linear" else
             f"{spec.ride.seconds:g} s at {spec.ride.speed:g} m/s, "
             + (f"the trace {spec.ride.trace}" if spec.ride.trace else
                f"rider {spec.ride.rider}")) + ") varying " + ", ".join(spec.names)
          + (f", on {plan.scheduler}" if plan.scheduler else ""))


def execute(plan: SweepPlan):
    """Run the sweep: the runner's result dict, or the KeyboardInterrupt
    that stopped it."""
    from bikesim.loop.progress import Progress
    from bikesim.sweep import runner
    if plan.spec.task == "ride":      # compiled once here, not in every worker at once
        from bikesim.physics import jit
        from bikesim.rider import block_kernel  # noqa: F401  (the rides' loop: registers it)
        jit.prepare(say)
    progress = Progress() if plan.progress else None
    bar = (lambda done, total, wall: progress.count(done, total, wall, "bicycles")) \
        if progress else None
    try:
        return runner.run(plan.spec, plan.out, workers=plan.workers, backend=plan.backend,
                          scheduler=plan.scheduler, resume=plan.resume, progress=bar)
    except KeyboardInterrupt as e:
        return e
    except OSError as e:
        raise UserError(files.write_error(e.filename or str(plan.out), "results",
                                          e)) from None
    finally:
        if progress:
            progress.close()


def report(plan: SweepPlan, result) -> int:
    """What the sweep did (and its map, drawn here); the exit code."""
    from bikesim.sweep import runner
    spec, out = plan.spec, plan.out
    if isinstance(result, KeyboardInterrupt):
        done = len(runner.read_journal(spec, out)) if plan.journal.exists() else 0
        print(f"\ninterrupted ({interrupted_name(result)}): {done:,} of {spec.count():,} "
              f"bicycles done, in {out}; `--resume` goes on from there")
        return interrupted_code(result)
    rate = result["ran"] / result["seconds"] if result["seconds"] > 0 else math.inf
    resumed = f"{result['ran']:,} of them now, " if result["ran"] != result["rows"] else ""
    print(f"{result['rows']:,} rows in {out} ({resumed}{result['seconds']:.1f} s, {rate:,.0f} "
          f"bicycles/s, {result['backend']}, {result['workers']} worker"
          f"{'s' if result['workers'] != 1 else ''})")
    for line in _summary(spec, out):
        print(line)
    if plan.plot:
        from bikesim.sweep.plot import stability_map
        try:
            stability_map(spec, runner.read_results(out), plan.plot)
        except OSError as e:
            raise UserError(files.write_error(e.filename or str(plan.plot), "plot",
                                              e)) from None
        print(f"plot: {plan.plot}")
    return 0


def cmd_sweep(args) -> int:
    plan = plan_sweep(args)
    _say_what(plan)
    return report(plan, execute(plan))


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
