"""What the window shows: the scene, the camera and the HUD (View), and
for a ride (RideView) the controller's state drawn with the parameter
panel, captions, force arrows and part labels. A view reads state and
draws it; it changes the ride only through the controller's methods (a
new bicycle from the panel)."""

from __future__ import annotations

from bikesim.physics import core
from bikesim.render import kinematics
from bikesim.render.camera import Camera, MouseOrbit
from bikesim.render.hud import KEYS, Hud
from bikesim.render.info import HudInfo, hud_info
from bikesim.render.scene import Renderer


def feedback_shown(ff):
    """(sent, limit) in N m of a force feedback (its ``sent`` and ``limit``
    attributes) for the HUD; None when there is none or it reports neither."""
    sent, limit = getattr(ff, "sent", None), getattr(ff, "limit", None)
    if sent is None or limit is None:
        return None
    return float(sent), float(limit)


class View:
    """A scene, its camera and HUD, drawn into a target.

    Parameters
    ----------
    ctx : moderngl.Context
        The window's or an offscreen context.
    params : bikesim.physics.parameters.ModelParameters
        The bicycle drawn.
    size : tuple of int
        (width, height) px.
    samples : int, optional
        MSAA samples (None: the renderer's choice).
    camera : str
        "chase", "first_person", "orbit" or "top_down" (C cycles them).
    markers : sequence
        Cones to draw, (x, y) m.
    course : bikesim.world.course.Course, optional
        Its road, gates and scenery.
    keys : tuple, optional
        The help box's (key, what) lines.
    """

    def __init__(self, ctx, params, size, samples=None, camera="chase", markers=(),
                 course=None, keys=KEYS):
        self.ctx, self.params, self.size = ctx, params, tuple(size)
        self.course, self._samples = course, samples
        self.renderer = Renderer(ctx, params, self.size, samples, markers)
        self.renderer.set_course(course)
        self.camera = Camera(params, camera)
        self.hud = Hud(keys=keys)
        self.mouse = MouseOrbit()

    def set_bicycle(self, params):
        """Draw another bicycle (the camera keeps its mode)."""
        self.params = params
        self.renderer = Renderer(self.ctx, params, self.size, self._samples,
                                 self.renderer.markers)
        self.renderer.set_course(self.course)
        self.camera = Camera(params, self.camera.mode)

    def resize(self, size):
        self.size = tuple(size)
        self.renderer.resize(self.size)

    def handle(self, pg, ev) -> bool:
        """The view's events: window size, C camera, H/F1 help, the mouse.
        True if it took the event."""
        if ev.type in (pg.WINDOWSIZECHANGED, pg.VIDEORESIZE):
            self.resize(pg.display.get_window_size())
        elif ev.type == pg.KEYDOWN and ev.key == pg.K_c:
            self.camera.cycle()
        elif ev.type == pg.KEYDOWN and ev.key in (pg.K_h, pg.K_F1):
            self.hud.show_help = not self.hud.show_help
        else:
            return self.mouse.handle(pg, ev, self.camera)
        return True

    def look(self, y, dt):
        """The bodies' poses of state y, the camera moved to them (dt s)."""
        poses = kinematics.poses(y, self.params, self.renderer.height_under(y))
        self.camera.update(poses, dt)
        return poses

    def labels(self, poses) -> list:
        """Name tags for the parts, placed with the camera as it is."""
        from bikesim.render.labels import label_overlays
        return label_overlays(self.hud, poses, self.params, self.camera, self.size)

    def draw(self, y, target, overlays=None, **kw):
        """Render state y with HUD overlays into target (no flip)."""
        self.renderer.render(y, self.camera, target, hud=overlays, **kw)


