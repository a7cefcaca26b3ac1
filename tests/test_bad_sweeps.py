"""Bad sweeps: every mistake in a sweep file, in the files it names and in a
journal given to --resume is refused before any work, naming the file and
the key or line, exit 2 and no traceback; a refused or failed sweep leaves
no journal that blocks the next run; a cell that fails is a `problem` row.

Property tests of the spec and journal readers (hypothesis, the "ci"
profile's 300 cases), then one corpus test per kind through the command."""

import json
import math
import pathlib
import tempfile

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bikesim.errors import InputError
from bikesim.sweep import runner
from bikesim.sweep import spec as sweep_spec

WORK = pathlib.Path(tempfile.mkdtemp(prefix="bikesim-bad-sweeps-"))
(WORK / "trace.csv").write_text("time,steer_torque\n0,0\n1,0.5\n")
(WORK / "nan_trace.csv").write_text("time,steer_torque\n0,nan\n")
(WORK / "path.csv").write_text("x,y\n0,0\n5,0\n10,1\n")
GRID = "[vary.c]\nfrom = 0.0\nto = 0.1\nsteps = 2\n"


# --- the spec reader
def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, str):
        return json.dumps(v)             # TOML basic strings take JSON's escapes
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return str(v)


VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.floats(-2.0, 100.0),
    st.integers(-10, 10 ** 7), st.just(10 ** 400), st.booleans(),
    st.sampled_from(["benchmark", "trace.csv", "path.csv", "nan_trace.csv", "nope.csv",
                     "lane_change", "a\x00b", "", ".", "ride", "linear", "balance", "path"]),
    st.lists(st.integers(0, 3), max_size=2))
NEAR = st.one_of(st.floats(0.0, 0.2), st.floats(60.0, 80.0), st.integers(1, 4))
SECTION_KEYS = {
    "": ["description", "bicycle", "task", "samples", "seed", "junk"],
    "speeds": ["from", "to", "step", "steps"],
    "ride": ["seconds", "speed", "rider", "path", "trace", "push", "push_at", "junk"],
    "vary.c": ["from", "to", "steps", "step"], "vary.head_angle": ["from", "to", "steps"],
    "vary.\"rider.mass\"": ["from", "to", "steps"], "vary.trail": ["from", "to"],
    "vary.lambda": ["from", "to", "steps"]}


BASES = [GRID + '[vary.head_angle]\nfrom = 64.0\nto = 80.0\nsteps = 2\n'
         '[speeds]\nfrom = 0.0\nto = 10.0\nstep = 0.5\n',
         'samples = 3\nseed = 1\n[vary."rider.mass"]\nfrom = 10.0\nto = 20.0\n',
         'task = "ride"\n' + GRID + '[ride]\nseconds = 1.0\nspeed = 4.0\n'
         'rider = "none"\ntrace = "trace.csv"\n',
         'task = "ride"\n' + GRID + '[ride]\nseconds = 1.0\nrider = "path"\n'
         'path = "path.csv"\npush = 10.0\npush_at = 0.5\n']
EXTRA_LINES = [f"[{section}]" for section in SECTION_KEYS if section] + ["", "[junk]"]


@st.composite
def spec_texts(draw):
    """A valid spec with a few lines changed (a value, a key, a section)."""
    lines = draw(st.sampled_from(BASES)).splitlines()
    for _ in range(draw(st.integers(0, 2))):
        k = draw(st.integers(0, len(lines) - 1))
        how = draw(st.sampled_from(["value", "near", "near", "key", "line", "delete"]))
        if how in ("value", "near") and "=" in lines[k]:
            new = draw(VALUES if how == "value" else NEAR)
            lines[k] = lines[k].split("=")[0] + "= " + _toml(new)
        elif how == "key":
            section = draw(st.sampled_from(list(SECTION_KEYS)))
            lines.insert(k, f"{draw(st.sampled_from(SECTION_KEYS[section]))} = "
                         f"{_toml(draw(VALUES))}")
        elif how == "line":
            lines.insert(k, draw(st.sampled_from(EXTRA_LINES)))
        elif len(lines) > 1:
            del lines[k]
    return "\n".join(lines) + "\n"


@given(spec_texts())
def test_any_sweep_file_is_a_spec_within_limits_or_refused_naming_file_and_key(text):
    path = WORK / "spec.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        spec = sweep_spec.load(path)
    except InputError as e:
        assert str(path) in str(e) and "\n" not in str(e), str(e)
        return
    assert 1 <= spec.count() <= sweep_spec.MAX_SWEEP_BICYCLES
    assert len(spec.speed_grid()) >= 2 and spec.speed_grid().max() <= spec.speeds[1] + 1e-9
    if spec.count() <= 1000:
        assert all(math.isfinite(v) for v in spec.points().ravel())


