"""Terrain in the world and on the screen: the shipped hill, bump, loop
and crosswind courses are the surfaces they say; a curved road's grid
follows its profile; height grid files round-trip; the scene's ground and
the bicycle stand on the surface; the HUD's grade and power."""
import math
import pathlib

import numpy as np
import pytest

from bikesim.physics import core
from bikesim.physics import surface_splines as ss
from bikesim.render import terrain as render_terrain
from bikesim.world import course as world_course
from bikesim.world import heightgrid, terrain

ROOT = pathlib.Path(__file__).resolve().parents[1]
FLAT_COURSES = ("lane_change", "slalom", "figure_eight", "town_loop", "slow_race", "plank")


def along(c, s):
    """(x, y, heading) of the course's road at s."""
    x, y, heading, _ = c.road.point_at(s)
    return x, y, heading


def height_and_grade(c, s):
    x, y, heading = along(c, s)
    return (render_terrain.height(c.surface, x, y),
            render_terrain.grade(c.surface, x, y, heading))


@pytest.mark.parametrize("name", FLAT_COURSES)
def test_the_level_courses_stay_flat(name):
    c = world_course.load(name)
    assert c.surface.tolist() == [0.0] and c.terrain.departure == 0.0


def test_the_hill_climb_is_300_m_at_6_percent_scored_by_time():
    c = world_course.load("hill_climb")
    assert c.surface[0] == ss.PROFILE and c.goal == "fastest"
    for s in (50.0, 190.0, 330.0):                    # on the climb
        h, g = height_and_grade(c, s)
        assert g == pytest.approx(0.06, abs=1e-12)
        assert h == pytest.approx(0.06 * (s - 40.0), abs=1e-10)
    assert height_and_grade(c, 20.0) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert height_and_grade(c, c.finish)[0] == pytest.approx(18.0, abs=1e-12)
    assert c.finish > 340.0                            # past the top


def test_the_speed_bumps_are_where_and_as_high_as_the_file_says():
    c = world_course.load("speed_bumps")
    for at, height in ((25.0, 0.075), (50.0, 0.06), (75.0, 0.04)):
        assert height_and_grade(c, at) == pytest.approx((height, 0.0), abs=1e-12)
    assert height_and_grade(c, 37.5) == pytest.approx((0.0, 0.0), abs=1e-15)


def test_the_crosswind_road_falls_to_its_left():
    c = world_course.load("crosswind")
    x, y, heading = along(c, 100.0)
    j = render_terrain.jets(c.surface, [x], [y + 1.0])[0]
    assert j[0] == pytest.approx(-0.02, abs=1e-12) and j[2] == pytest.approx(-0.02)


def test_the_rolling_hills_grid_follows_the_loops_profile_and_needs_the_brakes():
    c = world_course.load("rolling_hills")
    assert c.road.closed and c.surface[0] == ss.GRID
    # the grid on the centre line against the profile alone (its own spline)
    elevation = [[0, 0], [15, 0], [115, 5], [205, 5], [255, 0], [290, 0], [320, 1.2],
                 [350, 0]]
    s_pts, h_pts = np.array(elevation, float).T
    profile = terrain.line_profile(s_pts, h_pts, 2.0, period=c.road.length)
    s = c.road.s[::10]
    want = terrain.heights_along(profile, s, c.road.length)
    got = render_terrain.jets(c.surface, c.road.x[::10], c.road.y[::10])[:, 0]
    assert np.abs(got - want).max() <= c.terrain.departure + 1e-12
    assert c.terrain.departure < 0.01                  # m: the grid's smoothing
    grades = [height_and_grade(c, v)[1] for v in np.arange(0.0, c.road.length, 1.0)]
    assert min(grades) == pytest.approx(-0.10, abs=0.005)    # 10 % down
    assert max(grades) == pytest.approx(0.05, abs=0.003)     # 5 % up
    # free fall down the descent from 4 m/s: faster than the last turn allows
    v = math.sqrt(4.0 ** 2 + 2 * 9.81 * 5.0)
    assert math.degrees(math.atan(v * v / (9.81 * 25.0))) > 20.0


