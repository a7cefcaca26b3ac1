"""Where the files the program reads at run time live.

``assets/`` holds what the program loads that is not code and not meant to be
edited by a user (shaders, the window icon, textures); ``config/`` holds what a
user reads, copies and edits (the default configuration, bicycles, device
profiles, example traces). In a source checkout and an editable install both
are the top-level folders of the project; a wheel carries copies inside the
package as ``bikesim/_data/assets`` and ``bikesim/_data/config``
(``pyproject.toml`` maps them there). The generated equations of motion,
``generated_eom/``, travel the same way but as code: they are imported as
``bikesim._data.generated_eom`` everywhere (``bikesim/_data/__init__.py``
loads a checkout's folder under that name). This module imports nothing of
the project, so every layer may use it.
"""

from __future__ import annotations

import pathlib

_PACKAGE = pathlib.Path(__file__).resolve().parent


def _find(name: str) -> pathlib.Path:
    installed = _PACKAGE / "_data" / name
    if installed.is_dir():
        return installed
    checkout = _PACKAGE.parent
    if (checkout / "pyproject.toml").is_file() and (checkout / name).is_dir():
        return checkout / name
    raise FileNotFoundError(
        f"bikesim's {name}/ folder is missing (looked in {installed} and "
        f"{checkout / name}): reinstall bikesim")


ASSETS = _find("assets")
CONFIG = _find("config")


def asset(*parts: str) -> pathlib.Path:
    """A file under assets/, e.g. asset("shaders", "body.vert")."""
    return ASSETS.joinpath(*parts)


def config_file(*parts: str) -> pathlib.Path:
    """A file or folder under config/, e.g. config_file("bicycles")."""
    return CONFIG.joinpath(*parts)


def named(name_or_path, folder: pathlib.Path, suffix: str):
    """A file given by path, or a shipped one by name (folder/NAME.suffix):
    (path, None); (None, the shipped names) when there is no such name.
    Anything with a suffix, a slash or that exists is taken as a path."""
    p = pathlib.Path(name_or_path)
    if p.suffix or p.exists() or "/" in str(name_or_path):
        return p, None
    candidate = folder / f"{name_or_path}{suffix}"
    if candidate.exists():
        return candidate, None
    return None, sorted(q.stem for q in folder.glob(f"*{suffix}"))
