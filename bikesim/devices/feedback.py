"""Force feedback: the steer torque the rider should feel, as rumble."""

from __future__ import annotations


class ForceFeedback:
    """The steer torque the rider should feel (required in steer-angle
    mode) sent to the device as rumble intensity (0..1 over max_torque),
    where SDL can; off unless asked for. Returns the intensity sent."""

    def __init__(self, joystick, max_torque=5.0, period=0.1):
        self.js = joystick
        self.max_torque = max_torque
        self.period = period
        self.ok = True

    def send(self, steer_torque) -> float:
        level = min(1.0, abs(steer_torque) / self.max_torque)
        if self.ok:
            try:
                if not self.js.rumble(level, level, int(self.period * 1000) + 20):
                    self.ok = False          # the device has no rumble
            except Exception:
                self.ok = False
        return level
