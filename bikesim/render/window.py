"""The window: a pygame OpenGL window and its moderngl context, or
NoDisplayError saying why there is none."""

from __future__ import annotations

import sys

from bikesim.resources import asset


class NoDisplayError(RuntimeError):
    """No screen to open the window on (the message says why)."""


def init_display():
    """pygame's display initialised on a screen; NoDisplayError with the
    reason when there is none (SDL's offscreen and dummy drivers count as
    none unless SDL_VIDEODRIVER asks for them)."""
    import os

    import pygame
    requested = os.environ.get("SDL_VIDEODRIVER")
    if (not requested and sys.platform.startswith("linux")
            and not os.environ.get("DISPLAY")
            and not os.environ.get("WAYLAND_DISPLAY")):
        raise NoDisplayError("neither DISPLAY nor WAYLAND_DISPLAY is set")
    try:
        pygame.display.init()
    except pygame.error as e:
        raise NoDisplayError(str(e)) from None
    driver = pygame.display.get_driver()
    if driver in ("offscreen", "dummy") and requested != driver:
        pygame.display.quit()
        raise NoDisplayError(f"SDL found no screen (video driver {driver!r})")


def open_window(size, fullscreen=False):
    """A pygame OpenGL window (vsync where available) and its moderngl
    context; NoDisplayError with the reason when there is none."""
    import moderngl
    import pygame
    init_display()
    pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 3)
    pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
    pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK,
                                    pygame.GL_CONTEXT_PROFILE_CORE)
    pygame.display.set_icon(pygame.image.load(str(asset("icon.png"))))   # before set_mode
    flags = pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE
    if fullscreen:
        flags |= pygame.FULLSCREEN
    vsync = True
    try:
        pygame.display.set_mode(size, flags, vsync=1)
    except pygame.error:
        vsync = False           # refused (Xvfb, some drivers): pace ourselves
        try:
            pygame.display.set_mode(size, flags)
        except pygame.error as e:
            raise NoDisplayError(f"no OpenGL window: {e}") from None
    pygame.display.set_caption("bikesim")
    try:
        ctx = moderngl.create_context()
    except Exception as e:
        raise NoDisplayError(f"no OpenGL 3.3 context for the window: {e}") from None
    return ctx, vsync
