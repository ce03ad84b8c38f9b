"""The constant-velocity and social-force predictors (sharewalk.prediction)."""

import numpy as np
import pytest

from sharewalk._params import ParameterError
from sharewalk.prediction import (
    ConstantVelocity,
    ConstantVelocityParams,
    SceneContext,
    SocialForceParams,
    SocialForcePredictor,
)

DT = 0.4


def straight(p0, v, k=8, dt=DT):
    """(K, 2) positions of a walker at constant velocity, the last at p0 + v (k - 1) dt."""
    return np.asarray(p0, float)[None, :] + np.asarray(v, float)[None, :] * (np.arange(k) * dt)[:, None]


def future(p0, v, k=8, h=12, dt=DT):
    return np.asarray(p0, float)[None, :] + np.asarray(v, float)[None, :] * ((k - 1 + np.arange(1, h + 1)) * dt)[:, None]


def test_constant_velocity_extrapolates_a_straight_walker_exactly():
    hist = np.stack([straight([0, 0], [1.2, 0.3]), straight([5, 5], [-0.4, 0.9])])
    pred = ConstantVelocity().predict(hist, 12, DT)
    assert pred.shape == (2, 12, 2)
    np.testing.assert_allclose(pred[0], future([0, 0], [1.2, 0.3]), atol=1e-12)
    np.testing.assert_allclose(pred[1], future([5, 5], [-0.4, 0.9]), atol=1e-12)


def test_constant_velocity_least_squares_fit_averages_noise():
    hist = straight([0, 0], [1.0, 0.0])
    noisy = hist + np.array([[0, 0.0], [0, 0.1], [0, -0.1], [0, 0.1], [0, -0.1], [0, 0.1], [0, -0.1], [0, 0.1]])
    two = ConstantVelocity().predict(noisy[None], 12, DT)
    eight = ConstantVelocity(ConstantVelocityParams(fit_steps=8)).predict(noisy[None], 12, DT)
    # the last two observations say vy = +0.5 m/s; the fit over 8 nearly 0
    assert abs(two[0, -1, 1] - 0.1 - 0.5 * 12 * DT) < 1e-9
    assert abs(eight[0, -1, 1] - 0.1) < 0.2


def test_constant_velocity_nan_rows():
    hist = np.stack([straight([0, 0], [1.0, 0.0]), straight([3, 0], [0.0, 1.0]), straight([9, 9], [0, 0])])
    hist[0, -1] = np.nan            # last instant missed: velocity from instants 5 and 6, extrapolated
    hist[1, :-1] = np.nan           # seen once: stays
    hist[2] = np.nan                # never seen: NaN
    pred = ConstantVelocity().predict(hist, 12, DT)
    np.testing.assert_allclose(pred[0], future([0, 0], [1.0, 0.0]), atol=1e-12)
    np.testing.assert_allclose(pred[1], np.repeat(straight([3, 0], [0, 1])[-1:], 12, axis=0), atol=1e-12)
    assert np.isnan(pred[2]).all()
    hist[0, 3] = np.nan             # a gap inside the fit window: the baseline widens, still exact
    np.testing.assert_allclose(ConstantVelocity().predict(hist, 12, DT)[0], future([0, 0], [1.0, 0.0]), atol=1e-12)


def test_social_force_nan_rows_match_the_documented_state():
    hist = np.stack([straight([0, 0], [1.0, 0.0]), straight([3, 50], [0.0, 1.0]), straight([90, 9], [0, 0])])
    hist[0, -1] = np.nan
    hist[1, :-1] = np.nan
    hist[2] = np.nan
    pred = SocialForcePredictor().predict(hist, 12, DT)
    np.testing.assert_allclose(pred[0], future([0, 0], [1.0, 0.0]), atol=1e-9)
    np.testing.assert_allclose(pred[1], np.repeat(hist[1, -1:], 12, axis=0), atol=1e-9)   # standing
    assert np.isnan(pred[2]).all()


def test_lone_person_walks_straight_at_their_speed():
    hist = straight([1, 2], [1.1, -0.5])[None]
    sf = SocialForcePredictor().predict(hist, 12, DT)
    cv = ConstantVelocity().predict(hist, 12, DT)
    np.testing.assert_allclose(sf, cv, atol=1e-9)


def test_two_people_head_on_deviate_and_keep_apart():
    # 10 m apart, a 0.1 m lateral offset, 1.3 m/s each (the circular repulsion of Helbing &
    # Molnar's constants reacts late: at the predicted instants the centres
    # come 0.33 m close; unperturbed they would pass 0.1 m apart)
    a = straight([-6.0, 0.05], [1.3, 0.0])
    b = straight([6.0, -0.05], [-1.3, 0.0])
    pred = SocialForcePredictor().predict(np.stack([a, b]), 12, DT)
    gap = np.linalg.norm(pred[0] - pred[1], axis=1)
    assert gap.min() > 0.3
    assert pred[0, :, 1].max() > 0.3 and pred[1, :, 1].min() < -0.3       # both step aside
    assert pred[0, -1, 0] > pred[1, -1, 0]                                  # and pass each other