# --- the journal reader
JOURNALED = WORK / "journaled.toml"
JOURNALED.write_text(GRID)
SPEC = sweep_spec.load(JOURNALED)
HEADER = json.dumps({"spec": SPEC.digest, "count": SPEC.count(), "file": SPEC.file})
JSON = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-3, 3),
                              st.just(10 ** 30), st.floats(allow_nan=False), st.text(max_size=4),
                              st.sampled_from(["index", "weave_speed", "problem"])),
                    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(
                        st.sampled_from(["index", "weave_speed", "stable_at_top", "problem",
                                         "fell", "junk"]), inner, max_size=3)), max_leaves=8)
GOOD_ROWS = [json.dumps([r]) for r in runner.evaluate_chunk(SPEC, [0, 1], SPEC.points())]
ROW = st.fixed_dictionaries({"index": st.integers(-1, 2)}, optional={
    "weave_speed": st.one_of(st.none(), st.floats(0, 10), st.text(max_size=2)),
    "stable_at_top": st.one_of(st.booleans(), st.integers(0, 1)),
    "problem": st.one_of(st.text(max_size=5), st.none())})
LINES = st.one_of(st.sampled_from(GOOD_ROWS), st.sampled_from(GOOD_ROWS),
                  st.lists(ROW, max_size=3).map(json.dumps), JSON.map(json.dumps),
                  st.sampled_from(["", "[", "NaN", '[{"index": 0, "weave', "\x00", "[]"]),
                  st.just(HEADER))


@st.composite
def journal_lines(draw):
    """A journal's lines after its header: whole rows with now and then
    a line that no sweep writes."""
    lines = draw(st.lists(st.sampled_from(GOOD_ROWS), max_size=3))
    for _ in range(draw(st.integers(0, 2))):
        lines.insert(draw(st.integers(0, len(lines))), draw(LINES))
    return lines


@given(st.one_of(st.just(HEADER), st.just(HEADER), LINES), journal_lines(),
       st.booleans(), st.binary(max_size=8))
def test_any_journal_is_rows_of_this_spec_or_refused_naming_journal_and_line(
        head, lines, cut, junk):
    results = WORK / "r.csv"
    data = "\n".join([head] + lines).encode() + (b"" if cut else b"\n")
    runner.journal_path(results).write_bytes(data + (junk if cut else b""))
    try:
        rows = runner.read_journal(SPEC, results)
    except InputError as e:
        assert str(runner.journal_path(results)) in str(e) and "\n" not in str(e), str(e)
        if head == HEADER and ":" not in str(e).split(" ")[0]:
            assert "binary" in str(e) or "UTF" in str(e), str(e)   # else the line is named
        return
    assert all(0 <= i < SPEC.count() for i in rows)
    runner.write_results(SPEC, results, rows)      # what was read can be written


# --- corpus through the command
def _refused(run_cli, tmp_path, text, *naming, out="r.csv", extra=()):
    spec = tmp_path / "s.toml"
    spec.write_text(text)
    code, _, err = run_cli("sweep", spec, "--out", tmp_path / out, "--workers", "1",
                           "--no-progress", *extra)
    assert code == 2 and "Traceback" not in err, err
    for name in (str(spec), *naming):
        assert name in err, (name, err)
    assert not (tmp_path / out).exists() and not runner.journal_path(tmp_path / out).exists()
    return err


RIDE = 'task = "ride"\n' + GRID + "[ride]\nseconds = 1.0\n"


