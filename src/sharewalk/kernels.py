"""Compiled kernels with their numpy references, and the switch between them.

The hot parts of a step (path evaluation and projection, the laws and automata, the
motor model, the step metrics) exist twice:

* a **numpy reference**: the readable, vectorized definition, which is what the tests
  and the thesis's equations are checked against;
* a **compiled kernel**: the same arithmetic written as one loop over the walkers of a
  batch and compiled by `numba <https://numba.pydata.org>`_ (``@njit(cache=True)``), so
  that one walker costs a few microseconds instead of ~60 numpy calls on 1-element
  arrays, and ten thousand walkers run without temporaries.

Both are wrapped in a :class:`Kernel`, registered in :data:`KERNELS`, and tested equal
(to 1e-12) on random inputs by ``tests/test_kernels.py``. Which one runs is chosen by
:func:`use` or the environment variable ``SHAREWALK_KERNELS``:

``auto`` (default)
    the compiled kernels once something that runs many steps has asked for them with
    :func:`activate` or :func:`warm_up` (the simulator does, at the start of every run),
    when numba can be imported; the numpy references before that or without numba;
``numba``
    compiled from the first call (an error if numba is missing);
``numpy``
    the references only (no numba import at all).

So ``import sharewalk`` never imports numba, and neither does a short-lived command that
only plans a path or reads a map (importing numba and loading the kernels costs about
0.5 s, more than such a command's work). Each kernel is compiled, or loaded from its
on-disk cache next to this package (``cache=True``), at its first compiled call. **A
real-time loop calls** :func:`warm_up` **before its first period**: it selects the
compiled kernels and compiles them then, so that no compilation falls on a deadline
(the first compilation takes seconds; loading them from the cache about 0.5 s).

A batch of N walkers through a kernel equals N single-walker calls: every kernel is a loop
whose iterations share nothing. Kernels with ``parallel=True`` split that loop over the
machine's cores (``numba.prange``) for batches of at least :data:`PARALLEL_MIN_BATCH`.
"""

from __future__ import annotations

import contextlib
import os
import types
from collections.abc import Callable, Iterator
from typing import Any

#: Environment variable choosing the backend (``auto``, ``numba`` or ``numpy``).
ENV_VAR = "SHAREWALK_KERNELS"
BACKENDS = ("auto", "numba", "numpy")
#: Smallest batch a ``parallel`` kernel spreads over several threads (below it the
#: threads' start-up costs more than they save).
PARALLEL_MIN_BATCH = 2048

_choice: str | None = None  # set by use(); None: read the environment
_numba_ok: bool | None = None
_activated = False  # auto: compiled kernels once asked for (activate, warm_up)


def _requested() -> str:
    value = _choice if _choice is not None else os.environ.get(ENV_VAR, "auto").strip().lower() or "auto"
    if value not in BACKENDS:
        raise ValueError(f"{ENV_VAR}={value!r}: expected one of {', '.join(BACKENDS)}")
    return value


def numba_available() -> bool:
    """Whether numba can be imported (checked once, importing it)."""
    global _numba_ok
    if _numba_ok is None:
        try:
            import numba  # noqa: F401
        except ImportError:
            _numba_ok = False
        else:
            _numba_ok = True
    return _numba_ok


def backend() -> str:
    """The backend the kernels use now: ``"numba"`` or ``"numpy"``."""
    value = _requested()
    if value == "numpy" or (value == "auto" and not _activated):
        return "numpy"
    if numba_available():
        return "numba"
    if value == "numba":
        raise RuntimeError(f"{ENV_VAR}=numba but numba cannot be imported: pip install numba")
    return "numpy"


def activate() -> str:
    """Ask for the compiled kernels from now on (``auto``: they run when numba can be
    imported); returns the backend in use. Called by the simulator at the start of a run;
    cheap once done."""
    global _activated
    if not _activated:
        _activated = True
        _refresh()
    return backend()


@contextlib.contextmanager
def use(name: str) -> Iterator[None]:
    """Run a block with the kernels of backend ``name`` (``auto``, ``numba``, ``numpy``)."""
    global _choice
    if name not in BACKENDS:
        raise ValueError(f"unknown kernel backend {name!r}: expected one of {', '.join(BACKENDS)}")
    before = _choice
    _choice = name
    _refresh()
    try:
        yield
    finally:
        _choice = before
        _refresh()


