"""The two kinds of trouble that are the user's to fix, each shown as one
line and exit 2 by ``bikesim.cli.main``, in one place.

``InputError``: a mistake in what the user gave: a file, a key, an option,
a number, a device. Every reader raises a subclass with a message that
names the file (and the line or key where there is one) and says what was
expected. Subclasses keep the reader's name (``ConfigError``,
``TraceError``, ...) so that a caller can catch one kind; nothing
translates between them. It is a ``ValueError``: code that caught the
readers' errors as ``ValueError`` keeps working.

``SetupError``: something the user's machine lacks for what was asked: an
OpenGL driver, a video encoder, an optional package (matplotlib, pyarrow,
dask), a Dask scheduler that answers. (No folder for numba's cache is the
user's too: ``jitcache.CacheUnavailable``, which cannot derive from this
one since ``jitcache`` imports nothing of the project; ``main`` catches it
beside these two.) Not a mistake in the input, but no bug of bikesim either; the
message says what to install or change. It is a ``RuntimeError``, as each
of its subclasses was before.

Imports nothing of the project.
"""

from __future__ import annotations


class InputError(ValueError):
    """A mistake in the user's input: shown as one line, exit 2, no traceback."""


class SetupError(RuntimeError):
    """What the machine lacks for the command (a driver, an encoder, a
    package, a writable folder): shown as one line, exit 2, no traceback."""
