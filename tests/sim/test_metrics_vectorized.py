"""Metrics computed over the whole batch (issue 12): ``compute_metrics`` gives exactly what
the per-walker definitions give, from a full log and from ``LogStatistics``, whose
compiled update equals its numpy reference; ``MemoryWriter`` may store float32.

The reference below is the per-walker code ``compute_metrics`` ran before it was
vectorized, kept verbatim (with the per-walker code of the step-metric accumulators)."""

import math
import pickle

import numpy as np
import pytest

from sharewalk import kernels
from sharewalk.devices import device_metric_names
from sharewalk.geometry import Path
from sharewalk.metrics.columns import WalkerMetrics
from sharewalk.metrics.core import (
    DeviceCounter,
    LogStatistics,
    aggregate,
    compute_metrics,
    device_metrics,
    log_statistics,
    walker_metrics,
)
from sharewalk.metrics.passivity import PassivityMetrics
from sharewalk.metrics.steering import SteeringMetrics
from sharewalk.models import DiffDriveWalker, FrontSteeringWalker
from sharewalk.sim import MemoryWriter
from sharewalk.sim.writers import LOG_COLUMNS

HAVE_NUMBA = kernels.numba_available()
BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(not HAVE_NUMBA, reason="numba missing"))]


# ====================================================================== the reference
def _finite(x):
    return float(x) if math.isfinite(x) else None


def ref_walker_metrics(log, i, *, path_length, dt, completed, collided, min_clearance, devices=None, steps=0,
                       step_dt=None, step_metrics=None):
    n, core = log.walker(i) if isinstance(log, RefLogStatistics) else ref_log_statistics(log, i)
    started = n > 0

    def stat(key):
        return core[key] if started else None

    duration = steps * step_dt if step_dt is not None else n * dt
    out = {
        "duration_s": float(duration),
        "path_length_m": float(path_length),
        "started": started,
        "completed": bool(completed),
        "mean_abs_lateral_error_m": stat("mean_abs_lateral_error_m"),
        "std_abs_lateral_error_m": stat("std_abs_lateral_error_m"),
        "max_abs_lateral_error_m": stat("max_abs_lateral_error_m"),
        "mean_abs_attitude_error_deg": stat("mean_abs_attitude_error_deg"),
        "robot_authority_fraction": stat("robot_authority_fraction"),
        "mean_robot_authority": stat("mean_robot_authority"),
        "interventions": int(core["interventions"]) if started else 0,
        "collisions": int(bool(collided)),
        "min_clearance_m": None if min_clearance is None else _finite(min_clearance),
    }
    if devices:
        out.update(ref_device_metrics(devices, i, steps, dt if step_dt is None else step_dt))
    for acc in step_metrics or ():
        out.update(REF_STEP[type(acc)][0](acc, i, steps, dt if step_dt is None else step_dt))
    return out


def ref_log_statistics(log, i):
    mask = log["active"][:, i] > 0.5 if "active" in log else np.zeros(0, dtype=bool)
    n = int(mask.sum())
    if not n:
        return 0, {"interventions": 0}
    dist = log["distance"][mask, i]
    e = np.abs(log["e_theta"][mask, i])
    share = log["authority"][mask, i]
    auth = share > 0.0
    return n, {
        "mean_abs_lateral_error_m": float(np.mean(dist)),
        "std_abs_lateral_error_m": float(np.std(dist)),
        "max_abs_lateral_error_m": float(np.max(dist)),
        "mean_abs_attitude_error_deg": float(np.degrees(e.mean())),
        "robot_authority_fraction": float(np.mean(auth)),
        "mean_robot_authority": float(np.mean(share)),
        "interventions": int(np.count_nonzero(auth[1:] & ~auth[:-1])) + int(auth[0]),
    }


class RefCompensatedSum:
    def __init__(self, batch):
        self.s = np.zeros(batch)
        self.c = np.zeros(batch)

    def add(self, x, mask):
        x = np.where(mask, x, 0.0)
        t = self.s + x
        self.c += np.where(np.abs(self.s) >= np.abs(x), (self.s - t) + x, (x - t) + self.s)
        self.s = t

    @property
    def value(self):
        return self.s + self.c


