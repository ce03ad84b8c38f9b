"""Static obstacle forces of the social force model (sharewalk.group.field)."""

import math

import numpy as np
import pytest
import shapely

from sharewalk import kernels
from sharewalk.group.field import ObstacleField, obstacle_forces
from sharewalk.planning import load_bundled_map

SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]
U0, R = 2.0, 0.5


@pytest.fixture(scope="module")
def department():
    m = load_bundled_map("department")
    return m, ObstacleField.from_map(m)


def _square(range_m=2.5):
    return ObstacleField([SQUARE], range_m=range_m, cell_m=1.0)


def _mag(d):
    return U0 / R * math.exp(-d / R)


def _one(field, p, w=(10.0, 10.0), vortex=True):
    out = field.forces([p[0]], [p[1]], [w[0]], [w[1]], U0, R, vortex)
    return tuple(float(a[0]) for a in out)


def test_the_department_field_builds_and_lists_nearby_obstacles(department):
    m, field = department
    assert len(field.polygons) == len(m.obstacle_polygons(include_walls=True))
    assert field.range_m == 2.5
    assert field.edges.dtype == np.float64 and field.edges.flags.c_contiguous and field.edges.shape[1] == 4
    assert field.obj_start[-1] == len(field.edges) and len(field.obj_start) == len(field.polygons) + 1
    assert field.cell_start[-1] == len(field.cell_obj) and len(field.cell_start) == field.nx * field.ny + 1
    for arr in (field.obj_start, field.cell_start, field.cell_obj):
        assert arr.dtype == np.int64 and arr.flags.c_contiguous


@pytest.mark.slow
def test_distance_is_shapelys_on_the_department_map(department):
    m, field = department
    polys = [shapely.Polygon(p) for p in m.obstacle_polygons(include_walls=True)]
    union = shapely.union_all(polys)
    xmin, ymin, xmax, ymax = m.bounds()
    rng = np.random.default_rng(1)
    x = rng.uniform(xmin - 4.0, xmax + 4.0, 400)
    y = rng.uniform(ymin - 4.0, ymax + 4.0, 400)
    pts = shapely.points(x, y)
    outside = ~shapely.intersects(union, pts)
    want = np.min([shapely.distance(p, pts) for p in polys], axis=0)
    got = field.distance(x, y)
    assert outside.sum() > 200
    assert np.allclose(got[outside], want[outside], rtol=0, atol=1e-12)
    # inside an obstacle: minus the distance to its boundary
    k = int(np.argmax([p.area for p in polys[: len(m.obstacles)]]))
    inner = shapely.Polygon(m.obstacle_polygons(include_walls=True)[k])
    pts_in = shapely.points(rng.uniform(*inner.bounds[0::2], 300), rng.uniform(*inner.bounds[1::2], 300))
    pts_in = pts_in[shapely.contains(inner, pts_in) & ~shapely.intersects(
        shapely.union_all([p for i, p in enumerate(polys) if i != k]), pts_in)]
    assert len(pts_in) > 10
    xi, yi = shapely.get_x(pts_in), shapely.get_y(pts_in)
    d = field.distance(xi, yi)
    assert np.all(d < 0)
    assert np.allclose(-d, shapely.distance(inner.boundary, pts_in), rtol=0, atol=1e-12)


def test_force_outside_a_square():
    field = _square()
    # right of the square: closest point (2, 1), d = 0.5, force along +x
    fx, fy, _, _, d = _one(field, (2.5, 1.0))
    assert d == pytest.approx(0.5, abs=1e-15)
    assert fx == pytest.approx(_mag(0.5), rel=1e-14) and fy == pytest.approx(0.0, abs=1e-15)
    # beyond a corner: closest point (2, 2), d = 0.5 sqrt 2, along (1, 1) / sqrt 2
    fx, fy, _, _, d = _one(field, (2.5, 2.5))
    dd = 0.5 * math.sqrt(2.0)
    assert d == pytest.approx(dd, rel=1e-14)
    assert fx == pytest.approx(_mag(dd) / math.sqrt(2.0), rel=1e-14)
    assert fy == pytest.approx(fx, rel=1e-14)


