"""The compiled kernels equal their numpy references (:mod:`sharewalk.kernels`).

Each kernel is checked three ways on the same inputs: the numba-compiled loop, the same
loop run as plain Python (``source``) and the numpy ``reference``, to 1e-12. Batches of at
least :data:`~sharewalk.kernels.PARALLEL_MIN_BATCH` also run the threaded version, which
must equal the one-thread one exactly (a batch of N equals N single runs).
"""

import numpy as np
import pytest

import sharewalk.control  # noqa: F401  (registers the control kernels)
import sharewalk.control.stiffness  # noqa: F401  (the steering kernels)
import sharewalk.group.field  # noqa: F401  (the obstacle-force kernel of chapter 9)
import sharewalk.group.sim  # noqa: F401  (the group loop's statistics)
import sharewalk.group.step  # noqa: F401  (the social-force step of chapter 9)
import sharewalk.group.users  # noqa: F401  (the users of §9.8)
import sharewalk.localization  # noqa: F401  (the odometry kernel)
import sharewalk.models.acceleration  # noqa: F401  (the chapter-9 walker)
import sharewalk.people  # noqa: F401  (the replayed and reactive pedestrians of §9.8.3)
import sharewalk.sim  # noqa: F401  (registers every kernel the loop uses)
from sharewalk import kernels
from sharewalk.control import laws
from sharewalk.geometry import Path, sampled

numba = pytest.importorskip("numba")
EXAMPLES_DIR = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(autouse=True)
def _compiled():
    """These tests compare the compiled kernels: select them (backend auto)."""
    kernels.activate()

TOL = dict(rtol=1e-12, atol=1e-12)


def _rows(a):
    """A kernel returns one 2-D array whose rows are the reference's tuple."""
    return tuple(a) if isinstance(a, tuple | list) or np.ndim(a) > 1 else (a,)


def _close(got, want):
    got, want = _rows(got), _rows(want)
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        g, w = np.asarray(g), np.asarray(w)
        assert g.shape == w.shape
        assert np.allclose(g, w, equal_nan=True, **TOL), np.max(np.abs(g - w))


def test_every_kernel_of_the_package_is_checked_here():
    """Every ``@kernel`` in the sources is registered by this module's imports, so the
    equality test below covers it."""
    import pathlib
    import re

    src = pathlib.Path(sharewalk.control.__file__).resolve().parents[1]
    pattern = re.compile(r'^@kernel\("([\w.]+)"', re.MULTILINE)
    declared = {m for f in src.rglob("*.py") for m in pattern.findall(f.read_text(encoding="utf-8"))}
    assert declared and declared <= set(kernels.KERNELS), declared - set(kernels.KERNELS)


@pytest.mark.parametrize("name", sorted(kernels.KERNELS))
def test_every_kernel_equals_its_reference_on_its_example(name):
    k = kernels.KERNELS[name]
    want = k.reference(*k.example())
    _close(k.compiled(*k.example()), want)
    _close(k.source(*k.example()), want)


def _random_path(rng):
    n = int(rng.integers(2, 7))
    pts = np.cumsum(rng.uniform(0.5, 3.0, (n, 2)) * [1.0, 0.0] + rng.normal(0, 1.0, (n, 2)) * [0.0, 1.0], axis=0)
    return Path.from_waypoints(pts)


def _path_cases(seed, batch):
    rng = np.random.default_rng(seed)
    path = _random_path(rng)
    s_samples, table, last, length, spacing = path.arrays
    s = rng.uniform(0.0, length, batch)
    s[: min(batch, 2)] = [0.0, length][: min(batch, 2)]  # both ends exactly
    x, y, th = path.pose(s)
    px = x + rng.normal(0, 0.5, batch)
    py = y + rng.normal(0, 0.5, batch)
    return rng, path, (s_samples, table, last, length, spacing), s, px, py, th


@pytest.mark.parametrize("batch", [1, 7, 300])
@pytest.mark.parametrize("seed", range(6))
def test_path_kernels_on_random_paths(seed, batch):
    rng, path, (s_samples, table, last, length, spacing), s, px, py, _ = _path_cases(seed, batch)
    for k, args in ((sampled.evaluate, (s_samples, table, last, s)),
                    (sampled.project_near, (s_samples, table, last, length, spacing, px, py,
                                            np.clip(s + rng.normal(0, 0.1, batch), 0, length), 2))):
        want = k.reference(*args)
        _close(k.compiled(*args), want)
        _close(k.source(*args), want)


