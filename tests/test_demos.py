"""Every demo runs headless and its claim holds; captions reach the frames."""
import numpy as np
import pytest

from bikesim.cli import main
from bikesim.teach import demos


def test_demo_list(capsys):
    assert main(["demo", "--list"]) == 0
    out = capsys.readouterr().out
    for name in ("self_stability", "weave", "capsize", "countersteer",
                 "rider_lean", "two_mass_skate"):
        assert name in out


@pytest.mark.parametrize("name", sorted(demos.DEMOS))
def test_every_demo_runs_headless_and_its_claim_holds(name, capsys):
    assert main(["demo", name]) == 0
    out = capsys.readouterr().out
    assert "shown: " in out and "NOT shown" not in out
    assert demos.DEMOS[name].captions[0][2] in out      # captions printed


def test_a_demo_whose_claim_fails_says_so(capsys, monkeypatch):
    # the same push below the weave speed is not self-stable
    demo = demos.DEMOS["self_stability"]
    monkeypatch.setitem(demos.DEMOS, "self_stability",
                        demos.Demo(**{**demo.__dict__, "sets": ("initial.speed=2.5",)}))
    assert main(["demo", "self_stability"]) == 1
    assert "NOT shown" in capsys.readouterr().out


def test_unknown_demo_is_a_clear_error(capsys):
    assert main(["demo", "wobble"]) == 2
    assert "unknown demo 'wobble'" in capsys.readouterr().err


def test_demo_frames_carry_the_captions_and_the_hud(tmp_path):
    import pygame
    imgs = {}
    for hud in ("--hud", "--no-hud"):
        frames = tmp_path / hud
        assert main(["demo", "countersteer", "--frames", str(frames), "--fps", "2",
                     "--size", "480x270", hud, "--no-slow-motion"]) == 0
        files = sorted(frames.glob("*.png"))
        assert len(files) == 8                            # 4 s at 2 fps
        # rows first, as the picture is seen (t = 0.5 s)
        imgs[hud] = pygame.surfarray.array3d(pygame.image.load(str(files[1]))).swapaxes(0, 1)
    white = {k: img.min(axis=2) > 220 for k, img in imgs.items()}
    # without the HUD the caption sits at the bottom, clear of the bicycle
    assert white["--no-hud"][200:260].sum() > 200
    assert white["--no-hud"][:60, :160].sum() == 0       # nothing top left
    # with it: the readout's text top left, the gauges and the strip chart at
    # the bottom, and the caption above them
    differ = np.abs(imgs["--hud"].astype(int) - imgs["--no-hud"]).max(axis=2) > 30
    assert differ[10:50, 10:110].mean() > 0.5             # the readout's panel
    assert white["--hud"][120:205].sum() > 200
    assert differ[-60:, -150:].mean() > 0.3               # the chart, bottom right
    assert differ[-60:, :60].mean() > 0.3                 # the speedometer


def test_demo_in_the_window():
    import os
    import pathlib
    import subprocess
    import sys
    root = pathlib.Path(__file__).resolve().parents[1]
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy",
               PYTHONPATH=str(root))
    r = subprocess.run([sys.executable, "-m", "bikesim", "demo", "rider_lean",
                        "--window"], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert "shown: " in r.stdout and "Traceback" not in r.stderr


def test_a_demos_key_moment_is_slowed_on_frames_and_on_the_ride(tmp_path):
    import pathlib
    import sys

    import pygame

    from bikesim.loop import config
    from bikesim.physics.model import Model
    from bikesim.ride import RideController
    frames = tmp_path / "f"
    assert main(["demo", "countersteer", "--frames", str(frames), "--fps", "2",
                 "--size", "160x90", "--no-hud"]) == 0
    # 0 and 0.5 s, then the key moment 0.5-1.5 s at 8 frames a second, then
    # 1.5 to 3.5 s at 2 again
    assert len(list(frames.glob("*.png"))) == 1 + 8 + 5
    # the window's ride controller, paced by a frame clock (no window)
    sys.path.insert(0, str(pathlib.Path(__file__).parent))
    import person as P
    demo = demos.DEMOS["countersteer"]
    clock = P.FrameClock()
    ride = RideController(pygame, Model(), config.load(sets=list(demo.sets)), clock=clock,
                          source=demos.trace_of(demo), demo=demo, slow_motion=True)
    times, captions = [], []

    def each(r):
        clock.tick()
        times.append(r.engine.t)
        captions.append((r.engine.t, r.timeline.caption))
    ride.run(each_frame=each, max_frames=240)
    t = np.array(times)
    rate = np.diff(t) * 60                                   # simulated s per real s
    assert np.allclose(rate[(t[1:] > 0.1) & (t[1:] < 0.45)], 1.0, atol=0.07)
    assert np.allclose(rate[(t[1:] > 0.6) & (t[1:] < 1.4)], 0.25, atol=0.05)
    for when, text in captions:                              # the caption of the moment
        assert text == demos.caption_at(demo, when)