def test_a_straight_road_in_any_direction_is_a_profile_along_it(tmp_path):
    (tmp_path / "road.csv").write_text("x,y\n5,5\n" + f"{5 + 30 * 0.6},{5 + 30 * 0.8}\n")
    f = tmp_path / "c.toml"
    f.write_text('[road]\npath = "road.csv"\n[road.elevation]\n'
                 "points = [[0, 0], [30, 3]]\nspacing = 1.0\ncross_fall = 0.01\n")
    c = world_course.load(f)
    assert c.surface[0] == ss.PROFILE
    x, y, heading = along(c, 15.0)
    assert heading == pytest.approx(math.atan2(0.8, 0.6))
    h, g = height_and_grade(c, 15.0)
    assert (h, g) == pytest.approx((1.5, 0.1), abs=1e-12)


def test_a_height_grid_file_round_trips_and_becomes_the_courses_surface(tmp_path):
    rng = np.random.default_rng(7)
    surface = ss.grid((-10.0, -20.0), (2.0, 1.5), rng.normal(size=(30, 40)))
    heightgrid.save(tmp_path / "hills.csv", surface)
    assert np.array_equal(heightgrid.load(tmp_path / "hills.csv"), surface)
    f = tmp_path / "c.toml"
    f.write_text('[road]\npath = "straight_30m"\n[road.elevation]\ngrid = "hills.csv"\n')
    c = world_course.load(f)
    assert np.array_equal(c.surface, surface)
    assert tmp_path / "hills.csv" in c.inputs()         # never a run's output


