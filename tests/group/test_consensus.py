"""The group's centroid (thesis §9.8.2): exact on a complete graph, the Metropolis
consensus otherwise."""

import numpy as np
import pytest

from sharewalk.contract import Observation
from sharewalk.group import consensus
from sharewalk.group.controller import SocialForceController
from sharewalk.group.params import GroupOptions


def test_exact_centroid_per_group_of_the_present_walkers():
    px = np.array([0.0, 2.0, 4.0, 10.0, 20.0, 30.0])
    py = np.zeros(6)
    present = np.array([True, True, False, True, True, True])
    cx, _ = consensus.exact_centroid(px, py, present, 3)
    np.testing.assert_allclose(cx, [1.0, 1.0, 1.0, 20.0, 20.0, 20.0])


def test_metropolis_weights_are_symmetric_and_doubly_stochastic():
    rng = np.random.default_rng(1)
    px, py = rng.uniform(0, 10, 12), rng.uniform(0, 3, 12)
    adj = consensus.neighbours(px, py, np.ones(12, dtype=bool), 6, 4.0)
    w = consensus.metropolis_weights(adj)
    np.testing.assert_allclose(w, np.transpose(w, (0, 2, 1)))
    np.testing.assert_allclose(w.sum(axis=2), 1.0)
    assert np.all(w >= 0.0)


def test_metropolis_converges_to_the_average_at_the_rate_of_the_second_eigenvalue():
    """A line of 5 walkers 2 m apart hearing only their neighbours (range 2.5 m): the
    estimates reach the true centroid geometrically, |c_k - mean| <= |c_0 - mean| lambda_2^k."""
    px = np.arange(5) * 2.0
    py = np.zeros(5)
    present = np.ones(5, dtype=bool)
    adj = consensus.neighbours(px, py, present, 5, 2.5)
    assert not consensus.complete(adj, present)[0]
    w = consensus.metropolis_weights(adj)
    lam = np.sort(np.abs(np.linalg.eigvalsh(w[0])))[-2]
    assert lam < 1.0
    cx, cy = px.copy(), py.copy()
    e0 = np.linalg.norm(cx - px.mean())
    for k in range(1, 150):
        cx, cy = consensus.consensus_round(cx, cy, w)
        assert cx.sum() == pytest.approx(px.sum(), rel=1e-12)  # the sum is kept
        assert np.linalg.norm(cx - px.mean()) <= e0 * lam**k * (1 + 1e-9) + 1e-12
    assert np.abs(cx - 4.0).max() < 1e-6


def _line_obs(px):
    n = len(px)
    return Observation(t=0.0, x=px - 0.2, y=np.zeros(n), theta=np.zeros(n), v=np.zeros(n), omega=np.zeros(n))


def test_controller_centroid_exact_when_everybody_hears_everybody():
    c = SocialForceController([[50.0, 0.0]], 4)
    obs = _line_obs(np.array([0.0, 1.0, 2.0, 7.0]))
    s = c.init(4, obs)
    s, cmd = c.step(s, obs, 0.007)
    np.testing.assert_allclose(cmd.signals["centroid_x"], 2.5)


def test_controller_centroid_tracks_the_average_over_a_partial_graph():
    """Each step is one Metropolis round plus the own displacement (dynamic average
    consensus): for still walkers the estimates converge to the centroid."""
    c = SocialForceController([[50.0, 0.0]], 5, options=GroupOptions(communication_range=2.5))
    obs = _line_obs(np.arange(5) * 2.0)
    s = c.init(5, obs)
    for _ in range(200):
        s, cmd = c.step(s, obs, 0.007)
    np.testing.assert_allclose(cmd.signals["centroid_x"], 4.0, atol=1e-6)
    np.testing.assert_allclose(s.cx.sum(), (obs.x + 0.2).sum(), rtol=1e-12)
