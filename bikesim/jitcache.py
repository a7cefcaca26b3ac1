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

numba checks a cached function only against its own file, not against the
functions it calls and inlines from other files: after core.py changes, the
batch stepper in batch.py (which inlines core.step) would load its old
machine code. So ``choose()`` also keeps a digest of every source file that
holds numba functions beside each cache folder and empties the folder when
the digest differs (one recompile, up to a minute, after an update).

``choose()`` also puts a memo in front of numba's typing of arithmetic on
numbers (``install_typing_memo``), which halves the compile of the
generated equations. numba types every operation on its own: for ``a * b``
on two float64 it tries each of ``operator.mul``'s templates in turn
(numpy's ufunc loops among them) until one matches, and lowering asks
again for every operation with a constant operand. The generated equations
are thousands of such operations on a handful of types, so most of their
compile (``reduced``: some 3.5 s, of which 0.4 s is LLVM's) went on
answering the same question. The memo keeps the answer per (function
type, typing context's class, target, argument types) for the operator
module's functions on numbers and booleans only, where numba's answer
depends on nothing else, and only while the function type still holds the
implementation key numba recorded with it (``_impl_keys``, which lowering
reads); anything else, and every miss, goes to numba as before, so the
compiled code is the same (a test holds the signatures to numba's own and
a function's LLVM IR to the IR without the memo). ``BIKESIM_TYPING_MEMO=0``
turns it off.

``choose()`` also picks numba's threading layer for the parallel loops (the
batch stepper, the vector environments): a fork-safe one. numba's default
on Linux is GNU OpenMP, after which every ``fork()`` of the process dies
(Gymnasium's ``AsyncVectorEnv``, multiprocessing's default start method);
"forksafe" takes TBB where the ``tbb`` package is installed and numba's own
workqueue otherwise (a benchmark on two busy cores saw no difference
from OpenMP in simulate_batch). A
``NUMBA_THREADING_LAYER`` the user set wins.
"""

from __future__ import annotations

import hashlib
import operator
import os
import pathlib
import tempfile

_PACKAGE = pathlib.Path(__file__).resolve().parent
# the generated equations: inside the package in a wheel, beside it in a checkout
_EOM = _PACKAGE / "_data" / "generated_eom"
if not _EOM.is_dir():
    _EOM = _PACKAGE.parent / "generated_eom"
# the folders whose modules hold cached numba functions
SOURCE_DIRS = (_PACKAGE / "physics", _PACKAGE / "loop", _PACKAGE / "cli",
               _PACKAGE / "rider", _PACKAGE / "gym", _EOM)
DIGEST_FILE = "bikesim-sources.sha1"     # beside numba's index files

chosen: str | None = None     # the fallback folder, when one was needed
reason: str = ""
_ready = False                # choose() has run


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


def sources_digest(dirs=SOURCE_DIRS) -> str:
    """SHA-1 over every source file in dirs that defines numba functions
    (names and contents, in a fixed order)."""
    h = hashlib.sha1()
    for d in dirs:
        for f in sorted(pathlib.Path(d).glob("*.py")):
            text = f.read_bytes()
            if b"njit" in text:
                h.update(f"{pathlib.Path(d).name}/{f.name}\0".encode())
                h.update(text)
    return h.hexdigest()


def cache_folders(dirs=SOURCE_DIRS) -> list:
    """The folder numba caches each source folder's functions in, as its
    locators choose: NUMBA_CACHE_DIR, else __pycache__ beside the source
    when writable, else the user-wide cache."""
    from numba.core.caching import UserProvidedCacheLocator
    found = []
    base = os.environ.get("NUMBA_CACHE_DIR")
    for d in dirs:
        sub = UserProvidedCacheLocator.get_suitable_cache_subpath(str(pathlib.Path(d) / "x.py"))
        if base:
            found.append(pathlib.Path(base) / sub)
        elif _writable(pathlib.Path(d) / "__pycache__"):
            found.append(pathlib.Path(d) / "__pycache__")
        else:
            found.append(user_cache_dir() / sub)
    return found


def drop_stale(dirs=SOURCE_DIRS) -> int:
    """Empty the numba cache of dirs if any of their numba sources changed
    since it was written (see the module docstring). Returns the number of
    cache files removed. A folder that cannot be written is left alone."""
    digest = sources_digest(dirs)
    removed = 0
    for folder in cache_folders(dirs):
        stamp = folder / DIGEST_FILE
        try:
            if stamp.read_text() == digest:
                continue
        except OSError:
            pass
        try:
            for f in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
                f.unlink(missing_ok=True)
                removed += 1
            folder.mkdir(parents=True, exist_ok=True)
            stamp.write_text(digest)
        except OSError:
            continue
    return removed


def choose() -> None:
    """Make sure numba has somewhere to write its cache, that nothing
    stale is in it, and that its parallel loops survive a fork
    (idempotent)."""
    global _ready
    if _ready:
        return
    choose_threading_layer()
    _choose()
    drop_stale()
    install_typing_memo()
    _ready = True


THREADING_LAYER = "forksafe"


def choose_threading_layer() -> None:
    """A fork-safe threading layer for numba's parallel loops (see the
    module docstring), unless the user chose one. numba reads it when a
    parallel loop first runs, so this must come before that."""
    if os.environ.get("NUMBA_THREADING_LAYER"):
        return
    from numba.core import config
    config.THREADING_LAYER = THREADING_LAYER


def _choose() -> None:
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


_OPERATORS = frozenset(getattr(operator, name) for name in dir(operator)
                       if not name.startswith("_") and callable(getattr(operator, name)))

typing_memo_installed = False
typing_memo: dict = {}
numba_get_call_type = None     # numba's own, kept for the misses and the tests


def install_typing_memo() -> bool:
    """Put the typing memo (see the module docstring) in front of numba's
    function typing (idempotent). Returns whether it is installed: not
    where BIKESIM_TYPING_MEMO=0 or numba's internals moved."""
    global typing_memo_installed, numba_get_call_type
    if typing_memo_installed:
        return True
    if os.environ.get("BIKESIM_TYPING_MEMO", "1").strip() == "0":
        return False
    try:
        from numba.core import types
        from numba.core.target_extension import get_local_target
        from numba.core.types.functions import BaseFunction
        original = BaseFunction.get_call_type
    except (ImportError, AttributeError):
        return False
    scalar = (types.Number, types.Boolean)

    def get_call_type(self, context, args, kws):
        if (kws or getattr(self, "typing_key", None) not in _OPERATORS
                or not all(isinstance(a, scalar) for a in args)):
            return original(self, context, args, kws)
        key = (self, type(context), get_local_target(context), args)
        sig = typing_memo.get(key)
        if sig is not None and sig.args in self._impl_keys:
            return sig
        sig = original(self, context, args, kws)
        typing_memo[key] = sig
        return sig

    numba_get_call_type = original
    BaseFunction.get_call_type = get_call_type
    typing_memo_installed = True
    return True
