"""Batch states from single walkers and walkers replaced in a batch (sharewalk.envs.rows,
sharewalk.noise.RandomStream.stack / replace_rows): every walker draws exactly what its
own stream would have drawn, however the blocks of draws made ahead line up."""

from typing import NamedTuple

import numpy as np
import pytest

from sharewalk.envs.rows import replace_rows, stack_rows
from sharewalk.noise import RandomStream, walker_seeds


def single(seed, used):
    s = RandomStream(walker_seeds(seed, 1), block=7)
    for _ in range(used):
        s.next()
    return s


@pytest.mark.parametrize("used", [(0, 0, 0), (3, 0, 10), (6, 7, 1)])
def test_stacked_streams_draw_what_each_walker_would_have(used):
    seeds = [11, 12, 13]
    stacked = RandomStream.stack([single(s, u) for s, u in zip(seeds, used, strict=True)])
    got = np.array([stacked.next() for _ in range(30)])
    for j, (s, u) in enumerate(zip(seeds, used, strict=True)):
        ref = RandomStream(walker_seeds(s, 1))
        expected = [ref.next()[0] for _ in range(u + 30)][u:]
        np.testing.assert_array_equal(got[:, j], expected)


@pytest.mark.parametrize("advance", [0, 2, 6, 13])
def test_replaced_walkers_start_their_own_stream_and_the_others_go_on(advance):
    batch = RandomStream(walker_seeds(5, 4), block=7)
    before = [batch.next() for _ in range(advance)]
    fresh = RandomStream.stack([single(21, 0), single(22, 2)])
    out = batch.replace_rows(np.array([1, 3]), fresh)
    got = np.array([out.next() for _ in range(20)])
    ref = RandomStream(walker_seeds(5, 4))
    expected_batch = np.array([ref.next() for _ in range(advance + 20)])[advance:]
    np.testing.assert_array_equal(got[:, 0], expected_batch[:, 0])
    np.testing.assert_array_equal(got[:, 2], expected_batch[:, 2])
    for col, (seed, used) in ((1, (21, 0)), (3, (22, 2))):
        r = RandomStream(walker_seeds(seed, 1))
        np.testing.assert_array_equal(got[:, col], [r.next()[0] for _ in range(used + 20)][used:])
    assert len(before) == advance


class State(NamedTuple):
    x: np.ndarray
    inner: tuple
    fixed: np.ndarray
    label: str


def test_tree_operations_keep_types_and_copy_arrays():
    states = [State(np.array([float(i)]), (np.array([i]), None), np.arange(3.0), "a") for i in range(4)]
    batch = stack_rows(states)
    assert isinstance(batch, State)
    np.testing.assert_array_equal(batch.x, [0, 1, 2, 3])
    np.testing.assert_array_equal(batch.fixed, [0, 1, 2])
    fresh = stack_rows([State(np.array([9.0]), (np.array([9]), None), np.arange(3.0), "a")])
    out = replace_rows(batch, np.array([2]), fresh, 4)
    np.testing.assert_array_equal(out.x, [0, 1, 9, 3])
    np.testing.assert_array_equal(out.inner[0], [0, 1, 9, 3])
    np.testing.assert_array_equal(batch.x, [0, 1, 2, 3])  # never written in place


def test_states_that_differ_where_they_are_not_per_walker_are_refused():
    with pytest.raises(ValueError, match="not per walker"):
        stack_rows([np.arange(3.0), np.arange(3.0) + 1])
    with pytest.raises(TypeError, match="of type object"):
        stack_rows([object(), 3])
