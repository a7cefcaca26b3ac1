"""The shipped paths, drawn from their definitions:
``python -m bikesim.world.shapes`` writes ``config/paths/*.csv`` (a test
checks the committed files are what it draws).

* ``lane_change``: 20 m straight, a 3 m lane change to the right over a 25 m
  cosine-shaped transition, 40 m straight;
* ``circle_10m``: a closed circle of 10 m radius, turning right;
* ``slalom``: 10 m straight, eased over 10 m into six gates 10 m apart,
  alternately 1 m right and left of the centre line, eased out, 10 m straight;
* ``figure_eight``: a closed figure eight, 72 m by 22 m (tightest radius 9 m);
* ``double_lane_change``: 15 m, 2.5 m to the left over 12 m, 11 m there, back
  over 12 m, 25 m out (the lane_change course's road);
* ``town_loop``: a closed circuit of right turns of 12, 8, 20 and 6 m radius;
* ``straight_30m``: 30 m straight (the slow race's and the plank's road);
* ``straight_400m``: 400 m straight (the hill climb's and the speed bumps' road);
* ``oval``: a closed oval, two 120 m straights joined by half turns of 25 m
  radius (the rolling hills' road).
"""

from __future__ import annotations

import math
import sys

import numpy as np

STEP = 0.5     # m between the points written


def lane_change(offset=3.0, transition=25.0, lead=20.0, tail=40.0):
    x = np.arange(0.0, lead + transition + tail + STEP / 2, STEP)
    y = np.where(x < lead, 0.0, np.where(
        x < lead + transition, 0.5 * offset * (1 - np.cos(math.pi * (x - lead) / transition)),
        offset))
    return np.column_stack([x, y])


def circle(radius=10.0):
    a = np.linspace(0.0, 2 * math.pi, int(round(2 * math.pi * radius / STEP)) + 1)
    pts = np.column_stack([radius * np.sin(a), radius * (1 - np.cos(a))])
    pts[-1] = pts[0]
    return pts


def slalom(gates=6, spacing=10.0, amplitude=1.0, lead=10.0, tail=10.0):
    """Through the gate centres with zero slope at each (a cosine between
    them), eased in and out over one gate spacing (a half cosine)."""
    first = lead + spacing
    last = first + (gates - 1) * spacing
    x = np.arange(0.0, last + spacing + tail + STEP / 2, STEP)
    side = 1.0 if (gates - 1) % 2 == 0 else -1.0
    y = np.select(
        [x < lead, x < first, x <= last, x <= last + spacing],
        [0.0, 0.5 * amplitude * (1 - np.cos(math.pi * (x - lead) / spacing)),
         amplitude * np.cos(math.pi * (x - first) / spacing),
         0.5 * side * amplitude * (1 + np.cos(math.pi * (x - last) / spacing))], 0.0)
    return np.column_stack([x, y])


def gate_positions(gates=6, spacing=10.0, amplitude=1.0, lead=10.0):
    """(x, y) of the slalom's gate centres, alternately right and left."""
    first = lead + spacing
    return [(first + spacing * k, amplitude * (1 if k % 2 == 0 else -1))
            for k in range(gates)]


def figure_eight(a=36.0, b=11.0):
    """x = a sin t, y = b sin 2t; b near 0.3 a makes the tightest turn as
    wide as it can be for the size (0.25 a)."""
    t = np.linspace(0.0, 2 * math.pi, int(round(8 * a / STEP)) + 1)
    pts = np.column_stack([a * np.sin(t), b * np.sin(2 * t)])
    pts[-1] = pts[0]
    return pts


def double_lane_change(offset=2.5, lead=15.0, transition=12.0, lane=11.0, tail=25.0):
    """ISO 3888-1 in spirit, scaled to a bicycle: a lane, a cosine-shaped
    move of offset to the left, a lane there, back, and a lane out."""
    x = np.arange(0.0, lead + 2 * transition + lane + tail + STEP / 2, STEP)
    back = lead + transition + lane
    y = np.select(
        [x < lead, x < lead + transition, x < back, x < back + transition],
        [0.0, -0.5 * offset * (1 - np.cos(math.pi * (x - lead) / transition)), -offset,
         -0.5 * offset * (1 + np.cos(math.pi * (x - back) / transition))], 0.0)
    return np.column_stack([x, y])


def town_loop(straights=(40.0, 20.0), radii=(12.0, 8.0, 20.0, 6.0)):
    """A closed circuit of four right turns of different radii joined by
    straights; the last two straights are what closes it."""
    r1, r2, r3, r4 = radii
    l1, l2 = straights
    l3 = l1 + r1 - r2 - r3 + r4
    l4 = r1 + l2 + r2 - r3 - r4
    pts, pos, heading = [], np.zeros(2), 0.0
    for length, radius in zip((l1, l2, l3, l4), radii):
        d = np.array([math.cos(heading), math.sin(heading)])
        for t in np.arange(0.0, length, STEP):
            pts.append(pos + t * d)
        pos = pos + length * d
        centre = pos + radius * np.array([-math.sin(heading), math.cos(heading)])
        n = max(2, int(round(0.5 * math.pi * radius / STEP)))
        for k in range(n):
            a = heading - 0.5 * math.pi + 0.5 * math.pi * k / n
            pts.append(centre + radius * np.array([math.cos(a), math.sin(a)]))
        heading += 0.5 * math.pi
        pos = centre + radius * np.array([math.cos(heading - 0.5 * math.pi),
                                          math.sin(heading - 0.5 * math.pi)])
    pts.append(pts[0])
    return np.array(pts)


def straight(length=30.0):
    return np.column_stack([np.arange(0.0, length + STEP / 2, STEP), np.zeros(
        int(round(length / STEP)) + 1)])


def oval(length=120.0, radius=25.0):
    """Two straights joined by half turns to the right (town_loop's four
    quarter turns, two of them back to back)."""
    return town_loop((length, 0.0), (radius,) * 4)


SHAPES = {  # name: (drawing, what it is)
    "double_lane_change": (double_lane_change, "a double lane change: 2.5 m to the "
                           "left over 12 m, 11 m there, back over 12 m"),
    "town_loop": (town_loop, "a closed circuit of right turns of 12, 8, 20 and 6 m radius"),
    "straight_30m": (straight, "30 m straight"),
    "lane_change": (lane_change, "a 3 m lane change to the right over 25 m"),
    "circle_10m": (circle, "a closed circle of 10 m radius, turning right"),
    "slalom": (slalom, "six gates 10 m apart, 1 m either side"),
    "figure_eight": (figure_eight, "a closed figure eight, 72 m by 22 m"),
    "straight_400m": (lambda: straight(400.0), "400 m straight"),
    "oval": (oval, "a closed oval, two 120 m straights joined by half turns of 25 m radius"),
}


def csv_text(name) -> str:
    draw, what = SHAPES[name]
    pts = draw()
    lines = [f"# {name}: {what} (drawn by python -m bikesim.world.shapes)",
             "# metres, ground frame: x forward, y right", "x,y"]
    lines += [f"{x:.4f},{y:.4f}" for x, y in pts]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    from bikesim.world.path import PATH_DIR
    PATH_DIR.mkdir(exist_ok=True)
    for name in SHAPES:
        (PATH_DIR / f"{name}.csv").write_text(csv_text(name))
        print(f"wrote {PATH_DIR / name}.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