# --- the scene
def test_the_ground_mesh_lies_on_the_surface_with_its_normals():
    for name in ("hill_climb", "rolling_hills", "speed_bumps"):
        c = world_course.load(name)
        vertices, indices = render_terrain.ground_mesh(c)
        rows = vertices[indices].astype(float)
        pick = rows[:: max(1, len(rows) // 2000)]
        j = render_terrain.jets(c.surface, pick[:, 0], pick[:, 2])
        assert pick[:, 1] == pytest.approx(j[:, 0], abs=1e-4)          # float32
        n = np.stack([-j[:, 1], np.ones(len(j)), -j[:, 2]], axis=1)
        n /= np.linalg.norm(n, axis=1)[:, None]
        assert np.abs(pick[:, 3:6] - n).max() < 1e-5
        # counter-clockwise from above: the side the normals face
        t = rows.reshape(-1, 3, 6)
        up = np.cross(t[:, 1, :3] - t[:, 0, :3], t[:, 2, :3] - t[:, 0, :3])[:, 1]
        assert np.all(up > 0)


def test_the_road_and_what_stands_beside_it_are_raised_to_the_terrain():
    from bikesim.render import meshes
    c = world_course.load("hill_climb")
    rows = meshes.course_meshes(c).astype(float)
    road = rows[np.all(np.abs(rows[:, 6:9] - meshes.ROAD) < 1e-6, axis=1)]
    j = render_terrain.jets(c.surface, road[:, 0], road[:, 2])
    assert road[:, 1] - j[:, 0] == pytest.approx(np.full(len(road), 0.01), abs=1e-4)
    trunks = rows[np.all(np.abs(rows[:, 6:9] - meshes.TRUNK) < 1e-6, axis=1)]
    assert trunks[:, 1].max() > 18.0          # the trees at the top stand on the hill


def test_the_bicycle_stands_on_the_terrain_under_its_rear_contact():
    from bikesim.physics.model import Model
    from bikesim.render import kinematics
    m, c = Model(), world_course.load("hill_climb")
    y = m.state(speed=5.0).vector.copy()
    y[core.X] = 190.0
    h = render_terrain.height(c.surface, y[core.X], y[core.Y])
    flat, raised = kinematics.poses(y, m.params), kinematics.poses(y, m.params, h)
    assert h == pytest.approx(9.0)
    assert raised.rear_contact == pytest.approx(flat.rear_contact + [0.0, h, 0.0])
    assert raised.rear_frame[:3, 3] == pytest.approx(flat.rear_frame[:3, 3] + [0, h, 0])


def test_the_scene_draws_the_terrain_and_the_bicycle_on_it():
    from bikesim.physics.model import Model
    from bikesim.render.camera import Camera
    from bikesim.render.scene import Renderer, create_offscreen_context, project, read_pixels
    ctx = create_offscreen_context()
    size = (320, 180)
    target = ctx.framebuffer(color_attachments=[ctx.texture(size, 3)])
    m = Model()
    y = m.state(speed=5.0).vector.copy()
    y[core.X] = 190.0
    r = Renderer(ctx, m.params, size)
    r.set_course(world_course.load("hill_climb"))
    cam = Camera(m.params, "chase")
    poses = r.render(y, cam, target, mask=True)
    mask = read_pixels(target, size).max(axis=2) > 0
    cam.update(poses, 0.0)
    poses = r.render(y, cam, target, mask=True)
    mask = read_pixels(target, size).max(axis=2) > 0
    col, row = project(poses.rear_wheel[:3, 3], cam, poses, size)
    assert mask[int(row) - 2:int(row) + 3, int(col) - 2:int(col) + 3].any()
    # the picture: the ground is drawn (no sky under the horizon) and has
    # contour lines across the climb (rows of the grass darker than others)
    r.render(y, cam, target)
    img = read_pixels(target, size).astype(float)
    grass = img[110:170, 5:40].mean(axis=1).sum(axis=1)
    assert grass.max() - grass.min() > 20


def test_the_hud_shows_grade_and_power():
    from bikesim.physics.model import Inputs, Model
    from bikesim.render.info import hud_info, readout_lines
    m, c = Model(), world_course.load("hill_climb")
    st = m.state(speed=5.0)
    y = st.vector.copy()
    y[core.X] = 190.0
    _, out, _, _ = m.evaluate(st, Inputs())
    out = out.copy()
    out[core.OUT_DRIVE_TORQUE] = 12.5
    info = hud_info(y, out, Inputs().as_array(), 0.0, surface=c.surface)
    assert info.grade == pytest.approx(0.06, abs=1e-12)
    assert info.power == pytest.approx(12.5 * y[core.REAR_WHEEL_RATE])
    assert f"power {info.power:6.0f} W   grade   6.0 %" in readout_lines(y, out, info)
    flat = hud_info(y, out, Inputs().as_array(), 0.0)
    assert flat.grade is None and not any("grade" in x for x in readout_lines(y, out, flat))


def test_the_crosswind_trace_blows_across_the_road_in_gusts():
    lines = [x for x in (ROOT / "config" / "traces" / "crosswind_gusts.csv").read_text()
             .splitlines() if x and not x.startswith("#")]
    assert lines[0] == "time,wind_speed,wind_direction"
    t, speed, direction = np.array([[float(v) for v in x.split(",")] for x in lines[1:]]).T
    assert np.all(np.diff(t) > 0) and t[-1] >= 40.0          # the 200 m at 5 m/s
    assert speed.min() >= 0 and 8.0 <= speed.max() <= 15.0
    # toward the right of the road (heading 0): a crosswind from the left
    assert np.all(np.abs(direction - math.pi / 2) < math.radians(30))


def test_height_jet_dispatches_profile_and_grid():
    """The terrain model evaluates every surface through surface.height_jet:
    PROFILE and GRID give their own module's jets there, bit for bit."""
    from bikesim.physics import surface
    from bikesim.physics import surface_splines as ss
    prof = ss.profile_from_points(np.array([0.0, 100.0, 200.0]),
                                  np.array([0.0, 6.0, 6.0]), spacing=2.0)
    xs = np.linspace(-1.0, 4.0, 6)
    heights = np.add.outer(0.1 * xs, 0.05 * xs ** 2)
    grd = ss.grid((-1.0, -1.0), (1.0, 1.0), heights)
    for surf, own in ((prof, ss.profile_jet), (grd, ss.grid_jet)):
        for x, y in ((50.0, 0.3), (1.3, 2.2), (0.7, -0.4)):
            via, direct = np.zeros(10), np.zeros(10)
            surface.height_jet(surf, x, y, via)
            own(surf, x, y, direct)
            assert np.array_equal(via, direct)
            assert np.all(np.isfinite(via))
