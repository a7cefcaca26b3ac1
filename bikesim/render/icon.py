"""The window icon, drawn from shapes: a bicycle on a rounded blue tile.

``python -m bikesim.render.icon`` writes ``assets/icon.png``; a test decodes
the committed file and compares it with ``draw()`` pixel for pixel, so the
picture and the script cannot drift apart. Anti-aliased by distance fields,
numpy only.
"""

from __future__ import annotations

import pathlib
import struct
import sys
import zlib

import numpy as np

SIZE = 64
TILE = (0.16, 0.36, 0.62)
INK = (0.97, 0.97, 0.95)
ACCENT = (0.98, 0.62, 0.15)


def _segment(px, py, a, b):
    """Distance from each pixel to the segment a-b."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0, 1)
    return np.hypot(px - (ax + t * dx), py - (ay + t * dy))


def _cover(distance, half_width):
    """Pixel coverage of a stroke of the given half width (1 px ramp)."""
    return np.clip(half_width + 0.5 - distance, 0.0, 1.0)


def draw(size: int = SIZE) -> np.ndarray:
    """The icon as RGBA uint8, size x size (coordinates in a 64 grid)."""
    s = size / 64.0
    y, x = np.mgrid[0:size, 0:size] + 0.5
    px, py = x / s, y / s
    # rounded tile
    q = np.maximum(np.abs(np.stack([px - 32, py - 32])) - 24, 0)
    tile = np.clip(8.5 - np.hypot(q[0], q[1]), 0, 1) * s
    tile = np.clip(tile, 0, 1)
    rgb = np.zeros((size, size, 3)) + TILE
    alpha = tile
    ink = np.zeros((size, size))
    rear, front = (18.0, 40.0), (46.0, 40.0)
    for c in (rear, front):
        ink = np.maximum(ink, _cover(np.abs(np.hypot(px - c[0], py - c[1]) - 9.0), 1.6))
    crank, seat, head = (30.0, 40.0), (26.0, 24.0), (41.0, 24.0)
    for a, b in ((rear, crank), (crank, seat), (seat, rear), (seat, head),
                 (head, crank), (head, front), (head, (39.0, 19.0)),
                 ((23.0, 22.0), (29.0, 22.0))):
        ink = np.maximum(ink, _cover(_segment(px, py, a, b), 1.4))
    hubs = np.zeros((size, size))
    for c in (rear, front, crank):
        hubs = np.maximum(hubs, _cover(np.hypot(px - c[0], py - c[1]), 2.0))
    for colour, cover in ((INK, ink), (ACCENT, hubs)):
        rgb = rgb * (1 - cover[..., None]) + np.asarray(colour) * cover[..., None]
    img = np.concatenate([rgb, alpha[..., None]], axis=2)
    return np.round(np.clip(img, 0, 1) * 255).astype(np.uint8)


def png_bytes(rgba: np.ndarray) -> bytes:
    """A minimal RGBA PNG (no dependency beyond zlib)."""
    h, w = rgba.shape[:2]
    raw = b"".join(b"\x00" + rgba[r].tobytes() for r in range(h))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main(argv=None) -> int:
    from bikesim.resources import asset
    out = pathlib.Path(argv[0]) if argv else asset("icon.png")
    out.write_bytes(png_bytes(draw()))
    print(f"wrote {out} ({SIZE}x{SIZE})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
