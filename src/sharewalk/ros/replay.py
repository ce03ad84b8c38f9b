"""Replay a recorded walk: run any strategy offline over a bag's odometry.

:func:`read_walk` reads a rosbag2 folder or an MCAP file (with ``rosbags``' reader) and
checks it: the odometry topic (``nav_msgs/msg/Odometry``) must be there with strictly
increasing stamps and a valid pose covariance (finite, symmetric, with a non-negative
diagonal), every topic must be of a standard message type (ROS 2 Jazzy's), the planned
path must be on ``/plan``, once (a walk re-planned during the run, with several paths on
``/plan``, is refused: the replay does not reproduce the path switches nor the waits of
§3.3); the applied commands (``P/authority``, ``P/actuators/<name>``) are read when
present. Every topic read must have been written in stamp order (rosbags' reader sorts
by stamp, so the order is read from the files themselves: the MCAP files listed in
``metadata.yaml``, or the ``messages`` table of a sqlite3 rosbag2 in insertion order). :func:`replay` then steps the strategy
at each odometry message as the simulator does (:mod:`sharewalk.sim.loop`):

* the observation at message ``k`` is its pose (``x``, ``y``, the yaw of the quaternion,
  unwrapped to be continuous as the simulator's heading is, on the 2 pi branch whose first
  heading is nearest the scenario's start heading) and the velocities of
  message ``k - 1``'s twist (``v = linear.x``, ``omega = angular.z``; zero at the first
  message): in a bag of :mod:`sharewalk.ros.export` the twist at ``k`` is the motion over
  the step that starts at ``k``, which the controller measures at ``k + 1``. The pose
  covariance goes to the observation when the odometry has one (the estimate topic);
* the period is the scenario's ``dt`` when the stamps are that far apart (within 1 us,
  exported bags), and otherwise the measured interval between the stamps;
* the command goes through the scenario's actuation delay and the simulated devices
  (the bracelets' lag): what would have been **applied**, beside what was
  **commanded**.

* the walker's own sensors are read from ``P/hardware/<name>`` when the bag has them
  (:data:`SENSORS`: the steering angle and rate, the drives' feedback, the wheel
  encoders), from the row before, as the simulator's controller reads them one step
  after the step that produced them; before the first step, the scenario's walker
  gives them (``walker.observe`` of its initial state at the first pose).

A bag written by ``sharewalk export`` of a run replays, with the run's strategy, to the
commands that were applied: exactly (bit for bit) for the hybrid, on/off decisions
(authority, brakes, bracelets, steering mode), and within about 1e-14 for the continuous
commands of the steering motors (the yaw goes through a quaternion and back: sin, cos
and atan2 round off at 1e-16). What a bag does not carry cannot be replayed: the people
perceived by a group controller, injected sensor faults (``[faults]``), the steps of a
run that logged one step in ``log_every > 1``, and, for a bag recorded elsewhere without
``P/hardware/*``, the sensors above (then ``phi`` and ``actuated`` keep their initial
values and ``v``, ``omega`` come from the odometry's twist).

The metrics are those of :func:`sharewalk.metrics.core.compute_metrics` over the
recorded poses (the lateral error to the scenario's path, the attitude error of the
monitoring approach angle) with the replayed applied authority (share, interventions,
hand-overs) and devices (braking actions...).
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from ..errors import InputError
from . import messages as m


@dataclass
class Walk:
    """A recorded walk: odometry ``(N,)`` arrays and the recorded commands."""

    source: str
    topic: str
    stamps_ns: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    covariance: np.ndarray | None
    plan: tuple[np.ndarray, np.ndarray] | None
    recorded: dict[str, np.ndarray] = field(default_factory=dict)
    #: The walker's own sensors recorded on ``P/hardware/<name>`` (:data:`SENSORS`),
    #: aligned on the odometry; each row is the value after the step that starts there.
    sensors: dict[str, np.ndarray] = field(default_factory=dict)


#: The walker's own sensors a controller sees besides the pose (:class:`~sharewalk.contract.
#: Observation`), read from ``P/hardware/<name>`` when the bag has them: the steering
#: angle and rate of the front-steering walker (``phi`` [rad], ``phi_rate`` [rad/s]), the
#: drives' feedback (``motors_on``) and the wheel encoders (``enc_right``, ``enc_left``
#: [rad/s], whose unicycle velocities are the measured ``v``, ``omega``).
SENSORS = ("phi", "phi_rate", "motors_on", "enc_right", "enc_left")


def _bag_kind(path: FsPath) -> str:
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise InputError([("", "a folder without metadata.yaml: expected a rosbag2 folder or an .mcap file")],
                             str(path))
        return "rosbag2"
    if path.is_file():
        return "mcap"
    raise InputError([("", "no such file or folder: expected a rosbag2 folder or an .mcap file")], str(path))


def read_walk(bag: str | FsPath, namespace: str = "", odom_topic: str | None = None) -> Walk:
    """The walk recorded in ``bag`` (a rosbag2 folder or an MCAP file), checked
    (:class:`InputError` naming the file and the topic otherwise). ``namespace``:
    ``/walker_<i>`` for one walker of a batch export. ``odom_topic``: default
    ``NS/odom/estimate`` when the bag has it (the pose the controller saw), else
    ``NS/odom``."""
    store = m.typestore()  # (without rosbags: an InputError naming the extra)
    from rosbags.rosbag2 import Reader

    path = FsPath(bag)
    _bag_kind(path)
    source = str(path)
    try:
        with Reader(path) as reader:
            conns = {c.topic: c for c in reader.connections}
            unknown = [(c.topic, c.msgtype) for c in reader.connections if c.msgtype not in store.types]
            if unknown:
                raise InputError([(topic, f"unknown message type {kind!r}: expected standard ROS 2 (Jazzy) messages")
                                  for topic, kind in unknown], source)
            if odom_topic is None:
                odom_topic = f"{namespace}/odom/estimate" if f"{namespace}/odom/estimate" in conns else f"{namespace}/odom"
            odom = conns.get(odom_topic)
            if odom is None:
                found = sorted(t for t, c in conns.items() if c.msgtype == m.ODOMETRY)
                raise InputError([(odom_topic, f"no odometry topic: expected {m.ODOMETRY} on {odom_topic}"
                                   + (f" (the bag has it on {found})" if found else " (the bag has none)"))], source)
            if odom.msgtype != m.ODOMETRY:
                raise InputError([(odom_topic, f"expected {m.ODOMETRY}, got {odom.msgtype}")], source)
            wanted = {odom_topic}
            plan_conn = conns.get("/plan")
            if plan_conn is None or plan_conn.msgtype != m.PATH:
                raise InputError([("/plan", f"missing planned path: expected {m.PATH} on /plan")], source)
            wanted.add("/plan")
            command_topics = {t: t[len(namespace) + 1:] for t, c in conns.items()
                              if c.msgtype == m.FLOAT64 and (t == f"{namespace}/authority"
                                                             or t.startswith(f"{namespace}/actuators/"))}
            wanted |= set(command_topics)
            sensor_topics = {f"{namespace}/hardware/{n}": n for n in SENSORS
                             if conns.get(f"{namespace}/hardware/{n}") is not None
                             and conns[f"{namespace}/hardware/{n}"].msgtype == m.FLOAT64}
            wanted |= set(sensor_topics)
            rows: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
            for conn, stamp, raw in reader.messages(connections=[conns[t] for t in wanted]):
                try:
                    msg = store.deserialize_cdr(raw, conn.msgtype)
                except Exception as exc:
                    raise InputError([(conn.topic, f"cannot decode a {conn.msgtype} message at stamp {stamp} ns: "
                                                   f"{type(exc).__name__}: {exc}")], source) from None
                rows[conn.topic].append((int(stamp), msg))
    except InputError:
        raise
    except Exception as exc:  # a truncated or damaged file: rosbags' ReaderError and what it lets through
        raise InputError([("", f"cannot read the bag (truncated or damaged?): {type(exc).__name__}: {exc}")],
                         source) from None
    _check_file_order(path, sorted(wanted), source)
    odom_rows = rows[odom_topic]
    if not odom_rows:
        raise InputError([(odom_topic, "no odometry message")], source)
    stamps = np.array([s for s, _ in odom_rows], dtype=np.int64)
    header = np.array([msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec for _, msg in odom_rows],
                      dtype=np.int64)
    for name, arr in (("stamps", stamps), ("header stamps", header)):
        back = np.flatnonzero(np.diff(arr) <= 0)
        if len(back):
            i = int(back[0])
            raise InputError([(odom_topic, f"non-monotonic {name}: message {i + 1} at {arr[i + 1]} ns does not follow "
                                           f"message {i} at {arr[i]} ns; expected strictly increasing stamps")], source)
    msgs = [msg for _, msg in odom_rows]
    theta = np.unwrap([m.yaw(msg.pose.pose.orientation) for msg in msgs])
    cov = np.array([msg.pose.covariance for msg in msgs], dtype=float).reshape(-1, 6, 6)
    _check_covariance(cov, stamps, odom_topic, source)
    cov3 = cov[:, [0, 1, 5]][:, :, [0, 1, 5]]
    walk = Walk(source=source, topic=odom_topic, stamps_ns=stamps,
                x=np.array([msg.pose.pose.position.x for msg in msgs]),
                y=np.array([msg.pose.pose.position.y for msg in msgs]), theta=theta,
                v=np.array([msg.twist.twist.linear.x for msg in msgs]),
                omega=np.array([msg.twist.twist.angular.z for msg in msgs]),
                covariance=cov3 if np.any(cov3) else None, plan=None)
    bad = [k for k in ("x", "y", "theta", "v", "omega") if not np.isfinite(getattr(walk, k)).all()]
    if bad:
        raise InputError([(odom_topic, f"non-finite {', '.join(bad)}: expected finite poses and twists")], source)
    plan_msgs = rows["/plan"]
    if not plan_msgs or not plan_msgs[0][1].poses:
        raise InputError([("/plan", "missing planned path: the nav_msgs/msg/Path has no poses")], source)
    if len(plan_msgs) > 1:
        when = ", ".join(f"{(st - plan_msgs[0][0]) / 1e9:.3f}" for st, _ in plan_msgs[1:])
        raise InputError([("/plan", f"re-planned during the run: {len(plan_msgs) - 1} more path(s) at t = {when} s "
                                    "after the first; the replay steps one strategy on one path and does not "
                                    "reproduce the path switches nor the waits of re-planning: expected a walk "
                                    "on one path (replay a run without [replanning])")], source)
    poses = plan_msgs[0][1].poses
    walk.plan = (np.array([p.pose.position.x for p in poses]), np.array([p.pose.position.y for p in poses]))
    for topic, name in [*command_topics.items(), *sensor_topics.items()]:  # aligned on the odometry stamps
        got = rows[topic]
        values = np.full(len(stamps), np.nan)
        s = np.array([st for st, _ in got], dtype=np.int64)
        idx = np.searchsorted(stamps, s)
        ok = (idx < len(stamps)) & (stamps[np.minimum(idx, len(stamps) - 1)] == s)
        values[idx[ok]] = [got[j][1].data for j in np.flatnonzero(ok)]
        if topic in sensor_topics:
            if not np.isfinite(values).all():
                raise InputError([(topic, "expected one finite value at each odometry stamp")], source)
            walk.sensors[name] = values
        else:
            walk.recorded[name] = values
    return walk


def _check_covariance(cov: np.ndarray, stamps: np.ndarray, topic: str, source: str) -> None:
    """Each message's 6x6 pose covariance: finite, symmetric (to 1e-9 of its largest
    entry), with a non-negative diagonal (variances)."""
    finite = np.isfinite(cov).all(axis=(1, 2))
    scale = np.maximum(np.abs(np.where(np.isfinite(cov), cov, 0.0)).max(axis=(1, 2)), 1e-300)
    symmetric = np.abs(cov - cov.transpose(0, 2, 1)).max(axis=(1, 2)) <= 1e-9 * scale
    diagonal = (np.diagonal(cov, axis1=1, axis2=2) >= 0).all(axis=1)
    for ok, what in ((finite, "a non-finite pose covariance (NaN or infinity)"),
                     (symmetric | ~finite, "an asymmetric pose covariance"),
                     (diagonal | ~finite, "a negative variance on the pose covariance's diagonal")):
        bad = np.flatnonzero(~ok)
        if len(bad):
            i = int(bad[0])
            raise InputError([(topic, f"{what} at message {i} (stamp {stamps[i]} ns) and {len(bad) - 1} more: "
                                      "expected a finite, symmetric covariance with non-negative variances")],
                             source)


def _bag_files(path: FsPath, source: str) -> tuple[str, list[FsPath]]:
    """The storage (``"mcap"`` or ``"sqlite3"``) and the files of a bag, as its
    ``metadata.yaml`` lists them (one MCAP file: itself)."""
    if not path.is_dir():
        return "mcap", [path]
    from ruamel.yaml import YAML  # (rosbags' own YAML reader)

    meta_file = path / "metadata.yaml"
    try:
        info = YAML(typ="safe").load(meta_file.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        storage = str(info["storage_identifier"])
        files = [path / FsPath(str(f)).name for f in info["relative_file_paths"]]
    except Exception as exc:  # (rosbags' reader read it already: this is a corner case)
        raise InputError([("", f"cannot read metadata.yaml: {type(exc).__name__}: {exc}")], str(meta_file)) from None
    if storage not in ("mcap", "sqlite3"):
        raise InputError([("storage_identifier", f"unknown storage {storage!r}: expected mcap or sqlite3")],
                         str(meta_file))
    return storage, files


def _check_file_order(path: FsPath, topics: list[str], source: str) -> None:
    """The stamps of ``topics`` in the order the messages were written (rosbags' reader
    yields them sorted by stamp): from the files ``metadata.yaml`` lists, read with
    ``mcap`` (MCAP storage) or ``sqlite3`` (the ``messages`` table by insertion id)."""
    storage, files = _bag_files(path, source)
    for file in files:
        times: dict[str, list[int]] = {t: [] for t in topics}
        try:
            if storage == "mcap":
                from mcap.reader import make_reader

                with open(file, "rb") as f:
                    for _, channel, msg in make_reader(f).iter_messages(topics=topics, log_time_order=False):
                        times[channel.topic].append(msg.log_time)
            else:
                import sqlite3

                with sqlite3.connect(f"file:{file}?mode=ro", uri=True) as db:
                    query = ("SELECT topics.name, messages.timestamp FROM messages JOIN topics ON "
                             "topics.id = messages.topic_id ORDER BY messages.id")
                    for topic, stamp in db.execute(query):
                        if topic in times:
                            times[topic].append(int(stamp))
        except Exception as exc:
            raise InputError([("", f"cannot read the bag (truncated or damaged?): {type(exc).__name__}: {exc}")],
                             str(file)) from None
        for topic, got in times.items():
            back = np.flatnonzero(np.diff(np.asarray(got, dtype=np.int64)) <= 0)
            if len(back):
                i = int(back[0])
                raise InputError([(topic, f"non-monotonic stamps: message {i + 1} (written at {got[i + 1]} ns) does "
                                          f"not follow message {i} ({got[i]} ns); expected strictly increasing "
                                          "stamps")], str(file))


def _check_plan(walk: Walk, path: Any, scenario_source: str | None) -> None:
    """The bag's /plan must be the scenario's path (within 1 mm)."""
    px, py = walk.plan
    proj = path.project(px, py)
    worst = float(np.max(proj.distance))
    if worst > 1e-3:
        raise InputError([("/plan", f"the recorded path is {worst:.3g} m away from the path of the scenario "
                                    f"{scenario_source}: expected the scenario the walk was recorded with")], walk.source)


def _periods(walk: Walk, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The time of each message [s] from the first and the period of each step [s]."""
    rel = (walk.stamps_ns - walk.stamps_ns[0]) / 1e9
    k = np.arange(len(rel))
    if np.all(np.abs(rel - k * dt) <= 1e-6):  # the scenario's period (an exported run): its exact times
        return k * dt, np.full(len(rel), dt)
    gaps = np.diff(rel)
    return rel, np.append(gaps, gaps[-1] if len(gaps) else dt)