def test_a_person_walking_at_a_wall_stays_out_of_it():
    wall = SceneContext(walls=np.array([[2.0, -5.0, 2.0, 5.0]]))
    # straight at the wall and at 45 degrees
    hist = np.stack([straight([-6.0, 0.0], [1.3, 0.0]), straight([-5.0, 3.0], [0.9, -0.9])])
    hist[1] += [0.0, 10.0]      # far from the first
    pred = SocialForcePredictor().predict(hist, 12, DT, context=wall)
    assert pred[:, :, 0].max() < 2.0 - 0.1
    # the oblique one turns along the wall: still moving at the end, in -y
    assert pred[1, -1, 1] - pred[1, -2, 1] < -0.2
    free = SocialForcePredictor().predict(hist, 12, DT)
    assert free[:, -1, 0].max() > 2.5


def test_a_person_in_front_of_a_walker_moves_away_from_its_path():
    robot = SceneContext(robots=np.array([[0.0, 0.0, 1.0, 0.0]]))       # walker along y = 0 at 1 m/s
    hist = np.repeat(np.array([[[3.0, 0.3]]]), 8, axis=1)                 # standing just beside its path
    pred = SocialForcePredictor().predict(hist, 12, DT, context=robot)
    alone = SocialForcePredictor().predict(hist, 12, DT)
    np.testing.assert_allclose(alone[0], np.repeat(hist[0, -1:], 12, axis=0), atol=1e-12)
    assert pred[0, :, 1].max() > 0.8
    assert np.all(np.diff(pred[0, :6, 1]) >= 0.0)


def test_batch_invariance_far_apart():
    rng = np.random.default_rng(3)
    people = [straight(rng.uniform(-1, 1, 2) + [200.0 * i, 0.0], rng.normal(0, 1, 2)) for i in range(6)]
    ctx = SceneContext(walls=np.array([[0.0, 3.0, 1000.0, 3.0]]), robots=np.array([[0.0, -2.0, 1.0, 0.0]]))
    for c in (None, ctx):
        together = SocialForcePredictor().predict(np.stack(people), 12, DT, context=c)
        for i, p in enumerate(people):
            alone = SocialForcePredictor().predict(p[None], 12, DT, context=c)
            np.testing.assert_allclose(together[i], alone[0], atol=1e-9)


def test_known_goals_are_followed():
    hist = straight([0.0, 0.0], [1.0, 0.0])[None]
    ctx = SceneContext(goals=np.array([[2.8, 5.0]]))
    pred = SocialForcePredictor().predict(hist, 12, DT, context=ctx)
    assert pred[0, -1, 1] > 3.0 and abs(pred[0, -1, 0] - 2.8) < 1.0


def test_deterministic():
    rng = np.random.default_rng(0)
    hist = rng.uniform(0, 10, (20, 1, 2)) + rng.normal(0, 1, (20, 1, 2)) * (np.arange(8) * DT)[None, :, None]
    ctx = SceneContext(walls=np.array([[0, 0, 10, 0], [0, 10, 10, 10]]), robots=np.array([[5, 5, 0.5, 0]]))
    a = SocialForcePredictor().predict(hist, 12, DT, context=ctx)
    b = SocialForcePredictor().predict(hist, 12, DT, context=ctx)
    assert np.isfinite(a).all() and np.array_equal(a, b)


@pytest.mark.parametrize(("cls", "field", "value"), [
    (SocialForceParams, "tau", 0.0), (SocialForceParams, "people_range", -1.0),
    (SocialForceParams, "fov_weight", 1.5), (SocialForceParams, "substeps", 0),
    (SocialForceParams, "substeps", 2.5), (SocialForceParams, "people_strength", float("nan")),
    (SocialForceParams, "max_speed_factor", 0.5), (ConstantVelocityParams, "fit_steps", 1),
])
def test_bad_parameters_name_the_field(cls, field, value):
    with pytest.raises(ParameterError) as info:
        cls(**{field: value})
    assert info.value.field == field


@pytest.mark.parametrize("predictor", [ConstantVelocity(), SocialForcePredictor()])
def test_bad_arguments(predictor):
    with pytest.raises(ValueError, match="history"):
        predictor.predict(np.zeros((3, 8)), 12, DT)
    with pytest.raises(ValueError, match="horizon_steps"):
        predictor.predict(np.zeros((3, 8, 2)), 0, DT)
    with pytest.raises(ValueError, match="dt"):
        predictor.predict(np.zeros((3, 8, 2)), 12, -1.0)
    with pytest.raises(ValueError, match="goals"):
        predictor.predict(np.zeros((3, 8, 2)), 12, DT, context=SceneContext(goals=np.zeros((2, 2))))
    with pytest.raises(ValueError, match="walls"):
        SceneContext(walls=np.zeros((2, 3)))