class Kernel:
    """One kernel: a numpy ``reference`` and a loop ``source`` that numba compiles.

    Calling the kernel runs the current backend's version. ``source`` is a plain Python
    function over arrays and scalars (loops, ``math``, no Python objects) written for
    ``numba.njit``; it also runs uncompiled, slowly, which the tests use to check it
    against ``reference`` where numba is missing.
    """

    def __init__(self, name: str, reference: Callable[..., Any], source: Callable[..., Any], *,
                 example: Callable[[], tuple[Any, ...]], parallel: bool = False, batch_arg: int = 0) -> None:
        self.name = name
        self.reference = reference
        self.source = source
        self.example = example
        self.parallel = parallel
        self.batch_arg = batch_arg
        self._compiled: Callable[..., Any] | None = None
        self._threaded: Callable[..., Any] | None = None
        self._impl: Callable[..., Any] | None = None

    @property
    def compiled(self) -> Callable[..., Any]:
        """The numba-compiled ``source``, one thread (compiled, or loaded from the on-disk
        cache, on first use)."""
        if self._compiled is None:
            import numba

            _compile_helpers()
            self._compiled = numba.njit(cache=True, nogil=True)(self.source)
        return self._compiled

    @property
    def threaded(self) -> Callable[..., Any]:
        """The numba-compiled ``source`` with its ``prange`` loop over the machine's cores
        (only for ``parallel`` kernels)."""
        if self._threaded is None:
            import numba

            _compile_helpers()
            # a copy under another name: numba's cache tells functions apart by name and
            # line, not by options, so the same function would load its one-thread code
            source = types.FunctionType(self.source.__code__, self.source.__globals__, self.source.__name__ + "_threaded",
                                        self.source.__defaults__, self.source.__closure__)
            source.__qualname__ = self.source.__qualname__ + "_threaded"
            self._threaded = numba.njit(cache=True, nogil=True, parallel=True)(source)
        return self._threaded

    def __call__(self, *args: Any) -> Any:
        impl = self._impl
        if impl is None:
            impl = self._impl = self._resolve()
        return impl(*args)

    def _resolve(self) -> Callable[..., Any]:
        """The function calls run now: the reference, the compiled loop, or for a
        ``parallel`` kernel a choice between its one-thread and threaded forms by batch."""
        if backend() != "numba":
            return self.reference
        serial = self.compiled
        if not self.parallel:
            return serial
        i = self.batch_arg

        def by_batch(*args: Any) -> Any:
            if len(args[i]) >= PARALLEL_MIN_BATCH and not _THREADS["forked"]:
                _THREADS["launched"] = True
                return self.threaded(*args)
            return serial(*args)

        return by_batch

    def __repr__(self) -> str:
        return f"Kernel({self.name!r}, parallel={self.parallel})"


def prange(*args: int) -> range:
    """``range`` for the loop over the walkers of a kernel source: compiled, ``numba.prange``
    (numba recognises the name), which its ``parallel`` version splits over the cores."""
    return range(*args)


_PLAIN_PRANGE = prange


#: Every kernel by name (filled by the modules that define them).
KERNELS: dict[str, Kernel] = {}
#: Scalar helpers that kernel sources call (see :func:`jitable`).
HELPERS: list[Callable[..., Any]] = []


