"""An .mp4 of a run needs no system ffmpeg: the video extra's imageio-ffmpeg
brings one; an ffmpeg on the PATH serves without it; with neither the
message says what to install."""
import struct
import sys

import pytest

from bikesim.cli import main
from bikesim.render import offscreen

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


@pytest.fixture
def no_ffmpeg_on_the_path(monkeypatch, tmp_path):
    """A PATH with no ffmpeg on it (the folder holds nothing)."""
    empty = tmp_path / "bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    assert offscreen.shutil.which("ffmpeg") is None


def _boxes(data):
    """The top-level ISO-BMFF boxes of an mp4: [(type, size)]."""
    boxes, at = [], 0
    while at + 8 <= len(data):
        size, kind = struct.unpack(">I4s", data[at:at + 8])
        if size == 1:
            size = struct.unpack(">Q", data[at + 8:at + 16])[0]
        assert size >= 8, f"bad box size {size} at byte {at}"
        boxes.append((kind.decode("latin-1"), size))
        at += size
    assert at == len(data), "the boxes do not tile the file"
    return boxes


def test_the_bundled_ffmpeg_is_used_without_one_on_the_path(no_ffmpeg_on_the_path):
    exe = offscreen.ffmpeg_executable()
    assert exe is not None and exe == imageio_ffmpeg.get_ffmpeg_exe()
    assert offscreen.check_video_encoder("ride.mp4") == "ffmpeg"


def test_an_mp4_is_written_with_no_ffmpeg_on_the_path(no_ffmpeg_on_the_path, tmp_path):
    trace = tmp_path / "short.csv"
    trace.write_text("time,lateral_force:hold\n0,0\n0.5,50\n0.7,0\n2.0,0\n")
    video = tmp_path / "ride.mp4"
    assert main(["run", str(trace), "--out", str(tmp_path / "log.csv"), "--fps", "10",
                 "--size", "160x96", "--video", str(video), "--no-progress"]) == 0
    data = video.read_bytes()
    boxes = _boxes(data)
    assert boxes[0][0] == "ftyp" and data[8:12] in (b"isom", b"mp42", b"iso5")
    assert {"moov", "mdat"} <= {kind for kind, _ in boxes}
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == 20                             # 2 s at 10 frames per second
    assert seconds == pytest.approx(2.0, abs=0.11)
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 96)
    first = next(reader)
    assert len(first) == 160 * 96 * 3
    assert max(first) - min(first) > 50             # a picture, not one flat colour
    reader.close()


def test_without_any_ffmpeg_the_message_says_what_to_install(monkeypatch,
                                                             no_ffmpeg_on_the_path):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)     # not installed
    with pytest.raises(offscreen.VideoError) as e:
        offscreen.check_video_encoder("ride.mp4")
    assert "needs ffmpeg" in str(e.value)
    assert "bikesim[video]" in str(e.value) and "apt install ffmpeg" in str(e.value)


def test_an_ffmpeg_on_the_path_serves_without_imageio_ffmpeg(monkeypatch, tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "ffmpeg").symlink_to(imageio_ffmpeg.get_ffmpeg_exe())
    monkeypatch.setenv("PATH", str(bin_dir))
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    assert offscreen.ffmpeg_executable() == str(bin_dir / "ffmpeg")
