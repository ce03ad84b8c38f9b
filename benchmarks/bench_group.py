"""Speed of the group guidance of chapter 9 (sharewalk.group): the social-force loop.

Run from the repository root::

    .venv/bin/python benchmarks/bench_group.py            # full run, about 2 min
    .venv/bin/python benchmarks/bench_group.py --quick    # short runs, about 25 s
    .venv/bin/python benchmarks/bench_group.py --json     # table on stderr, one JSON object on stdout
    .venv/bin/python benchmarks/bench_group.py --check    # exit status 1 if a target is missed

The figures
-----------
``group3``
    one group of 3 cooperative walkers (1 m/s) through the ``department`` map: from the
    east end of the corridor through the rooms to the west end (the route of
    ``/tmp/corr.py``: 8 waypoints, the map's obstacle field), the whole
    :func:`~sharewalk.group.sim.simulate_group` call until every walker has arrived
    (at most 90 s simulated), the log sparse (``log_every=1000``, so that the log does
    not dominate). Reported: wall time (median and p90 of the repeats), **real-time
    factor** = simulated time / wall time (the simulated time: the loop's steps x 7 ms,
    i.e. the longest walker's ``duration_s``; **target >= 200**) and walker-steps per
    second. The walker-steps are counted exactly: the loop counts each walker's active
    steps (the ``steps`` row of its statistics) and reports them as
    ``per_walker`` ``duration_s`` = steps x dt; their sum / dt is the count (a walker
    stops counting when it arrives).
``group3_default_log``
    the same run with the default logging (every step logged: ``log_every`` unset), for
    people who run the loop as the CLI does.
``group3_numpy``
    the plain reference of the same work in the same run: ``group3``'s settings under
    ``kernels.use("numpy")`` (the numpy references of every kernel), and the ratio
    compiled / numpy of the walker-steps per second (``--quick``: 10 s simulated for both).
``group100``
    one group of 100 walkers in open space (no obstacle field): a 10 x 10 lattice 1.2 m
    apart heading east to a waypoint 60 m away, 20 s simulated (``--quick``: 5 s), with
    ``stop_on_collision=False`` so that all 100 walkers stay in the computation (the
    lattice is tight: discs touch; the count of walkers that touched is reported):
    walker-steps per second.
``groups1000x3``
    1,000 groups of 3 stacked on the batch axis (B = 3,000, ``users.tiled(1000)``, the
    poses ``np.tile``-d) on ``group3``'s route, until all arrive (``--quick``: 5 s
    simulated): walker-steps per second (**target >= 1,000,000**).
``controller_step_b3``
    one :meth:`SocialForceController.step` for 3 walkers at the start of the corridor
    route (the state fed back, the observation fixed), timed on its own
    (``time.perf_counter_ns``) after a warm-up: median and p90 [us], for people who run
    it in a 7 ms loop on a robot.
``peer_psf3``, ``peer_psf100``
    PySocialForce 1.1.2 (a peer social-force implementation, a benchmark-only dependency:
    ``pip install pysocialforce``) on the same scenes: the same 3 (100) agents and start
    positions, the department map's obstacle polygons as its line obstacles (their edges;
    none for 100), one goal (the last waypoint: it has no waypoints; the far waypoint for
    100), one group (``groups=[[0, 1, 2]]``, ``[[0..99]]``), its ``step_width`` set to
    7 ms, the agents started at 1 m/s towards the goal (its desired speed is the initial
    speed), its other settings the defaults. Timed over the same number of steps as our
    run (``--quick``: 300): agent-steps per second and the ratio sharewalk /
    PySocialForce. **The two do different work**: ours is the forces of §9.4-9.5, the
    authority automaton of §9.6, the walker plant and the users, with the statistics of
    the loop; theirs is the extended SFM of Helbing-Molnar / Moussaid (desired, social,
    obstacle and group forces) on point agents. The ratio compares the cost of a
    social-force step on the same scene, not identical arithmetic. Its numba compile
    (about 4 s) is done before timing; it sets the root logger to DEBUG and writes
    ``file.log`` at import, so it is imported in a temporary directory and the logging
    is restored. If it is not importable the rows are skipped with the reason.

``crowd50x3``
    one group of 3 cooperative walkers (1 m/s, open space: no obstacle field) crossing the
    UCY ``univ`` recording (``/work/shared/data/pedestrians/ucy/univ/students003.txt``)
    west to east, from ``(0.5, 7.0)`` to the waypoint ``(15.5, 7.0)``, among 50 replayed
    pedestrians (``ReplayedPeople(load_recording(...), [30.0], max_people=50)``: the window
    starts at 30 s, the busiest 20 s of the recording, 39-50 people present, 44 on
    average), 25 s simulated (``--quick``: 8 s), ``log_every=1000``: real-time factor
    (**target >= 100**) and the pedestrian metrics of the loop.
``crowd50x3_default_log``
    the same with the default logging (the people logged every step as well).
``crowd_reactive50x3``
    the same walkers and settings among 50 :class:`ReactivePeople` (the compiled kernel
    ``group.reactive_step``) who react to them and to each other: two counterflows across
    the walkers' route, 25 people walking north (from ``y`` in [-14, 5] m) and 25 south
    (from ``y`` in [9, 28] m), ``x`` spread over 2-14 m, goals 34 m ahead (nobody leaves
    during the run), speeds 0.8-1.4 m/s (seed 0): real-time factor.
``experiment_pedestrian_replay``
    the wall time of ``run_experiment("pedestrian-replay")`` at its default size, when that
    experiment is registered (``sharewalk.experiments.EXPERIMENTS``; skipped with the reason
    otherwise, and with ``--quick``).

Timings depend on the machine and its load; compare runs made on the same machine.
Another engineer may be optimizing the loop: the figures measure whatever the code does.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import shutil
import sys
import tempfile
import time
from typing import Any

import numpy as np

from sharewalk import kernels
from sharewalk.group.controller import SocialForceController
from sharewalk.group.field import ObstacleField
from sharewalk.group.sim import GroupSimSettings, simulate_group
from sharewalk.group.users import GroupUsers
from sharewalk.planning import load_bundled_map

DT = 0.007
SPARSE_LOG = 1000
TARGET_RTF_GROUP3 = 200.0
TARGET_WS_GROUPS = 1e6
GROUPS = 1000
#: The corridor route of the department map (east end of the corridor, through the rooms, to the west end).
WAYPOINTS = [[9.8, 7.3], [9.8, 6.0], [9.8, 4.2], [6.5, 2.8], [3.8, 4.2], [3.8, 6.0], [3.8, 7.3], [1.2, 7.3]]
POSE3 = np.array([[27.5, 7.3, np.pi], [28.5, 6.7, np.pi], [28.5, 7.9, np.pi]])
GOAL100 = [60.0, 5.4]
#: The crowd scenes: the UCY univ recording, the window start [s] (the busiest 20 s) and the walkers' crossing.
UNIV = "/work/shared/data/pedestrians/ucy/univ/students003.txt"
UNIV_T0 = 30.0
CROWD_PEOPLE = 50
TARGET_RTF_CROWD = 100.0
POSE_CROSS = np.array([[0.5, 7.0, 0.0], [-0.5, 6.4, 0.0], [-0.5, 7.6, 0.0]])
GOAL_CROSS = [15.5, 7.0]


def lattice100() -> np.ndarray:
    xs, ys = np.meshgrid(np.arange(10) * 1.2, np.arange(10) * 1.2)
    return np.column_stack([xs.ravel(), ys.ravel(), np.zeros(100)])


def _corridor() -> tuple[Any, SocialForceController]:
    m = load_bundled_map("department")
    return m, SocialForceController(WAYPOINTS, 3, field=ObstacleField.from_map(m))


def walker_steps(result: Any) -> int:
    """The active walker-steps the loop counted (``duration_s`` = steps x dt per walker)."""
    return int(round(float(np.sum(np.asarray(result.per_walker.column("duration_s"), dtype=float))) / DT))


def sim_steps(result: Any) -> int:
    """The steps the loop ran (the longest walker's; all start active)."""
    return int(round(float(np.max(np.asarray(result.per_walker.column("duration_s"), dtype=float))) / DT))


def time_sim(controller: SocialForceController, users: GroupUsers, pose: np.ndarray, settings: GroupSimSettings,
             repeats: int) -> dict[str, Any]:
    """Wall times of ``repeats`` whole ``simulate_group`` calls; the figures of the median."""
    walls = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate_group(controller, users, pose, settings)
        walls.append(time.perf_counter() - t0)
    assert result is not None
    w = np.array(walls)
    med = float(np.median(w))
    ws, steps = walker_steps(result), sim_steps(result)
    return {"batch": len(pose), "repeats": repeats, "wall_median_s": med, "wall_p90_s": float(np.percentile(w, 90)),
            "steps": steps, "simulated_s": steps * DT, "walker_steps": ws, "walker_steps_per_s": ws / med,
            "real_time_factor": steps * DT / med, "log_every": settings.log_every,
            "collisions": int(result.metrics["collisions"]),
            "goal_reached_fraction": float(result.metrics["goal_reached_fraction"])}


def time_controller(calls: int, warmup: int) -> dict[str, Any]:
    from sharewalk.contract import Observation

    _, c = _corridor()
    obs = Observation(t=0.0, x=POSE3[:, 0].copy(), y=POSE3[:, 1].copy(), theta=POSE3[:, 2].copy(),
                      v=np.full(3, 1.0), omega=np.zeros(3))
    state = [c.init(3, obs)]
    step = c.step
    for _ in range(warmup):
        state[0], _cmd = step(state[0], obs, DT)
    out = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for k in range(calls):
        t0 = clock()
        state[0], _cmd = step(state[0], obs, DT)
        out[k] = clock() - t0
    us = out.astype(float) / 1e3
    med = float(np.median(us))
    return {"batch": 3, "calls": calls, "median_us": med, "p90_us": float(np.percentile(us, 90)),
            "walker_steps_per_s": 3 / (med * 1e-6), "budget_fraction_of_7ms": med * 1e-6 / DT}


# ---------------------------------------------------------------- walkers among people
def reactive_crowd(people: int = CROWD_PEOPLE, seed: int = 0) -> Any:
    """``people`` :class:`ReactivePeople` in two counterflows across the crossing route
    (half north from ``y`` in [-14, 5] m, half south from [9, 28] m, goals 34 m ahead)."""
    from sharewalk.people import ReactivePeople

    rng = np.random.default_rng(seed)
    north = people // 2
    x = rng.permutation(np.linspace(2.0, 14.0, people))
    y0 = np.concatenate([rng.uniform(-14.0, 5.0, north), rng.uniform(9.0, 28.0, people - north)])
    heading = np.concatenate([np.ones(north), -np.ones(people - north)])
    starts = np.column_stack([x, y0])
    goals = np.column_stack([x, y0 + 34.0 * heading])
    return ReactivePeople(starts, goals, rng.uniform(0.8, 1.4, people))


def time_crowd(crowd: Any, settings: GroupSimSettings, repeats: int) -> dict[str, Any]:
    """``time_sim`` of the crossing walkers among ``crowd``, with the pedestrian metrics."""
    c = SocialForceController([GOAL_CROSS], 3)
    u = GroupUsers(["cooperative"] * 3, 1.0)
    simulate_group(c, u, POSE_CROSS, GroupSimSettings(duration=0.5, log_every=SPARSE_LOG), crowd=crowd)  # warm
    walls = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate_group(c, u, POSE_CROSS, settings, crowd=crowd)
        walls.append(time.perf_counter() - t0)
    assert result is not None
    w = np.array(walls)
    med = float(np.median(w))
    steps = sim_steps(result)
    people = result.info["people"]["x"]
    present = np.isfinite(people).sum(axis=-1)
    return {"batch": 3, "people_columns": int(crowd.size), "people_present_mean": float(present.mean()),
            "people_present_max": int(present.max()), "repeats": repeats, "wall_median_s": med,
            "wall_p90_s": float(np.percentile(w, 90)), "steps": steps, "simulated_s": steps * DT,
            "real_time_factor": steps * DT / med, "step_us": med / steps * 1e6, "log_every": settings.log_every,
            "pedestrian_encounters": int(result.metrics["pedestrian_encounters"]),
            "pedestrian_collisions": int(result.metrics["pedestrian_collisions"]),
            "min_pedestrian_distance_m": float(result.metrics["min_pedestrian_distance_m"])}


def crowd_figures(quick: bool) -> dict[str, Any]:
    """``crowd50x3``, ``crowd50x3_default_log``, ``crowd_reactive50x3``."""
    duration = 8.0 if quick else 25.0
    out: dict[str, Any] = {}
    if os.path.isfile(UNIV):
        from sharewalk.people import ReplayedPeople, load_recording

        replay = ReplayedPeople(load_recording(UNIV), [UNIV_T0], max_people=CROWD_PEOPLE)
        r = time_crowd(replay, GroupSimSettings(duration=duration, log_every=SPARSE_LOG), 2 if quick else 5)
        r.update(window_start_s=UNIV_T0, target_real_time_factor=TARGET_RTF_CROWD,
                 meets_target=r["real_time_factor"] >= TARGET_RTF_CROWD)
        out["crowd50x3"] = r
        out["crowd50x3_default_log"] = time_crowd(replay, GroupSimSettings(duration=duration), 1 if quick else 3)
    else:
        reason = f"the shared pedestrian data is missing ({UNIV})"
        out["crowd50x3"] = out["crowd50x3_default_log"] = {"skipped": reason}
    out["crowd_reactive50x3"] = time_crowd(reactive_crowd(), GroupSimSettings(duration=duration,
                                                                              log_every=SPARSE_LOG),
                                           2 if quick else 5)
    return out


def time_experiment(name: str, quick: bool) -> dict[str, Any]:
    """The wall time of the experiment ``name`` at its default size, if it is registered."""
    import importlib

    import sharewalk.experiments as ex

    try:  # registered by sharewalk.experiments, or by its own module where that is not imported yet
        importlib.import_module("sharewalk.experiments.chapter9_people")
    except ModuleNotFoundError:
        pass
    except Exception as exc:  # noqa: BLE001 - a module being written: a reason to skip
        return {"skipped": f"sharewalk.experiments.chapter9_people does not import ({type(exc).__name__}: {exc})"}
    if name not in ex.EXPERIMENTS:
        return {"skipped": f"experiment {name!r} is not registered (sharewalk.experiments.EXPERIMENTS)"}
    if quick:
        return {"skipped": "--quick: not run (the full run times it at its default size)"}
    t0 = time.perf_counter()
    result = ex.run_experiment(name)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "runs": ex.EXPERIMENTS[name].default_runs, "rows": len(result.rows)}


