"""The README matches the program: every command line it shows parses,
every option it names exists on its command, and each command runs (with
--help where it needs a screen, a device or minutes)."""
import pathlib
import re
import shlex

import pytest

from bikesim.cli import build_parser

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()

# the README's placeholders, and what stands in for them here
PLACEHOLDERS = {"TRACE": "config/traces/coast_push.csv", "LOG": "log.csv",
                "LOG.npz": "log.npz", "PNG": "snap.png", "NAME": "self_stability",
                "V": "5", "DIR": "frames", "FILE": "clip.gif", "SECONDS": "1",
                "RIDE.csv": "ride.csv", "LOG2.csv": "log2.csv", "SPEC.toml":
                "sweep.toml", "RESULTS": "results.csv",
                "FILE.json": "score.json", "FILE.png": "plot.png"}
# placeholders that depend on the option before them
AFTER = {("--path", "FILE"): "config/paths/lane_change.csv",
         ("--course", "NAME"): "lane_change", ("--bike", "FILE"): "config/bicycles/city.toml"}
# commands that need a screen, a device, a cluster or minutes: --help only
# (the shipped ride sweep: 46 s here with an empty cache, its block loop's
# compile; test_sweep rides two of its bicycles, test_lockstep the loop)
HELP_ONLY = re.compile(r"--window|--device|--imu|--watch|--scheduler|^bench|^calibrate"
                       r"|^devices|^replay|^ride(?!.*--headless)|^sweep push_recovery")


def _commands():
    found = []
    for m in re.finditer(r"`((?:\.venv/bin/)?bikesim [^`]+)`", README):
        found.append(m.group(1))
    for block in re.findall(r"```\w*\n(.*?)```", README, re.S) + re.findall(
            r"\n\n((?:    .*\n)+)", README):
        for line in block.splitlines():
            m = re.search(r"(?:\.venv/bin/)?bikesim (?!\.)[a-z].*", line)
            if m and "pip install" not in line:
                found.append(m.group(0).split(" && ")[0])
    commands = []
    for text in found:
        text = text.replace(".venv/bin/", "").replace("[", "").replace("]", "")
        raw = shlex.split(text)[1:]
        tokens = [AFTER.get((a, t), PLACEHOLDERS.get(t, t))
                  for a, t in zip([""] + raw, raw)]
        if tokens and re.fullmatch(r"[a-z]+", tokens[0]):
            commands.append(tokens)
    return commands


COMMANDS = _commands()
# a command that another one extends (the same words, then more options)
# runs as part of it: each is parsed, the longest run
RUNS = [c for c in COMMANDS if not any(len(o) > len(c) and o[:len(c)] == c for o in COMMANDS)]


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices


def test_the_readme_shows_commands():
    assert len(COMMANDS) >= 15


@pytest.mark.parametrize("tokens", COMMANDS, ids=" ".join)
def test_each_command_line_in_the_readme_parses(tokens):
    assert tokens[0] in _subparsers(), f"bikesim {tokens[0]}: no such command"
    build_parser().parse_args(tokens)        # exits 2 on an unknown option


def test_every_option_in_the_command_table_exists():
    subs = _subparsers()
    table = README[README.index("| command |"):].split("\n\n")[0]
    for row in table.splitlines()[2:]:
        command = re.search(r"`bikesim (\w+)", row).group(1)
        known = set(subs[command]._option_string_actions)
        for option in re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", row):
            assert option in known, f"bikesim {command} has no {option}"


def test_every_command_that_loads_a_model_takes_config_set_and_bike():
    for name, sub in _subparsers().items():
        # sweep: its bicycle and task come from its spec file
        if name in ("devices", "calibrate", "bench", "replay", "sweep"):
            continue
        for option in ("--config", "--set", "--bike", "--strict"):
            assert option in sub._option_string_actions, f"{name} lacks {option}"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme")
    (d / "config").symlink_to(ROOT / "config")
    (d / "frames").mkdir()
    # what a window ride (--help only here) would have recorded
    (d / "ride.csv").write_text((ROOT / "config" / "traces" / "coast_push.csv").read_text())
    # the shipped sweep on a coarser grid: 6 x 7 bicycles, not 61 x 71
    # (the whole map, minutes on two cores, is one more of the same; its
    # file and rows are checked in test_sweep.py)
    spec = (ROOT / "config" / "sweeps" / "trail_vs_head_angle.toml").read_text()
    coarse = spec.replace("steps = 61", "steps = 6").replace("steps = 71", "steps = 7")
    assert "steps = 6\n" in coarse and "steps = 7\n" in coarse
    (d / "sweep.toml").write_text(coarse)
    return d


@pytest.mark.parametrize("tokens", RUNS, ids=" ".join)
def test_each_command_in_the_readme_runs(tokens, workdir, run_cli, monkeypatch):
    text = " ".join(tokens)
    args = tokens + ["--help"] if HELP_ONLY.search(text) else list(tokens)
    if tokens[0] == "ride" and "--help" not in args:
        args += ["--fast", "--seconds", "2"]
    for name, value in (("SDL_AUDIODRIVER", "dummy"), ("PYGAME_HIDE_SUPPORT_PROMPT", "1"),
                        ("MPLBACKEND", "Agg")):
        monkeypatch.setenv(name, value)
    monkeypatch.chdir(workdir)
    code, out, err = run_cli(*args)
    # 0 done; 1 a run that stopped early as documented (a fall)
    assert code in (0, 1), f"bikesim {' '.join(args)}:\n{out}\n{err}"
    assert "Traceback" not in err
