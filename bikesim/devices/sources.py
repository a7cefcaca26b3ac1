"""Input sources from joysticks, wheels and pads: one device with hot-plug
(``DeviceSource``), several at once (``CombinedSource``), the low-pass
filter, and finding a device by index or name.
"""

from __future__ import annotations

import math

import numpy as np

from bikesim.devices.profiles import (HAT_DIRECTIONS, TARGETS, Profile, ProfileError,
                                      choose_profile, load_profile)
from bikesim.loop.engine import Follower
from bikesim.physics import core


class LowPass:
    """First-order low-pass filter (cutoff in Hz; 0 passes through)."""

    def __init__(self, cutoff):
        self.cutoff = cutoff
        self.y = None

    def __call__(self, x, dt):
        if self.cutoff <= 0 or self.y is None or dt <= 0:
            self.y = x
            return x
        a = dt / (dt + 1.0 / (2 * math.pi * self.cutoff))
        self.y += a * (x - self.y)
        return self.y


class DeviceSource:
    """An input source for the engine from one joystick and its profile.

    poll(dt) reads the device (call it once per frame, after pumping
    pygame's events); the engine's steps until the next poll use those
    values. An imposed steer angle follows the wheel through a critically
    damped follower, so its rate and acceleration are continuous.
    handle_event() keeps track of unplugging and replugging: while the
    device is away the source is ``paused`` (with a message) and gives no
    inputs; it resumes when a device matching the profile returns."""

    FOLLOW_OMEGA = 40.0    # rad/s: the steer angle follows the wheel in ~50 ms
    TURN_RATE = 0.5        # rad/s of commanded heading at full lock (heading assist)

    def __init__(self, joystick, profile: Profile, actions=None):
        profile.check_device(joystick.get_numaxes(), joystick.get_numbuttons())
        for action, (hat, _) in profile.hats.items():
            if hat >= joystick.get_numhats():
                raise ProfileError(f"{profile.path}: hats.{action}: hat {hat}: the "
                                   f"device has {joystick.get_numhats()} hats")
        self.js = joystick
        self.profile = profile
        self.actions = actions or {}
        self.duration = None
        self.provides = set(profile.axes)
        self.filters = {t: LowPass(m.cutoff) for t, m in profile.axes.items()}
        self.values = {t: 0.0 for t in profile.axes}
        self.steer = Follower(self.FOLLOW_OMEGA)
        self.recentre = 0.0
        self._buttons = {}
        self.paused = False
        self.message = ""
        self.instance_id = joystick.get_instance_id()
        # heading assist: the steer axis commands a heading instead of steering
        self.assist = "off"
        self.heading = 0.0
        self._targets = None

    def observe(self, speed, heading=None):
        """As KeyboardSource.observe: a heading assist starts from here."""
        if heading is not None:
            self.heading = heading

    def targets(self, t0, dt, n):
        """The heading commanded for the steps of the last inputs()."""
        if self._targets is None or len(self._targets) != n:
            return None
        return self._targets

    def _steer_fraction(self):
        """The steer axis as a fraction of its full travel (-1..1), or None."""
        for name in ("steer_angle", "steer_torque"):
            if name in self.values and self.profile.axes[name].range:
                return self.values[name] / self.profile.axes[name].range
        return None

    def poll(self, dt):
        if self.paused:
            return
        for target, m in self.profile.axes.items():
            raw = self.js.get_axis(m.axis)
            v = m.value(raw)
            if target == "steer_angle":
                v -= self.recentre
            self.values[target] = self.filters[target](v, dt)
        pressed = {a: bool(self.js.get_button(b)) for a, b in self.profile.buttons.items()}
        for action, (hat, direction) in self.profile.hats.items():
            pressed[action] = pressed.get(action, False) or \
                self.js.get_hat(hat) == HAT_DIRECTIONS[direction]
        for action, down in pressed.items():
            if down and not self._buttons.get(action, False):
                if action == "recenter" and "steer_angle" in self.values:
                    self.recentre += self.values["steer_angle"]
                elif action in self.actions:
                    self.actions[action]()
            self._buttons[action] = down

    def handle_event(self, ev, pygame):
        """Hot-plug: returns "removed", "returned" or None."""
        if ev.type == pygame.JOYDEVICEREMOVED and ev.instance_id == self.instance_id:
            self.paused = True
            self.message = (f"{self.profile.name}: device unplugged - paused, "
                            "keyboard takes over; plug it back in to go on")
            return "removed"
        if ev.type == pygame.JOYDEVICEADDED and self.paused:
            js = pygame.joystick.Joystick(ev.device_index)
            if self.profile.matches(js.get_name(), js.get_guid()) or not self.profile.match:
                self.js = js
                self.instance_id = js.get_instance_id()
                self.paused = False
                self.message = f"{self.profile.name}: back"
                return "returned"
        return None

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        if self.paused:
            u[:, core.IN_STEER_MODE] = steer_mode
            u[:, core.IN_SPEED_MODE] = speed_mode
            return u
        heading = self.assist == "heading" and self._steer_fraction() is not None
        self._targets = None
        if heading:
            self._targets = np.full((n, 4), np.nan)
            rate = self.TURN_RATE * self._steer_fraction()
            self._targets[:, 0] = self.heading + rate * dt * np.arange(1, n + 1)
            self.heading = float(self._targets[-1, 0])
        for target, v in self.values.items():
            if target != "steer_angle" and not (heading and target == "steer_torque"):
                u[:, TARGETS[target]] = v
        u[:, core.IN_SPEED_MODE] = 1.0 if "speed" in self.values else speed_mode
        if "steer_angle" in self.values and not heading:
            u[:, core.IN_STEER_MODE] = 1.0
            target = self.values["steer_angle"]
            for k in range(n):
                u[k, core.IN_STEER_ANGLE:core.IN_STEER_ACCEL + 1] = self.steer.step(target, dt)
        else:
            u[:, core.IN_STEER_MODE] = steer_mode
        return u


