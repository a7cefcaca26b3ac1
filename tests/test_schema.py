"""One schema for every file a user writes: its reader names the file, the
key and the line, suggests the nearest key, refuses wrong types, huge
integers and control characters; the README's tables are the schemas'."""
import pathlib
import re
import tomllib

import pytest

from bikesim import schema
from bikesim.devices import profiles
from bikesim.loop import config
from bikesim.physics import bicycles
from bikesim.sweep import spec
from bikesim.world import course

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
SCHEMAS = {"bikesim.loop.config": config.SCHEMA, "bikesim.physics.bicycles": bicycles.SCHEMA,
           "bikesim.world.course": course.SCHEMA, "bikesim.sweep.spec": spec.SCHEMA,
           "bikesim.devices.profiles": profiles.SCHEMA}
HUGE = "9" * 400


def _readme_table(module):
    m = re.search(rf"<!-- schema {re.escape(module)}:SCHEMA[^>]*-->\n(.*?)\n<!-- /schema -->",
                  README, re.S)
    assert m, f"the README has no table for {module}"
    return m.group(1)


@pytest.mark.parametrize("module", SCHEMAS)
def test_the_readme_documents_every_key_and_only_those(module):
    table = _readme_table(module)
    documented = re.findall(r"^\| `([^`]+)` \|", table, re.M)
    assert documented == schema.documented_keys(SCHEMAS[module])
    assert table == schema.markdown(SCHEMAS[module]), \
        f"stale: paste python -m bikesim.schema {module}:SCHEMA into the README"


def test_the_schema_defaults_are_those_of_the_default_file():
    shipped = tomllib.loads(config.DEFAULT_FILE.read_text())
    for section, table in config.SCHEMA.items():
        for key, declared in table.keys.items():
            if section != "bicycle":
                assert shipped[section][key] == declared.default, f"{section}.{key}"


def test_key_lines_follow_tables_and_arrays_of_tables():
    text = ('a = 1\n[road]\nwidth = 3\n[[gates]]\nat = 1\n[[gates]]\n# c\nat = 2\n'
            '[vary."rider.mass"]\nfrom = 1\nb.c = 2\n')
    lines = schema.key_lines(text)
    assert lines[("a",)] == 1 and lines[("road", "width")] == 3
    assert lines[("gates", 0, "at")] == 5 and lines[("gates", 1, "at")] == 8
    assert lines[("vary", "rider.mass", "from")] == 10
    assert lines[("vary", "rider.mass", "b", "c")] == 11


GOOD_COURSE = '[road]\npath = "straight_30m"\n'
GOOD_SPEC = "[vary.c]\nfrom = 0\nto = 0.1\nsteps = 2\n"
GOOD_PROFILE = "[axes.steer_torque]\naxis = 0\nrange = 4.0\n"
BIKE = (ROOT / "config" / "bicycles" / "benchmark.toml").read_text()
READERS = {
    "course": (course.load, course.CourseError, GOOD_COURSE),
    "sweep": (spec.load, spec.SpecError, GOOD_SPEC),
    "profile": (profiles.load_profile, profiles.ProfileError, GOOD_PROFILE),
    "bicycle": (bicycles.load, bicycles.BicycleFileError, BIKE),
    "config": (lambda f: config.load([f]), config.ConfigError, "[run]\nrealtime = false\n"),
}
# (reader, text added to the good file (a top-level key before it, a table
# after it), what the message must say, line)
BROKEN = [
    ("course", "speeed = 5\n", ["unknown key 'speeed'", "did you mean speed?"], 1),
    ("course", "[scenery]\ntrees = 'many'\n", ["scenery.trees = 'many'", "expected a number"], 4),
    ("course", f"speed = {HUGE}\n", ["speed = a 400-digit integer", "out of range"], 1),
    ("course", 'description = "a\\u0000b"\n', ["description", "control characters"], 1),
    ("sweep", "[speeds]\nstpe = 1\n", ["unknown key speeds.stpe", "did you mean speeds.step?"], 6),
    ("sweep", f"seed = {HUGE}\n", ["seed = a 400-digit integer"], 1),
    ("sweep", "[vary.cc]\nfrom = 0\nto = 1\nsteps = 2\n", ["vary.cc", "did you mean c?"], 5),
    ("profile", "[axes.steer_angel]\naxis = 1\nrange = 1\n",
     ["axes.steer_angel: unknown input", "did you mean axes.steer_angle?"], 4),
    ("profile", 'name = "x\\u0000"\n', ["name = 'x\\x00'", "control characters"], 1),
    ("profile", f"[buttons]\npause = {HUGE}\n", ["buttons.pause = a 400-digit integer"], 5),
    ("bicycle", "[steer_stop]\ndampng = 1\n", ["did you mean steer_stop.damping?"], None),
    ("config", "[initial]\nlaen = 0.1\n", ["unknown key initial.laen",
                                            "did you mean initial.lean?"], 4),
    ("config", f"[log]\nrate = {HUGE}\n", ["log.rate = a 400-digit integer"], 4),
    ("config", "[modes]\nsteer = true\n", ["modes.steer = True", "expected one of"], 4),
    ("config", "[phyiscs]\nrate = 100\n", ["unknown section [phyiscs]",
                                            "did you mean [physics]?"], 3),
]


