"""The one type for a mistake in what the user gave: a file, a key, an
option, a number, a device. Every reader raises a subclass of
``InputError`` with a message that names the file (and the line or key
where there is one) and says what was expected; ``bikesim.cli.main``
prints it on one line and exits 2, in one place. Subclasses keep the
reader's name (``ConfigError``, ``TraceError``, ...) so that a caller can
catch one kind; nothing translates between them.

``InputError`` is a ``ValueError``: code that caught the readers' errors as
``ValueError`` keeps working. Imports nothing of the project.
"""

from __future__ import annotations


class InputError(ValueError):
    """A mistake in the user's input: shown as one line, exit 2, no traceback."""