def test_inside_the_force_pushes_out_and_the_distance_is_negative():
    field = _square()
    # 0.3 from the left edge (closest point (0, 0.8)): pushed towards -x, out of the square
    fx, fy, _, _, d = _one(field, (0.3, 0.8))
    assert d == pytest.approx(-0.3, abs=1e-15)
    assert fx == pytest.approx(-_mag(0.3), rel=1e-14) and fy == pytest.approx(0.0, abs=1e-15)
    fx, fy, _, _, d = _one(field, (1.0, 1.9))  # near the top edge: pushed up
    assert d == pytest.approx(-0.1, abs=1e-15)
    assert fy == pytest.approx(_mag(0.1), rel=1e-13) and fx == pytest.approx(0.0, abs=1e-15)


def test_on_the_boundary_no_force_but_zero_distance():
    field = _square()
    for p in ((2.0, 1.0), (0.0, 0.0), (1.0, 0.0)):
        fx, fy, vx, vy, d = _one(field, p)
        assert (fx, fy, vx, vy) == (0.0, 0.0, 0.0, 0.0)
        assert d == 0.0


def test_the_cutoff_is_inclusive_at_range_m():
    field = _square(range_m=1.5)
    fx, _, _, _, d = _one(field, (3.5, 1.0))  # d == range_m exactly
    assert d == 1.5 and fx == pytest.approx(_mag(1.5), rel=1e-14)
    fx, fy, vx, vy, d = _one(field, (3.5 + 1e-9, 1.0))
    assert (fx, fy, vx, vy) == (0.0, 0.0, 0.0, 0.0)
    assert d == pytest.approx(1.5 + 1e-9, abs=1e-14)
    # far outside the grid: still the exact distance, no force
    fx, _, _, _, d = _one(field, (40.0, 1.0))
    assert fx == 0.0 and d == 38.0


def test_vortex_sign_follows_the_waypoint():
    field = _square()
    p = (2.5, 1.0)  # F_obs = (m, 0): CCW (0, m), CW (0, -m)
    m = _mag(0.5)
    _, _, vx, vy, _ = _one(field, p, w=(3.0, 5.0))  # waypoint above: CCW
    assert vx == pytest.approx(0.0, abs=1e-15) and vy == pytest.approx(m, rel=1e-14)
    _, _, vx, vy, _ = _one(field, p, w=(3.0, -5.0))  # below: CW
    assert vx == pytest.approx(0.0, abs=1e-15) and vy == pytest.approx(-m, rel=1e-14)
    for w in ((6.0, 1.0), p):  # waypoint along the force, or at the walker: a tie, CCW
        _, _, vx, vy, _ = _one(field, p, w=w)
        assert vy == pytest.approx(m, rel=1e-14)
    # with the vortex along (w - p) positive in every case
    rng = np.random.default_rng(3)
    px, py = rng.uniform(-2, 4, 200), rng.uniform(-2, 4, 200)
    wx, wy = rng.uniform(-5, 7, 200), rng.uniform(-5, 7, 200)
    fx, fy, vx, vy, _ = field.forces(px, py, wx, wy, U0, R)
    assert np.allclose(np.hypot(vx, vy), np.hypot(fx, fy), rtol=1e-12, atol=1e-15)  # one obstacle: a rotation
    assert np.allclose(vx * fx + vy * fy, 0.0, atol=1e-12)
    assert np.all(vx * (wx - px) + vy * (wy - py) >= 0.0)


def test_vortex_off_gives_zero_vortex_forces():
    field = _square()
    fx, fy, vx, vy, d = field.forces([2.5, 0.3], [1.0, 0.8], [3.0, 3.0], [5.0, 5.0], U0, R, vortex=False)
    assert np.all(vx == 0.0) and np.all(vy == 0.0)
    assert fx[0] > 0 and fx[1] < 0


def test_non_finite_positions_give_nan_distance_and_no_force():
    field = _square()
    fx, fy, vx, vy, d = field.forces([np.nan, 1.0, np.inf, 2.5], [1.0, -np.inf, 0.0, 1.0], 0.0, 5.0, U0, R)
    assert np.isnan(d[:3]).all() and d[3] == pytest.approx(0.5)
    for a in (fx, fy, vx, vy):
        assert np.all(a[:3] == 0.0)
    assert np.isnan(field.distance(np.nan, 0.0)).all()


