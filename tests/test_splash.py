"""The window's first frames while the model compiles (render.splash): it
opens at the first tick, draws the progress bar to scale, stops the
compile when closed, and does nothing where there is no screen."""

import sys

import pytest

from bikesim.render import splash as sp


@pytest.fixture
def dummy_display(monkeypatch):
    """SDL's dummy video driver, asked for (a window with no screen)."""
    import pygame
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    yield pygame
    pygame.display.quit()


def _colour(surface, x, y):
    return tuple(surface.get_at((x, y)))[:3]


def test_the_bar_shows_the_pieces_compiled(dummy_display):
    s = sp.CompileSplash((320, 180))
    assert s.surface is None                 # nothing opens before the first tick
    s.tick(1, 4)
    assert s.surface is not None and s.surface.get_size() == (320, 180)
    x, y, w, h = s.bar()
    mid = y + h // 2
    assert _colour(s.surface, x + w // 8, mid) == sp.BAR            # a quarter done
    assert _colour(s.surface, x + w // 2, mid) == sp.BAR_EMPTY
    s.tick(4, 4)                              # the last tick always draws
    assert _colour(s.surface, x + w - 2, mid) == sp.BAR


def test_closing_the_window_stops_the_compile(dummy_display):
    pygame = dummy_display
    s = sp.CompileSplash((200, 120))
    s.tick(0, 3)
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    with pytest.raises(KeyboardInterrupt, match="closed while the model compiled"):
        s.tick(1, 3)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="DISPLAY is X11's")
def test_without_a_screen_the_ticks_do_nothing(monkeypatch):
    for name in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(name, raising=False)
    s = sp.CompileSplash((200, 120))
    s.tick(0, 3)
    s.tick(3, 3)
    assert s.failed and s.surface is None