def jitable(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Mark a scalar helper (plain Python on floats, for example one path evaluation) that
    kernel sources call. It stays a plain function until the first kernel compiles; then
    every ``sharewalk`` module name bound to it is rebound to its compiled form, which
    numba calls (and inlines) from compiled code and Python can still call."""
    HELPERS.append(fn)
    return fn


def _compile_helpers() -> None:
    """Compile the helpers registered since the last call and rebind every ``sharewalk``
    module name bound to a plain helper (or to :func:`prange`) to its compiled form, so a
    module imported after the first compilation is covered too."""
    import sys

    import numba

    _configure_cache()
    for fn in HELPERS:
        if id(fn) not in _COMPILED_HELPERS:
            _COMPILED_HELPERS[id(fn)] = (fn, numba.njit(cache=True, nogil=True)(fn))
    if len(HELPERS) == _helpers_bound[0] and len(sys.modules) == _helpers_bound[1]:
        return  # nothing new since the last rebinding
    plain = {id(fn): jitted for fn, jitted in _COMPILED_HELPERS.values()}
    plain[id(_PLAIN_PRANGE)] = numba.prange
    for name, module in list(sys.modules.items()):
        if module is None or name == __name__ or not (name == "sharewalk" or name.startswith("sharewalk.")):
            continue  # (this module keeps its plain prange and helpers list)
        for attr, value in list(vars(module).items()):
            jitted = plain.get(id(value))
            if jitted is not None and (value is _PLAIN_PRANGE or value in HELPERS):
                setattr(module, attr, jitted)
    _helpers_bound[:] = [len(HELPERS), len(sys.modules)]


#: plain helper id -> (helper, its compiled form); [helpers, modules] at the last rebinding
_COMPILED_HELPERS: dict[int, tuple[Callable[..., Any], Any]] = {}
_helpers_bound = [-1, -1]
_cache_configured = False


def cache_directory() -> str:
    """Where the compiled kernels are cached: ``$NUMBA_CACHE_DIR`` (or
    ``$XDG_CACHE_HOME/sharewalk``, ``~/.cache/sharewalk``) / ``kernels-<hash>``, the hash
    of numba's version and of every source file of this package that defines a kernel or
    a helper. numba checks only a kernel's own file before it reuses a cached kernel; a
    change in a helper it calls from another file changes the hash, hence the directory."""
    import hashlib
    import pathlib

    import numba

    digest = hashlib.sha256(numba.__version__.encode())
    root = pathlib.Path(__file__).resolve().parent
    for f in sorted(root.rglob("*.py")):
        text = f.read_bytes()
        if b"@jitable" in text or b"@kernel(" in text:
            digest.update(f.relative_to(root).as_posix().encode() + b"\0" + text)
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "sharewalk")
    return os.path.join(base, "kernels-" + digest.hexdigest()[:16])


def _configure_cache() -> None:
    """The kernels' cache directory (:func:`cache_directory`), and numba's own
    ``workqueue`` threading layer unless ``NUMBA_THREADING_LAYER`` chooses another.

    Measured here (10,000 walkers, 2 cores): GNU OpenMP, numba's first choice where
    present, runs the loop at 3.2 M walker-steps/s on an idle machine against 2.2 M, but
    its threads spin while they wait, and with another process on the cores it falls to
    1.0 M against 2.0 M: Monte Carlo users run several processes at once. workqueue does
    not allow two Python threads to run threaded kernels at the same moment; only batches
    of at least :data:`PARALLEL_MIN_BATCH` walkers run them."""
    global _cache_configured
    if not _cache_configured:
        import numba

        numba.config.CACHE_DIR = _writable(cache_directory())
        if not os.environ.get("NUMBA_THREADING_LAYER"):
            numba.config.THREADING_LAYER = "workqueue"
        _cache_configured = True


def _writable(directory: str) -> str:
    """``directory``, created, or where it cannot be written (a read-only home) the same
    name under the system's temporary directory; numba refuses to compile a cached kernel
    it cannot cache."""
    import tempfile

    for candidate in (directory, os.path.join(tempfile.gettempdir(), f"sharewalk-{os.getuid()}",
                                              os.path.basename(directory))):
        try:
            os.makedirs(candidate, exist_ok=True)
        except OSError:
            continue
        if os.access(candidate, os.W_OK):
            return candidate
    raise RuntimeError(f"no writable directory for the compiled kernels' cache ({directory}): set NUMBA_CACHE_DIR "
                       f"or SHAREWALK_KERNELS=numpy")


#: Threads of the parallel kernels: ``launched`` once a threaded kernel ran in this
#: process; ``forked`` in a child forked after that. Threads do not survive a fork (and
#: numba aborts a forked child that restarts GNU OpenMP's), so such a child (a process
#: pool of a sweep) runs every kernel on one thread instead: the same numbers, as every
#: threaded kernel equals its one-thread form.
_THREADS = {"launched": False, "forked": False}


def _after_fork_in_child() -> None:
    if _THREADS["launched"]:
        _THREADS["forked"] = True


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def kernel(name: str, reference: Callable[..., Any], *, example: Callable[[], tuple[Any, ...]],
           parallel: bool = False, batch_arg: int = 0) -> Callable[[Callable[..., Any]], Kernel]:
    """Decorator: register the decorated loop function as the compiled form of
    ``reference``; ``example()`` returns arguments of a typical call (float64 arrays),
    used by :func:`warm_up` and the equality tests. A ``parallel`` kernel loops over the
    walkers with :func:`prange`; its argument number ``batch_arg`` is a ``(B, ...)``
    array whose length decides whether the threaded version runs."""

    def wrap(source: Callable[..., Any]) -> Kernel:
        if name in KERNELS:
            raise ValueError(f"kernel {name!r} registered twice")
        k = KERNELS[name] = Kernel(name, reference, source, example=example, parallel=parallel, batch_arg=batch_arg)
        return k

    return wrap




def _refresh() -> None:
    for k in KERNELS.values():
        k._impl = None


def warm_up(names: tuple[str, ...] | None = None) -> float:
    """Select the compiled kernels (:func:`activate`) and compile (or load from the
    cache) the kernels ``names`` (default: all registered ones) now, so that none
    compiles during a time-critical loop; returns the seconds it took. Only selects with
    the numpy backend."""
    import time

    t0 = time.perf_counter()
    if activate() == "numba":
        for name in names or tuple(KERNELS):
            k = KERNELS[name]
            k._impl = k._resolve()
            k.compiled(*k.example())
    return time.perf_counter() - t0


def as_batch(*arrays: Any) -> tuple[Any, ...]:
    """The arrays as float64 1-D arrays of one common length (broadcast where needed):
    the argument form of the kernels. Free when they already are."""
    import numpy as np

    n = -1
    for a in arrays:
        if type(a) is not np.ndarray or a.ndim != 1 or a.dtype != np.float64 or (n >= 0 and len(a) != n):
            break
        n = len(a)
    else:
        return arrays
    shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))
    return tuple(np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=np.float64), shape).reshape(-1))
                 for a in arrays)