class CombinedSource:
    """Several devices at once (a wheel to steer, an IMU to lean): each
    channel comes from the first source that provides it."""

    def __init__(self, sources):
        self.sources = list(sources)
        self.duration = None
        self.provides = set().union(*(getattr(s, "provides", set()) for s in sources))

    @property
    def paused(self):
        return any(getattr(s, "paused", False) for s in self.sources)

    def poll(self, dt):
        for s in self.sources:
            if hasattr(s, "poll"):
                s.poll(dt)

    def handle_event(self, ev, pygame):
        results = [s.handle_event(ev, pygame) for s in self.sources
                   if hasattr(s, "handle_event")]
        return next((r for r in results if r), None)

    def observe(self, speed, heading=None):
        for s in self.sources:
            if hasattr(s, "observe"):
                s.observe(speed, heading)

    def targets(self, t0, dt, n):
        """Each target from the first source (not unplugged) commanding it."""
        found = None
        for s in self.sources:
            if getattr(s, "paused", False) or not hasattr(s, "targets"):
                continue
            t = s.targets(t0, dt, n)
            if t is None:
                continue
            if found is None:
                found = t.copy()
            else:
                found = np.where(np.isnan(found), t, found)
        return found

    def inputs(self, t0, dt, n, steer_mode=0.0, speed_mode=0.0):
        u = np.zeros((n, core.N_INPUT))
        u[:, core.IN_STEER_MODE] = steer_mode
        u[:, core.IN_SPEED_MODE] = speed_mode
        taken = set()
        groups = {"steer_angle": (core.IN_STEER_MODE, core.IN_STEER_ANGLE,
                                  core.IN_STEER_RATE, core.IN_STEER_ACCEL),
                  "lean_angle": (core.IN_UPPER_LEAN, core.IN_UPPER_LEAN_RATE,
                                 core.IN_UPPER_LEAN_ACCEL),
                  "speed": (core.IN_SPEED_MODE, core.IN_SPEED, core.IN_SPEED_RATE)}
        for s in self.sources:
            if getattr(s, "paused", False):
                continue                 # unplugged: the next source takes over
            rows = s.inputs(t0, dt, n, steer_mode, speed_mode)
            for ch in getattr(s, "provides", set()):
                if ch in taken:
                    continue
                taken.add(ch)
                cols = groups.get(ch, (TARGETS[ch],))
                u[:, list(cols)] = rows[:, list(cols)]
        return u


def describe(pygame):
    """Connected devices: (index, name, guid, axes, buttons, hats, profile)."""
    rows = []
    for i in range(pygame.joystick.get_count()):
        js = pygame.joystick.Joystick(i)
        p = choose_profile(js.get_name(), js.get_numaxes(), guid=js.get_guid())
        rows.append((i, js.get_name(), js.get_guid(), js.get_numaxes(),
                     js.get_numbuttons(), js.get_numhats(), p.name if p else "(none)"))
    return rows


def open_device(pygame, spec, profile_path=None):
    """(joystick, profile) for a device given by index or name; a clear
    ValueError listing what is connected when nothing matches."""
    n = pygame.joystick.get_count()
    chosen = None
    if spec is not None and str(spec).isdigit() and int(spec) < n:
        chosen = pygame.joystick.Joystick(int(spec))
    else:
        for i in range(n):
            js = pygame.joystick.Joystick(i)
            if spec is None or str(spec).lower() in js.get_name().lower():
                chosen = js
                break
    if chosen is None:
        listing = "; ".join(f"{r[0]}: {r[1]}" for r in describe(pygame)) or "none"
        raise ValueError(f"no device matching {spec!r} (connected: {listing})")
    profile = (load_profile(profile_path) if profile_path else
               choose_profile(chosen.get_name(), chosen.get_numaxes(), guid=chosen.get_guid()))
    if profile is None:
        raise ValueError(f"{chosen.get_name()}: no axes and no profile for it")
    return chosen, profile