# ---------------------------------------------------------------- the peer: PySocialForce
def import_pysocialforce() -> tuple[Any, str | None]:
    """``(module, None)`` or ``(None, reason)``. Imported in a temporary directory (it
    writes ``file.log`` there), the root logger's level and handlers restored."""
    root = logging.getLogger()
    level, handlers, disabled = root.level, list(root.handlers), logging.root.manager.disable
    cwd = os.getcwd()
    logging.disable(logging.CRITICAL)  # its import logs (matplotlib's DEBUG lines) through its handlers
    tmp = tempfile.mkdtemp(prefix="bench_group_psf_")
    try:
        os.chdir(tmp)
        import pysocialforce as psf  # noqa: PLC0415
    except Exception as exc:  # noqa: BLE001 - any failure is a reason to skip
        return None, f"pysocialforce not importable ({type(exc).__name__}: {exc}); pip install pysocialforce"
    finally:
        os.chdir(cwd)
        for h in list(root.handlers):
            if h not in handlers:
                root.removeHandler(h)
                h.close()
        root.setLevel(level)
        logging.disable(disabled)
        shutil.rmtree(tmp, ignore_errors=True)  # its file.log, the handler closed
    return psf, None


def department_segments(map_data: Any) -> list[tuple[float, float, float, float]]:
    """The obstacle polygons' edges as PySocialForce's lines ``(x1, x2, y1, y2)``."""
    segs = []
    for poly in map_data.obstacle_polygons():
        p = np.asarray(poly, dtype=float)
        for a, b in zip(p, np.roll(p, -1, axis=0), strict=True):
            segs.append((float(a[0]), float(b[0]), float(a[1]), float(b[1])))
    return segs