def test_several_obstacles_sum():
    a = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    b = [[3.0, 0.0], [4.0, 0.0], [4.0, 1.0], [3.0, 1.0]]
    field = ObstacleField([a, b], range_m=2.5)
    fx, fy, _, _, d = _one(field, (1.5, 0.5))  # 0.5 from a, 1.5 from b
    assert d == pytest.approx(0.5)
    assert fx == pytest.approx(_mag(0.5) - _mag(1.5), rel=1e-13)


@pytest.mark.parametrize("bad, match", [
    (dict(polygons=[]), "at least one polygon"),
    (dict(polygons=[[[0, 0], [1, 0]]]), "polygon 0: expected at least 3"),
    (dict(polygons=[SQUARE, [[0, 0], [1, np.nan], [1, 1]]]), "polygon 1, vertex 1"),
    (dict(range_m=0.0), "range_m must be positive"),
    (dict(range_m=np.inf), "range_m must be positive"),
    (dict(cell_m=-1.0), "cell_m must be positive"),
    (dict(cell_m=np.nan), "cell_m must be positive"),
    (dict(cell_m=1e-6), "use larger cells"),
])
def test_invalid_fields_are_refused(bad, match):
    args = dict(polygons=[SQUARE], range_m=2.5, cell_m=1.0) | bad
    with pytest.raises(ValueError, match=match):
        ObstacleField(args["polygons"], range_m=args["range_m"], cell_m=args["cell_m"])


def test_invalid_force_parameters_are_refused():
    field = _square()
    with pytest.raises(ValueError, match="r must be positive"):
        field.forces([1.0], [1.0], [0.0], [0.0], U0, 0.0)
    with pytest.raises(ValueError, match="u0 must be finite"):
        field.forces([1.0], [1.0], [0.0], [0.0], np.nan, R)


@pytest.mark.parametrize("vortex", [True, False])
def test_kernel_equals_reference_on_the_department_map(department, vortex):
    m, field = department
    xmin, ymin, xmax, ymax = m.bounds()
    rng = np.random.default_rng(7)
    n = 500
    px = rng.uniform(xmin - 3.0, xmax + 3.0, n)
    py = rng.uniform(ymin - 3.0, ymax + 3.0, n)
    wx = px + rng.normal(0, 3.0, n)
    wy = py + rng.normal(0, 3.0, n)
    verts = np.vstack(field.polygons)[:20]  # on the boundary exactly
    px[:20], py[:20] = verts[:, 0], verts[:, 1]
    px[20], py[21], wx[22] = np.nan, np.inf, np.nan
    results = {}
    for backend in ("numpy", "numba"):
        with kernels.use(backend):
            results[backend] = field.forces(px, py, wx, wy, 3.0, 0.6, vortex)
    for a, b in zip(results["numpy"], results["numba"], strict=True):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12, equal_nan=True)
    assert np.count_nonzero(results["numba"][0]) > 100
    args = (*field._arrays, px, py, wx, wy, 3.0, 0.6, field.range_m, vortex)
    assert np.allclose(obstacle_forces.source(*args[:9], px[:60], py[:60], wx[:60], wy[:60], *args[13:]),
                       obstacle_forces.reference(*args[:9], px[:60], py[:60], wx[:60], wy[:60], *args[13:]),
                       rtol=1e-12, atol=1e-12, equal_nan=True)


@pytest.mark.slow  # the first compilation of the threaded kernel takes seconds
def test_threaded_kernel_equals_one_thread(department):
    _, field = department
    rng = np.random.default_rng(11)
    n = kernels.PARALLEL_MIN_BATCH + 3
    px, py = rng.uniform(-3, 33, n), rng.uniform(-3, 19, n)
    args = (*field._arrays, px, py, px + 1.0, py - 1.0, 2.0, 0.5, field.range_m, True)
    assert np.array_equal(obstacle_forces.threaded(*args), obstacle_forces.compiled(*args), equal_nan=True)
