"""A sharewalk run as a ROS 2 bag of standard messages, without ROS (``rosbags``).

:func:`export_run` writes a run folder (``metrics.json``, ``log.npz`` or ``log.parquet``,
and ``run.json``, :mod:`sharewalk.io.run_description`: the planned path, the map's
obstacles, walls and landmarks, the scenario's name, strategy, vehicle and period) as one
MCAP file (``fmt="mcap"``) or a rosbag2 folder (``fmt="rosbag2"``: ``metadata.yaml`` and
one MCAP file, the storage of ROS 2 Jazzy). Both hold the same messages, with the
message definitions of ROS 2 Jazzy (:mod:`sharewalk.ros.messages`), CDR-encoded.

Topics (``P`` is empty for one walker, ``/walker_<i>`` for walker ``i`` of a batch run;
frames ``odom`` and ``base_link`` get the prefix ``walker_<i>/`` likewise):

=============================  ===============================  ==========================================
topic                          type                             content [unit]
=============================  ===============================  ==========================================
``/plan``                      ``nav_msgs/msg/Path``            the planned path in ``map`` at t = 0, then
                                                                each re-planned path when it was adopted
``/map_markers``               ``visualization_msgs/msg/        obstacles and walls (``LINE_STRIP``
                               MarkerArray``                    outlines), landmarks (``SPHERE_LIST``), once
``/tf_static``                 ``tf2_msgs/msg/TFMessage``       ``map -> odom``: the identity (no drift)
``/tf``                        ``tf2_msgs/msg/TFMessage``       ``odom -> base_link``: the true pose, each step
``P/odom``                     ``nav_msgs/msg/Odometry``        true pose [m, rad as quaternion], twist in
                                                                ``base_link``: ``v`` [m/s], ``omega`` [rad/s]
``P/odom/estimate``            ``nav_msgs/msg/Odometry``        the estimator's pose in ``map`` with its
                                                                covariance (only when an estimator ran)
``P/cmd_vel/user``             ``geometry_msgs/msg/Twist``      the user's intent ``v_user``, ``omega_user``
                                                                (when logged: a group run logs none)
``P/cmd_vel``                  ``geometry_msgs/msg/Twist``      the twist executed under the applied command
``P/authority``                ``std_msgs/msg/Float64``         the robot's applied share of authority [0..1]
``P/actuators/<name>``         ``std_msgs/msg/Float64``         each applied device command (``brake``:
                                                                -1 right, 0 none, +1 left; ``bracelet``)
``P/hardware/<name>``          ``std_msgs/msg/Float64``         the walker's other logged columns (brake state,
                                                                motor references, wheel speeds, steering
                                                                angle, currents; a group's ``mode``...)
``P/controller/<name>``        ``std_msgs/msg/Float64``         the strategy's signals (``ctrl.*``: ``q``...)
``P/errors/<name>``            ``std_msgs/msg/Float64``         static-frame errors ``l_y``, ``e_theta``...
``P/estimator/<name>``         ``std_msgs/msg/Float64``         the estimator's other columns (``est.*``)
=============================  ===============================  ==========================================

A message at log row ``k`` carries the state at the start of the step ``[t_k, t_k + dt)``
(the pose) and what happened during it (the twist, the applied commands): the log's
convention. Only the rows where the walker was active are written. The odometry's pose
covariance is zero for the truth; for the estimate it is the logged pose covariance
``est.P_xx``, ``est.P_xy``, ``est.P_yy``, ``est.P_xtheta``, ``est.P_ytheta`` and
``est.P_thetatheta`` at the (x, y, yaw) entries of the row-major 6x6 matrix (indices 0, 1/6,
7, 5/30, 11/31 and 35); a log written before the cross terms were logged gives
``est.sigma_theta**2`` for the yaw and 0 for x-yaw and y-yaw.

``/plan``, ``/map_markers`` and ``/tf_static`` are offered reliable, transient-local,
keep-last-1 (:data:`LATCHED_TOPICS`), as ROS 2 publishes a static transform and a map:
``ros2 bag play`` then serves them to a late subscriber such as tf2 and RViz.

Every bag is written under a temporary name beside its destination and renamed when
complete: a failure leaves nothing half-written.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator, Mapping
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..errors import InputError
from ..io.run_description import (
    RUN_DESCRIPTION,
    describe_result,
    frame_prefix,
    read_description,
    stamp_ns,
    write_description,
)
from . import messages as m

#: The bag formats.
FORMATS = ("mcap", "rosbag2")
#: Default bag names inside a run folder, by format.
DEFAULT_NAMES = {"mcap": "run.mcap", "rosbag2": "run_bag"}

#: Columns every exported log must hold.
REQUIRED_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "authority", "active")
#: The user's intent, on ``P/cmd_vel/user`` when logged (a group run's log has none).
INTENT_COLUMNS = ("v_user", "omega_user")
#: Log columns written on ``P/errors/<name>``.
ERROR_COLUMNS = ("s", "l_y", "distance", "theta_tilde", "e_theta", "clearance")
#: Estimate columns that go into ``P/odom/estimate`` (the rest go to ``P/estimator/<name>``).
ESTIMATE_COLUMNS = ("est.x", "est.y", "est.theta", "est.P_xx", "est.P_xy", "est.P_yy", "est.P_xtheta",
                    "est.P_ytheta", "est.P_thetatheta", "est.sigma_theta", "est.sigma_xy")
#: Topics offered reliable, transient-local, keep-last-1 (latched): what tf2 and RViz
#: subscribe ``/tf_static`` and a map with.
LATCHED_TOPICS = ("/plan", "/map_markers", "/tf_static")


_NO_PATH_REPLANNED = ("re-planned during the run: the path at t = 0 is not in the result (it ends on its last "
                      "detour); expected the run with its scenario")


def _read_log(run_dir: FsPath) -> tuple[dict[str, np.ndarray], FsPath]:
    from ..io.outputs import load_log

    for name in ("log.npz", "log.parquet"):
        file = run_dir / name
        if file.is_file():
            try:
                return load_log(file), file
            except Exception as exc:  # a damaged or foreign file is bad input
                raise InputError([("", f"cannot read the log: {type(exc).__name__}: {exc}")], str(file)) from None
    raise InputError([("", "no log.npz nor log.parquet: expected a run folder of `sharewalk run` with its per-step "
                           "log (without --no-log)")], str(run_dir))


def check_log(log: Mapping[str, np.ndarray], source: str) -> None:
    """A log a bag can be written from: one run's ``(T, B)`` columns with
    :data:`REQUIRED_COLUMNS`, a finite increasing time."""
    if any("/" in k for k in log):
        runs = sorted({k.split("/", 1)[0] for k in log if "/" in k})
        raise InputError([("", f"the log holds several runs {runs}; expected the log of one run "
                               "(a folder of `sharewalk run`)")], source)
    missing = [c for c in REQUIRED_COLUMNS if c not in log]
    if missing:
        raise InputError([(c, "missing log column") for c in missing], source)
    t = np.asarray(log["t"])
    if t.ndim != 2 or t.shape[0] < 1:
        raise InputError([("t", f"expected a (T, B) array, got the shape {t.shape}")], source)
    bad = [k for k, v in log.items() if np.asarray(v).shape != t.shape]
    if bad:
        raise InputError([(k, f"expected the shape {t.shape} of t") for k in bad], source)
    if not np.isfinite(t).all() or (np.diff(t[:, 0]) <= 0).any():
        raise InputError([("t", "expected finite, strictly increasing times")], source)


def _topic_plan(log: Mapping[str, np.ndarray]) -> tuple[list[str], list[str], list[str], list[str], list[str]]:
    acts = sorted(k[4:] for k in log if k.startswith("act."))
    ctrl = sorted(k[5:] for k in log if k.startswith("ctrl."))
    est = sorted(k[4:] for k in log if k.startswith("est.") and k not in ESTIMATE_COLUMNS)
    errors = [c for c in ERROR_COLUMNS if c in log]
    known = set(REQUIRED_COLUMNS) | set(ERROR_COLUMNS) | set(INTENT_COLUMNS)
    hardware = sorted(k for k in log if "." not in k and k not in known)
    return acts, ctrl, est, errors, hardware


def bag_messages(log: Mapping[str, np.ndarray], desc: Mapping[str, Any],
                 builder: m.Builder | None = None) -> Iterator[tuple[str, str, int, Any]]:
    """Every message of the bag, in stamp order: ``(topic, type, stamp [ns], message)``."""
    b = builder or m.Builder()
    t_all = np.asarray(log["t"], dtype=float)
    walkers = t_all.shape[1]
    active = np.asarray(log["active"]) > 0.5
    frame = [frame_prefix(i, walkers) for i in range(walkers)]
    prefix = [f"/{f[:-1]}" if f else "" for f in frame]
    acts, ctrl, est, errors, hardware = _topic_plan(log)
    has_estimate = all(c in log for c in ("est.x", "est.y", "est.theta"))
    has_intent = all(c in log for c in INTENT_COLUMNS)
    cols = {k: np.asarray(v, dtype=float) for k, v in log.items()}

    t0 = stamp_ns(float(t_all[0, 0]))
    path = desc["path"]
    yield "/plan", m.PATH, t0, b.path(t0, "map", np.asarray(path["x_m"]), np.asarray(path["y_m"]),
                                     np.asarray(path["theta_rad"]))
    replans = sorted(desc.get("replans") or [], key=lambda r: float(r["t_s"]))  # each adopted path, when adopted
    markers = []
    for ns_name, rings, rgba in (("obstacles", desc.get("obstacles", []), (0.45, 0.45, 0.45, 1.0)),
                                 ("walls", desc.get("walls", []), (0.1, 0.1, 0.1, 1.0))):
        for i, ring in enumerate(rings):
            pts = np.asarray(ring, dtype=float).reshape(-1, 2)
            markers.append(b.marker(t0, "map", ns_name, i, "line_strip", np.vstack([pts, pts[:1]]), 0.05, rgba))
    if desc.get("landmarks"):
        markers.append(b.marker(t0, "map", "landmarks", 0, "sphere_list",
                                np.asarray(desc["landmarks"], dtype=float).reshape(-1, 2), 0.15, (0.9, 0.6, 0.0, 1.0)))
    yield "/map_markers", m.MARKER_ARRAY, t0, b.marker_array(markers)
    yield "/tf_static", m.TF, t0, b.tf([b.transform(t0, "map", f"{f}odom", 0.0, 0.0, 0.0) for f in frame])

    for k in range(t_all.shape[0]):
        live = [i for i in range(walkers) if active[k, i]]
        if not live:
            continue
        ns = stamp_ns(float(t_all[k, 0]))
        while replans and stamp_ns(float(replans[0]["t_s"])) <= ns:
            r = replans.pop(0)
            at = max(stamp_ns(float(r["t_s"])), t0 + 1)  # after the path of t = 0
            yield "/plan", m.PATH, at, b.path(at, "map", np.asarray(r["x_m"]), np.asarray(r["y_m"]),
                                              np.asarray(r["theta_rad"]))
        yield "/tf", m.TF, ns, b.tf([b.transform(ns, f"{frame[i]}odom", f"{frame[i]}base_link", cols["x"][k, i],
                                                 cols["y"][k, i], cols["theta"][k, i]) for i in live])
        for i in live:
            p, f = prefix[i], frame[i]
            x, y, th = float(cols["x"][k, i]), float(cols["y"][k, i]), float(cols["theta"][k, i])
            v, w = float(cols["v"][k, i]), float(cols["omega"][k, i])
            yield f"{p}/odom", m.ODOMETRY, ns, b.odometry(ns, f"{f}odom", f"{f}base_link", x, y, th, v, w)
            if has_estimate:
                cov = np.zeros(36)
                if "est.P_xx" in cols:
                    cov[0], cov[1], cov[6], cov[7] = (cols["est.P_xx"][k, i], cols["est.P_xy"][k, i],
                                                      cols["est.P_xy"][k, i], cols["est.P_yy"][k, i])
                if "est.P_thetatheta" in cols:
                    cov[35] = cols["est.P_thetatheta"][k, i]
                    cov[5] = cov[30] = cols["est.P_xtheta"][k, i]
                    cov[11] = cov[31] = cols["est.P_ytheta"][k, i]
                elif "est.sigma_theta" in cols:  # (a log from before the full covariance was logged)
                    cov[35] = cols["est.sigma_theta"][k, i] ** 2
                yield f"{p}/odom/estimate", m.ODOMETRY, ns, b.odometry(
                    ns, "map", f"{f}base_link", float(cols["est.x"][k, i]), float(cols["est.y"][k, i]),
                    float(cols["est.theta"][k, i]), v, w, cov)
            if has_intent:
                yield f"{p}/cmd_vel/user", m.TWIST, ns, b.twist(float(cols["v_user"][k, i]),
                                                                float(cols["omega_user"][k, i]))
            yield f"{p}/cmd_vel", m.TWIST, ns, b.twist(v, w)
            yield f"{p}/authority", m.FLOAT64, ns, b.float64(float(cols["authority"][k, i]))
            for group, names, col in (("actuators", acts, "act."), ("hardware", hardware, ""),
                                      ("controller", ctrl, "ctrl."), ("errors", errors, ""),
                                      ("estimator", est, "est.")):
                for name in names:
                    yield f"{p}/{group}/{name}", m.FLOAT64, ns, b.float64(float(cols[col + name][k, i]))


def write_bag(log: Mapping[str, np.ndarray], desc: Mapping[str, Any], target: str | FsPath,
              fmt: str = "mcap") -> dict[str, Any]:
    """Write the bag of ``log`` and ``desc`` at ``target`` (an ``.mcap`` file, or a rosbag2
    folder), under a temporary name renamed when complete. Returns its summary: topics
    with their type and message count, messages, start stamp [ns], duration [s]."""
    m.typestore()  # (without rosbags: an InputError naming the extra)
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer

    never = QosTime(0, 0)  # (deadline, lifespan, lease: ROS 2's "unspecified")
    latched = (Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, never, never,
                   QosLiveliness.AUTOMATIC, never, False),)

    if fmt not in FORMATS:
        raise InputError([("format", f"expected one of {list(FORMATS)}, got {fmt!r}")])
    target = FsPath(target)
    if target.exists() and (target.is_dir() != (fmt == "rosbag2")):
        raise InputError([("", f"exists and is not {'a folder' if fmt == 'rosbag2' else 'a file'}; expected "
                               f"a path for the {fmt} bag")], str(target))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError([("", f"cannot create the folder: {exc.strerror or exc}")], str(target.parent)) from None
    staging = target.parent / f".{target.name}.partial-{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    bag_dir = staging / (target.stem if fmt == "mcap" else target.name)
    builder = m.Builder()
    topics: dict[str, dict[str, Any]] = {}
    connections: dict[str, Any] = {}
    first = last = None
    try:
        staging.mkdir()
        with Writer(bag_dir, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            for topic, msgtype, ns, msg in bag_messages(log, desc, builder):
                conn = connections.get(topic)
                if conn is None:
                    conn = connections[topic] = writer.add_connection(
                        topic, msgtype, typestore=builder.store,
                        offered_qos_profiles=latched if topic in LATCHED_TOPICS else ())
                    topics[topic] = {"type": msgtype, "count": 0}
                writer.write(conn, ns, builder.serialize(msg))
                topics[topic]["count"] += 1
                first = ns if first is None else first
                last = ns
        if fmt == "mcap":
            produced = bag_dir / f"{bag_dir.name}.mcap"
            os.replace(produced, target)
        else:
            old = staging / ".previous"
            if target.exists():
                os.replace(target, old)
            try:
                os.replace(bag_dir, target)
            except OSError:
                if old.exists():  # the previous bag is put back
                    os.replace(old, target)
                raise
    except OSError as exc:
        raise InputError([("", f"cannot write the bag: {exc.strerror or exc}")], str(target)) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return {"format": fmt, "store": m.STORE, "start_ns": first, "duration_s": ((last or 0) - (first or 0)) / 1e9,
            "messages": sum(v["count"] for v in topics.values()), "topics": topics}


def export_run(run_dir: str | FsPath, fmt: str = "mcap", *, out: str | FsPath | None = None, result: Any = None,
               scenario: Any = None, with_summary: bool = False) -> Any:
    """Write the bag of the run folder ``run_dir`` and return its path (and its summary
    with ``with_summary``). ``out``: the bag (default ``run_dir/run.mcap`` or
    ``run_dir/run_bag``). Given the run's ``result`` (and its ``scenario``), as
    ``sharewalk run --export`` does, the log is taken from memory and
    :data:`RUN_DESCRIPTION` is written into the folder first, so that a later
    ``sharewalk export RUN_DIR`` works too."""
    if fmt not in FORMATS:
        raise InputError([("--format", f"expected one of {list(FORMATS)}, got {fmt!r}")])
    folder = FsPath(run_dir)
    if result is not None:
        if not result.has_log:
            raise InputError([("", "the run kept no per-step log (--no-log): a bag needs it")], str(folder))
        folder.mkdir(parents=True, exist_ok=True)
        desc = describe_result(result, scenario)
        if desc["path"] is None:
            raise InputError([("path", _NO_PATH_REPLANNED if desc.get("replans") else
                               "the run has no planned path to export")], str(folder))
        write_description(folder, desc)
        log, log_source = result.log, str(folder)
    else:
        if not folder.is_dir():
            raise InputError([("", "not a folder: expected a run folder of `sharewalk run`")], str(folder))
        desc = read_description(folder)
        log, log_file = _read_log(folder)
        log_source = str(log_file)
    check_log(log, log_source)
    target = FsPath(out) if out is not None else folder / DEFAULT_NAMES[fmt]
    summary = write_bag(log, desc, target, fmt)
    return (target, summary) if with_summary else target


def export_experiment(result: Any, out: str | FsPath, fmt: str) -> list[FsPath]:
    """The bags of an experiment's kept runs (``result.runs`` with a per-step log), one per
    run in ``out/bags/<run>.mcap`` (or ``out/bags/<run>/``; ``<run>`` is the run's name with
    other characters than letters, digits, ``-_.`` replaced by ``_``, and a suffix ``-2``,
    ``-3``... for a name already taken, ignoring case). An experiment that kept no
    run with a log is refused (:class:`InputError`, exit 2): its table comes from
    metrics only."""
    from ..sim.result import Result

    runs = {name: r for name, r in result.runs.items()
            if isinstance(r, Result) and r.has_log and r.path is not None}
    if not runs:
        raise InputError([("--export", f"experiment {result.name!r} keeps no run with a per-step log and a path "
                                       "(its table is computed from metrics only), so there is nothing to write as "
                                       "a bag; export a scenario run instead: sharewalk run SCENARIO.toml --export "
                                       f"{fmt}")])
    files = []
    taken: set[str] = set()
    for name, run in runs.items():
        safe = base = "".join(c if c.isalnum() or c in "-_." else "_" for c in str(name)) or "run"
        n = 1
        while safe.lower() in taken:  # two names that sanitise alike (or differ in case only): a suffix
            n += 1
            safe = f"{base}-{n}"
        taken.add(safe.lower())
        target = FsPath(out) / "bags" / (f"{safe}.mcap" if fmt == "mcap" else safe)
        desc = describe_result(run, name=f"{result.name}/{name}")
        if desc["path"] is None:
            raise InputError([("--export", f"run {name!r}: {_NO_PATH_REPLANNED}")], result.name)
        check_log(run.log, f"{result.name}: run {name!r}")
        write_bag(run.log, desc, target, fmt)
        files.append(target)
    return files


__all__ = ["DEFAULT_NAMES", "FORMATS", "LATCHED_TOPICS", "RUN_DESCRIPTION", "bag_messages", "check_log", "describe_result",
           "export_experiment", "export_run", "read_description", "write_bag"]
