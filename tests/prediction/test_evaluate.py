"""The ETH/UCY evaluation protocol (sharewalk.prediction.evaluate)."""

import time

import numpy as np
import pytest

from helpers import pedestrian_data
from sharewalk.prediction import ConstantVelocity, SocialForcePredictor, evaluate, make_windows, windows_from_tracks

DATA = pedestrian_data()
ETH = DATA / "eth" / "obsmat.txt"


def walker_rows(pid, n, p0, v, t0=0.0, interval=0.4):
    t = t0 + np.arange(n) * interval
    return t, np.full(n, pid), np.asarray(p0, float)[None, :] + np.asarray(v, float)[None, :] * (t - t0)[:, None]


def stack(*tracks):
    return tuple(np.concatenate(parts) for parts in zip(*tracks, strict=True))


def test_one_straight_walker_windows_and_zero_error():
    t, person, xy = walker_rows(7, 25, [1.0, 2.0], [1.2, -0.4])
    w = make_windows(t, person, xy)
    assert w.windows == 25 - 20 + 1 == len(w.scenes)
    assert w.people == 1 and w.neighbours == 0.0
    assert [round(s.times[0], 6) for s in w.scenes] == [round(0.4 * i, 6) for i in range(6)]
    s = evaluate(ConstantVelocity(), w)
    assert s.windows == 6 and s.ade < 1e-12 and s.fde < 1e-12
    assert make_windows(t, person, xy, stride=2).windows == 3      # starts 0, 2, 4
    assert make_windows(t, person, xy, stride=5).windows == 2      # starts 0, 5
    assert make_windows(t[:19], person[:19], xy[:19]).windows == 0


def test_several_walkers_far_apart_neighbours_and_counts():
    tracks = [walker_rows(1, 25, [0, 0], [1.0, 0.0]),              # 6 windows
              walker_rows(2, 20, [0, 100], [0.0, 1.3], t0=0.8),    # 1 window, starts with walker 1's third
              walker_rows(3, 30, [100, 0], [-0.7, 0.7], t0=0.2),   # 11 windows, on a grid 0.2 s off
              walker_rows(4, 19, [100, 100], [1.0, 1.0])]          # too short: never a target
    t, person, xy = stack(*tracks)
    rng = np.random.default_rng(1)
    order = rng.permutation(t.size)                                 # any row order
    w = make_windows(t[order], person[order], xy[order])
    assert w.windows == 6 + 1 + 11 and w.people == 3
    by_start = {round(s.times[0], 6): s for s in w.scenes}
    scene = by_start[0.8]
    assert sorted(scene.person_ids[: scene.targets]) == [1, 2]
    # neighbours: walker 3 (0.2 s off: matched within 0.2 s) and walker 4 (there until 7.2 s)
    assert sorted(scene.person_ids[scene.targets:]) == [3, 4]
    for predictor in (ConstantVelocity(), SocialForcePredictor()):
        s = evaluate(predictor, w)
        assert s.windows == 18 and s.ade < 1e-9 and s.fde < 1e-9


def test_a_gap_or_an_irregular_step_breaks_the_windows():
    t, person, xy = walker_rows(1, 40, [0, 0], [1.0, 0.0])
    t = t.copy()
    t[20:] += 0.04                          # within the tolerance: still consecutive
    assert make_windows(t, person, xy).windows == 21
    t[20:] += 0.1                           # a 0.54 s step: windows cannot cross it
    assert make_windows(t, person, xy).windows == 1 + 1
    keep = np.arange(40) != 30              # a missed annotation
    assert make_windows(t[keep], person[keep], xy[keep]).windows == 1   # rows 20-39 split into 10 + 9


def test_neighbours_with_partial_histories_are_nan_rows():
    target = walker_rows(1, 20, [0, 0], [1.0, 0.0])
    late = walker_rows(2, 5, [0, 50], [1.0, 0.0], t0=0.4 * 5)       # seen at observed instants 5, 6, 7 only
    w = make_windows(*stack(target, late))
    (scene,) = w.scenes
    hist = scene.history[1]
    assert np.isnan(hist[:5]).all() and np.isfinite(hist[5:]).all()


def test_duplicate_rows_are_refused():
    t, person, xy = walker_rows(1, 20, [0, 0], [1.0, 0.0])
    with pytest.raises(ValueError, match="same time"):
        make_windows(np.r_[t, t[:1]], np.r_[person, person[:1]], np.r_[xy, xy[:1]])


@pytest.mark.slow
@pytest.mark.skipif(not ETH.is_file(), reason=f"the shared pedestrian data is missing ({ETH}); "
                    "set $SHAREWALK_PEDESTRIANS")
def test_eth_scores_are_plausible():
    from sharewalk.people import load_recording

    rec = load_recording(ETH)
    t0 = time.perf_counter()
    w = windows_from_tracks(rec)
    cv = evaluate(ConstantVelocity(), w)
    sf = evaluate(SocialForcePredictor(), w)
    print(f"ETH: {w.windows} windows, {w.people} people, {len(w.scenes)} scenes; CV ADE/FDE {cv.ade:.3f}/{cv.fde:.3f}, "
          f"SF {sf.ade:.3f}/{sf.fde:.3f} ({time.perf_counter() - t0:.1f} s)")
    assert w.windows > 1000 and w.people > 100
    assert cv.windows == sf.windows == w.windows
    for s in (cv, sf):
        assert np.isfinite(s.ade) and np.isfinite(s.fde) and s.fde > s.ade
        assert np.isfinite(s.per_window_ade).all()
    assert 0.3 < cv.ade < 1.0