class RefLogStatistics:
    def __init__(self, batch=0):
        self.begin(batch, 0, 1)

    def begin(self, batch, capacity_rows, every):
        self.batch = int(batch)
        self.n = np.zeros(batch, dtype=np.int64)
        self.shift = np.zeros(batch)
        self.dist = RefCompensatedSum(batch)
        self.dist_sq = RefCompensatedSum(batch)
        self.dist_max = np.full(batch, -np.inf)
        self.abs_e = RefCompensatedSum(batch)
        self.share = RefCompensatedSum(batch)
        self.auth_steps = np.zeros(batch, dtype=np.int64)
        self.rises = np.zeros(batch, dtype=np.int64)
        self.prev_auth = np.zeros(batch, dtype=bool)

    def write(self, row):
        m = np.asarray(row["active"]) > 0.5
        first = m & (self.n == 0)
        self.shift = np.where(first, row["distance"], self.shift)
        self.n += m
        d = np.asarray(row["distance"]) - self.shift
        self.dist.add(d, m)
        self.dist_sq.add(d * d, m)
        self.dist_max = np.where(m, np.maximum(self.dist_max, row["distance"]), self.dist_max)
        self.abs_e.add(np.abs(row["e_theta"]), m)
        share = np.asarray(row["authority"])
        self.share.add(share, m)
        auth = m & (share > 0.0)
        self.auth_steps += auth
        self.rises += auth & ~self.prev_auth
        self.prev_auth = np.where(m, auth, self.prev_auth)

    def walker(self, i):
        n = int(self.n[i])
        if not n:
            return 0, {"interventions": 0}
        d_mean = float(self.dist.value[i]) / n
        var = max(float(self.dist_sq.value[i]) / n - d_mean * d_mean, 0.0)
        return n, {
            "mean_abs_lateral_error_m": float(self.shift[i]) + d_mean,
            "std_abs_lateral_error_m": float(np.sqrt(var)),
            "max_abs_lateral_error_m": float(self.dist_max[i]),
            "mean_abs_attitude_error_deg": float(np.degrees(float(self.abs_e.value[i]) / n)),
            "robot_authority_fraction": float(self.auth_steps[i] / n),
            "mean_robot_authority": float(self.share.value[i]) / n,
            "interventions": int(self.rises[i]),
        }


def ref_device_metrics(counters, i, steps, dt):
    out = {}
    for c in counters.values():
        n = c.names
        actions = int(c.onsets[i])
        time = float(c.on_steps[i] * dt)
        out[n.onsets] = actions
        if n.on_time is not None:
            out[n.on_time] = time
        if n.mean_on_time is not None:
            out[n.mean_on_time] = time / actions if actions else 0.0
        out[n.on_fraction] = float(c.on_steps[i] / steps) if steps else 0.0
    if counters:
        out["actuator_switches"] = int(sum(int(c.switches[i]) for c in counters.values()))
    return out


def ref_passivity_walker(self, i, steps, step_dt):
    robot = bool(self.robot_steps[i])
    return {
        "robot_time_fraction": float(self.robot_steps[i] / steps) if steps else 0.0,
        "robot_windows": int(self.windows[i]),
        "max_wheel_speed_ratio": float(self.max_ratio[i]) if robot else None,
        "max_measured_wheel_speed_ratio": float(self.max_measured[i]) if robot else None,
        "max_settled_wheel_speed_ratio": float(self.max_settled[i]) if self.settled_steps[i] else None,  # issue 13
        "mean_speed_ratio": float(self.speed_sum[i] / self.speed_n[i]) if self.speed_n[i] else None,
        "speed_estimate_rmse_mps": float(np.sqrt(self.err_sq[i] / self.err_n[i])) if self.err_n[i] else None,
        "robot_distance_user_still_m": float(self.still_distance[i] * step_dt),
        "robot_windows_user_still": int(self.still_windows[i]),
        "min_robot_wheel_speed_mps": float(self.min_wheel[i]) if robot and np.isfinite(self.min_wheel[i])
        else None,
    }


