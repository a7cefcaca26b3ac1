"""The one frame loop: scripted events, the frame's events, one frame,
the limits. The window (``bikesim.render.app.App``), the replay
(``bikesim.render.replay.LogPlayer``) and a ride with no window
(``RideController.run``) all run through it."""

from __future__ import annotations

import time


class EventQueue:
    """The events of a ride with no window: those posted (a script, a test's
    person) and, once pygame's event system is up (a device's hot-plug and
    axes), pygame's own.

    Parameters
    ----------
    pygame : module or None
        pygame, whose queue is drained too while its display is initialised.
    """

    def __init__(self, pygame=None):
        self.pg = pygame
        self.posted = []

    def post(self, event) -> None:
        """Queue an event for the next frame."""
        self.posted.append(event)

    def get(self) -> list:
        """The events queued since the last call, pygame's first."""
        found = []
        if self.pg is not None and self.pg.display.get_init():
            found = list(self.pg.event.get())
        found, self.posted = found + self.posted, []
        return found


def run_frames(program, queue, script=(), max_frames=None, seconds=None, until=None,
               each_frame=None, clock=time.perf_counter, pace=None):
    """Run frames until the program stops or a limit is reached.

    Parameters
    ----------
    program : object
        Has ``running`` (bool), ``frames`` (int, counted here), ``handle(event)``
        and ``frame(dt)``, dt in seconds of the clock since the last frame.
    queue : object
        ``post(event)`` and ``get() -> events``: pygame.event for a window,
        an EventQueue without one.
    script : sequence of (int, event)
        Events posted at the start of those frames.
    max_frames : int, optional
        Stop after this many frames.
    seconds : float, optional
        Stop once this many seconds of ``clock`` have passed.
    until : callable, optional
        Stop after a frame at which ``until()`` is true.
    each_frame : callable, optional
        ``each_frame(program)`` before each frame's events are read: it may
        post more (a scripted person) or move a frame clock.
    clock : callable
        Seconds (monotonic); a test's frame clock makes every frame the same
        length, so the ride does not depend on how busy the machine is.
    pace : callable, optional
        Called after each frame (a window without vsync waits there).

    Returns
    -------
    object
        The program.
    """
    script = sorted(script, key=lambda s: s[0])
    start = last = clock()
    while program.running:
        while script and script[0][0] <= program.frames:
            queue.post(script.pop(0)[1])
        if each_frame is not None:
            each_frame(program)
        for event in queue.get():
            program.handle(event)
        now = clock()
        dt, last = now - last, now
        program.frame(dt)
        program.frames += 1
        if pace is not None:
            pace()
        if max_frames is not None and program.frames >= max_frames:
            break
        if seconds is not None and now - start >= seconds:
            break
        if until is not None and until():
            break
    return program
