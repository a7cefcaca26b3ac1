"""The layout keeps its architecture: layers import only downward, the
physics and the loop know nothing of pygame or OpenGL, and the run-time
files are found from a checkout, an editable install and a wheel alike."""
import ast
import os
import pathlib
import subprocess
import sys
import sysconfig

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "bikesim"

# rank of each layer: a module may import its own package and lower ranks
# (equal ranks only without a cycle between the packages)
RANKS = {
    "generated_eom": 0, "_data": 0, "resources": 0, "files": 0, "jitcache": 0,
    "errors": 0, "userdirs": 0, "schema": 0,
    "physics": 1, "loop": 2, "world": 3, "rider": 3,
    # ride: the ride controller, beside the devices it drives and below
    # render, so that nothing in it can draw
    "render": 4, "teach": 4, "devices": 4, "ride": 4,
    "gym": 5, "sweep": 5, "bench": 6, "cli": 6, "__main__": 6,
}


def _unit(module: str) -> str | None:
    """The layer a dotted module name belongs to (None: the package face)."""
    parts = module.split(".")
    if parts[0] == "generated_eom" or parts[:3] == ["bikesim", "_data", "generated_eom"]:
        return "generated_eom"
    if parts[0] != "bikesim" or len(parts) == 1:
        return None
    return parts[1]


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        yield name, path


def _imports(path):
    """Every bikesim/generated_eom module imported anywhere in the file
    (function-level imports too: they are dependencies all the same)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found |= {f"{node.module}.{a.name}" for a in node.names}
    return {m for m in found if m.split(".")[0] in ("bikesim", "generated_eom")}


def test_every_module_belongs_to_a_known_layer():
    units = {_unit(name) for name, _ in _modules()} - {None}
    assert units <= set(RANKS), f"new package(s) without a layer: {units - set(RANKS)}"


def test_no_module_imports_a_layer_above_its_own():
    wrong = []
    for name, path in _modules():
        unit = _unit(name)
        if unit is None:
            continue
        for imported in _imports(path):
            other = _unit(imported)
            if other is None or other == unit or other not in RANKS:
                continue
            if RANKS[other] > RANKS[unit]:
                wrong.append(f"{name} imports {imported}")
    assert not wrong, "imports upward:\n" + "\n".join(wrong)


def test_no_import_cycle_between_packages():
    edges = {}
    for name, path in _modules():
        unit = _unit(name)
        for imported in _imports(path):
            other = _unit(imported)
            if unit and other and other != unit and other in RANKS:
                edges.setdefault(unit, set()).add(other)

    def reaches(a, b, seen=()):
        return any(n == b or (n not in seen and reaches(n, b, seen + (n,)))
                   for n in edges.get(a, ()))
    cycles = sorted(f"{a} <-> {b}" for a in edges for b in edges[a] if reaches(b, a))
    assert not cycles, cycles


@pytest.mark.parametrize("module", ["resources", "files", "jitcache", "errors", "userdirs",
                                    "_data/__init__"])
def test_the_base_modules_import_nothing_of_the_project(module):
    assert _imports(PACKAGE / f"{module}.py") == set()


def test_the_schema_imports_only_the_files_and_errors_modules():
    imported = {m.split(".")[1] for m in _imports(PACKAGE / "schema.py")}
    assert imported == {"files", "errors"}


def test_physics_and_loop_load_without_pygame_moderngl_or_glm():
    mods = [name for name, _ in _modules()
            if _unit(name) in ("physics", "loop", "resources")]
    code = ("import sys\n" + "".join(f"import {m}\n" for m in mods)
            + "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
              "('pygame', 'moderngl', 'glm', 'pyglm', 'glcontext'))\n"
              "print(','.join(bad))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True,
                       text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    assert len(mods) >= 15 and r.stdout.strip() == ""


def test_the_package_face_loads_lazily():
    code = ("import sys, bikesim\nassert 'numba' not in sys.modules\n"
            "from bikesim import Model, Inputs, Engine\n"
            "print(Model.__module__, Engine.__module__)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True,
                       text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["bikesim.physics.model", "bikesim.loop.engine"]


def test_run_time_files_are_found_in_the_checkout():
    from bikesim import resources
    assert resources.ASSETS == ROOT / "assets"
    assert resources.CONFIG == ROOT / "config"
    for name in ("body", "flat", "ground", "hud", "sky"):
        assert resources.asset("shaders", f"{name}.vert").is_file()
    assert resources.config_file("default.toml").is_file()


def test_the_committed_icon_is_what_the_script_draws():
    import pygame

    from bikesim.render import icon
    surface = pygame.image.load(str(ROOT / "assets" / "icon.png"))
    rgba = np.frombuffer(pygame.image.tobytes(surface, "RGBA"), np.uint8)
    expected = icon.draw()
    assert surface.get_size() == expected.shape[:2]
    assert np.array_equal(rgba.reshape(expected.shape), expected), \
        "assets/icon.png is stale: run python -m bikesim.render.icon"
    # a bicycle on a tile: transparent corners, opaque centre, light strokes
    assert expected[0, 0, 3] == 0 and expected[32, 32, 3] == 255
    assert (expected[..., :3].min(axis=2) > 230).sum() > 200


def _python(venv):
    return venv / ("Scripts" if os.name == "nt" else "bin") / "python"


def _venv_with_our_dependencies(path):
    """A fresh virtual environment that sees this one's third-party packages
    (numpy, numba, pygame, moderngl...) but not bikesim."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(path)],
                   check=True, timeout=120)
    py = _python(path)
    purelib = subprocess.run([str(py), "-c", "import sysconfig; print("
                              "sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    pathlib.Path(purelib, "_bikesim_test_dependencies.pth").write_text(
        "\n".join(sorted(deps)) + "\n")
    return py


def _clean_env():
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "VIRTUAL_ENV")}
    env.update(PYGAME_HIDE_SUPPORT_PROMPT="1", SDL_AUDIODRIVER="dummy")
    return env