@pytest.mark.parametrize("batch", [1, 7, 300, kernels.PARALLEL_MIN_BATCH + 5])
@pytest.mark.parametrize("seed", range(4))
def test_control_kernels_on_random_walkers(seed, batch):
    rng, path, (s_samples, table, last, length, _), s, px, py, th = _path_cases(100 + seed, batch)
    theta = th + rng.normal(0, 1.0, batch)
    v = rng.uniform(-0.2, 1.5, batch)
    frame_args = (s_samples, table, last, s, px.copy(), py.copy(), theta.copy(), float(rng.uniform(0.2, 2.0)))
    # sensor glitches the guards of a step must catch: NaN, infinity, impossible values
    for arr, bad in ((px, np.nan), (py, np.inf), (v, 50.0), (theta, -np.inf)):
        if batch > 4:
            arr[rng.integers(0, batch)] = bad
    step_args = (s_samples, table, last, length, s, px, py, theta, v, float(rng.uniform(0.5, 8.0)),
                 float(rng.uniform(0.2, 2.0)), float(rng.uniform(0.2, 2.0)), 0.007)
    for k, args in ((laws.frame_terms_kernel, frame_args), (laws.attitude_step, step_args)):
        want = k.reference(*args)
        _close(k.compiled(*args), want)
        if batch < 1000:
            _close(k.source(*args), want)
    got = laws.attitude_step.compiled(*step_args)
    assert all(np.all(np.isfinite(a)) for a in got[:4])  # never NaN to an actuator
    threaded = laws.attitude_step.threaded(*step_args)
    for a, b in zip(threaded, got, strict=True):
        assert np.array_equal(a, b)  # the threads share nothing: the same numbers


def test_the_backend_switch():
    assert kernels.backend() in ("numba", "numpy")
    with kernels.use("numpy"):
        assert kernels.backend() == "numpy"
        with kernels.use("numba"):
            assert kernels.backend() == "numba"
        assert kernels.backend() == "numpy"
    with pytest.raises(ValueError, match="unknown kernel backend"):
        with kernels.use("fortran"):
            pass


def test_auto_compiles_only_once_asked(monkeypatch):
    """auto: the references until a run (or warm_up) activates the compiled kernels."""
    monkeypatch.delenv(kernels.ENV_VAR, raising=False)
    monkeypatch.setattr(kernels, "_activated", False)
    kernels._refresh()
    assert kernels.backend() == "numpy"
    assert kernels.activate() == "numba"
    assert kernels.backend() == "numba"
    kernels._refresh()


def test_a_plan_does_not_import_numba_a_run_does():
    import subprocess
    import sys

    code = ("import sys; from sharewalk.geometry import Path; p = Path.from_waypoints([[0, 0], [4, 1], [8, 0]]); "
            "p.project([1.0], [0.5]); p.project_near([1.0], [0.5], [1.0]); print('numba' in sys.modules, end=' '); "
            "import sharewalk, pathlib; sc = sharewalk.load_scenario(pathlib.Path(sys.argv[1])); "
            "import dataclasses; sc = dataclasses.replace(sc, settings=dataclasses.replace(sc.settings, duration=0.1)); "
            "sharewalk.simulate(sc); print('numba' in sys.modules)")
    example = str(EXAMPLES_DIR / "spline_attitude.toml")
    env = {k: v for k, v in __import__("os").environ.items() if k != kernels.ENV_VAR}
    out = subprocess.run([sys.executable, "-c", code, example], capture_output=True, text=True, check=True,
                         env=env).stdout
    assert out.split() == ["False", "True"]


def test_the_environment_variable_is_checked(monkeypatch):
    monkeypatch.setenv(kernels.ENV_VAR, "gpu")
    with pytest.raises(ValueError, match="SHAREWALK_KERNELS='gpu'"):
        kernels.backend()
    monkeypatch.setenv(kernels.ENV_VAR, "numpy")
    assert kernels.backend() == "numpy"


def test_kernels_are_registered_once_and_warm_up_compiles_them():
    with pytest.raises(ValueError, match="registered twice"):
        kernels.kernel("path.evaluate", sampled.evaluate_reference, example=sampled._evaluate_example)(
            lambda *a: None)
    with kernels.use("numba"):
        seconds = kernels.warm_up(("path.evaluate", "control.attitude_step"))
        assert sampled.evaluate._impl is not None and sampled.evaluate._impl is not sampled.evaluate.reference
    assert seconds >= 0.0


