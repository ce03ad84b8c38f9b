"""Moving people (thesis §9.8.3): recordings of real pedestrians, scripted, replayed and
reactive people (:mod:`sharewalk.group.people`)."""

import math

import numpy as np
import pytest

from helpers import pedestrian_data
from sharewalk import kernels
from sharewalk.errors import InputError
from sharewalk.people import (
    Crowd,
    PedestrianFileError,
    ReactivePeople,
    ReplayedPeople,
    ScriptedPeople,
    ScriptedPerson,
    TimeState,
    load_recording,
    replay_observe,
)

DATA = pedestrian_data()
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"the shared pedestrian data is missing ({DATA})")

# README of the shared data: rows, pedestrians, span [s], x range, y range, median speed
STATS = {
    "eth/obsmat.txt": (8908, 360, 773.4, (-7.45, 13.87), (-3.27, 13.29), 1.47, 15.0),
    "ucy/zara01/obsmat.txt": (5024, 148, 360.4, (-7.35, 6.36), (4.98, 20.73), 1.19, 25.0),
    "ucy/univ/students003.txt": (17953, 434, 216.0, (-0.17, 15.44), (-0.22, 13.85), 0.72, 25.0),
}


@pytest.fixture(scope="module")
def eth():
    if not DATA.is_dir():
        pytest.skip(f"the shared pedestrian data is missing ({DATA})")
    return load_recording(DATA / "eth/obsmat.txt")


def _write(tmp_path, text, name="p.txt"):
    f = tmp_path / name
    f.write_text(text)
    return f


# ----------------------------------------------------------------------- the shared files
@needs_data
@pytest.mark.parametrize("name", sorted(STATS))
def test_the_shared_files_reproduce_the_readme_statistics(name):
    rows, peds, span, xr, yr, speed, fps = STATS[name]
    rec = load_recording(DATA / name)
    assert (rec.rows, rec.pedestrians, rec.frame_rate) == (rows, peds, fps)
    assert rec.duration == pytest.approx(span, abs=1e-9)
    assert rec.xy[:, 0].min() == pytest.approx(xr[0], abs=0.005) and rec.xy[:, 0].max() == pytest.approx(xr[1], abs=0.005)
    assert rec.xy[:, 1].min() == pytest.approx(yr[0], abs=0.005) and rec.xy[:, 1].max() == pytest.approx(yr[1], abs=0.005)
    same = np.repeat(np.arange(peds), np.diff(rec.offsets))
    step = (same[1:] == same[:-1]) & np.isclose(np.diff(rec.t), 0.4)
    v = np.hypot(*np.diff(rec.xy, axis=0).T)[step] / 0.4
    assert np.median(v) == pytest.approx(speed, abs=0.005)
    assert np.all(np.diff(rec.t)[same[1:] == same[:-1]] > 0)  # sorted within each pedestrian


@needs_data
def test_zara01_sorted_by_ped_id_reads_like_a_frame_sorted_file(tmp_path):
    rec = load_recording(DATA / "ucy/zara01/obsmat.txt")
    lines = (DATA / "ucy/zara01/obsmat.txt").read_text().splitlines()
    shuffled = _write(tmp_path, "\n".join(lines[::-1]))
    again = load_recording(shuffled)
    assert np.array_equal(again.t, rec.t) and np.array_equal(again.xy, rec.xy) and np.array_equal(again.ids, rec.ids)


def test_positions_are_the_annotations_at_their_times_and_linear_between(eth):
    for i in (0, 17, 200, 359):
        t, xy = eth.track(i)
        for k in range(len(t)):
            assert np.array_equal(eth.positions(t[k])[i, :2], xy[k])  # exact
        for k in range(len(t) - 1):
            mid = 0.3 * t[k] + 0.7 * t[k + 1]
            got = eth.positions(mid)[i]
            slope = (xy[k + 1] - xy[k]) / (t[k + 1] - t[k])
            assert np.allclose(got[:2], xy[k] + (mid - t[k]) * slope, atol=1e-12)
            assert np.allclose(got[2:], slope, atol=1e-12)
        assert np.allclose(eth.positions(t[-1])[i, 2:], (xy[-1] - xy[-2]) / (t[-1] - t[-2]))


