"""The user's own folders for bikesim, where each platform keeps them.

``config_dir()`` holds what a user writes to configure bikesim (device
profiles, in ``devices/``), ``cache_dir()`` what can be recomputed at will
(the rider's gain tables, in ``gains/``) and ``data_dir()`` what a user keeps
(best results). platformdirs knows each platform's convention:

=========  ===============================  =============================================
platform   folder                           default
=========  ===============================  =============================================
Linux      config: ``$XDG_CONFIG_HOME``     ``~/.config/bikesim``
           cache: ``$XDG_CACHE_HOME``       ``~/.cache/bikesim``
           data: ``$XDG_DATA_HOME``         ``~/.local/share/bikesim``
macOS      config, data                     ``~/Library/Application Support/bikesim``
           cache                            ``~/Library/Caches/bikesim``
Windows    config, data                     ``%LOCALAPPDATA%\\bikesim``
           cache                            ``%LOCALAPPDATA%\\bikesim\\Cache``
=========  ===============================  =============================================

Each call reads the environment afresh, so a changed ``XDG_*`` variable is
seen at once. Nothing is created here; writers make the folders they need.
numba's own cache folder is not ours: ``bikesim/jitcache.py`` mirrors numba's
rule for it. Imports nothing of the project.
"""

from __future__ import annotations

import os
import pathlib

import platformdirs

APP = "bikesim"


def config_dir() -> pathlib.Path:
    """The user's configuration folder for bikesim (device profiles).

    Returns
    -------
    pathlib.Path
        e.g. ``~/.config/bikesim`` on Linux (``$XDG_CONFIG_HOME/bikesim`` when set).
    """
    return pathlib.Path(platformdirs.user_config_dir(APP, appauthor=False))


def cache_dir() -> pathlib.Path:
    """The user's cache folder for bikesim (files that can be recomputed).

    Returns
    -------
    pathlib.Path
        e.g. ``~/.cache/bikesim`` on Linux (``$XDG_CACHE_HOME/bikesim`` when set).
    """
    return pathlib.Path(platformdirs.user_cache_dir(APP, appauthor=False))


def data_dir() -> pathlib.Path:
    """The user's data folder for bikesim (results worth keeping).

    Returns
    -------
    pathlib.Path
        e.g. ``~/.local/share/bikesim`` on Linux (``$XDG_DATA_HOME/bikesim`` when set).
    """
    return pathlib.Path(platformdirs.user_data_dir(APP, appauthor=False))


def shown(path) -> str:
    """path as a user reads it in help text: the home folder written ``~``.

    Parameters
    ----------
    path : str or os.PathLike
        Any path.

    Returns
    -------
    str
        ``~/.config/bikesim/devices`` for ``/home/me/.config/bikesim/devices``;
        a path outside the home folder unchanged.
    """
    path = pathlib.Path(path)
    home = pathlib.Path(os.path.expanduser("~"))
    try:
        return str(pathlib.Path("~") / path.relative_to(home))
    except ValueError:
        return str(path)