@pytest.mark.parametrize("reader, extra, saying, line", BROKEN,
                         ids=[f"{b[0]}-{b[2][0]}" for b in BROKEN])
def test_a_broken_file_is_refused_naming_file_key_and_line(tmp_path, reader, extra, saying,
                                                           line):
    load, error, good = READERS[reader]
    if reader == "bicycle":
        good = good[: good.index("[steer_stop]")]
    path = tmp_path / "broken.toml"
    path.write_text(good + extra if extra.startswith("[") else extra + good)
    with pytest.raises(error) as e:
        load(str(path))
    message = str(e.value)
    assert message.startswith(str(path)) and "\n" not in message, message
    for part in saying:
        assert part in message, message
    if line is not None:
        assert message.endswith(f"(line {line})"), message
    assert len(message) < 600, message


def test_a_missing_required_table_and_key_are_named(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("speed = 5\n")
    with pytest.raises(course.CourseError, match=r"missing table \[road\]"):
        course.load(path)
    path.write_text('[road]\nwidth = 3\n')
    with pytest.raises(course.CourseError, match=r"road.path: missing: expected a path name"):
        course.load(path)
    path.write_text("[bicycle]\nw = 1\n")
    with pytest.raises(bicycles.BicycleFileError, match=r"bicycle: missing c, lambda, g"):
        bicycles.load(str(path))


def test_a_toml_integer_beyond_python_s_limit_is_a_clear_error(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[initial]\nspeed = " + "9" * 5000 + "\n")
    with pytest.raises(config.ConfigError, match="not valid TOML"):
        config.load([path])


def test_overrides_are_values_checked_by_the_same_schema():
    cfg = config.load(overrides={"initial.lean": 0.3, "modes.steer": "angle"})
    assert cfg["initial"]["lean"] == 0.3 and cfg["modes"]["steer"] == "angle"
    assert config.load(sets=["initial.lean=0.2"], overrides={"initial.lean": 0.1}
                       )["initial"]["lean"] == 0.1
    with pytest.raises(config.ConfigError, match=r"^--set initial.lean: initial.lean = 3.0: "
                                                 r"expected a number <= 1.5 rad$"):
        config.load(overrides={"initial.lean": 3.0})
    with pytest.raises(config.ConfigError, match="did you mean initial.lean"):
        config.load(overrides={"initial.laen": 0.1})
    with pytest.raises(config.ConfigError, match="^--set speed: expected a key section.key"):
        config.load(overrides={"speed": 1.0})
    with pytest.raises(config.ConfigError, match=r"^--set log.rate and --set physics.rate: log.rate = 200 Hz"):
        config.load(overrides={"physics.rate": 100.0, "log.rate": 200.0})


def test_a_long_set_is_shortened_in_the_message():
    with pytest.raises(config.ConfigError) as e:
        config.load(sets=["initial.speed=" + HUGE])
    assert len(str(e.value)) < 200 and "400-digit" in str(e.value)