@pytest.mark.parametrize("ride, files, naming", [
    ('trace = "nope.csv"', {}, ["ride.trace", "nope.csv", "no such"]),
    ('trace = "t.csv"', {"t.csv": "time,steer_torque\n0,nan\n"}, ["ride.trace", "t.csv:2"]),
    ('trace = "t.csv"', {"t.csv": "when,steer\n0,1\n"}, ["ride.trace", "t.csv:1"]),
    ('trace = "t.csv"', {"t.csv": "time,steer_torque\n0,1,2\n"}, ["ride.trace", "t.csv:2"]),
    ('trace = "t.csv"', {"t.csv": "# set: physics.rate=-5\ntime\n0\n"}, ["ride.trace"]),
    ('trace = "."', {}, ["ride.trace", "folder"]),
    ('rider = "path"\npath = "nope.csv"', {}, ["ride.path", "nope.csv"]),
    ('rider = "path"\npath = "p.csv"', {"p.csv": "x,y\n0,0\n"}, ["ride.path", "p.csv"]),
    ('rider = "path"\npath = "p.csv"', {"p.csv": "x,y\n0,0\n1,nan\n"}, ["ride.path", "p.csv:3"]),
    ('rider = "path"\npath = "no_such_path"', {}, ["ride.path", "no_such_path"]),
])
def test_the_files_a_ride_names_are_checked_when_the_spec_loads(run_cli, tmp_path, ride,
                                                                 files, naming):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    err = _refused(run_cli, tmp_path, RIDE + ride + "\n", *naming)
    assert "(line " in err


@pytest.mark.parametrize("bicycle, text, naming", [
    ("nope.toml", None, "nope.toml"),
    ("b.toml", "[bicycle]\nw = 1.0\n", "b.toml"),
    ("b.toml", "\x00\x01binary", "b.toml"),
    ("b.txt", "w = nan\n", "b.txt"),
])
def test_the_bicycle_a_spec_names_is_checked(run_cli, tmp_path, bicycle, text, naming):
    if text is not None:
        (tmp_path / bicycle).write_text(text)
    _refused(run_cli, tmp_path, f'bicycle = "{bicycle}"\n' + GRID, "bicycle", naming)


@pytest.mark.parametrize("text, naming", [
    ("[vary.c]\nfrom = 0\nto = 1" + "0" * 400 + "\nsteps = 2\n", "vary.c.to"),
    ('description = "a\\u0000b"\n' + GRID, "description"),
    ('[vary."c\\u0000"]\nfrom = 0\nto = 0.1\nsteps = 2\n', "not a bicycle parameter"),
    ('[vary.c]\nfrom = "a"\nto = 0.1\nsteps = 2\n', "vary.c.from"),
    ("[vary.c]\nfrom = [0]\nto = 0.1\nsteps = 2\n", "vary.c.from"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2\nfrom = 1\n", "not valid TOML"),
    ("[vary.c]\n", "vary.c"),
    ("[vary]\n", "nothing to vary"),
    ("vary = 5\n", "vary"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 0\n", "vary.c.steps"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = -3\n", "vary.c.steps"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 1\n", "vary.c.steps"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nstep = 0.01\n", "steps"),
    ("[vary.c]\nfrom = nan\nto = 0.1\nsteps = 2\n", "vary.c.from"),
    (GRID + "[speeds]\nstep = 0.0\n", "speeds.step"),
    (GRID + "[speeds]\nstep = -0.1\n", "speeds.step"),
    (GRID + "[speeds]\nstep = nan\n", "speeds.step"),
    (GRID + "[speeds]\nfrom = 0\nto = 1\nstep = 5\n", "speeds.step"),
    (GRID + '[vary."bicycle.c"]\nfrom = 0\nto = 0.1\nsteps = 2\n', "the same parameter"),
    (GRID + "[ride]\nseconds = 2\n", "[ride]"),
    ('task = "ride"\n' + GRID + "[speeds]\nstep = 0.5\n", "[speeds]"),
    (RIDE + 'path = "lane_change"\n', "ride.path"),
    (RIDE + "push = 50\npush_at = 5\n", "ride.push_at"),
    ("[vary.c]\nfrom = -1.7e308\nto = 1.7e308\nsteps = 3\n", "c = -1.7e+308"),
])
def test_values_in_a_spec_are_refused_with_file_and_key(run_cli, tmp_path, text, naming):
    _refused(run_cli, tmp_path, text, naming)


@pytest.mark.parametrize("text, naming", [
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 1001\n[vary.w]\nfrom = 1\nto = 1.1\n"
     "steps = 1000\n", "1,001,000 bicycles"),
    ("samples = 5000000\n[vary.c]\nfrom = 0\nto = 0.1\n", "samples = 5,000,000"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 10000\n[speeds]\nfrom = 0\nto = 50\n"
     "step = 0.0001\n", "eigenvalue problems"),
    ('task = "ride"\n[ride]\nseconds = 3600\n[vary.c]\nfrom = 0\nto = 0.1\nsteps = 1000\n',
     "s of riding"),
])
def test_sizes_beyond_memory_and_time_are_refused_with_the_limit_and_why(
        run_cli, tmp_path, text, naming):
    err = _refused(run_cli, tmp_path, text, naming)
    assert "at most" in err and ("memory" in err or "hours" in err)


