"""The people and the limit cycles in the group figures and animation."""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from sharewalk.group.controller import SocialForceController
from sharewalk.group.limit_cycles import oval_rho
from sharewalk.group.params import LimitCycleParams
from sharewalk.group.sim import GroupSimSettings, simulate_group
from sharewalk.group.users import GroupUsers
from sharewalk.people import ScriptedPeople, ScriptedPerson
from sharewalk.viz.group import (
    animate_group,
    limit_cycle_curve,
    limit_cycle_info,
    oval_heading,
    plot_distance_histogram,
    plot_group,
    plot_limit_cycle_shapes,
    select_group,
)


def test_limit_cycle_curve_lies_on_rho_zero():
    b1, b2, nu, x_c = LimitCycleParams().curve()
    person, h = (1.0, 2.0), (math.cos(0.7), math.sin(0.7))
    x, y = limit_cycle_curve(person, h, b1, b2, nu, x_c)
    dx, dy = x - person[0], y - person[1]
    x1 = h[0] * dx + h[1] * dy + x_c  # the frame of limit_cycle_force: the person at [x_c, 0]
    x2 = -h[1] * dx + h[0] * dy
    assert np.allclose(oval_rho(x1, x2, b1, b2, nu), 0.0, atol=1e-9)


@pytest.fixture(scope="module")
def stacked():
    """Two groups of two walkers, each with its own crossing person (here: the same), 4 s."""
    lc = LimitCycleParams()
    ctrl = SocialForceController([[10.0, 0.0]], 2, limit_cycle=lc)
    crowd = ScriptedPeople([ScriptedPerson.constant((4.0, -3.0), (0.0, 1.0)),
                            ScriptedPerson.constant((6.0, 0.3), (0.0, 0.0))])
    pose = [[0, -0.6, 0], [0, 0.6, 0]] * 2
    return simulate_group(ctrl, GroupUsers(["cooperative"] * 4, 1.0), pose, GroupSimSettings(duration=4.0, dt=0.05),
                          crowd=crowd, info={"limit_cycle": limit_cycle_info(lc), "footprint_radius": 0.4})


def test_select_group(stacked):
    one = select_group(stacked, 1)
    assert one.batch == 2 and one.info["people"]["x"].shape[1] == 1
    assert np.array_equal(one.log["x"], stacked.log["x"][:, 2:4], equal_nan=True)
    assert oval_heading(one, (6.0, 0.3)) == pytest.approx((-1.0, 0.0), abs=0.1)


@pytest.mark.slow
def test_figures_and_animation_with_people(stacked, tmp_path):
    one = select_group(stacked, 0)
    assert isinstance(plot_group(one, instants=[0.0, 3.0]), Figure)
    assert isinstance(plot_limit_cycle_shapes({"oval": one}), Figure)
    assert isinstance(plot_distance_histogram({"a": [0.5, 1.0, None], "b": [2.0]}, contact_m=0.65), Figure)
    out = animate_group(one, tmp_path / "people", writer="gif", fps=5)
    assert out.suffix == ".gif" and out.stat().st_size > 0