def ref_passivity_aggregate(per_walker):
    def values(k):
        return [m[k] for m in per_walker if m.get(k) is not None]

    def mean(k):
        v = values(k)
        return float(np.mean(v)) if v else None

    def worst(k):
        v = values(k)
        return float(max(v)) if v else None

    def lowest(k):
        v = values(k)
        return float(min(v)) if v else None
    return {
        "robot_time_fraction": mean("robot_time_fraction"),
        "robot_windows": int(sum(m["robot_windows"] for m in per_walker)),
        "max_wheel_speed_ratio": worst("max_wheel_speed_ratio"),
        "max_measured_wheel_speed_ratio": worst("max_measured_wheel_speed_ratio"),
        "max_settled_wheel_speed_ratio": worst("max_settled_wheel_speed_ratio"),
        "mean_speed_ratio": mean("mean_speed_ratio"),
        "speed_estimate_rmse_mps": mean("speed_estimate_rmse_mps"),
        "robot_distance_user_still_m": float(sum(m["robot_distance_user_still_m"] for m in per_walker)),
        "robot_windows_user_still": int(sum(m.get("robot_windows_user_still", 0) for m in per_walker)),
        "min_robot_wheel_speed_mps": lowest("min_robot_wheel_speed_mps"),
    }


def ref_steering_walker(self, i, steps, step_dt):
    energy = float(self.energy[i]) / self.length
    return {
        "cooperation_index_a2": 1.0 / energy if energy > 0.0 else math.inf,
        "rigid_time_fraction": float(self.rigid_steps[i] / steps) if steps else 0.0,
        "rigid_activations": int(self.activations[i]),
        "max_steering_deg": math.degrees(float(self.max_phi[i])),
        "mean_kappa_p": float(self.kp_sum[i] / self.kp_n[i]) if self.kp_n[i] else None,
    }


def ref_steering_aggregate(per_walker):
    def mean(k):
        v = [m[k] for m in per_walker if m[k] is not None]
        return float(np.mean(v)) if v else None
    energy = float(np.mean([1.0 / m["cooperation_index_a2"] for m in per_walker]))
    return {
        "cooperation_index_a2": 1.0 / energy if energy > 0.0 else math.inf,
        "rigid_time_fraction": mean("rigid_time_fraction"),
        "rigid_activations": int(sum(m["rigid_activations"] for m in per_walker)),
        "max_steering_deg": float(max(m["max_steering_deg"] for m in per_walker)),
        "mean_kappa_p": mean("mean_kappa_p"),
    }


REF_STEP = {PassivityMetrics: (ref_passivity_walker, ref_passivity_aggregate),
            SteeringMetrics: (ref_steering_walker, ref_steering_aggregate)}


def ref_aggregate(per_walker, step_metrics=None, devices=None):
    if len(per_walker) == 1:
        return dict(per_walker[0])
    extra_steps = {}
    for acc in step_metrics or ():
        extra_steps.update(REF_STEP[type(acc)][1](per_walker))

    def mean(key):
        values = [m[key] for m in per_walker if m[key] is not None]
        return float(np.mean(values)) if values else None

    def largest(key):
        values = [m[key] for m in per_walker if m[key] is not None]
        return float(max(values)) if values else None
    clear = [m["min_clearance_m"] for m in per_walker if m["min_clearance_m"] is not None]
    extra = {}
    for c in (devices or {}).values():
        n = c.names
        extra[n.onsets] = int(sum(m[n.onsets] for m in per_walker))
        if n.on_time is not None:
            extra[n.on_time] = float(sum(m[n.on_time] for m in per_walker))
            if n.mean_on_time is not None:
                extra[n.mean_on_time] = extra[n.on_time] / extra[n.onsets] if extra[n.onsets] else 0.0
        extra[n.on_fraction] = mean(n.on_fraction)
    if devices:
        extra["actuator_switches"] = int(sum(m["actuator_switches"] for m in per_walker))
    return extra | extra_steps | {
        "duration_s": float(max(m["duration_s"] for m in per_walker)),
        "path_length_m": per_walker[0]["path_length_m"],
        "started": all(m["started"] for m in per_walker),
        "started_fraction": mean("started"),
        "completed": all(m["completed"] for m in per_walker),
        "completed_fraction": mean("completed"),
        "mean_abs_lateral_error_m": mean("mean_abs_lateral_error_m"),
        "std_abs_lateral_error_m": mean("std_abs_lateral_error_m"),
        "max_abs_lateral_error_m": largest("max_abs_lateral_error_m"),
        "mean_abs_attitude_error_deg": mean("mean_abs_attitude_error_deg"),
        "robot_authority_fraction": mean("robot_authority_fraction"),
        "mean_robot_authority": mean("mean_robot_authority"),
        "interventions": int(sum(m["interventions"] for m in per_walker)),
        "collisions": int(sum(m["collisions"] for m in per_walker)),
        "min_clearance_m": float(min(clear)) if clear else None,
        "walkers": len(per_walker),
    }


