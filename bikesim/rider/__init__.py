"""Rider controllers: models that act like a person on the bicycle
(balance, turn on command, follow a path, hold a speed). They output what a
person gives (steer torque or angle, drive and brake torques) and plug into
the engine where a device or a trace does."""
