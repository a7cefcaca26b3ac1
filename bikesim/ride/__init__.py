"""The ride without its window: input sources and devices to the engine,
assists, calibration, pause/reset/modes, the course's result, all driven by
events and a frame clock (``controller``); the one frame loop that the
window, the replay and a windowless ride share (``frames``); the course's
result as a listener of the engine (``course``).

This layer sits beside ``devices`` and never imports ``render``: nothing
here draws, so tests ride it with no window and no OpenGL.
"""

from bikesim.ride.controller import RideController, held_key_name
from bikesim.ride.course import CourseResult
from bikesim.ride.frames import EventQueue, run_frames

__all__ = ["CourseResult", "EventQueue", "RideController", "held_key_name", "run_frames"]