def ref_compute_metrics(log, *, path_length, dt, completed, collided, min_clearance=None, devices=None, steps=None,
                        step_dt=None, step_metrics=None):
    per = [ref_walker_metrics(log, i, path_length=path_length, dt=dt, completed=bool(completed[i]),
                              collided=bool(collided[i]),
                              min_clearance=None if min_clearance is None else float(min_clearance[i]),
                              devices=devices, steps=0 if steps is None else int(steps[i]), step_dt=step_dt,
                              step_metrics=step_metrics)
           for i in range(len(completed))]
    return ref_aggregate(per, step_metrics, devices), per


# ====================================================================== random batches
def same(a, b, rtol=1e-15):
    """The same metrics: the same keys in the same order, the same types (ints, bools,
    floats, None), floats within ``rtol`` relative."""
    assert list(a) == list(b)
    for k in a:
        x, y = a[k], b[k]
        assert type(x) is type(y), (k, x, y)
        if isinstance(x, float) and not (math.isinf(x) and x == y) and not (math.isnan(x) and math.isnan(y)):
            assert abs(x - y) <= rtol * max(abs(x), abs(y)), (k, x, y)
        else:
            assert x == y or (x != x and y != y), (k, x, y)


def random_log(rng, batch, rows, gaps=False):
    """A (rows, batch) log: walkers stop at random rows, walker 0 never starts; with
    ``gaps`` the active rows are random (not a prefix). Inactive rows hold NaN."""
    stop = rng.integers(0, rows + 1, batch)
    stop[rng.random(batch) < 0.5] = rows  # half of them run to the end
    stop[0] = 0
    active = np.arange(rows)[:, None] < stop[None, :]
    if gaps:
        active &= rng.random((rows, batch)) < 0.8
        active[:, 0] = False
    scale = 10.0 ** rng.uniform(-3, 1, batch)  # distances of very different sizes
    dist = (0.5 + rng.random((rows, batch))) * scale
    dist[:, 1 % batch] = 0.25 + 1e-9 * rng.random(rows)  # nearly constant: a tiny std
    share = np.where(rng.random((rows, batch)) < 0.4, rng.random((rows, batch)), 0.0)
    share[rng.random((rows, batch)) < 0.2] = 1.0
    log = {"t": np.arange(rows)[:, None] * 0.07 + np.zeros((1, batch)), "active": active.astype(float),
           "distance": dist, "e_theta": rng.normal(0.0, 0.3, (rows, batch)), "authority": share}
    for k in ("distance", "e_theta", "authority"):
        log[k] = np.where(active, log[k], np.nan)
    return log, np.minimum(stop * 10, rows * 10).astype(np.int64)


def random_extras(rng, batch):
    """Device counters and step-metric accumulators with random counts (zeros included)."""
    counters = {n: DeviceCounter(batch, device_metric_names(n)) for n in ("brake", "bracelet", "horn")}
    for c in counters.values():
        c.onsets[:] = rng.integers(0, 4, batch)
        c.switches[:] = c.onsets + rng.integers(0, 3, batch)
        c.on_steps[:] = np.where(c.onsets > 0, rng.integers(0, 300, batch), 0)
    path = Path.line((0, 0), (12, 0))
    pas = PassivityMetrics(batch, DiffDriveWalker(), path)
    pas.robot_steps[:] = rng.integers(0, 3, batch) * rng.integers(0, 200, batch)
    pas.windows[:] = rng.integers(0, 4, batch)
    pas.max_ratio[:] = rng.random(batch)
    pas.max_measured[:] = 1.2 * rng.random(batch)
    pas.speed_sum[:] = rng.random(batch) * 50
    pas.speed_n[:] = rng.integers(0, 3, batch) * 40
    pas.err_sq[:] = rng.random(batch)
    pas.err_n[:] = rng.integers(0, 2, batch) * 100
    pas.still_distance[:] = rng.random(batch)
    pas.still_windows[:] = rng.integers(0, 2, batch)
    pas.min_wheel[:] = np.where(rng.random(batch) < 0.3, np.inf, rng.normal(0.5, 0.2, batch))
    ste = SteeringMetrics(batch, FrontSteeringWalker(), path)
    ste.energy[:] = np.where(rng.random(batch) < 0.3, 0.0, rng.random(batch) * 40)
    ste.rigid_steps[:] = rng.integers(0, 300, batch)
    ste.activations[:] = rng.integers(0, 3, batch)
    ste.max_phi[:] = rng.random(batch)
    ste.kp_sum[:] = rng.random(batch) * 10
    ste.kp_n[:] = rng.integers(0, 2, batch) * 30
    return counters, [pas, ste]