def _psf_state(pose: np.ndarray, goal: tuple[float, float]) -> np.ndarray:
    """``(x, y, v_x, v_y, goal_x, goal_y)``: 1 m/s towards the goal."""
    d = np.asarray(goal) - pose[:, :2]
    v = d / np.linalg.norm(d, axis=1, keepdims=True)
    return np.column_stack([pose[:, :2], v, np.tile(goal, (len(pose), 1))])


def time_psf(psf: Any, pose: np.ndarray, goal: tuple[float, float], obstacles: Any, steps: int) -> dict[str, Any]:
    n = len(pose)

    def make() -> Any:
        sim = psf.Simulator(_psf_state(pose, goal), groups=[list(range(n))], obstacles=obstacles)
        sim.peds.step_width = DT  # its time step (the config's default is 1 s)
        return sim

    make().step(3)  # numba compile
    sim = make()
    t0 = time.perf_counter()
    sim.step(steps)
    wall = time.perf_counter() - t0
    if not np.all(np.isfinite(sim.peds.state[:, :4])):
        raise RuntimeError("PySocialForce produced a non-finite state")
    points = sum(len(o) for o in sim.get_obstacles()) if obstacles else 0
    return {"agents": n, "steps": steps, "wall_s": wall, "agent_steps_per_s": n * steps / wall,
            "obstacle_lines": len(obstacles) if obstacles else 0, "obstacle_points": points}


