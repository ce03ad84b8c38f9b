"""Issue 13 part 6: the clearance annotation of a path (Path.set_clearance, clearance_at)
and its computation from a map (sharewalk.sim.world.clearance_profile)."""

import math

import numpy as np
import pytest

from sharewalk.geometry import Path
from sharewalk.geometry.path import PathError
from sharewalk.sim.world import World, clearance_profile

PATH = Path.line((0.0, 0.0), (10.0, 0.0))


def fresh():
    return Path.line((0.0, 0.0), (10.0, 0.0))


def test_no_profile_is_open_space():
    c = fresh().clearance_at(np.array([[0.0, 5.0], [10.0, 20.0]]))
    assert c.shape == (2, 2) and np.all(c == np.inf)
    assert fresh().clearance is None


def test_interpolation_and_ends():
    p = fresh()
    p.set_clearance([0.0, 4.0, 10.0], [1.0, 0.0, 3.0])
    assert p.clearance_at(np.array([-1.0, 0.0, 2.0, 4.0, 7.0, 10.0, 12.0])).tolist() == [1.0, 1.0, 0.5, 0.0, 1.5,
                                                                                        3.0, 3.0]
    assert float(p.clearance_at(3.0)) == 0.25
    assert np.isnan(p.clearance_at(np.array([np.nan])))[0]
    p.set_clearance(None)
    assert p.clearance is None and p.clearance_at(1.0) == np.inf


def test_the_profile_is_copied_and_read_only():
    p = fresh()
    s, c = np.array([0.0, 10.0]), np.array([1.0, 2.0])
    p.set_clearance(s, c)
    c[0] = 99.0
    assert float(p.clearance_at(0.0)) == 1.0
    with pytest.raises(ValueError):
        p.clearance[1][0] = 5.0


@pytest.mark.parametrize(("s", "c", "match"), [
    ([[0.0, 1.0]], [[1.0, 1.0]], "1-D"),
    ([0.0, 1.0], [1.0], "same length"),
    ([], [], "at least one"),
    ([0.0, math.nan], [1.0, 1.0], "finite"),
    ([0.0, 1.0, 1.0], [1.0, 1.0, 1.0], "increasing"),
    ([0.0, 2.0, 1.0], [1.0, 1.0, 1.0], "increasing"),
    ([-0.1, 1.0], [1.0, 1.0], "within"),
    ([0.0, 10.5], [1.0, 1.0], "within"),
    ([0.0, 1.0], [1.0, math.inf], "finite"),
    ([0.0, 1.0], [1.0, math.nan], "finite"),
    ([0.0, 1.0], [-0.01, 1.0], ">= 0"),
])
def test_validation(s, c, match):
    p = fresh()
    with pytest.raises(PathError, match=match):
        p.set_clearance(s, c)
    assert p.clearance is None  # a rejected profile leaves the path as it was


def test_a_single_point_profile_is_constant():
    p = fresh()
    p.set_clearance([5.0], [0.7])
    assert p.clearance_at(np.array([0.0, 10.0])).tolist() == [0.7, 0.7]


def test_the_annotation_leaves_evaluation_alone():
    p = fresh()
    before = p.evaluate(np.linspace(0, 10, 7))
    p.set_clearance([0.0, 10.0], [0.0, 0.0])
    after = p.evaluate(np.linspace(0, 10, 7))
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)


def test_clearance_profile_from_a_world():
    # a box 1 m above the line, from x = 4 to 6: the clearance dips to 1 m there
    world = World([[(4.0, 1.0), (6.0, 1.0), (6.0, 2.0), (4.0, 2.0)]])
    s, c = clearance_profile(PATH, world, spacing=0.1)
    assert s[0] == 0.0 and s[-1] == PATH.length and np.all(np.diff(s) <= 0.1 + 1e-12)
    expected = np.hypot(np.maximum(np.maximum(4.0 - s, s - 6.0), 0.0), 1.0)
    np.testing.assert_allclose(c, expected, rtol=1e-12)
    p = fresh()
    p.set_clearance(s, c)
    assert float(p.clearance_at(5.0)) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        clearance_profile(PATH, world, spacing=0.0)


def test_clearance_profile_is_zero_inside_an_obstacle():
    world = World([[(4.0, -1.0), (6.0, -1.0), (6.0, 1.0), (4.0, 1.0)]])
    s, c = clearance_profile(PATH, world, spacing=0.5)
    assert np.all(c[(s >= 4.0) & (s <= 6.0)] == 0.0) and np.all(c >= 0.0)
