"""Offscreen output with a standalone EGL context (no display needed):
PNG frames of a run, a video or animated GIF, and snapshots of one state."""

from __future__ import annotations

import pathlib
import shutil
import subprocess

import numpy as np

from bikesim import files
from bikesim.errors import SetupError
from bikesim.loop.engine import Listener


class VideoError(SetupError):
    """No encoder for the requested video format: the message says which
    is needed."""


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"size {text!r}: expected WIDTHxHEIGHT, e.g. 1280x720") from None
    if not (16 <= w <= 7680 and 16 <= h <= 4320):
        raise ValueError(f"size {text!r}: expected 16x16 to 7680x4320")
    return w, h


def ffmpeg_executable() -> str | None:
    """The ffmpeg that writes videos: the one imageio-ffmpeg ships in its
    wheel (the video extra), else one on the PATH, else None."""
    try:
        import imageio_ffmpeg
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):     # not installed / no binary for here
        return shutil.which("ffmpeg")


def check_video_encoder(path) -> str:
    """'gif' (Pillow) or 'ffmpeg' for path's suffix; VideoError if missing."""
    suffix = pathlib.Path(path).suffix.lower()
    if suffix == ".gif":
        try:
            import PIL  # noqa: F401
        except ImportError:
            raise VideoError(f"--video {path}: an animated GIF needs Pillow "
                             "(pip install 'bikesim[video]' or pip install "
                             "pillow)") from None
        return "gif"
    if suffix in (".mp4", ".webm", ".mkv", ".mov"):
        if ffmpeg_executable() is None:
            raise VideoError(f"--video {path}: {suffix} video needs ffmpeg: "
                             "pip install 'bikesim[video]' (imageio-ffmpeg brings "
                             "one), or an ffmpeg on the PATH (Debian/Ubuntu: apt "
                             "install ffmpeg); or write an animated .gif (needs Pillow)")
        return "ffmpeg"
    raise VideoError(f"--video {path}: unknown video type {suffix or '(none)'}: "
                     "expected .gif, .mp4, .webm, .mkv or .mov")


class Offscreen:
    """A view (scene, camera, HUD) on a standalone context with its own
    target.

    Parameters
    ----------
    params : bikesim.physics.parameters.ModelParameters
        The bicycle drawn.
    size : tuple of int
        (width, height) px.
    camera, samples, markers, course
        As for bikesim.render.view.View.
    """

    def __init__(self, params, size=(1280, 720), camera="chase", samples=None,
                 markers=(), course=None):
        from bikesim.render.scene import create_offscreen_context
        from bikesim.render.view import View
        self.ctx = create_offscreen_context()
        self.size = size
        self.view = View(self.ctx, params, size, samples, camera, markers, course)
        self.renderer = self.view.renderer
        self.target = self.ctx.framebuffer(
            color_attachments=[self.ctx.texture(size, 3)])

    @property
    def camera(self):
        return self.view.camera

    @camera.setter
    def camera(self, camera):           # a vector environment's camera per bicycle
        self.view.camera = camera

    def image(self, y, hud=None, dt=0.0, labels=False, **kw) -> np.ndarray:
        """The picture of state y; hud: overlays; labels: name the parts
        (placed with the camera as it is for this picture)."""
        from bikesim.render.scene import read_pixels
        poses = self.view.look(y, dt)
        if labels:
            hud = list(hud or []) + self.view.labels(poses)
        self.view.draw(y, self.target, hud, **kw)
        return read_pixels(self.target, self.size)


def save_png(img: np.ndarray, path) -> None:
    """An RGB image as a PNG file (encoded in memory, then written, so that
    a failed write is an OSError naming the file)."""
    import io

    import pygame
    h, w = img.shape[:2]
    files.check_write(path, "picture")       # never over a file this run read
    buf = io.BytesIO()
    pygame.image.save(pygame.image.frombuffer(np.ascontiguousarray(img).tobytes(),
                                              (w, h), "RGB"), buf, "frame.png")
    pathlib.Path(path).write_bytes(buf.getvalue())