# ---------------------------------------------------------------- the run
def run(quick: bool) -> dict[str, Any]:
    kernels.warm_up()
    m, c3 = _corridor()
    u3 = GroupUsers(["cooperative"] * 3, 1.0)
    route_s = 90.0
    simulate_group(c3, u3, POSE3, GroupSimSettings(duration=1.0, log_every=SPARSE_LOG))  # warm the loop
    out: dict[str, Any] = {"machine": {"platform": platform.platform(), "python": platform.python_version(),
                                       "numpy": np.__version__, "kernel_backend": kernels.backend(),
                                       "cpu_count": os.cpu_count()}, "mode": "quick" if quick else "full"}

    g3 = time_sim(c3, u3, POSE3, GroupSimSettings(duration=route_s, log_every=SPARSE_LOG), 2 if quick else 5)
    g3.update(target_real_time_factor=TARGET_RTF_GROUP3, meets_target=g3["real_time_factor"] >= TARGET_RTF_GROUP3)
    out["group3"] = g3
    out["group3_default_log"] = time_sim(c3, u3, POSE3, GroupSimSettings(duration=route_s), 1 if quick else 3)

    ref_s = 10.0 if quick else route_s
    ref_settings = GroupSimSettings(duration=ref_s, log_every=SPARSE_LOG)
    compiled = g3 if ref_s == route_s else time_sim(c3, u3, POSE3, ref_settings, 2)
    with kernels.use("numpy"):
        ref = time_sim(c3, u3, POSE3, ref_settings, 1)
    ref.update(simulated_limit_s=ref_s, compiled_walker_steps_per_s=compiled["walker_steps_per_s"],
               compiled_over_numpy=compiled["walker_steps_per_s"] / ref["walker_steps_per_s"])
    out["group3_numpy"] = ref

    c100 = SocialForceController([GOAL100], 100)
    u100 = GroupUsers(["cooperative"] * 100, 1.0)
    p100 = lattice100()
    out["group100"] = time_sim(c100, u100, p100, GroupSimSettings(duration=5.0 if quick else 20.0,
                                                                  log_every=SPARSE_LOG, stop_on_collision=False),
                               1 if quick else 3)

    ug, pg = u3.tiled(GROUPS), np.tile(POSE3, (GROUPS, 1))
    # untimed: the threaded kernels (B >= kernels.PARALLEL_MIN_BATCH) compile or load on first use
    simulate_group(c3, ug, pg, GroupSimSettings(duration=0.05, log_every=SPARSE_LOG))
    gg = time_sim(c3, ug, pg, GroupSimSettings(duration=5.0 if quick else route_s, log_every=SPARSE_LOG), 1)
    gg.update(groups=GROUPS, target_walker_steps_per_s=TARGET_WS_GROUPS,
              meets_target=gg["walker_steps_per_s"] >= TARGET_WS_GROUPS)
    out["groups1000x3"] = gg

    out["controller_step_b3"] = time_controller(1000 if quick else 10_000, 100)

    out.update(crowd_figures(quick))
    out["experiment_pedestrian_replay"] = time_experiment("pedestrian-replay", quick)

    psf, reason = import_pysocialforce()
    if psf is None:
        out["peer_psf3"] = {"skipped": reason}
        out["peer_psf100"] = {"skipped": reason}
    else:
        out["peer_psf3"] = time_psf(psf, POSE3, tuple(WAYPOINTS[-1]), department_segments(m),
                                    300 if quick else g3["steps"])
        out["peer_psf100"] = time_psf(psf, p100, tuple(GOAL100), None, 300 if quick else out["group100"]["steps"])
        for ours, peer in (("group3", "peer_psf3"), ("group100", "peer_psf100")):
            out[peer]["sharewalk_walker_steps_per_s"] = out[ours]["walker_steps_per_s"]
            out[peer]["sharewalk_over_psf"] = out[ours]["walker_steps_per_s"] / out[peer]["agent_steps_per_s"]
        out["peer_psf3"]["version"] = getattr(psf, "__version__", "?")
    return out