def _check_png(path, size):
    from PIL import Image
    img = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    assert img.shape == (size[1], size[0], 3)
    # sky above, ground and bicycle below: far from one flat colour
    assert img.std() > 20 and abs(img[:10].mean() - img[-10:].mean()) > 10


def test_a_wheel_installed_in_a_fresh_venv_renders_a_snapshot(tmp_path):
    wheels = tmp_path / "wheels"
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                        "-w", str(wheels), str(ROOT)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    (wheel,) = wheels.glob("bikesim-*.whl")
    import zipfile
    names = set(zipfile.ZipFile(wheel).namelist())
    for path in PACKAGE.rglob("*.py"):
        assert path.relative_to(ROOT).as_posix() in names, f"{path} not in the wheel"
    for folder, inside in (("assets", "bikesim/_data/assets"),
                           ("config", "bikesim/_data/config")):
        for path in (ROOT / folder).rglob("*"):
            if path.is_file():
                rel = path.relative_to(ROOT / folder).as_posix()
                assert f"{inside}/{rel}" in names, f"{path} not in the wheel"
    # the equations travel inside the package: no top-level generated_eom
    assert not [n for n in names if n.split("/")[0] == "generated_eom"]
    for path in (ROOT / "generated_eom").glob("*.py"):
        assert f"bikesim/_data/generated_eom/{path.name}" in names, f"{path} not in the wheel"

    py = _venv_with_our_dependencies(tmp_path / "venv")
    # no PYTHONPATH: a checkout on it (with its bikesim.egg-info) reads to
    # pip as bikesim installed already, and it would skip the wheel;
    # --force-reinstall: the venv sees this one's packages, where pip may
    # find a bikesim of the same version (an editable install) and skip ours
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install",
                        "-q", "--no-deps", "--no-index", "--force-reinstall", str(wheel)],
                       capture_output=True, text=True, timeout=600, env=_clean_env())
    assert r.returncode == 0, r.stdout + r.stderr
    where = subprocess.run(
        [str(py), "-c", "import bikesim, bikesim.resources as r; "
         "print(bikesim.__file__); print(r.ASSETS); print(r.CONFIG)"],
        capture_output=True, text=True, cwd=tmp_path, env=_clean_env(), timeout=120)
    assert where.returncode == 0, where.stderr
    for line in where.stdout.split():
        assert pathlib.Path(line).is_relative_to(tmp_path / "venv"), line
    bikesim_cmd = py.parent / "bikesim"
    # the suite's one cold compile: the fresh install has no cache yet, so
    # its first command compiles (said once, timed) and says where it keeps
    # it; the next commands load it without compiling
    # (minutes on a busy machine: the bound is only against a hang)
    first = subprocess.run([str(bikesim_cmd), "info"], capture_output=True, text=True,
                           cwd=tmp_path, env=_clean_env(), timeout=1800)
    assert first.returncode == 0, first.stdout + first.stderr
    assert first.stderr.count("compiling the model") == 1
    assert "done in" in first.stderr
    assert "compiled the rest now" in first.stdout
    folder = first.stdout.split("numba cache: ")[1].split()[0]
    assert pathlib.Path(folder).is_relative_to(tmp_path / "venv"), folder
    second = subprocess.run([str(bikesim_cmd), "ride", "--headless", "--fast", "--seconds",
                             "1"], capture_output=True, text=True, cwd=tmp_path,
                            env=_clean_env(), timeout=600)
    assert second.returncode == 0, second.stdout + second.stderr
    assert "compiling" not in second.stderr
    out = tmp_path / "wheel.png"
    r = subprocess.run([str(bikesim_cmd), "snapshot", "--out", str(out),
                        "--size", "320x180", "--set", "initial.lean=0.2"],
                       capture_output=True, text=True, cwd=tmp_path,
                       env=_clean_env(), timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "compiling" not in r.stderr
    _check_png(out, (320, 180))
    third = subprocess.run([str(bikesim_cmd), "info"], capture_output=True, text=True,
                           cwd=tmp_path, env=_clean_env(), timeout=600)
    assert "were cached and current: loaded without compiling" in third.stdout
    # a second process loads the whole model from the wheel's numba cache,
    # and jitcache stamped the equations' folder inside the package
    loaded = subprocess.run(
        [str(py), "-c", "import importlib.util, sysconfig\n"
         "from bikesim.physics import jit\n"
         "import bikesim._data.generated_eom.whipple as w\n"
         "r = jit.cache_report()\n"
         "print(importlib.util.find_spec('generated_eom') is None, len(r['cached']) == r['total'])\n"
         "print(w.__file__); print(r['folder']); print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, cwd=tmp_path, env=_clean_env(), timeout=300)
    assert loaded.returncode == 0, loaded.stderr
    flags, eom, folder, purelib = loaded.stdout.split("\n")[:4]
    assert flags == "True True", loaded.stdout
    assert not (pathlib.Path(purelib) / "generated_eom").exists()
    assert pathlib.Path(eom) == pathlib.Path(purelib, "bikesim", "_data", "generated_eom",
                                             "whipple.py")
    assert pathlib.Path(folder).is_relative_to(pathlib.Path(purelib, "bikesim"))
    assert (pathlib.Path(eom).parent / "__pycache__" / "bikesim-sources.sha1").is_file()


def test_a_source_checkout_without_install_renders_a_snapshot(tmp_path):
    py = _venv_with_our_dependencies(tmp_path / "venv")
    env = dict(_clean_env(), PYTHONPATH=str(ROOT))
    out = tmp_path / "checkout.png"
    r = subprocess.run([str(py), "-m", "bikesim", "snapshot", "--out", str(out),
                        "--size", "320x180"], capture_output=True, text=True,
                       cwd=tmp_path, env=env, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    _check_png(out, (320, 180))


def _same(a, b):
    if isinstance(a, tuple):
        return type(a) is type(b) and all(_same(x, y) for x, y in zip(a, b))
    return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


def test_scratch_made_in_python_is_the_compiled_makers():
    # Python's callers take new_work (no compile at a cold start's outset);
    # numba's loops take make_work: the same arrays, of the same types
    import types

    from numba import typeof

    from bikesim.physics import layout, terrain_layout
    for plain, compiled in ((layout.new_work, layout.make_work),
                            (terrain_layout.new_terrain_work, terrain_layout.make_terrain_work)):
        assert isinstance(plain, types.FunctionType)
        called = [plain.__globals__[n] for n in plain.__code__.co_names
                  if n in plain.__globals__]
        assert not any(hasattr(f, "py_func") for f in called)     # no dispatcher
        made, made_compiled = plain(), compiled()
        assert typeof(made) == typeof(made_compiled)
        assert _same(made, made_compiled)
