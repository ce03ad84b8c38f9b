"""Per-walker random streams for batched simulations (users, sensors, estimators).

Every simulated walker draws from its own generator, spawned from the scenario seed
(``SeedSequence(seed).spawn(B)``), so walker ``i`` of a batch behaves exactly as a single
run with the same child seed: a batch of N equals N single runs. Draws are made in
blocks so that a batch of 10 000 walkers costs one generator call per walker every
``block`` steps, not per step.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def walker_seeds(seed: int | np.random.SeedSequence, batch: int,
                 offset: int = 0) -> list[np.random.SeedSequence]:
    """Child seed sequences of walkers ``offset .. offset + batch - 1``."""
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (offset + i,))
            for i in range(batch)]


#: Spawn-key branch of the walkers' own sensor noise (encoders), apart from the users'.
_PLANT_BRANCH = 0x5EED


def plant_seeds(seed: int | np.random.SeedSequence, batch: int,
                offset: int = 0) -> list[np.random.SeedSequence]:
    """Child seeds of the walkers' sensor noise: independent of :func:`walker_seeds`
    (another spawn-key branch), one per walker, so a batch of N still equals N runs."""
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    branch = np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (_PLANT_BRANCH,))
    return walker_seeds(branch, batch, offset)


class RandomStream:
    """Standard normal and uniform draws of shape ``(B,)`` per call, one independent
    stream per walker.

    A stream is *stateful* (it is a generator): stepping a saved state that holds one twice
    draws different numbers. States that hold one say so (``DiffDriveState.noise``, the
    users' ``UserState.noise``); rebuild them with ``init`` and the same seed to replay.
    """

    def __init__(self, seeds: list[np.random.SeedSequence], block: int = 512) -> None:
        self._gens = [np.random.default_rng(s) for s in seeds]
        self._normal = _Blocks(self._gens, block, lambda g, n: g.standard_normal(n))
        self._uniform = _Blocks(self._gens, block, lambda g, n: g.random(n))

    def __len__(self) -> int:
        return len(self._gens)

    def next(self) -> NDArray[np.float64]:
        """Standard normal draws of shape ``(B,)``."""
        return self._normal.next()

    def uniform_next(self) -> NDArray[np.float64]:
        """Uniform draws in [0, 1) of shape ``(B,)``, from a block of their own."""
        return self._uniform.next()

    def uniform(self, low: float, high: float) -> NDArray[np.float64]:
        """One uniform draw per walker (for parameters drawn once at the start)."""
        return np.array([g.uniform(low, high) for g in self._gens])

    # ------------------------------------------------------------ rows of a batch
    # Environments that reset walkers one at a time (sharewalk.envs) assemble a batch from
    # streams made for single walkers, and replace some walkers' streams by fresh ones.
    # Both keep every walker's sequence of draws exactly as its own stream would give it:
    # the draws a stream made ahead (its block) move with its walker, and the others' blocks
    # are extended by drawing further from their own generators, which is what their next
    # block would have drawn.

    @classmethod
    def stack(cls, streams: list[RandomStream]) -> RandomStream:
        """One stream whose walkers are those of ``streams``, in order (each walker draws
        exactly what it would have drawn from its own stream)."""
        if not streams:
            raise ValueError("stack needs at least one stream")
        out = cls.__new__(cls)
        out._gens = [g for s in streams for g in s._gens]
        out._normal = _Blocks.joined(out._gens, [s._normal for s in streams])
        out._uniform = _Blocks.joined(out._gens, [s._uniform for s in streams])
        return out

    def replace_rows(self, rows: NDArray[np.intp], other: RandomStream) -> RandomStream:
        """A stream in which walkers ``rows`` (ascending, unique) are those of ``other`` (one
        per row, in order) and the other walkers keep their own streams. ``self`` and
        ``other`` must not be used afterwards (they share generators with the result)."""
        rows = np.asarray(rows, dtype=np.intp)
        if len(rows) != len(other):
            raise ValueError(f"{len(rows)} rows to replace with a stream of {len(other)} walkers")
        keep = np.setdiff1d(np.arange(len(self)), rows)
        order = np.argsort(np.concatenate([keep, rows]), kind="stable")  # back to row order
        parts = [self._subset(keep), other]
        joined = RandomStream.stack(parts)
        return joined._subset(order)

    def _subset(self, rows: NDArray[np.intp]) -> RandomStream:
        """The stream of walkers ``rows`` (with their blocks of draws made ahead)."""
        out = RandomStream.__new__(RandomStream)
        out._gens = [self._gens[i] for i in rows]
        out._normal = self._normal.subset(out._gens, rows)
        out._uniform = self._uniform.subset(out._gens, rows)
        return out


#: The former name of :class:`RandomStream` (it draws uniforms too).
NormalStream = RandomStream


class _Blocks:
    """Draws of one distribution, made ``block`` at a time per walker generator."""

    def __init__(self, gens: list[np.random.Generator], block: int, draw) -> None:  # noqa: ANN001
        self._gens, self._block, self._draw = gens, int(block), draw
        self._buf = np.empty((0, len(gens)))  # (block, B): each step's draws are one contiguous row
        self._pos = 0

    def remaining(self) -> NDArray[np.float64]:
        """The draws made ahead and not used yet: ``(R, B)``."""
        return self._buf[self._pos:]

    @classmethod
    def joined(cls, gens: list[np.random.Generator], parts: list[_Blocks]) -> _Blocks:
        """The blocks of several streams side by side (``gens``: all their generators, in
        order): each column keeps its draws made ahead, and the shorter columns draw further
        from their own generators (what their next block would have drawn first)."""
        first = parts[0]
        depth = max(p.remaining().shape[0] for p in parts)
        columns = []
        for p in parts:
            rem = p.remaining()
            if rem.shape[0] < depth:
                more = np.stack([p._draw(g, depth - rem.shape[0]) for g in p._gens], axis=1)
                rem = np.concatenate([rem, more.reshape(depth - rem.shape[0], len(p._gens))], axis=0)
            columns.append(rem)
        out = cls(gens, first._block, first._draw)
        out._buf = np.concatenate(columns, axis=1) if depth else np.empty((0, len(gens)))
        return out

    def subset(self, gens: list[np.random.Generator], rows: NDArray[np.intp]) -> _Blocks:
        out = _Blocks(gens, self._block, self._draw)
        out._buf = self.remaining()[:, rows]
        return out

    def next(self) -> NDArray[np.float64]:
        if self._pos >= self._buf.shape[0]:
            self._buf = np.stack([self._draw(g, self._block) for g in self._gens], axis=1)
            self._pos = 0
        out = self._buf[self._pos]
        self._pos += 1
        return out