def test_people_are_absent_outside_their_tracks(eth):
    t, _ = eth.track(5)
    assert np.all(np.isnan(eth.positions(t[0] - 1e-9)[5]))
    assert np.all(np.isfinite(eth.positions(t[0])[5]))
    assert np.all(np.isfinite(eth.positions(t[-1])[5]))
    assert np.all(np.isnan(eth.positions(t[-1] + 1e-9)[5]))
    assert np.all(np.isnan(eth.positions(eth.t_start - 1.0)))
    assert eth.present(0.5 * (eth.t_start + eth.t_end)).sum() > 0


def test_a_gap_longer_than_max_gap_leaves_the_person_out(tmp_path):
    f = _write(tmp_path, "0 1 0 0\n10 1 1 0\n30 1 3 0\n40 1 4 0\n0 2 5 5\n")  # 25 fps; 0.8 s from 10 to 30
    rec = load_recording(f)
    assert rec.frame_rate == 25.0
    assert np.allclose(rec.positions(0.2)[0], [0.5, 0, 2.5, 0])
    rec2 = load_recording(f, max_gap_s=0.5)
    assert np.all(np.isnan(rec2.positions(0.6)[0]))
    assert np.array_equal(rec2.positions(0.4)[0, :2], [1, 0])  # exact at the annotation
    assert np.allclose(rec2.positions(0.4)[0], [1, 0, 2.5, 0])  # the point before the gap: back slope
    assert np.array_equal(rec2.positions(1.2)[0, :2], [3, 0])
    assert np.allclose(rec2.positions(1.2)[0], [3, 0, 2.5, 0])  # after: forward slope
    assert np.array_equal(rec.positions(0.0)[1], [5, 5, 0, 0])  # a single annotation: there, still
    assert np.all(np.isnan(rec.positions(0.01)[1]))


def test_the_default_gap_interpolates_two_annotation_intervals(tmp_path):
    rec = load_recording(_write(tmp_path, "0 1 0 0\n10 1 1 0\n30 1 3 0\n"))
    assert np.allclose(rec.positions(0.6)[0], [1.5, 0, 2.5, 0])  # 0.8 s apart: still interpolated


# ----------------------------------------------------------------------- malformed files
@pytest.mark.parametrize("text, line, what", [
    ("0 1 0 0\n10 1 1\n", "line 2", "expected 4 columns"),
    ("0 1 0 0 0 0 0 0\n6 1 1 0 nan 0 0 0\n", "line 2", "finite"),
    ("0 1 0 0\n10 1 a 0\n", "line 2", "'a'"),
    ("0 1 0 0\n10 1 1 0\n\n10 1 2 0\n", "line 4", "one row per (frame, ped_id)"),
    ("0 1 0 0\n10 1.5 1 0\n", "line 2", "integer ped_id"),
    ("0 1 0\n", "line 1", "expected 8 columns"),
    ("\n  \n", "", "empty file"),
])
def test_malformed_files_name_the_file_and_line(tmp_path, text, line, what):
    f = _write(tmp_path, text)
    with pytest.raises(PedestrianFileError) as err:
        load_recording(f)
    assert isinstance(err.value, InputError)
    msg = str(err.value)
    assert str(f) in msg and what in msg and (not line or f"{line}:" in msg), msg


def test_an_unknown_format_and_a_missing_file(tmp_path):
    f = _write(tmp_path, "0 1 0 0\n")
    with pytest.raises(PedestrianFileError, match="expected one of auto, obsmat, four_column"):
        load_recording(f, format="csv")
    with pytest.raises(PedestrianFileError, match="expected 8 columns"):
        load_recording(f, format="obsmat")
    with pytest.raises(PedestrianFileError, match="cannot read"):
        load_recording(tmp_path / "nope.txt")
    with pytest.raises(PedestrianFileError, match="cannot infer the frame rate"):
        load_recording(f)
    assert load_recording(f, frame_rate=10.0).t_start == 0.0