def batch_args(rng, batch, steps, clearance=True, extras=True):
    counters, accs = random_extras(rng, batch) if extras else (None, None)
    low = np.where(rng.random(batch) < 0.3, np.inf, rng.random(batch)) if clearance else None
    return dict(path_length=12.0, dt=0.07, completed=rng.random(batch) < 0.5, collided=rng.random(batch) < 0.2,
                min_clearance=low, devices=counters, steps=steps, step_dt=0.007, step_metrics=accs)


def check(got, want):
    (m, per), (m_ref, per_ref) = got, want
    assert isinstance(per, WalkerMetrics) and len(per) == len(per_ref)
    same(m, m_ref)
    for a, b in zip(per, per_ref, strict=True):
        same(a, b)


# ====================================================================== compute_metrics
@pytest.mark.parametrize("batch", [1, 3, 257])
@pytest.mark.parametrize("gaps", [False, True])
def test_metrics_of_a_full_log_are_those_of_each_walker(batch, gaps):
    rng = np.random.default_rng(batch + 7 * gaps)
    log, steps = random_log(rng, batch, rows=rng.integers(1, 400), gaps=gaps)
    args = batch_args(rng, batch, steps)
    check(compute_metrics(log, **args), ref_compute_metrics(log, **args))
    # without obstacles, devices, accumulators, simulated steps
    bare = dict(path_length=3.0, dt=0.07, completed=args["completed"], collided=args["collided"])
    check(compute_metrics(log, **bare), ref_compute_metrics(log, **bare))


@pytest.mark.parametrize("batch", [1, 3, 257])
@pytest.mark.parametrize("backend", BACKENDS)
def test_metrics_of_the_running_statistics_are_those_of_each_walker(batch, backend):
    rng = np.random.default_rng(100 + batch)
    log, steps = random_log(rng, batch, rows=int(rng.integers(1, 400)))
    args = batch_args(rng, batch, steps)
    ref = RefLogStatistics(batch)
    with kernels.use(backend):
        stats = LogStatistics()
        stats.begin(batch, len(log["t"]), 10)
        for r in range(len(log["t"])):
            row = {k: v[r] for k, v in log.items()}
            stats.write(row)
            ref.write(row)
        check(compute_metrics(stats, **args), ref_compute_metrics(ref, **args))
    # and the full log gives the same, to rounding
    full, _ = compute_metrics(log, **args)
    light, _ = compute_metrics(stats, **args)
    for k, v in full.items():
        assert light[k] == pytest.approx(v, rel=1e-12, abs=0.0) if isinstance(v, float) else light[k] == v, k


def test_a_walker_without_steps_and_a_log_without_rows():
    """Zero active steps: ``started`` false and None statistics; a log with no row or no
    ``active`` column: no walker started."""
    rng = np.random.default_rng(5)
    for log in ({k: np.empty((0, 3)) for k in LOG_COLUMNS}, {}):
        args = batch_args(rng, 3, np.zeros(3, dtype=np.int64))
        check(compute_metrics(log, **args), ref_compute_metrics(log, **args))
        m, per = compute_metrics(log, **args)
        assert not m["started"] and m["mean_abs_lateral_error_m"] is None and per[1]["interventions"] == 0
    stats = LogStatistics(2)
    m, per = compute_metrics(stats, path_length=1.0, dt=0.1, completed=np.zeros(2, bool), collided=np.zeros(2, bool))
    assert per[0]["started"] is False and per[1]["std_abs_lateral_error_m"] is None and m["started_fraction"] == 0.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_both_backends_give_the_same_metrics(backend):
    rng = np.random.default_rng(11)
    log, steps = random_log(rng, 64, rows=300)
    args = batch_args(rng, 64, steps)
    results = {}
    for name in ("numpy", backend):
        with kernels.use(name):
            stats = LogStatistics(64)
            for r in range(len(log["t"])):
                stats.write({k: v[r] for k, v in log.items()})
            results[name] = compute_metrics(stats, **args)
    check(results[backend], (results["numpy"][0], list(results["numpy"][1])))