def test_import_sharewalk_does_not_import_numba():
    import subprocess
    import sys

    code = ("import sys, sharewalk, sharewalk.control, sharewalk.sim; "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


@pytest.mark.parametrize("seed", range(5))
def test_locate_is_numpys_searchsorted(seed):
    """The walking search of ``locate`` finds numpy's index on paths of many uneven pieces,
    at random abscissae and exactly at the samples."""
    rng = np.random.default_rng(seed)
    pieces = [(float(rng.choice([rng.uniform(0.001, 0.03), rng.uniform(0.5, 4.0)])), float(rng.normal(0, 0.3)), 0.0)
              for _ in range(int(rng.integers(1, 40)))]
    path = Path.from_pieces(0.0, 0.0, 0.0, pieces)
    s_samples, table, last, length, _ = path.arrays
    s = np.concatenate([rng.uniform(0, length, 500), s_samples, [0.0, length, -1.0, np.nan]])
    want = np.minimum(np.searchsorted(s_samples, s, side="right") - 1, last)
    got = [sampled.locate.py_func(s_samples, last, v) if hasattr(sampled.locate, "py_func")
           else sampled.locate(s_samples, last, v) for v in s]
    assert np.array_equal(got, want)
    _close(sampled.evaluate.compiled(s_samples, table, last, s[:-2]),
           sampled.evaluate_reference(s_samples, table, last, s[:-2]))


@pytest.mark.parametrize("seed", range(6))
def test_the_global_projection_kernel_on_random_paths(seed):
    """Candidates, chord tie-breaking and refinement as numpy does, including points equally
    close to two branches (a closed path's start and end)."""
    rng, path, (s_samples, table, last, length, spacing), s, px, py, _ = _path_cases(200 + seed, 400)
    xs, ys = table[:, 6], table[:, 7]
    k = 16
    _, idx = path._tree().query(np.column_stack([px, py]), k=k)
    args = (s_samples, table, last, length, spacing, xs, ys, path._seg_dx, path._seg_dy, path._seg_len2, px, py,
            np.ascontiguousarray(idx.astype(np.int64)), 1e-3, 0.5, 2)
    want = sampled.project_candidates.reference(*args)
    _close(sampled.project_candidates.compiled(*args), want)
    _close(sampled.project_candidates.source(*args[:10], px[:20], py[:20], args[12][:20], *args[13:]),
           sampled.project_candidates.reference(*args[:10], px[:20], py[:20], args[12][:20], *args[13:]))
    circle = Path.arc((0.0, 0.0), 2.0, 0.0, 2 * np.pi * 0.999)
    cx, cy, _ = circle.pose(np.array([0.0]))
    with kernels.use("numpy"):
        ref = circle.project(cx + 0.01, cy)
    got = circle.project(cx + 0.01, cy)
    _close(tuple(got), tuple(ref))


@pytest.mark.parametrize("seed", range(4))
def test_tracking_from_a_projection_is_projecting_near_it(seed):
    """Path.track reuses the previous projection's path point: exactly project_near's numbers."""
    rng, path, _, s, px, py, _ = _path_cases(300 + seed, 257)
    previous = path.project(px, py)
    qx, qy = px + rng.normal(0, 0.02, 257), py + rng.normal(0, 0.02, 257)
    for backend in ("numba", "numpy"):
        with kernels.use(backend):
            previous = path.project(px, py)
            tracked = path.track(qx, qy, previous)
            near = path.project_near(qx, qy, previous.s)
        for a, b in zip(tracked, near, strict=True):
            assert np.array_equal(a, b)


def test_a_child_forked_after_threads_ran_computes_on_one_thread():
    """numba aborts a forked child that restarts OpenMP threads: the kernels of such a
    child (a process pool) run on one thread, with the same numbers."""
    import multiprocessing

    rng, path, (s_samples, table, last, length, _), s, px, py, th = _path_cases(7, kernels.PARALLEL_MIN_BATCH + 1)
    args = (s_samples, table, last, length, s, px, py, th, np.full(len(s), 0.8), 4.0, 1.0, 0.5, 0.007)
    parent = laws.attitude_step(*args)  # threaded
    assert kernels._THREADS["launched"]
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        child, forked = pool.apply(_child_step, (args,))
    assert forked and np.array_equal(child, parent)


def _child_step(args):
    return laws.attitude_step(*args), kernels._THREADS["forked"]


def test_an_unwritable_cache_directory_falls_back_to_the_temporary_one(tmp_path, monkeypatch):
    import os
    import tempfile

    home = str(tmp_path / "home" / "kernels-x")
    real = os.makedirs

    def refuse_home(path, *args, **kwargs):
        if str(path).startswith(str(tmp_path / "home")):
            raise PermissionError(13, "Permission denied", str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(os, "makedirs", refuse_home)
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    got = kernels._writable(home)
    assert got == os.path.join(str(tmp_path / "tmp"), f"sharewalk-{os.getuid()}", "kernels-x")
    assert os.path.isdir(got)
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(tmp_path / "home"))
    with pytest.raises(RuntimeError, match="NUMBA_CACHE_DIR"):
        kernels._writable(home)