# ----------------------------------------------------------------------- homography, transforms
def test_a_homography_maps_pixels_to_metres(tmp_path):
    h = np.array([[0.02, 0.001, -4.0], [0.0005, 0.025, -5.0], [0.0003, 0.0001, 0.5]])
    px = np.array([[100.0, 200.0], [110.0, 205.0], [130.0, 190.0]])
    lines = [f"{6 * k} 7 {a} 0 {b} 0 0 0" for k, (a, b) in enumerate(px)]
    f = _write(tmp_path, "\n".join(lines) + "\n")
    hf = _write(tmp_path, "\n".join(" ".join(f"{v:.10e}" for v in row) for row in h) + "\n", "H.txt")
    w = np.column_stack([px, np.ones(3)]) @ h.T
    want = w[:, :2] / w[:, 2:]
    for hom in (h, hf):
        rec = load_recording(f, homography=hom)
        assert rec.frame_rate == 15.0 and list(rec.ids) == [7]
        assert np.allclose(rec.xy, want, rtol=1e-12)
    with pytest.raises(PedestrianFileError, match="3x3"):
        load_recording(f, homography=_write(tmp_path, "1 2\n3 4\n", "bad.txt"))


def test_transformed_rotates_translates_and_shifts_time(tmp_path):
    rec = load_recording(_write(tmp_path, "0 1 1 0\n10 1 2 0\n"))
    moved = rec.transformed(math.pi / 2, (10.0, 20.0), 5.0)
    assert np.allclose(moved.xy, [[10, 21], [10, 22]])
    assert np.allclose(moved.t, rec.t + 5.0)
    assert np.allclose(moved.positions(5.2)[0], [10, 21.5, 0, 2.5])
    assert np.all(np.isnan(moved.positions(0.2)[0]))


# ----------------------------------------------------------------------- scripted people
def test_scripted_people_at_known_times():
    people = ScriptedPeople([
        ScriptedPerson.constant((0, 0), (1, 0)),
        ScriptedPerson.back_and_forth((5, 0), (0, 0.5), period_s=4.0),
        ScriptedPerson.crossing((0, 10), (0, -1), t_start_s=2.0, t_end_s=6.0),
    ])
    assert isinstance(people, Crowd) and people.size == 3
    s = people.init(2)
    s = people.step(s, 0.0, 3.0, np.zeros((4, 2)), 2)
    o = people.observe(s)
    assert o.shape == (2, 3, 4) and np.array_equal(o[0], o[1])
    assert np.allclose(o[0], [[3, 0, 1, 0], [5, 1.5, 0, 0.5], [0, 9, 0, -1]])
    o = people.observe(TimeState(5.0, 1))[0]  # on the way back; crossing still there
    assert np.allclose(o[1], [5, 1.5, 0, -0.5]) and np.allclose(o[2], [0, 7, 0, -1])
    assert np.allclose(people.observe(TimeState(8.0, 1))[0, 1], [5, 0, 0, 0.5])  # back at the start
    o = people.observe(TimeState(1.0, 1))[0]
    assert np.all(np.isnan(o[2])) and np.all(np.isnan(people.observe(TimeState(6.5, 1))[0, 2]))
    with pytest.raises(ValueError, match="period"):
        ScriptedPerson("back_and_forth", (0, 0), (1, 0))
    with pytest.raises(ValueError, match="kind"):
        ScriptedPerson("teleport", (0, 0), (1, 0))


# ----------------------------------------------------------------------- replayed people
# the compiled kernel's first call loads numba and the kernel (~0.4 s alone): slow; the
# numpy reference answers the same questions fast
BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.slow)]


@pytest.mark.parametrize("backend", BACKENDS)
def test_replayed_groups_see_their_own_window(eth, backend):
    with kernels.use(backend):
        _check_windows(eth)


def _check_windows(eth):
    starts = [eth.t_start, 300.0, 612.3]
    crowd = ReplayedPeople(eth, starts)
    assert isinstance(crowd, Crowd)
    s = crowd.init(3)
    assert crowd.size == int(eth.segments()["max_present"].max()) == 27
    for t in (0.0, 0.4, 1.2345, 40.0, 100.0):
        s = crowd.step(s, t - 0.007, 0.007, np.zeros((6, 2)), 2) if t else s
        obs, ids = crowd.observe_ids(s)
        assert obs.shape == (3, crowd.size, 4)
        for g, w in enumerate(starts):
            want = eth.positions(w + s.t)
            present = np.flatnonzero(np.isfinite(want[:, 0]))
            n = len(present)
            assert np.array_equal(ids[g, :n], present) and np.all(ids[g, n:] == -1)
            assert np.allclose(obs[g, :n], want[present], rtol=0, atol=1e-12)
            assert np.all(np.isnan(obs[g, n:]))  # padding


