"""The group's centroid, computed by the walkers themselves (thesis §9.8.2).

Each walker needs the centroid of its group for the cohesion force (§9.4). When every
walker hears every other (a complete communication graph, the practical case) the
centroid is the exact average of the positions. When the communication range is short,
each walker keeps an estimate and averages it with its neighbours' by the Metropolis
weights, a distributed algorithm whose fixed point is the average:

``w_ij = 1 / (1 + max(n_i, n_j))`` for neighbours ``j != i`` (``n_i``: the neighbours of
``i``), ``w_ii = 1 - sum_j w_ij``. ``W`` is symmetric and doubly stochastic, so
``c <- W c`` keeps the sum of the estimates and converges geometrically, at the rate of
the second largest eigenvalue modulus of ``W``, to the average over each connected part
of the graph. The positions move, so each round first adds each walker's own
displacement since the last one (dynamic average consensus):
``c(k+1) = W (c(k) + p(k+1) - p(k))``, which keeps ``sum c = sum p`` exactly and, on a
complete graph (``W = 1 1^T / n``), gives the exact centroid at every step.

Arrays are batch-first over all walkers, groups laid out in consecutive blocks of
``group_size`` (``B = G * n``); walkers not ``present`` (arrived, or with a broken
position) take no part.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def exact_centroid(px: FloatArray, py: FloatArray, present: BoolArray, group_size: int) -> tuple[FloatArray, FloatArray]:
    """The average of the present walkers' positions of each group, for each walker
    ((B,) arrays; NaN for a group with nobody present)."""
    g = _groups(present, group_size)
    w = g.astype(float)
    n = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = np.where(g, px.reshape(g.shape), 0.0).sum(axis=1) / n
        cy = np.where(g, py.reshape(g.shape), 0.0).sum(axis=1) / n
    return np.repeat(cx, group_size), np.repeat(cy, group_size)


def neighbours(px: FloatArray, py: FloatArray, present: BoolArray, group_size: int,
               communication_range: float | None) -> NDArray[np.bool_]:
    """(G, n, n) adjacency: present walkers of one group closer than the range
    (``None``: all of them), without self-loops."""
    g = _groups(present, group_size)
    x = px.reshape(g.shape)
    y = py.reshape(g.shape)
    both = g[:, :, None] & g[:, None, :]
    if communication_range is not None:
        with np.errstate(invalid="ignore"):
            both &= np.hypot(x[:, :, None] - x[:, None, :], y[:, :, None] - y[:, None, :]) < communication_range
    n = group_size
    both &= ~np.eye(n, dtype=bool)[None]
    return both


def metropolis_weights(adjacency: NDArray[np.bool_]) -> FloatArray:
    """(G, n, n) Metropolis weights of an adjacency (symmetric, doubly stochastic)."""
    deg = adjacency.sum(axis=2)
    w = np.where(adjacency, 1.0 / (1.0 + np.maximum(deg[:, :, None], deg[:, None, :])), 0.0)
    n = adjacency.shape[1]
    idx = np.arange(n)
    w[:, idx, idx] = 1.0 - w.sum(axis=2)
    return w


def complete(adjacency: NDArray[np.bool_], present: BoolArray) -> NDArray[np.bool_]:
    """(G,) whether the graph of each group's present walkers is complete."""
    g = present.reshape(adjacency.shape[:2])
    k = g.sum(axis=1)
    return adjacency.sum(axis=(1, 2)) == k * (k - 1)


def consensus_round(cx: FloatArray, cy: FloatArray, weights: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``c <- W c`` for each group ((B,) estimates, (G, n, n) weights)."""
    g, n, _ = weights.shape
    c = np.stack([cx.reshape(g, n), cy.reshape(g, n)], axis=-1)
    out = np.einsum("gij,gjk->gik", weights, c)
    return out[..., 0].reshape(-1), out[..., 1].reshape(-1)


def _groups(present: BoolArray, group_size: int) -> BoolArray:
    present = np.asarray(present, dtype=bool)
    if group_size < 1 or present.size % group_size:
        raise ValueError(f"a batch of {present.size} walkers is not a whole number of groups of {group_size}")
    return present.reshape(-1, group_size)
