"""Batch states assembled from single walkers, and walkers replaced in a batch.

The simulator's states are batch-first: named tuples (or tuples) of ``(B, ...)`` arrays,
with the walkers' random streams (:class:`~sharewalk.noise.RandomStream`) alongside. An
environment that resets walkers one at a time needs two operations on such states:

* :func:`stack_rows` builds the state of a batch from the states of single walkers (each
  made by the part's own ``init`` for a batch of one, with that walker's seed);
* :func:`replace_rows` puts fresh walkers in some rows of a batch state.

Both keep each walker exactly as its own single state would have evolved (the random
streams included), which is what makes a vector environment of ``B`` walkers equal to
``B`` single environments. A leaf they do not know (an object that is neither an array, a
tuple, a random stream, ``None``, a plain scalar nor a part of the same type for every
walker, such as the law a ``follow`` user steers with) is an error naming its type.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..noise import RandomStream

_SCALARS = (bool, int, float, str, np.generic)


def _is_tuple(value: Any) -> bool:
    return isinstance(value, tuple)


def _rebuild(template: tuple, items: list[Any]) -> tuple:
    """A tuple of the same kind as ``template`` (named tuples keep their type)."""
    return type(template)(*items) if hasattr(template, "_fields") else tuple(items)


def stack_rows(states: list[Any]) -> Any:
    """The batch state of the single-walker ``states`` (each for a batch of one), in order.

    Arrays whose first axis has length 1 are the walker's rows and are concatenated; other
    leaves (fixed-size arrays, scalars) must be equal in every state and are kept once.
    """
    first = states[0]
    if first is None:
        if any(s is not None for s in states):
            raise TypeError("a state is None for some walkers and not for others")
        return None
    if isinstance(first, RandomStream):
        return RandomStream.stack(list(states))
    if isinstance(first, np.ndarray):
        if first.ndim and first.shape[0] == 1:
            return np.concatenate(states, axis=0)
        if any(not np.array_equal(first, s, equal_nan=True) for s in states[1:]):
            raise ValueError(f"a state array of shape {first.shape} is not per walker and differs between walkers")
        return first
    if _is_tuple(first):
        return _rebuild(first, [stack_rows([s[i] for s in states]) for i in range(len(first))])
    if isinstance(first, _SCALARS):
        if any(s != first for s in states[1:]):
            raise ValueError(f"a scalar state ({first!r}) differs between walkers")
        return first
    if all(type(s) is type(first) for s in states[1:]):
        # a part, not a state: the law a ``follow`` user steers with (parts keep no state of
        # their own, the contract of sharewalk.contract; their state is in the arrays beside)
        return first
    raise TypeError(f"cannot assemble a batch from a state of type {type(first).__name__}")


def replace_rows(state: Any, rows: NDArray[np.intp], fresh: Any, batch: int) -> Any:
    """``state`` (a batch of ``batch`` walkers) with rows ``rows`` (ascending, unique)
    replaced by the walkers of ``fresh`` (a state of ``len(rows)`` walkers, in order).

    Arrays are copied, never written in place (states may share arrays between fields).
    The random streams of ``state`` and ``fresh`` are consumed: use only the result.
    """
    if state is None:
        if fresh is not None:
            raise TypeError("a state is None in the batch and not in the fresh walkers")
        return None
    if isinstance(state, RandomStream):
        return state.replace_rows(rows, fresh)
    if isinstance(state, np.ndarray):
        if state.ndim and state.shape[0] == batch:
            out = state.copy()
            out[rows] = fresh
            return out
        return state
    if _is_tuple(state):
        return _rebuild(state, [replace_rows(a, rows, b, batch) for a, b in zip(state, fresh, strict=True)])
    if isinstance(state, _SCALARS) or type(state) is type(fresh):  # scalars, and parts (stack_rows)
        return state
    raise TypeError(f"cannot replace walkers in a state of type {type(state).__name__}")