def test_the_per_walker_functions_are_the_batch_columns():
    """``walker_metrics``, ``device_metrics``, the accumulators' ``walker_metrics`` and
    ``aggregate`` of dicts: the per-walker forms of the batch computation."""
    rng = np.random.default_rng(3)
    log, steps = random_log(rng, 9, rows=50)
    args = batch_args(rng, 9, steps)
    m, per = compute_metrics(log, **args)
    for i in (0, 4, -1):
        kw = dict(args, completed=args["completed"][i], collided=args["collided"][i],
                  min_clearance=args["min_clearance"][i], steps=int(steps[i]))
        same(walker_metrics(log, i, **kw), per[i])
        same(walker_metrics(log, i, **kw), ref_walker_metrics(log, range(9)[i], **kw))
        same(device_metrics(args["devices"], i, int(steps[i]), 0.007),
             ref_device_metrics(args["devices"], range(9)[i], int(steps[i]), 0.007))
        for acc in args["step_metrics"]:
            same(acc.walker_metrics(i, int(steps[i]), 0.007), REF_STEP[type(acc)][0](acc, range(9)[i], int(steps[i]),
                                                                                      0.007))
    same(aggregate(list(per), args["step_metrics"], args["devices"]), m)
    for acc in args["step_metrics"]:
        same(type(acc).aggregate(list(per)), REF_STEP[type(acc)][1](list(per)))


# ====================================================================== WalkerMetrics
def test_walker_metrics_is_a_sequence_of_dicts_built_when_read():
    rng = np.random.default_rng(4)
    log, steps = random_log(rng, 5, rows=20)
    args = batch_args(rng, 5, steps)
    _, per = compute_metrics(log, **args)
    _, ref = ref_compute_metrics(log, **args)
    assert len(per) == 5 and not per.built
    assert per.column("interventions") == [r["interventions"] for r in ref] and not per.built
    same(per.row(2), ref[2])
    assert not per.built
    assert per == ref and per.built and per[1:3] == ref[1:3]
    first, *rest = per
    assert first is per[0] and len(rest) == 4
    per[0]["extra"] = 1  # the dicts are kept: a change stays
    assert per[0]["extra"] == 1
    per.add({"faults_injected": np.arange(5)})
    assert [r["faults_injected"] for r in per] == [0, 1, 2, 3, 4] and type(per[4]["faults_injected"]) is int
    copy = pickle.loads(pickle.dumps(per))
    assert copy == per and list(copy) == list(per)


# ====================================================================== the kernel
def random_rows(rng, batch, rows):
    """Rows for LogStatistics: walkers that stop, come back (``active`` is any float), a
    NaN or an infinity now and then in an inactive step, shares at 0, 1 and between."""
    out = []
    for _ in range(rows):
        active = np.where(rng.random(batch) < 0.8, 1.0, rng.choice([0.0, 0.4, 0.6], batch))
        dist = rng.random(batch) * 10.0 ** rng.uniform(-3, 2, batch)
        e = rng.normal(0, 0.5, batch)
        share = np.where(rng.random(batch) < 0.5, 0.0, np.where(rng.random(batch) < 0.5, 1.0, rng.random(batch)))
        off = active <= 0.5
        dist[off & (rng.random(batch) < 0.3)] = np.nan
        e[off & (rng.random(batch) < 0.3)] = np.inf
        out.append((active, dist, e, share))
    return out


@pytest.mark.parametrize("batch", [1, 7, 300])
def test_the_log_statistics_kernel_is_its_numpy_reference(batch):
    """The compiled kernel (and its source run by Python) equal the numpy reference, to
    1e-12 relative (in fact exactly: the same operations on the same floats)."""
    k = log_statistics
    assert kernels.KERNELS["metrics.log_statistics"] is k
    rng = np.random.default_rng(batch)
    rows = random_rows(rng, batch, 200)
    impls = {"reference": k.reference, "source": k.source}
    if HAVE_NUMBA:
        impls["compiled"] = k.compiled
    states = {}
    for name, fn in impls.items():
        sums, counts = LogStatistics(batch).sums, LogStatistics(batch).counts
        for row in (rows if name != "source" else rows[:40]):
            fn(sums, counts, *row)
        states[name] = (sums, counts)
    ref_short = LogStatistics(batch)
    for row in rows[:40]:
        k.reference(ref_short.sums, ref_short.counts, *row)
    for name, (sums, counts) in states.items():
        want = (ref_short.sums, ref_short.counts) if name == "source" else states["reference"]
        np.testing.assert_allclose(sums, want[0], rtol=1e-12, atol=0.0)
        np.testing.assert_array_equal(counts, want[1])
    # the example of the registry, as warm_up calls it: the state, updated in place and returned
    args = k.example()
    got = k.source(*args)
    assert got[0] is args[0] and got[1] is args[1]
    for g, w in zip(got, k.reference(*k.example()), strict=True):
        np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("backend", BACKENDS)
