"""The backdrop the scene is drawn on: the ground's checker texture and the
sky's screen-covering triangles (plain numpy, no OpenGL)."""

from __future__ import annotations

import numpy as np


def ground_texture(size=320, tiles=2):
    """Checker of 5 m squares with 1 m grid lines (sRGB bytes): one texture
    is 10 m, so the size is a multiple of ten pixels (256 put the lines
    0.977 m apart and doubled one every 10 m)."""
    i = np.arange(size)
    cell = size // tiles
    checker = ((i[:, None] // cell + i[None, :] // cell) % 2).astype(float)
    base = np.where(checker[..., None] > 0, (0.47, 0.58, 0.38), (0.42, 0.53, 0.34))
    line = size // (tiles * 5)
    grid = ((i % line) < 1)[:, None] | ((i % line) < 1)[None, :]
    img = np.where(grid[..., None], (0.58, 0.66, 0.50), base)
    return (np.clip(img, 0, 1) * 255).astype(np.uint8)


def sky_grid(columns=24, rows=32):
    """Triangles covering the screen (NDC), fine enough that the sky's
    gradient, computed at the vertices, looks smooth at any camera roll."""
    xs, ys = np.linspace(-1, 1, columns + 1), np.linspace(-1, 1, rows + 1)
    tris = []
    for i in range(columns):
        for j in range(rows):
            a, b = (xs[i], ys[j]), (xs[i + 1], ys[j])
            c, d = (xs[i + 1], ys[j + 1]), (xs[i], ys[j + 1])
            tris += [a, b, c, a, c, d]
    return np.array(tris, "f4")
