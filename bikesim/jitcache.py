"""Where numba keeps the compiled model, chosen before anything compiles.

numba caches each compiled function (``cache=True``) in the ``__pycache__``
folder beside its source, or, when that cannot be written (a read-only
install), in the user's cache folder (``~/.cache/numba``). When neither can
be written (a read-only home as well) numba refuses to load the model at
all ("cannot cache function ...: no locator available"). ``choose()`` sees
that coming and points numba at a writable temporary folder instead (a
``NUMBA_CACHE_DIR`` the user set always wins). It must run before the first
``@njit(cache=True)`` decorator: ``bikesim.physics`` and ``generated_eom``
call it when they load. Imports nothing of the project.
"""

from __future__ import annotations

import os
import pathlib
import tempfile

_PACKAGE = pathlib.Path(__file__).resolve().parent
# the folders whose modules hold cached numba functions
SOURCE_DIRS = (_PACKAGE / "physics", _PACKAGE / "loop", _PACKAGE / "cli",
               _PACKAGE.parent / "generated_eom")

chosen: str | None = None     # the fallback folder, when one was needed
reason: str = ""


class CacheUnavailable(RuntimeError):
    """No folder numba could write its cache to: the message says what to do."""


def _writable(folder: pathlib.Path) -> bool:
    """Can files be created in folder (creating it, and missing parents,
    if need be)?"""
    p = folder
    while not p.exists():
        if p.parent == p:
            return False
        p = p.parent
    return p.is_dir() and os.access(p, os.W_OK | os.X_OK)


def user_cache_dir() -> pathlib.Path:
    """numba's user-wide cache folder (as numba's own AppDirs computes it)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(
        os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "numba"


def choose() -> None:
    """Make sure numba has somewhere to write its cache (idempotent)."""
    global chosen, reason
    if chosen is not None or os.environ.get("NUMBA_CACHE_DIR"):
        return
    if all(_writable(d / "__pycache__") for d in SOURCE_DIRS if d.exists()):
        return
    if _writable(user_cache_dir()):
        return          # numba falls back to it by itself
    fallback = pathlib.Path(tempfile.gettempdir()) / f"bikesim-numba-cache-{os.getuid()}"
    if not _writable(fallback):
        raise CacheUnavailable(
            "bikesim cannot cache its compiled model: neither the install's "
            f"__pycache__ folders, nor {user_cache_dir()}, nor {fallback} can be "
            "written. Set NUMBA_CACHE_DIR to a writable folder, e.g. "
            "export NUMBA_CACHE_DIR=$HOME/bikesim-cache")
    fallback.mkdir(parents=True, exist_ok=True)
    from numba.core import config
    config.CACHE_DIR = str(fallback)
    os.environ["NUMBA_CACHE_DIR"] = str(fallback)    # and for child processes
    chosen = str(fallback)
    reason = ("the install's __pycache__ folders and "
              f"{user_cache_dir()} are read-only")