def test_log_statistics_takes_rows_of_any_array_form(backend):
    """Bools, scalars, float32 and strided columns are converted, as the numpy ops did."""
    rng = np.random.default_rng(9)
    with kernels.use(backend):
        a, b = LogStatistics(4), LogStatistics(4)
        for _ in range(30):
            active = rng.random(4) < 0.8
            dist = rng.random((4, 2))[:, 0]  # strided
            e = rng.normal(0, 1, 4).astype(np.float32)
            a.update(active, dist, e, 0.5)
            b.write({"active": active.astype(float), "distance": dist.copy(), "e_theta": e.astype(float),
                     "authority": np.full(4, 0.5)})
        np.testing.assert_array_equal(a.sums, b.sums)
        np.testing.assert_array_equal(a.counts, b.counts)
        assert a.n.tolist() == b.counts[0].tolist()


# ====================================================================== MemoryWriter dtype
def test_memory_writer_stores_float32_when_asked():
    rng = np.random.default_rng(2)
    rows = [{"t": np.full(3, 0.007 * k), "x": rng.normal(0, 10, 3), "count": np.arange(3) + 2**30 + k,
             "flag": np.array([True, False, k % 2 == 0])} for k in range(5)]
    rows[3]["late"] = rng.random(3)  # a column that appears in a later row
    for dtype in (np.float32, "float32"):
        w = MemoryWriter(dtype=dtype)
        w.begin(3, 8, 1)
        for row in rows:
            w.write(row)
        w.end()
        log = w.arrays()
        assert log["x"].dtype == np.float32 and log["t"].dtype == np.float32 and log["late"].dtype == np.float32
        assert log["count"].dtype == np.float64 and log["flag"].dtype == np.float64  # exact counts and flags
        assert log["x"].shape == (5, 3) and log["v"].shape == (0, 3)
        np.testing.assert_array_equal(log["x"], np.array([r["x"] for r in rows], dtype=np.float32))
        np.testing.assert_array_equal(log["count"], np.array([r["count"] for r in rows], dtype=np.float64))
        assert np.isnan(log["late"][:3]).all() and np.array_equal(log["late"][3], rows[3]["late"].astype(np.float32))
        np.testing.assert_allclose(log["x"], np.array([r["x"] for r in rows]), rtol=2**-24)
    default = MemoryWriter()
    default.begin(3, 8, 1)
    for row in rows:
        default.write(row)
    assert all(v.dtype == np.float64 for v in default.arrays().values())
    np.testing.assert_array_equal(default.arrays()["x"], np.array([r["x"] for r in rows]))
    with pytest.raises(ValueError, match="float64 or float32"):
        MemoryWriter(dtype=np.int32)


def test_a_float32_memory_writer_in_a_run():
    """Passed to the loop, a float32 MemoryWriter holds ``Result.log`` rounded to float32;
    the metrics are unaffected (they never come from a writer passed in)."""
    from sharewalk.sim import simulate_walkers
    from sharewalk.sim.scenario import parse_scenario

    sc = parse_scenario({"sim": {"duration_s": 1.0, "seed": 1}, "path": {"waypoints": [[0, 0], [5, 0]]},
                         "vehicle": {"model": "unicycle", "pose": [0, 0.2, 0]}, "user": {"model": "straight"},
                         "controller": {"strategy": "path_following"}})
    light = MemoryWriter(np.float32)
    pose = np.tile(sc.pose, (2, 1))
    r = simulate_walkers(sc.path, sc.walker, sc.user, sc.controller, pose, sc.settings, seed=sc.seed, writers=[light])
    assert sorted(light.arrays()) == sorted(r.log)
    for k, v in light.arrays().items():
        assert v.dtype == np.float32, k
        np.testing.assert_array_equal(v, r.log[k].astype(np.float32))
    plain = simulate_walkers(sc.path, sc.walker, sc.user, sc.controller, pose, sc.settings, seed=sc.seed)
    assert r.metrics == plain.metrics and r.per_walker == plain.per_walker