def test_the_readmes_ten_thousand_bicycle_sweep_stays_allowed(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 100\n"
                    "[vary.w]\nfrom = 1\nto = 1.1\nsteps = 100\n")
    assert sweep_spec.load(spec).count() == 10_000


@pytest.mark.parametrize("journal, naming", [
    (b"\x00\x01\x02\xff binary", "binary"),
    (b"", "empty"),
    (b'{"spec": "0000", "count": 2}\n', "another sweep"),
    (b"HEADER\n[{\"index\": 0, \"weave\n[{\"index\": 1}]\n", ":2"),
    (b"HEADER\n[{\"index\": 0, \"speed\": 1.0}]\n", ":2"),
    (b"HEADER\n[{\"index\": 9}]\n", ":2"),
    (b"HEADER\n{\"index\": 0}\n", ":2"),
    (b"HEADER\n[{\"index\": 0, \"weave_speed\": NaN}]\n", ":2"),
    (b"HEADER\n[{\"index\": 0, \"weave_speed\": \"fast\"}]\n", ":2"),
])
def test_a_journal_that_cannot_be_resumed_is_refused_and_kept(run_cli, tmp_path, journal,
                                                               naming):
    spec = tmp_path / "s.toml"
    spec.write_text(GRID)
    header = json.dumps({"spec": sweep_spec.load(spec).digest, "count": 2}).encode()
    out = tmp_path / "r.csv"
    path = runner.journal_path(out)
    path.write_bytes(journal.replace(b"HEADER", header))
    before = path.read_bytes()
    code, _, err = run_cli("sweep", spec, "--out", out, "--resume", "--workers", "1",
                           "--no-progress")
    assert code == 2 and "Traceback" not in err, err
    assert str(path) in err and naming in err, err
    assert path.read_bytes() == before and not out.exists()


def test_a_journal_cut_short_is_resumed_from_its_last_whole_line(run_cli, tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(GRID)
    header = json.dumps({"spec": sweep_spec.load(spec).digest, "count": 2})
    out = tmp_path / "r.csv"
    runner.journal_path(out).write_text(header + '\n[{"index": 0, "weave_sp')
    code, said, err = run_cli("sweep", spec, "--out", out, "--resume", "--workers", "1",
                              "--no-progress")
    assert code == 0, err
    assert len(runner.read_results(out)["c"]) == 2 and not runner.journal_path(out).exists()


def test_a_cell_that_fails_is_a_problem_row_and_the_sweep_goes_on(run_cli, tmp_path,
                                                                  monkeypatch):
    from bikesim.sweep import linear
    canonical = linear.canonical_matrices

    def fails_with_trail(bicycle):
        # fails the chunk's call for them all, then this bicycle's own
        if bicycle.c > 0.05:
            raise RuntimeError("the solver gave up")
        return canonical(bicycle)
    monkeypatch.setattr(linear, "canonical_matrices", fails_with_trail)
    spec, out = tmp_path / "s.toml", tmp_path / "r.csv"
    spec.write_text(GRID)
    code, said, err = run_cli("sweep", spec, "--out", out, "--workers", "1", "--no-progress")
    assert code == 0 and "Traceback" not in err, err
    rows = runner.read_results(out)
    assert rows["problem"][0] is None and rows["weave_speed"][0] is not None
    assert "the solver gave up" in rows["problem"][1] and rows["weave_speed"][1] is None
    assert "1 parameter sets" in said and not runner.journal_path(out).exists()


def test_a_sweep_that_fails_with_nothing_done_leaves_no_journal(tmp_path, monkeypatch,
                                                               run_cli):
    spec_file, out = tmp_path / "s.toml", tmp_path / "r.csv"
    spec_file.write_text(GRID)
    spec = sweep_spec.load(spec_file)
    monkeypatch.setattr(runner, "evaluate_chunk", lambda *a: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        runner.run(spec, out, workers=1)
    assert not runner.journal_path(out).exists()
    with pytest.raises(runner.SweepError, match="no Dask scheduler answered"):
        runner.run(spec, out, scheduler="tcp://127.0.0.1:9", connect_timeout=0.5)
    assert not runner.journal_path(out).exists()
    # and a journal that does block says exactly what to do
    runner.journal_path(out).write_text("{}\n")
    code, _, err = run_cli("sweep", spec_file, "--out", out, "--no-progress")
    assert code == 2 and "--resume" in err and f"delete {runner.journal_path(out)}" in err
