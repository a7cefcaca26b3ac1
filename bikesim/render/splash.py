"""The window's first frames while the model compiles (a first ride on a
fresh install): the window opens at once and shows the compile's progress,
instead of a terminal line and a minute of nothing.

``CompileSplash.tick(done, total)`` is physics.jit.prepare's progress
hook: the first call opens the window (a plain 2D one; the ride's OpenGL
window takes it over afterwards), every call handles the window's events
(closing it, or Esc, stops the compile: KeyboardInterrupt, as Ctrl-C) and
redraws at most every REDRAW seconds. The compile runs in worker processes
(jit_parallel), so this process is free to draw; compiling in this one
process (one core), the window changes only between pieces.
"""

from __future__ import annotations

import time

REDRAW = 0.1                  # s between frames
BACKGROUND = (24, 28, 34)
TEXT = (230, 232, 235)
DIM = (150, 156, 165)
BAR = (90, 170, 110)
BAR_EMPTY = (55, 60, 68)


class CompileSplash:
    """The compile's progress in the ride's window (module docstring);
    size: the window's (w, h) in pixels. Where no window opens, the ticks
    do nothing (the terminal says the progress anyway)."""

    def __init__(self, size, fullscreen=False):
        self.size = (int(size[0]), int(size[1]))
        self.fullscreen = fullscreen
        self.surface = None
        self.failed = False
        self.started = None
        self._drawn = 0.0

    def _open(self):
        import pygame

        from bikesim.render.window import NoDisplayError, init_display
        try:
            init_display()
            pygame.font.init()
            flags = pygame.FULLSCREEN if self.fullscreen else 0
            self.surface = pygame.display.set_mode(self.size, flags)
            pygame.display.set_caption("bikesim: compiling the model, once")
        except (NoDisplayError, pygame.error):
            self.failed = True
        self.started = time.perf_counter()

    def tick(self, done, total):
        """prepare's hook: done of total pieces compiled."""
        if self.failed:
            return
        if self.surface is None:
            self._open()
            if self.failed:
                return
        import pygame
        for event in pygame.event.get():
            if event.type == pygame.QUIT or (event.type == pygame.KEYDOWN
                                             and event.key == pygame.K_ESCAPE):
                raise KeyboardInterrupt("the window was closed while the model compiled")
        now = time.perf_counter()
        if now - self._drawn < REDRAW and done < total:
            return
        self._drawn = now
        self.draw(done, total, now - self.started)
        pygame.display.flip()

    def bar(self):
        """The progress bar's rectangle (x, y, w, h) in the window."""
        w, h = self.size
        return (w // 8, h // 2, w * 3 // 4, max(8, h // 30))

    def draw(self, done, total, seconds):
        import pygame
        s = self.surface
        s.fill(BACKGROUND)
        w, h = self.size
        big = pygame.font.Font(None, max(18, h // 16))
        small = pygame.font.Font(None, max(14, h // 28))
        lines = [(big, "bikesim", TEXT),
                 (small, "compiling the model, once: later rides start at once", DIM)]
        y = h // 4
        for font, text, colour in lines:
            img = font.render(text, True, colour)
            s.blit(img, ((w - img.get_width()) // 2, y))
            y += img.get_height() + h // 40
        x, by, bw, bh = self.bar()
        pygame.draw.rect(s, BAR_EMPTY, (x, by, bw, bh))
        filled = int(bw * done / total) if total else bw
        if filled:
            pygame.draw.rect(s, BAR, (x, by, filled, bh))
        img = small.render(f"{done} of {total} pieces, {seconds:.0f} s", True, DIM)
        s.blit(img, ((w - img.get_width()) // 2, by + bh + h // 40))
