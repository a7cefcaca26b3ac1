"""Running a sweep: bicycles in chunks, on this process, on local worker
processes, or on a Dask cluster; every finished chunk journalled; the
results written in the bicycles' order, whatever finished first.

Backends (``run(..., backend=)``):

* ``"serial"``: this process (what one worker means);
* ``"processes"``: a ``concurrent.futures`` pool of spawned processes;
* ``"dask"``: a ``dask.distributed`` LocalCluster of single-threaded
  worker processes, or an existing cluster's scheduler (``scheduler=
  "tcp://HOST:PORT"``, whose workers need bikesim installed).

Each row depends only on its bicycle, so the results are the same for any
backend and number of workers (a test holds a LocalCluster of two to the
serial run). The journal, ``RESULTS.journal`` beside the results, holds a
header line (the spec's digest) and one JSON line per finished chunk: an
interrupted sweep writes the rows it has and keeps the journal, and
``resume=True`` runs only what is missing, then removes it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import signal
import time

from bikesim import files
from bikesim.errors import InputError, SetupError
from bikesim.physics.parameters import ParameterError
from bikesim.sweep import linear as linear_task
from bikesim.sweep import ride as ride_task
from bikesim.sweep.spec import Spec, with_values

BACKENDS = ("serial", "processes", "dask")
_RIDES = {}          # per worker process: the spec's ride set up once
RIDE_BLOCK = 8       # rides stepped together (rider.block_kernel.LANES: a test holds them equal)


class SweepError(SetupError):
    """A sweep that cannot go on (a journal of another spec, a cluster that
    cannot be reached): the message says what to do."""


class JournalError(InputError, SweepError):
    """A journal that cannot be resumed (not a journal, cut or changed, of
    another sweep): the message names the journal file and line."""


MAX_PROBLEM = 500           # characters of a row's "problem": a journal row stays short
MAX_ROW_BYTES = 1024        # a journalled row's JSON is at most about this long
_FLAGS = ("fell", "stable_at_top")
_TEXTS = ("fall_reason", "problem")


def figures_of(spec: Spec) -> tuple:
    return (linear_task.FIGURES if spec.task == "linear" else ride_task.FIGURES) + ("problem",)


def columns_of(spec: Spec) -> list:
    return spec.names + list(figures_of(spec))


def evaluate_chunk(spec: Spec, indices, points) -> list:
    """Rows {"index": i, figures...} of the bicycles at points (one per
    index); a bicycle that is not one, or whose run fails, gets its reason
    in "problem" (a cell's failure never stops the sweep)."""
    speeds = spec.speed_grid()
    try:
        base = spec.base()
        rides = _rides_of(spec) if spec.task == "ride" else None
    except Exception as e:          # a file changed since the spec was checked
        return [{"index": int(i), "problem": _problem(e)} for i in indices]
    rows, found = [], []
    for i, values in zip(indices, points):
        try:
            found.append((int(i), with_values(base, spec.names, values)))
        except Exception as e:          # noqa: BLE001 -- the row says what went wrong
            found.append((int(i), e))
    bicycles = [p for _, p in found if not isinstance(p, Exception)]
    figures = iter(_linear_figures([p.bicycle for p in bicycles], speeds) if rides is None
                   else rides.run_many(bicycles))
    for i, params in found:
        row = {"index": i}
        result = params if isinstance(params, Exception) else next(figures)
        try:
            if isinstance(result, Exception):
                raise result
            bad = [k for k, v in result.items()
                   if isinstance(v, float) and not math.isfinite(v)]
            if bad:
                raise ArithmeticError(f"{', '.join(bad)} not finite")
            row.update({k: _one_line(v) if isinstance(v, str) else v
                        for k, v in result.items()})
        except Exception as e:          # noqa: BLE001 -- the row says what went wrong
            row["problem"] = _problem(e)
        rows.append(row)
    return rows


def _run_one(f, *args):
    """f(*args), or the exception it raised (a row's problem)."""
    try:
        return f(*args)
    except Exception as e:              # noqa: BLE001 -- the row says what went wrong
        return e


def _linear_figures(bicycles, speeds) -> list:
    """The linear figures of bicycles in one call (their eigenvalues on the
    grid in one), or where that fails, each one's own: its figures or the
    exception that is its row's problem."""
    try:
        return linear_task.stability_many(bicycles, speeds)
    except Exception:                   # noqa: BLE001 -- which one: each on its own
        return [_run_one(linear_task.stability, b, speeds) for b in bicycles]


def _rides_of(spec):
    rides = _RIDES.get(spec.digest)
    if rides is None:
        rides = _RIDES[spec.digest] = ride_task.Rides(spec.ride)
    return rides


def _problem(e: Exception) -> str:
    """A row's reason: the error's message (its kind too where it is not an
    input's), on one line and short."""
    text = str(e) if isinstance(e, (ParameterError, InputError, ValueError)) else \
        f"{type(e).__name__}: {e}"
    return _one_line(text)


def _one_line(text: str) -> str:
    text = "".join(c if c.isprintable() else " " for c in " ".join(text.split()))
    return text if len(text) <= MAX_PROBLEM else text[:MAX_PROBLEM - 3] + "..."


def chunk_size(spec: Spec, workers: int) -> int:
    """Bicycles a chunk: about a second's work each here, and for rides at
    least a block's worth (they step a block at a time) where the sweep
    has so many."""
    per = 200 if spec.task == "linear" else 2 * RIDE_BLOCK
    least = 1 if spec.task == "linear" else RIDE_BLOCK
    return max(1, min(per, max(least, math.ceil(spec.count() / (4 * max(1, workers)))),
                      spec.count()))


# --- the journal
JOURNAL = "sweep journal"      # its role in the run's ledger (bikesim.files)


def journal_path(results) -> pathlib.Path:
    return pathlib.Path(str(results) + ".journal")


def read_journal(spec: Spec, results) -> dict:
    """{index: row} of a journal of this spec. A last line cut short (the
    interruption came while it was written) is left out.

    Raises
    ------
    JournalError
        Naming the journal and the line: not a journal (binary data, not
        JSON lines), a row that a sweep of this spec does not write, or the
        journal of another sweep.
    """
    path = journal_path(results)
    count = spec.count()
    limit = 4096 + count * MAX_ROW_BYTES
    try:
        size = path.stat().st_size
    except OSError as e:
        raise JournalError(f"{path}: cannot read the sweep journal: {e.strerror or e}") from None
    if size > limit:
        raise JournalError(f"{path}: {size:,} bytes: a journal of {count:,} bicycles is at "
                           f"most {limit:,}: not this sweep's journal; delete it to start afresh")
    rows, pending, kinds = {}, None, _kinds(spec)
    for number, line in files.text_lines(path, JOURNAL, JournalError):
        if pending is not None:
            _journal_line(spec, path, *pending, rows, kinds)
        pending = (number, line)
    if pending is None:
        raise JournalError(f"{path}: empty: expected a sweep journal (a header line, then "
                           "one line per finished chunk); delete it to start afresh")
    if _terminated_length(path) == size or pending[0] == 1:
        _journal_line(spec, path, *pending, rows, kinds)    # not cut short
    return rows


def _kinds(spec: Spec) -> dict:
    return {name: ("flag" if name in _FLAGS else "text" if name in _TEXTS else "number")
            for name in figures_of(spec)}


def _refuse_json(text):
    raise ValueError(f"{text} is not a number here")


def _journal_line(spec, path, number, line, rows, kinds):
    where = f"{path}:{number}"
    try:
        value = json.loads(line, parse_constant=_refuse_json)
    except (ValueError, RecursionError) as e:
        raise JournalError(f"{where}: not a line of a sweep journal (JSON): "
                           f"{str(e)[:200]}; delete {path} to start afresh") from None
    if number == 1:
        if not isinstance(value, dict) or value.get("spec") != spec.digest or \
                value.get("count") != spec.count():
            raise JournalError(f"{where}: the journal of another sweep (not of {spec.file} "
                               f"as it is now): --resume cannot finish it; delete {path} to "
                               "start afresh")
        return
    if not isinstance(value, list):
        raise JournalError(f"{where}: expected a list of rows [{{\"index\": ...}}, ...]")
    for row in value:
        index = _journal_row(spec, where, row, kinds)
        rows[index] = row


def _journal_row(spec, where, row, kinds) -> int:
    """The index of one journalled row, checked as evaluate_chunk writes it."""
    if not isinstance(row, dict):
        raise JournalError(f"{where}: a row {files.shown(str(row))[:60]}: expected an "
                           "object {\"index\": ..., figures...}")
    index = row.get("index")
    if isinstance(index, bool) or not isinstance(index, int) or \
            not 0 <= index < spec.count():
        raise JournalError(f"{where}: index = {str(index)[:40]}: expected a bicycle's number "
                           f"from 0 to {spec.count() - 1:,}")
    for key, v in row.items():
        kind = kinds.get(key, "index" if key == "index" else None)
        if kind is None:
            raise JournalError(f"{where}: {files.shown(key)[:60]!r} is not a figure of a "
                               f"{spec.task} sweep: expected {', '.join(kinds)}")
        ok = (kind == "index" or v is None
              or (kind == "flag" and isinstance(v, bool))
              or (kind == "text" and isinstance(v, str) and v.isprintable()
                  and len(v) <= MAX_PROBLEM)
              or (kind == "number" and isinstance(v, (int, float)) and not isinstance(v, bool)
                  and abs(v) < 1e300))
        if not ok:
            raise JournalError(f"{where}: {key} = {files.shown(str(v))[:60]} (bicycle "
                               f"{index}): expected {_EXPECTED[kind]}")
    return index


_EXPECTED = {"flag": "true, false or null", "text": "short text or null",
             "number": "a finite number or null"}


def _terminated_length(path) -> int:
    """The length of the journal up to its last line end: what a resumed
    sweep keeps (a line cut short by the interruption goes)."""
    with open(path, "rb") as f:
        end = f.seek(0, os.SEEK_END)
        pos = end
        while pos > 0:
            step = min(65536, pos)
            f.seek(pos - step)
            block = f.read(step)
            k = block.rfind(b"\n")
            if k >= 0:
                return pos - step + k + 1
            pos -= step
        return 0


class _Journal:
    def __init__(self, spec, results, resume):
        self.path = journal_path(results)
        files.check_write(self.path, JOURNAL, update=True)
        if resume:
            os.truncate(self.path, _terminated_length(self.path))
            self.file = open(self.path, "a", encoding="utf-8")
        else:
            self.file = open(self.path, "w", encoding="utf-8")
            self.file.write(json.dumps({"spec": spec.digest, "count": spec.count(),
                                        "file": spec.file}) + "\n")
            self.file.flush()

    def add(self, rows):
        self.file.write(json.dumps(rows) + "\n")
        self.file.flush()

    def close(self):
        self.file.close()


# --- results files
def write_results(spec: Spec, results, rows: dict) -> int:
    """The rows in index order as CSV or Parquet (by the suffix); returns
    how many. Written whole or not at all (a temporary file, renamed)."""
    results = pathlib.Path(results)
    points = spec.points()
    cols = columns_of(spec)
    order = sorted(rows)
    table = {name: [float(points[i, j]) for i in order] for j, name in enumerate(spec.names)}
    for name in figures_of(spec):
        table[name] = [rows[i].get(name) for i in order]
    tmp = results.with_name(results.name + ".part")
    for path in (tmp, results):        # never over a file this run read
        files.check_write(path, "results")
    if results.suffix.lower() == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq
        types = {"fell": pa.bool_(), "stable_at_top": pa.bool_(), "fall_reason": pa.string(),
                 "problem": pa.string()}
        arrays = [pa.array(table[c], type=types.get(c, pa.float64())) for c in cols]
        pq.write_table(pa.Table.from_arrays(arrays, names=cols), tmp)
    else:
        def cell(v):
            if v is None:
                return ""
            if isinstance(v, bool):
                return "true" if v else "false"
            if isinstance(v, str):
                return '"' + v.replace('"', '""') + '"'
            return repr(float(v))
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(",".join(cols) + "\n")
            for k in range(len(order)):
                f.write(",".join(cell(table[c][k]) for c in cols) + "\n")
    os.replace(tmp, results)
    return len(order)


def read_results(path) -> dict:
    """{column: list} of a results file (CSV or Parquet): for tests and plots."""
    path = pathlib.Path(path)
    if path.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pydict()
    import csv
    with open(path, encoding="utf-8", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        out = {h: [] for h in header}
        for line in reader:
            for h, v in zip(header, line):
                if v == "":
                    v = None
                elif v in ("true", "false"):
                    v = v == "true"
                else:
                    try:
                        v = float(v)
                    except ValueError:
                        pass
                out[h].append(v)
    return out


# --- running
def run(spec: Spec, results, workers=None, backend=None, scheduler=None, resume=False,
        progress=None, connect_timeout=10.0) -> dict:
    """Run the sweep (or what is left of it) and write the results;
    backend: None for "dask" with a scheduler, else "processes" (measured
    the faster here); connect_timeout: s to wait for a scheduler's answer. Returns {"rows",
    "ran" (this time), "seconds", "workers", "backend", "interrupted"}."""
    if backend is None:
        backend = "dask" if scheduler else "processes"
    if backend not in BACKENDS:
        raise SweepError(f"backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    workers = workers or os.cpu_count() or 1
    done = read_journal(spec, results) if resume else {}
    points = spec.points()
    todo = [i for i in range(spec.count()) if i not in done]
    if scheduler is None and workers == 1:
        backend = "serial"
    size = chunk_size(spec, workers)
    chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
    journal = _Journal(spec, results, resume)
    t0 = time.perf_counter()
    finished = len(done)
    interrupted = False

    def take(rows):
        nonlocal finished
        journal.add(rows)
        for row in rows:
            done[row["index"]] = row
        finished += len(rows)
        if progress is not None:
            progress(finished, spec.count(), time.perf_counter() - t0)

    failed = False
    try:
        if backend == "serial":
            for c in chunks:
                take(evaluate_chunk(spec, c, points[c]))
        elif backend == "processes":
            _run_processes(spec, chunks, points, workers, take)
        else:
            _run_dask(spec, chunks, points, workers, scheduler, take, connect_timeout)
    except KeyboardInterrupt:
        interrupted = True
        raise
    except BaseException as e:
        failed = True
        if _worker_lost(e):
            raise SweepError(f"a worker process stopped ({type(e).__name__}: {e}; out of "
                             f"memory, say): {len(done):,} of {spec.count():,} bicycles are "
                             f"done, in {results}; --resume goes on from there, or delete "
                             f"{journal.path} to start afresh") from None
        raise
    finally:
        journal.close()
        if done:
            write_results(spec, results, done)
        if (not interrupted and len(done) == spec.count()) or (failed and not done):
            # finished, or nothing to resume: no journal to block the next run
            journal_path(results).unlink(missing_ok=True)
    return {"rows": len(done), "ran": len(done) - (spec.count() - len(todo)),
            "seconds": time.perf_counter() - t0,
            "workers": workers if backend != "serial" else 1, "backend": backend,
            "interrupted": interrupted}


def _worker_lost(e: BaseException) -> bool:
    """A worker process that died (killed, out of memory): not a cell's
    failure (those are rows) and not the user's mistake."""
    from concurrent.futures.process import BrokenProcessPool
    return isinstance(e, BrokenProcessPool) or type(e).__name__ == "KilledWorker"


@contextlib.contextmanager
def _workers_ignore_ctrl_c():
    """Worker processes started in here ignore SIGINT (a spawned Python
    keeps an ignored SIGINT ignored): Ctrl-C at a terminal reaches the
    whole process group, and this process, not each worker, is the one to
    stop the sweep, keep its rows and shut the workers down."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:             # not the main thread: nothing to arrange
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


# a worker's numerical libraries get one thread each: a ride's Riccati
# equations are 4 x 4, and OpenBLAS's own threads (one a core, spinning
# between calls) took the cores from the other workers: on 2 cores, 2
# worker processes ran 1,000 rides slower than one process did (Dask's
# workers get the same from its nanny's pre-spawn environment)
ONE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def _one_library_thread_each():
    """Processes spawned in here see ONE_THREAD set to 1 (where the user
    has not set them)."""
    added = [name for name in ONE_THREAD if name not in os.environ]
    for name in added:
        os.environ[name] = "1"
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


def _run_processes(spec, chunks, points, workers, take):
    import concurrent.futures as cf
    import multiprocessing
    # spawned, not forked: a fork of a process with numba's threads running
    # may hang
    with cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        # the pool starts its workers at submit
        with _workers_ignore_ctrl_c(), _one_library_thread_each():
            futures = [pool.submit(evaluate_chunk, spec, c, points[c]) for c in chunks]
        try:
            for f in cf.as_completed(futures):
                take(f.result())
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _run_dask(spec, chunks, points, workers, scheduler, take, connect_timeout):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("the dask backend needs dask.distributed: pip install "
                         "'bikesim[sweep]' (or --backend processes)") from None
    cluster = None
    try:
        if scheduler:
            try:
                client = Client(scheduler, timeout=f"{connect_timeout:g}s")
            except (OSError, TimeoutError) as e:
                raise SweepError(f"--scheduler {scheduler}: no Dask scheduler answered "
                                 f"({e})") from None
        else:
            with _workers_ignore_ctrl_c():
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None,
                                       silence_logs=40)
            client = Client(cluster)
        try:
            futures = [client.submit(evaluate_chunk, spec, c, points[c], pure=False)
                       for c in chunks]
            try:
                for f in as_completed(futures):
                    take(f.result())
            except BaseException:
                client.cancel(futures)
                raise
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()