@pytest.mark.parametrize("backend", BACKENDS)
def test_replay_is_exact_at_annotation_times_and_transformed(eth, backend):
    with kernels.use(backend):
        _check_transformed(eth)


def _check_transformed(eth):
    t, xy = eth.track(40)
    crowd = ReplayedPeople(eth, [t[0]], rotation_rad=0.3, translation=(1.0, -2.0), max_people=5)
    assert crowd.size == 5
    obs, ids = crowd.observe_ids(TimeState(0.0, 1))
    c, s = math.cos(0.3), math.sin(0.3)
    want = np.array([c * xy[0, 0] - s * xy[0, 1] + 1.0, s * xy[0, 0] + c * xy[0, 1] - 2.0])
    col = list(ids[0]).index(40) if 40 in ids[0] else None
    if col is not None:
        assert np.allclose(obs[0, col, :2], want, atol=1e-12)
    full = ReplayedPeople(eth, [t[0]], rotation_rad=0.3, translation=(1.0, -2.0))
    obs, ids = full.observe_ids(TimeState(0.0, 1))
    assert np.allclose(obs[0, list(ids[0]).index(40), :2], want, atol=1e-12)
    assert full.init(3).groups == 3  # one window for every group
    with pytest.raises(ValueError, match="window starts"):
        ReplayedPeople(eth, [100.0, 200.0]).init(3)


@pytest.mark.slow
def test_replay_kernel_equals_its_reference_on_the_eth_file(eth):
    kernels.activate()
    tab = eth.segments()
    rng = np.random.default_rng(3)
    times = np.concatenate([rng.uniform(eth.t_start - 5, eth.t_end + 5, 50), eth.t[rng.integers(0, eth.rows, 50)]])
    args = (times, tab["breaks"], tab["cand_start"], tab["cand_seg"], tab["seg"], tab["seg_ped"], 27)
    want = replay_observe.reference(*args)
    assert np.allclose(replay_observe(*args), want, rtol=1e-12, atol=1e-12, equal_nan=True)


# ----------------------------------------------------------------------- reactive people
def _run(crowd, walkers, groups, steps, dt=0.05):
    s = crowd.init(groups)
    track = [crowd.observe(s)]
    for i in range(steps):
        s = crowd.step(s, i * dt, dt, walkers, len(walkers) // groups)
        track.append(crowd.observe(s))
    return np.array(track)


def test_a_reactive_person_passes_a_walker_on_its_line_and_arrives():
    crowd = ReactivePeople([[0.0, 0.0]], [[10.0, 0.0]], [1.2])
    walker = np.array([[5.0, 0.0]])
    track = _run(crowd, walker, 1, 400)
    xy = track[:, 0, 0, :2]
    seen = np.isfinite(xy[:, 0])
    d = np.hypot(xy[seen, 0] - 5.0, xy[seen, 1])
    assert d.min() > 0.5  # stepped aside (to its right: y < 0)
    assert xy[seen][np.argmin(d), 1] < 0
    assert not seen[-1]  # reached the goal and left
    last = xy[seen][-1]
    assert np.hypot(last[0] - 10.0, last[1]) <= 0.5 + 1.2 * 1.3 * 0.05


def test_reactive_groups_in_a_batch_equal_separate_groups():
    starts = [[0.0, 0.0], [10.0, 0.3], [5.0, -5.0]]
    goals = [[10.0, 0.0], [0.0, 0.0], [5.0, 5.0]]
    crowd = ReactivePeople(starts, goals, [1.0, 1.3, 0.9])
    walkers = np.array([[5.0, 0.0], [6.0, 1.0], [3.0, 0.5], [np.nan, np.nan], [4.0, -1.0], [7.0, 0.0]])
    batch = _run(crowd, walkers, 3, 120)
    for g in range(3):
        alone = _run(crowd, walkers[2 * g:2 * g + 2], 1, 120)
        assert np.allclose(batch[:, g], alone[:, 0], rtol=0, atol=1e-12, equal_nan=True)
    assert not np.allclose(batch[-1, 0], batch[-1, 1], equal_nan=True)  # the walkers matter