class RideView(View):
    """A ride as the window shows it: the controller's state, interpolated
    between physics steps, with the HUD, the parameter panel (P), captions,
    force arrows (F) and part labels (L).

    Parameters
    ----------
    ctx : moderngl.Context
        The window's context.
    ride : bikesim.ride.RideController
        What is drawn; its callbacks get the camera button, the new
        bicycle and the reset.
    size : tuple of int
        (width, height) px.
    samples, camera, markers
        As for View (the source's cones, where it has them, win).
    arrows, labels : bool
        Show the force arrows, name the parts.
    """

    def __init__(self, ctx, ride, size, samples=None, camera="chase", markers=(),
                 arrows=False, labels=False):
        super().__init__(ctx, ride.model.params, size, samples, camera,
                         ride.markers or markers, ride.course)
        from bikesim.render.panel import ParamPanel
        self.ride = ride
        self.show_arrows, self.show_labels = arrows, labels
        self.panel = ParamPanel(ride.model.params)
        ride.callbacks.update(camera=lambda: self.camera.cycle(),
                              bicycle=self.set_bicycle,
                              reset=lambda: self.renderer.clear_tracks())

    def handle(self, pg, ev) -> bool:
        """The panel's keys while it is open, P, F, L, F11 and the View's."""
        if ev.type != pg.KEYDOWN:
            return super().handle(pg, ev)
        key = ev.key
        if self.panel.open and key in (pg.K_UP, pg.K_DOWN, pg.K_LEFT, pg.K_RIGHT, pg.K_p):
            if key == pg.K_p:
                self.panel.open = False
            elif key in (pg.K_UP, pg.K_DOWN):
                self.panel.move(-1 if key == pg.K_UP else 1)
            else:
                params = self.panel.change(-1 if key == pg.K_LEFT else 1)
                if params is not None:
                    self.ride.set_params(params)
        elif key == pg.K_p:
            self.panel.open = True
            self.ride.release_keys()
        elif key == pg.K_f:
            self.show_arrows = not self.show_arrows
        elif key == pg.K_l:
            self.show_labels = not self.show_labels
        elif key == pg.K_F11:
            try:
                pg.display.toggle_fullscreen()
            except pg.error:
                pass
        else:
            return super().handle(pg, ev)
        return True

    def state(self):
        """The state drawn: between the last two steps, by the pacer's
        leftover fraction of a step."""
        r = self.ride
        return kinematics.interpolate(r.latest.prev, r.latest.cur, r.pacer.alpha)

    def info(self, y, fps=0.0) -> HudInfo:
        """The HUD's info for the ride now."""
        r = self.ride
        course = {}
        if r.course is not None:
            course["surface"] = r.course.surface
        if r.course_result is not None:
            # beside the surface, not instead of it: a scored course's HUD
            # had lost its grade
            course.update(course_lines=r.course_result.lines(), finished=r.finish_text,
                          minimap=(r.course, y[core.X], y[core.Y], y[core.YAW]))
        return hud_info(y, r.latest.out, r.latest.inputs, r.engine.t, r.cfg["events"],
                        camera=self.camera.mode, fallen=r.latest.fallen,
                        warnings=r.warnings(), time_scale=r.pacer.time_scale, fps=fps,
                        paused=r.pacer.paused, assist=r.assist_text, stopped=r.stop_text(),
                        feedback=feedback_shown(getattr(r, "ff", None)), **course)

    def draw_ride(self, real_dt, target, fps=0.0):
        """Draw the ride now into target (no flip)."""
        r = self.ride
        y = self.state()
        poses = self.look(y, real_dt)
        self.hud.record(r.engine.t, y[core.LEAN], y[core.STEER])
        info = self.info(y, fps)
        panel = None
        if self.panel.open:       # laid out first: the banner keeps clear of it
            panel = self.panel.overlay(self.hud, self.size, float(r.latest.out[core.OUT_SPEED]))
            info = info.replace(keep_clear=self.hud.layout["panel"])
        overlays = self.hud.overlays(y, r.latest.out, info, self.size)
        if panel is not None:
            self.hud.layout["panel"] = info.keep_clear
        overlays += [self.hud.caption(text, self.size) for text in r.messages()]
        if panel is not None:
            overlays.append(panel)
        if r.timeline is not None and r.timeline.caption:
            overlays.append(self.hud.caption(r.timeline.caption, self.size))
        if self.show_labels:
            overlays += self.labels(poses)
        arrows = None
        if self.show_arrows:
            from bikesim.render.arrows import arrows as force_arrows
            arrows = force_arrows(y, r.latest.out, r.latest.inputs, poses, self.params)
        self.draw(y, target, overlays, arrows=arrows)