class FrameWriter(Listener):
    """Renders the run at `fps` frames per simulated second: PNG files in a
    folder and/or a video (GIF through Pillow, others through ffmpeg)."""

    def __init__(self, params, folder=None, video=None, fps=30.0, size=(640, 360),
                 camera="chase", markers=(), captions=None, course=None, hud=False,
                 arrows=False, slow_motion=False, labels=False, events=None):
        """hud: draw the HUD (readout, gauges, strip chart, warnings) on
        every frame, as the window shows it; arrows: the force arrows
        (arrows.py); slow_motion: a demo's (captions') key moment at a
        quarter speed: four times the frames per simulated second; labels:
        name the parts (labels.py); events: the configuration's events
        table (friction, fall_lean rad), which the HUD's warnings follow
        (None: the default configuration's)."""
        self.folder = pathlib.Path(folder) if folder else None
        self.video = pathlib.Path(video) if video else None
        if video:
            files.check_write(video, "video")     # never over a file this run read
        self.encoder = check_video_encoder(video) if video else None
        if self.folder:
            self.folder.mkdir(exist_ok=True)
        self.fps = fps
        self.off = Offscreen(params, size, camera, markers=markers, course=course)
        self.captions = captions        # a bikesim.teach.demos.Demo, or None
        self.show_hud = hud
        self.show_arrows = arrows
        self.slow_motion = slow_motion and captions is not None
        self.show_labels = labels
        if events is None:
            from bikesim.loop import config
            events = config.load()["events"]
        self.events = events
        self._hud = None
        self._chart_next = 0.0
        self.count = 0
        self.next_time = 0.0
        self._last_time = None
        self._gif = []
        self._ffmpeg = None

    def on_batch(self, batch):
        from bikesim.physics import core
        from bikesim.render.hud import Hud
        if self._hud is None and (self.show_hud or self.captions is not None):
            self._hud = Hud()
        for k, t in enumerate(batch.times):
            if self.show_hud and t + 1e-9 >= self._chart_next:     # the strip chart
                self._hud.record(t, batch.states[k, core.LEAN], batch.states[k, core.STEER])
                self._chart_next = t + 0.02
            if t + 1e-9 < self.next_time:
                continue
            dt = 0.0 if self._last_time is None else t - self._last_time
            self._last_time = t
            hud = []
            if self.show_hud:
                hud = self._overlays(batch, k, t)
            if self.captions is not None:
                from bikesim.teach.demos import caption_at
                text = caption_at(self.captions, t)
                if text:
                    hud.append(self._hud.caption(text, self.off.size, alone=not self.show_hud))
            extra = {"labels": True} if self.show_labels else {}
            if self.show_arrows:
                from bikesim.render import kinematics
                from bikesim.render.arrows import arrows as force_arrows
                y = batch.states[k]
                renderer = self.off.renderer
                extra["arrows"] = force_arrows(
                    y, batch.output_at(k), batch.inputs[k],
                    kinematics.poses(y, renderer.params, renderer.height_under(y)),
                    renderer.params)
            img = self.off.image(batch.states[k], hud=hud or None, dt=dt, **extra)
            self._write(img)
            self.count += 1
            self.next_time += self._scale(self.next_time) / self.fps

    def _scale(self, t):
        if not self.slow_motion:
            return 1.0
        from bikesim.teach.demos import time_scale_at
        return time_scale_at(self.captions, t)

    def _overlays(self, batch, k, t):
        """The window's HUD for step k of a batch (no key hint: a picture
        has no keys)."""
        from bikesim.render.info import hud_info
        y, out = batch.states[k], batch.output_at(k)
        info = hud_info(y, out, batch.inputs[k], t, self.events,
                        camera=self.off.camera.mode, time_scale=self._scale(t),
                        fps=self.fps, hint=False,
                        assist="demo" if self.captions is not None else "(a run)",
                        surface=None if self.off.view.course is None else
                        self.off.view.course.surface)
        return self._hud.overlays(y, out, info, self.off.size)

    def _write(self, img):
        if self.folder:
            save_png(img, self.folder / f"frame_{self.count:05d}.png")
        if self.encoder == "gif":
            from PIL import Image
            self._gif.append(Image.fromarray(img))
        elif self.encoder == "ffmpeg":
            if self._ffmpeg is None:
                h, w = img.shape[:2]
                self._ffmpeg = subprocess.Popen(
                    [ffmpeg_executable(), "-loglevel", "error", "-y", "-f", "rawvideo",
                     "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{self.fps:g}",
                     "-i", "-", "-pix_fmt", "yuv420p", str(self.video)],
                    stdin=subprocess.PIPE)
            self._ffmpeg.stdin.write(np.ascontiguousarray(img).tobytes())

    def close(self):
        if self.encoder == "gif" and self._gif:
            self._gif[0].save(self.video, save_all=True, append_images=self._gif[1:],
                              duration=int(round(1000 / self.fps)), loop=0)
            self._gif = []
        elif self._ffmpeg is not None:
            self._ffmpeg.stdin.close()
            self._ffmpeg.wait()
            self._ffmpeg = None
