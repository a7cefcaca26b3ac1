"""The user's folders come from platformdirs, and on Linux they are the XDG
folders bikesim has always used: the XDG_* variable when set, else the
default under the home folder."""
import sys

import pytest

from bikesim import userdirs

linux = pytest.mark.skipif(not sys.platform.startswith("linux"),
                           reason="the XDG folders are Linux's convention")

# (function, XDG variable, the default under the home folder)
FOLDERS = [(userdirs.config_dir, "XDG_CONFIG_HOME", ".config"),
           (userdirs.cache_dir, "XDG_CACHE_HOME", ".cache"),
           (userdirs.data_dir, "XDG_DATA_HOME", ".local/share")]


@linux
@pytest.mark.parametrize("folder, variable, default", FOLDERS)
def test_linux_folders_default_under_home(monkeypatch, tmp_path, folder, variable, default):
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.delenv(variable, raising=False)
    assert folder() == tmp_path / default / "bikesim"
    monkeypatch.setenv(variable, "")            # set but empty: the default too
    assert folder() == tmp_path / default / "bikesim"


@linux
@pytest.mark.parametrize("folder, variable, default", FOLDERS)
def test_linux_folders_follow_the_xdg_variable(monkeypatch, tmp_path, folder, variable, default):
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv(variable, str(tmp_path / "xdg"))
    assert folder() == tmp_path / "xdg" / "bikesim"


@linux
def test_the_project_keeps_its_files_in_the_user_folders(monkeypatch, tmp_path):
    from bikesim.devices.profiles import user_profile_dir
    from bikesim.rider.design import cache_dir
    from bikesim.world.score import data_folder
    monkeypatch.setenv("HOME", str(tmp_path))
    for variable in ("XDG_CONFIG_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME"):
        monkeypatch.delenv(variable, raising=False)
    assert user_profile_dir() == tmp_path / ".config" / "bikesim" / "devices"
    assert cache_dir() == tmp_path / ".cache" / "bikesim" / "gains"
    assert data_folder() == tmp_path / ".local" / "share" / "bikesim"
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "c"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "k"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "d"))
    assert user_profile_dir() == tmp_path / "c" / "bikesim" / "devices"
    assert cache_dir() == tmp_path / "k" / "bikesim" / "gains"
    assert data_folder() == tmp_path / "d" / "bikesim"


def test_shown_writes_the_home_folder_as_a_tilde(monkeypatch, tmp_path):
    monkeypatch.setenv("HOME", str(tmp_path / "me"))
    monkeypatch.setenv("USERPROFILE", str(tmp_path / "me"))     # Windows' home
    assert userdirs.shown(tmp_path / "me" / ".config" / "bikesim") == \
        str(userdirs.pathlib.Path("~", ".config", "bikesim"))
    assert userdirs.shown(tmp_path / "elsewhere") == str(tmp_path / "elsewhere")


@linux
def test_calibrate_help_names_the_profile_folder(monkeypatch, capsys, tmp_path):
    from bikesim.cli import main
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.delenv("XDG_CONFIG_HOME", raising=False)
    assert main(["calibrate", "--help"]) == 0
    assert "~/.config/bikesim/devices" in " ".join(capsys.readouterr().out.split())
