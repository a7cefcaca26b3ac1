"""Parameter sweeps (bikesim/sweep): the spec file, the linear task against
bikesim eig and the published speeds, results independent of the workers
(a Dask LocalCluster of two against the serial run), interruption and
--resume, CSV and Parquet, the ride task, the map, and mistakes named."""

import math
import re

import numpy as np
import pytest
from conftest import load_reference

from bikesim.cli import main
from bikesim.sweep import runner
from bikesim.sweep import spec as sweep_spec

REF = load_reference("benchmark_linear.json")

SMALL = """
bicycle = "benchmark"
task = "linear"
[vary.c]
from = 0.0
to = 0.12
steps = {c}
[vary.head_angle]
from = 64.0
to = 80.0
steps = {h}
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_grids_combine_in_order_and_head_angle_is_ninety_minus_lambda(tmp_path):
    spec = sweep_spec.load(write(tmp_path, SMALL.format(c=3, h=2)))
    pts = spec.points()
    assert spec.count() == 6 and spec.names == ["c", "head_angle"]
    np.testing.assert_allclose(pts[:, 0], [0, 0, 0.06, 0.06, 0.12, 0.12])   # slowest
    np.testing.assert_allclose(pts[:, 1], [64, 80] * 3)
    p = sweep_spec.with_values(spec.base(), spec.names, pts[1])
    assert p.bicycle.c == 0.0
    assert p.bicycle.lam == pytest.approx(math.radians(10.0), abs=1e-15)
    # and back: the benchmark's pi/10 is a head angle of 72 degrees
    assert 90.0 - math.degrees(math.pi / 10) == pytest.approx(72.0, abs=1e-12)


def test_random_samples_are_reproducible_and_within_their_ranges(tmp_path):
    text = ("samples = 500\nseed = 4\n[vary.mB]\nfrom = 60.0\nto = 100.0\n"
            "[vary.\"rider.mass\"]\nfrom = 10.0\nto = 25.0\n")
    a = sweep_spec.load(write(tmp_path, text)).points()
    b = sweep_spec.load(write(tmp_path, text, "t.toml")).points()
    c = sweep_spec.load(write(tmp_path, text.replace("seed = 4", "seed = 5"), "u.toml")).points()
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.shape == (500, 2) and a[:, 0].min() >= 60 and a[:, 0].max() <= 100
    spec = sweep_spec.load(write(tmp_path, text))
    p = sweep_spec.with_values(spec.base(), spec.names, a[0])
    assert p.rider.mass == a[0, 1] and p.bicycle.mB == a[0, 0]


def test_a_row_agrees_with_bikesim_eig_and_the_published_speeds(tmp_path, capsys):
    spec = sweep_spec.load("trail_vs_head_angle")
    pts = spec.points()
    i = int(np.argmin(np.abs(pts[:, 0] - 0.08) + np.abs(pts[:, 1] - 72.0)))   # the benchmark
    assert pts[i, 0] == pytest.approx(0.08) and pts[i, 1] == pytest.approx(72.0)
    row = runner.evaluate_chunk(spec, [i], pts[[i]])[0]
    assert main(["eig", "--speeds", "0:10:0.1"]) == 0
    printed = capsys.readouterr().out
    eig = {label: float(re.search(label + r"[^:]*:\s+([0-9.]+) m/s", printed).group(1))
           for label in ("weave speed", "capsize speed")}
    assert row["weave_speed"] == pytest.approx(eig["weave speed"], abs=1e-9)
    assert row["capsize_speed"] == pytest.approx(eig["capsize speed"], abs=1e-9)
    pub = REF["critical_speeds"]["published"]
    assert abs(row["weave_speed"] - pub["weave_speed_vw"]["value"]) < 1e-8
    assert abs(row["capsize_speed"] - pub["capsize_speed_vc"]["value"]) < 1e-8
    # the self-stable band is the one between them, as eig reports it
    assert row["self_stable_min"] == pytest.approx(row["weave_speed"], abs=1e-9)
    assert row["self_stable_max"] == pytest.approx(row["capsize_speed"], abs=1e-9)
    assert "self-stable (every eigenvalue decays) on the speeds swept: 4.3 to 6 m/s" in printed
    assert row["stable_at_top"] is False


def test_no_trail_is_never_self_stable_and_a_long_trail_runs_past_the_range():
    spec = sweep_spec.load("trail_vs_head_angle")
    pts = spec.points()
    no_trail = int(np.argmin(np.abs(pts[:, 0] + 0.05) + np.abs(pts[:, 1] - 72.0)))
    long_trail = int(np.argmin(np.abs(pts[:, 0] - 0.25) + np.abs(pts[:, 1] - 75.0)))
    a, b = runner.evaluate_chunk(spec, [no_trail, long_trail], pts[[no_trail, long_trail]])
    assert a["self_stable_min"] is None and a["self_stable_max"] is None
    assert b["stable_at_top"] is True and b["self_stable_max"] == 10.0


def test_results_are_the_same_on_a_local_cluster_of_two_and_with_processes(tmp_path):
    spec = sweep_spec.load(write(tmp_path, SMALL.format(c=7, h=5)))
    serial = tmp_path / "serial.csv"
    runner.run(spec, serial, workers=1)
    for backend in ("dask", "processes"):
        out = tmp_path / f"{backend}.csv"
        result = runner.run(spec, out, workers=2, backend=backend)
        assert result["backend"] == backend and result["workers"] == 2
        assert out.read_bytes() == serial.read_bytes(), backend
    assert not runner.journal_path(serial).exists()


def test_an_interrupted_sweep_keeps_what_it_finished_and_resume_goes_on(tmp_path):
    spec = sweep_spec.load(write(tmp_path, SMALL.format(c=8, h=5)))
    full = tmp_path / "full.csv"
    runner.run(spec, full, workers=1)
    out = tmp_path / "cut.csv"

    def stop_after_two_chunks(done, total, wall):
        if done >= 2 * runner.chunk_size(spec, 1):
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        runner.run(spec, out, workers=1, progress=stop_after_two_chunks)
    kept = runner.read_results(out)
    assert len(kept["c"]) == 2 * runner.chunk_size(spec, 1) < spec.count()
    assert runner.journal_path(out).exists()
    result = runner.run(spec, out, workers=1, resume=True)
    assert result["rows"] == spec.count()
    assert out.read_bytes() == full.read_bytes()
    assert not runner.journal_path(out).exists()
    # a journal of another spec is not resumed
    other = sweep_spec.load(write(tmp_path, SMALL.format(c=8, h=6), "other.toml"))
    with pytest.raises(KeyboardInterrupt):
        runner.run(spec, out, workers=1, progress=stop_after_two_chunks)
    with pytest.raises(runner.SweepError, match="another sweep"):
        runner.run(other, out, workers=1, resume=True)


def test_parquet_holds_the_csvs_numbers(tmp_path):
    spec = sweep_spec.load(write(tmp_path, SMALL.format(c=3, h=3)))
    runner.run(spec, tmp_path / "r.csv", workers=1)
    runner.run(spec, tmp_path / "r.parquet", workers=1)
    a, b = runner.read_results(tmp_path / "r.csv"), runner.read_results(tmp_path / "r.parquet")
    assert list(a) == list(b) == ["c", "head_angle", "weave_speed", "capsize_speed",
                                  "self_stable_min", "self_stable_max", "stable_at_top",
                                  "problem"]
    for col in a:
        assert a[col] == b[col], col


RIDE = """
bicycle = "benchmark"
task = "ride"
[vary.c]
from = 0.08
to = 0.08
steps = 1
[ride]
seconds = 6.0
speed = {speed}
rider = "{rider}"
push = 60.0
push_at = 1.0
"""


def test_the_ride_task_falls_below_the_weave_speed_hands_off_and_not_with_a_rider(tmp_path):
    rows = {}
    for speed, rider in ((2.0, "none"), (2.0, "balance"), (5.0, "none")):
        spec = sweep_spec.load(write(tmp_path, RIDE.format(speed=speed, rider=rider),
                                     f"{rider}{speed}.toml"))
        rows[speed, rider] = runner.evaluate_chunk(spec, [0], spec.points())[0]
    fallen = rows[2.0, "none"]
    assert fallen["fell"] and 1.0 < fallen["fall_time"] < 6.0 and fallen["fall_reason"]
    held = rows[2.0, "balance"]
    assert not held["fell"] and held["max_lean"] < math.radians(10)
    assert held["distance"] == pytest.approx(12.0, rel=0.02)
    stable = rows[5.0, "none"]                  # self-stable: recovers by itself
    assert not stable["fell"] and stable["max_lean"] < math.radians(10)
    assert held["rms_path_error"] is None


def test_the_command_writes_results_and_a_map(tmp_path, capsys):
    spec = write(tmp_path, SMALL.format(c=9, h=7))
    out, png = tmp_path / "r.csv", tmp_path / "map.png"
    assert main(["sweep", str(spec), "--out", str(out), "--plot", str(png),
                 "--workers", "1", "--no-progress"]) == 0
    said = capsys.readouterr().out
    assert "63 rows" in said and "self-stable somewhere" in said
    import pygame
    img = pygame.image.load(str(png))
    assert img.get_width() > 500
    px = pygame.surfarray.array3d(img).reshape(-1, 3)
    assert (np.abs(px.astype(int) - 0xbb).max(axis=1) < 3).any()       # never self-stable
    assert ((px[:, 0] < 120) & (px[:, 2] > 100) & (px[:, 1] > 60)).any()   # the colour map


@pytest.mark.parametrize("text, naming", [
    ("task = \"eigen\"\n[vary.c]\nfrom = 0\nto = 1\nsteps = 2\n", "task"),
    ("[vary.trail]\nfrom = 0\nto = 1\nsteps = 2\n", "vary.trail"),
    ("[vary.c]\nfrom = 0.1\nto = 0.0\nsteps = 2\n", "vary.c"),
    ("[vary.c]\nfrom = 0\nto = 0.1\n", "needs steps"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2.5\n", "vary.c.steps"),
    ("[vary.mB]\nfrom = -5\nto = 80\nsteps = 2\n", "mB"),
    ("samples = 10\n[vary.c]\nfrom = 0\nto = 0.1\nsteps = 3\n", "vary.c.steps"),
    ("[speeds]\nfrom = 5\nto = 1\n[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2\n", "speeds"),
    ("task = \"ride\"\n[ride]\nrider = \"path\"\n[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2\n",
     "ride.path"),
    ("[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2\n[vary.head_angle]\nfrom = 60\nto = 70\n"
     "steps = 2\n[vary.lambda]\nfrom = 0.2\nto = 0.3\nsteps = 2\n", "not both"),
    ("bicycle = \"no_such\"\n[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2\n", "no_such"),
    ("[vary.c]\nfrom = 0\n to = [1]\nsteps = 2\n", "vary.c.to"),
])
def test_mistakes_in_a_spec_are_named(tmp_path, capsys, text, naming):
    spec = write(tmp_path, text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    assert str(spec) in err and naming in err and "Traceback" not in err
    assert not (tmp_path / "r.csv").exists()


def test_the_commands_own_mistakes_are_named(tmp_path, capsys):
    three = write(tmp_path, SMALL.format(c=2, h=2) + "[vary.mB]\nfrom = 70\nto = 90\nsteps = 2\n")
    out = tmp_path / "r.csv"
    assert main(["sweep", str(three), "--out", str(out), "--plot", str(tmp_path / "m.png")]) == 2
    assert "two varied parameters" in capsys.readouterr().err
    assert main(["sweep", str(three), "--out", str(tmp_path / "r.txt")]) == 2
    assert "r.txt" in capsys.readouterr().err
    assert main(["sweep", str(three), "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "--resume: no" in err and "journal" in err
    runner.journal_path(out).write_text("{}\n")
    assert main(["sweep", str(three), "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["sweep", "no_such_sweep", "--out", str(out)]) == 2
    assert "trail_vs_head_angle" in capsys.readouterr().err


def test_ctrl_c_at_a_terminal_keeps_the_rows_quietly_and_resume_finishes(tmp_path):
    """Ctrl-C reaches the whole process group, workers included: the
    command keeps what finished, exits 130 without a traceback from any
    process, and --resume writes what an uninterrupted sweep writes."""
    import os
    import signal
    import subprocess
    import sys
    import time
    spec = write(tmp_path, SMALL.format(c=40, h=25))       # 1,000 bicycles
    out = tmp_path / "r.csv"
    cmd = [sys.executable, "-m", "bikesim", "sweep", str(spec), "--out", str(out),
           "--workers", "2", "--no-progress"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    journal = runner.journal_path(out)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (
            journal.exists() and journal.read_text().count("\n") >= 3):
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted (Ctrl-C)" in stdout
    kept = len(runner.read_results(out)["c"])
    assert 0 < kept < 1000
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{1000 - kept:,} of them now" in r.stdout
    whole = tmp_path / "whole.csv"
    runner.run(sweep_spec.load(spec), whole, workers=1)
    assert out.read_bytes() == whole.read_bytes()


def test_a_sweep_runs_on_an_existing_dask_cluster_by_its_address(tmp_path, capsys):
    from dask.distributed import LocalCluster
    spec = write(tmp_path, SMALL.format(c=5, h=4))
    out, serial = tmp_path / "r.csv", tmp_path / "serial.csv"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        assert main(["sweep", str(spec), "--out", str(out), "--no-progress",
                     "--scheduler", cluster.scheduler_address]) == 0
    said = capsys.readouterr().out
    assert f"on {cluster.scheduler_address}" in said and "dask" in said
    runner.run(sweep_spec.load(spec), serial, workers=1)
    assert out.read_bytes() == serial.read_bytes()
    with pytest.raises(runner.SweepError, match="no Dask scheduler answered"):
        runner.run(sweep_spec.load(spec), out, scheduler="tcp://127.0.0.1:9",
                   connect_timeout=1.0)


def test_worker_processes_get_one_library_thread_each_unless_the_user_chose(monkeypatch):
    import os
    for name in runner.ONE_THREAD:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")           # the user's own
    with runner._one_library_thread_each():
        assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
        assert os.environ["MKL_NUM_THREADS"] == "1"
        assert os.environ["OMP_NUM_THREADS"] == "3"
    assert "OPENBLAS_NUM_THREADS" not in os.environ and "MKL_NUM_THREADS" not in os.environ
    assert os.environ["OMP_NUM_THREADS"] == "3"


def test_the_shipped_ride_sweep_loses_the_light_rider_without_trail_and_not_the_heavy_one():
    spec = sweep_spec.load("push_recovery")
    assert spec.task == "ride" and spec.count() == 66
    points = spec.points()
    names = spec.names
    corners = [int(np.flatnonzero((points[:, names.index("c")] == c)
                                  & (points[:, names.index("mB")] == m))[0])
               for c, m in ((0.0, 60.0), (0.2, 110.0))]
    light, heavy = runner.evaluate_chunk(spec, corners, points[corners])
    assert light["fell"] and "wheel" in light["fall_reason"] and 2.0 < light["fall_time"] < 4.0
    assert not heavy["fell"] and heavy["max_lean"] < light["max_lean"]