def _rate(x: float) -> str:
    return f"{x / 1e6:.3f} M/s" if x >= 1e6 else f"{x / 1e3:.1f} k/s"


def table(r: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """Rows (figure, value, target, met?)."""
    g3, dl, ref, g100, gg, cs = (r[k] for k in ("group3", "group3_default_log", "group3_numpy", "group100",
                                                  "groups1000x3", "controller_step_b3"))
    yes = {True: "yes", False: "NO"}
    rows = [
        ("group3: real-time factor (log_every=1000)", f"{g3['real_time_factor']:.1f}x",
         f">= {TARGET_RTF_GROUP3:.0f}x", yes[g3["meets_target"]]),
        ("group3: walker-steps/s", _rate(g3["walker_steps_per_s"]), "", ""),
        ("group3: wall median / p90", f"{g3['wall_median_s']:.3f} / {g3['wall_p90_s']:.3f} s "
                                      f"({g3['simulated_s']:.1f} s simulated)", "", ""),
        ("group3, default logging: real-time factor", f"{dl['real_time_factor']:.1f}x", "", ""),
        ("group3, default logging: walker-steps/s", _rate(dl["walker_steps_per_s"]), "", ""),
        ("group3 numpy reference: walker-steps/s", _rate(ref["walker_steps_per_s"]), "", ""),
        ("group3 compiled / numpy", f"{ref['compiled_over_numpy']:.1f}x", "", ""),
        ("group100 (open space): walker-steps/s", _rate(g100["walker_steps_per_s"]), "", ""),
        (f"groups1000x3 (B={gg['batch']:,}): walker-steps/s", _rate(gg["walker_steps_per_s"]),
         f">= {TARGET_WS_GROUPS / 1e6:.0f} M/s", yes[gg["meets_target"]]),
        ("controller_step_b3: median / p90", f"{cs['median_us']:.1f} / {cs['p90_us']:.1f} us", "", ""),
    ]
    for key, label in (("crowd50x3", "crowd50x3 (replayed, log_every=1000)"),
                       ("crowd50x3_default_log", "crowd50x3, default logging"),
                       ("crowd_reactive50x3", "crowd_reactive50x3 (log_every=1000)")):
        c = r[key]
        if "skipped" in c:
            rows.append((label, "skipped: " + c["skipped"], "", ""))
            continue
        target = f">= {c['target_real_time_factor']:.0f}x" if "target_real_time_factor" in c else ""
        met = yes[c["meets_target"]] if "meets_target" in c else ""
        rows.append((label + ": real-time factor", f"{c['real_time_factor']:.1f}x ({c['step_us']:.0f} us/step, "
                     f"{c['people_present_mean']:.0f} people)", target, met))
    e = r["experiment_pedestrian_replay"]
    rows.append(("experiment pedestrian-replay: wall", "skipped: " + e["skipped"] if "skipped" in e
                 else f"{e['wall_s']:.1f} s ({e['runs']} runs)", "", ""))
    for key, label in (("peer_psf3", "PySocialForce, 3 agents (department)"),
                       ("peer_psf100", "PySocialForce, 100 agents (open)")):
        p = r[key]
        if "skipped" in p:
            rows.append((label, "skipped: " + p["skipped"], "", ""))
        else:
            rows.append((label + ": agent-steps/s", _rate(p["agent_steps_per_s"]), "", ""))
            rows.append((label.split(",")[1].strip().split(" (")[0] + ": sharewalk / PySocialForce",
                         f"{p['sharewalk_over_psf']:.1f}x", "", ""))
    return rows


def render(results: dict[str, Any], elapsed: float, out: Any) -> None:
    mach = results["machine"]
    print(f"sharewalk group benchmark ({results['mode']}); Python {mach['python']}, numpy {mach['numpy']}, kernel "
          f"backend {mach['kernel_backend']}, {platform.machine()}, {mach['cpu_count']} CPUs", file=out)
    rows = table(results)
    w = [max(len(row[i]) for row in rows + [("figure", "value", "target", "met?")]) for i in range(4)]
    for row in [("figure", "value", "target", "met?")] + rows:
        print("  " + "  ".join(cell.ljust(w[i]) for i, cell in enumerate(row)).rstrip(), file=out)
    print(f"total {elapsed:.1f} s", file=out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (well under a minute)")
    ap.add_argument("--json", action="store_true", help="table on stderr, one JSON object on stdout")
    ap.add_argument("--check", action="store_true", help="exit status 1 if a target is missed")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = run(args.quick)
    render(results, time.perf_counter() - t0, sys.stderr if args.json else sys.stdout)
    if args.json:
        sys.stdout.write(json.dumps(results) + "\n")
    missed = [k for k, v in results.items() if isinstance(v, dict) and v.get("meets_target") is False]
    return 1 if args.check and missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