def align_heading(walk: Walk, theta0: float) -> Walk:
    """``walk`` with its (unwrapped) heading shifted by the multiple of 2 pi that brings its
    first heading nearest ``theta0`` [rad] (the scenario's start heading): a quaternion
    gives the principal value, the simulator's heading starts where the scenario put it."""
    turns = np.round((theta0 - float(walk.theta[0])) / (2 * np.pi))
    return dataclasses.replace(walk, theta=walk.theta + turns * 2 * np.pi) if turns else walk


def replay(walk: Walk, scenario: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Step ``scenario.controller`` over ``walk``: the replay table (``(N,)`` columns,
    :data:`UNITS`) and the metrics."""
    from ..contract import Command, Observation
    from ..devices import device_metric_names, simulated_devices
    from ..metrics.core import DeviceCounter, compute_metrics
    from ..sim.loop import monitor_errors

    controller, walker, settings, path = scenario.controller, scenario.walker, scenario.settings, scenario.path
    walk = align_heading(walk, float(np.asarray(scenario.pose, dtype=float).reshape(-1)[2]))
    n = len(walk.x)
    t, periods = _periods(walk, settings.dt)
    names = (*controller.actuators, *controller.cues)
    cue_names = tuple(controller.cues)
    delay_steps = settings.delay_steps
    passive = Command.passive(1, names)
    devices = simulated_devices(tuple(a for a in names if a not in walker.motor_commands), 1)
    counters = {a: DeviceCounter(1, device_metric_names(a)) for a in devices}
    one = np.ones(1, dtype=bool)

    sensors = walk.sensors
    first = walker.observe(walker.init(np.array([[walk.x[0], walk.y[0], walk.theta[0]]])), 0.0, np.zeros(1),
                           np.zeros(1))  # the walker's sensors before its first step
    if "enc_right" in sensors and "enc_left" in sensors:  # the measured velocities: the encoders'
        from ..models.kinematics import wheels_to_unicycle

        g = walker.geometry
        v_meas, w_meas = wheels_to_unicycle(sensors["enc_right"], sensors["enc_left"], g.wheel_radius,
                                            g.axle_length)
    else:
        v_meas, w_meas = walk.v, walk.omega

    def obs(k: int) -> Any:
        cov = walk.covariance[k:k + 1] if walk.covariance is not None else None
        if not k:
            return Observation(0.0, walk.x[:1], walk.y[:1], walk.theta[:1], np.zeros(1), np.zeros(1),
                               covariance=cov, phi=first.phi, phi_rate=first.phi_rate, actuated=first.actuated)
        steering = first.phi is not None  # a walker with a steering column reads its encoders
        phi = sensors["phi"][k - 1:k] if steering and "phi" in sensors else first.phi
        phi_rate = sensors["phi_rate"][k - 1:k] if steering and "phi_rate" in sensors else first.phi_rate
        actuated = sensors["motors_on"][k - 1:k] if "motors_on" in sensors else None
        return Observation(float(t[k]), walk.x[k:k + 1], walk.y[k:k + 1], walk.theta[k:k + 1],
                           np.asarray(v_meas[k - 1:k], dtype=float), np.asarray(w_meas[k - 1:k], dtype=float),
                           covariance=cov, phi=phi, phi_rate=phi_rate, actuated=actuated)

    state = controller.init(1, obs(0))
    queue: deque[Any] = deque()
    table: dict[str, Any] = {"t": t, "x": walk.x, "y": walk.y, "theta": walk.theta, "v": walk.v,
                             "omega": walk.omega, "authority": np.zeros(n), "applied_authority": np.zeros(n),
                             "omega_cmd": np.zeros(n)}
    for a in names:
        table[f"cmd.{a}"] = np.zeros(n)
        table[f"applied.{a}"] = np.zeros(n)
    signals: dict[str, np.ndarray] = {}
    for k in range(n):
        state, command = controller.step(state, obs(k), float(periods[k]))
        applied = command
        if delay_steps:
            queue.append(command)
            applied = queue.popleft() if len(queue) > delay_steps else passive
            if cue_names:
                applied = dataclasses.replace(applied, actuators={
                    **applied.actuators, **{c: command.actuators[c] for c in cue_names if c in command.actuators}})
        if devices:
            for a, device in devices.items():
                device.command(applied.actuators.get(a, 0.0), float(t[k]))
            applied = dataclasses.replace(applied, actuators={**applied.actuators,
                                                              **{a: d.state for a, d in devices.items()}})
            for a, counter in counters.items():
                counter.update(applied.actuators[a], one)
        table["authority"][k] = float(command.authority[0])
        table["applied_authority"][k] = float(applied.authority[0])
        table["omega_cmd"][k] = float(command.omega[0])
        for a in names:
            table[f"cmd.{a}"][k] = float(np.asarray(command.actuators.get(a, 0.0)).reshape(-1)[0])
            table[f"applied.{a}"][k] = float(np.asarray(applied.actuators.get(a, 0.0)).reshape(-1)[0])
        for key, val in command.signals.items():
            signals.setdefault(f"ctrl.{key}", np.full(n, np.nan))[k] = float(np.asarray(val).reshape(-1)[0])
    table.update(signals)
    proj = path.project(walk.x, walk.y)
    _, e_theta = monitor_errors(walk.theta, proj.theta_d, proj.l_y, scenario.monitor_approach_gain)
    table.update({"s": proj.s, "l_y": proj.l_y, "distance": proj.distance, "e_theta": e_theta})
    for name, values in walk.recorded.items():
        table[f"recorded.{name}"] = values
    log = {"t": t[:, None], "active": np.ones((n, 1)), "distance": proj.distance[:, None],
           "e_theta": e_theta[:, None], "authority": table["applied_authority"][:, None]}
    step_dt = float(np.median(periods))
    metrics, _ = compute_metrics(log, path_length=path.length, dt=step_dt, completed=np.zeros(1, dtype=bool),
                                 collided=np.zeros(1, dtype=bool), devices=counters,
                                 steps=np.array([n], dtype=np.int64), step_dt=step_dt)
    metrics.pop("completed", None)  # a replay does not know whether the walk reached the goal
    metrics.pop("completion_rate", None)
    metrics.update(_agreement(table, walk, names))
    metrics.update({"messages": n, "odometry_topic": walk.topic, "strategy": scenario.strategy,
                    "period_s": step_dt, "actuation_delay_s": settings.delay_steps * settings.dt})
    return table, metrics


def _agreement(table: dict[str, np.ndarray], walk: Walk, names: tuple[str, ...]) -> dict[str, Any]:
    """How the replayed applied commands compare with the recorded ones (when recorded)."""
    out: dict[str, Any] = {}
    pairs = [("authority", "applied_authority")] + [(f"actuators/{a}", f"applied.{a}") for a in names]
    for rec, mine in pairs:
        if rec in walk.recorded:
            r = walk.recorded[rec]
            ok = np.isfinite(r)
            key = rec.replace("/", "_")
            out[f"recorded_{key}_messages"] = int(ok.sum())
            out[f"max_abs_diff_{key}"] = float(np.max(np.abs(r[ok] - table[mine][ok]))) if ok.any() else None
            out[f"agreement_{key}"] = float(np.mean(r[ok] == table[mine][ok])) if ok.any() else None
    return out


#: Units of the replay table's columns (the rest: dimensionless, or the device's own).
UNITS = {"t": "s", "x": "m", "y": "m", "theta": "rad", "v": "m/s", "omega": "rad/s", "omega_cmd": "rad/s",
         "s": "m", "l_y": "m", "distance": "m", "e_theta": "rad", "authority": "1", "applied_authority": "1"}



def unit_of(column: str) -> str:
    """The unit of a replay-table column (``""``: dimensionless or a device's own code)."""
    if column.startswith(("cmd.", "applied.", "recorded.", "ctrl.")):
        return ""
    return UNITS.get(column, "")


def write_replay(out: str | FsPath, table: dict[str, np.ndarray], metrics: dict[str, Any],
                 fmt: str = "parquet") -> list[FsPath]:
    """Write ``replay.parquet`` (each field's unit in its metadata, ``unit``) or
    ``replay.csv`` (units in the header, ``t [s]``) and ``metrics.json`` into ``out``,
    each under a temporary name renamed when complete."""
    from ..io.outputs import json_ready

    folder = FsPath(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError([("", f"cannot create the folder: {exc.strerror or exc}")], str(folder)) from None
    table_file = folder / f"replay.{fmt}"
    files = [table_file, folder / "metrics.json"]
    tmp = [f.with_name(f".{f.name}.partial-{os.getpid()}") for f in files]
    try:
        if fmt == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            fields = [pa.field(k, pa.float64(), metadata={"unit": unit_of(k)}) for k in table]
            pq.write_table(pa.table([pa.array(np.asarray(v, dtype=float)) for v in table.values()],
                                    schema=pa.schema(fields)), tmp[0])
        else:
            header = ",".join(f"{k} [{unit_of(k)}]" if unit_of(k) else k for k in table)
            np.savetxt(tmp[0], np.column_stack([np.asarray(v, dtype=float) for v in table.values()]),
                       delimiter=",", header=header, comments="", fmt="%.17g")
        units = {k: unit_of(k) for k in table}
        tmp[1].write_text(json.dumps(json_ready({**metrics, "units": units}), indent=2) + "\n", encoding="utf-8")
        for a, b in zip(tmp, files, strict=True):
            os.replace(a, b)
    except OSError as exc:
        raise InputError([("", f"cannot write there: {exc.strerror or exc}")], str(folder)) from None
    finally:
        for f in tmp:
            f.unlink(missing_ok=True)
    return files


__all__ = ["UNITS", "Walk", "align_heading", "read_walk", "replay", "unit_of", "write_replay"]
