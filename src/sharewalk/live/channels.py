"""The topics, frames, clock and signal schema of the live Foxglove view.

Topics (all advertised before the first client connects):

* :data:`MAP_TOPIC` ``/sharewalk/map``, ``foxglove.SceneUpdate`` (protobuf): the static
  scene in the ``map`` frame (walls, obstacles, landmarks, places, the planned path and
  its waypoints). Sent once when the server starts and again whenever a client
  subscribes to it, so a client joining late sees the map.
* :data:`SCENE_TOPIC` ``/sharewalk/scene``, ``foxglove.SceneUpdate`` (protobuf): one
  message per logged step played: each walker's footprint coloured by who holds the
  authority (blue: the user, red: the robot, orange: the braking mode of a group run),
  its heading arrow, the moving people when there are some, the markers of device
  events (brake, bracelet, motors) and, every :data:`TRAIL_EVERY_S` of simulated time,
  each walker's trail so far coloured as the footprint.
* :data:`TF_TOPIC` ``/tf``, ``foxglove.FrameTransforms`` (protobuf): one message per
  step: ``map`` -> :func:`base_frame` of every walker (REP-105; z up, x forward, SI
  units per REP-103). The simulator has no odometry drift, so no ``odom`` frame is
  published (the bag export of issue 17 writes ``map`` -> ``odom`` as identity).
* :data:`SIGNALS_TOPIC` ``/sharewalk/signals``, JSON with a JSON schema
  (``sharewalk.Signals``): one message per step, ``{"t_s": ..., "walkers": [{...}, ...]}``,
  one object per walker with the fields of :data:`SIGNAL_FIELDS` the run logged, in SI
  units (the unit is the suffix); a non-finite value is sent as ``null``. Plot them in
  Foxglove with message paths such as ``/sharewalk/signals.walkers[0].l_y_m``.
* :data:`EVENTS_TOPIC` ``/sharewalk/events``, ``foxglove.Log`` (protobuf): one message
  per device event (a brake engaging or releasing, a bracelet vibrating, the motors or
  the steering mode switching) and per authority change.

Clock: a message's ``log_time`` is the simulated time ``t`` [s] of its step on the fixed
epoch :data:`SIM_EPOCH_NS` (2024-01-01T00:00:00Z, as the ROS 2 bags), in nanoseconds:
``log_time = SIM_EPOCH_NS + round(t * 1e9)``; the server also broadcasts it as its time
(``Capability.Time``), so Foxglove's clock follows the simulation.
"""

from __future__ import annotations

from typing import Any

from ..io.run_description import SIM_EPOCH_NS as _SIM_EPOCH_NS
from ..io.run_description import base_frame  # noqa: F401  (the frames of the bags, re-exported)
from ..io.run_description import stamp_ns as log_time_ns  # noqa: F401  (the bags' stamps)

#: The epoch of the simulated clock [ns since 1970-01-01T00:00:00Z]: 2024-01-01T00:00:00Z,
#: the ROS 2 bags' too (:mod:`sharewalk.io.run_description`); ``log_time = SIM_EPOCH_NS +
#: round(t_s * 1e9)``.
SIM_EPOCH_NS = _SIM_EPOCH_NS

MAP_TOPIC = "/sharewalk/map"
SCENE_TOPIC = "/sharewalk/scene"
TF_TOPIC = "/tf"
SIGNALS_TOPIC = "/sharewalk/signals"
EVENTS_TOPIC = "/sharewalk/events"
#: Every topic the server advertises, with its schema name.
TOPICS: dict[str, str] = {MAP_TOPIC: "foxglove.SceneUpdate", SCENE_TOPIC: "foxglove.SceneUpdate",
                          TF_TOPIC: "foxglove.FrameTransforms", SIGNALS_TOPIC: "sharewalk.Signals",
                          EVENTS_TOPIC: "foxglove.Log"}
#: The topics with one message per logged step played.
PER_STEP_TOPICS = (SCENE_TOPIC, TF_TOPIC, SIGNALS_TOPIC)

MAP_FRAME = "map"
#: Seconds of simulated time between two trail updates of a walker.
TRAIL_EVERY_S = 0.5
#: Points at most in a trail (older points are thinned evenly).
TRAIL_MAX_POINTS = 400


#: Signal name -> (log column, unit, description). A walker's signals are those whose
#: column the run logged; ``authority`` is the robot's share (0: the user, 1: the robot).
SIGNAL_FIELDS: dict[str, tuple[str, str, str]] = {
    "x_m": ("x", "m", "rear-axle midpoint x in the map frame"),
    "y_m": ("y", "m", "rear-axle midpoint y in the map frame"),
    "theta_rad": ("theta", "rad", "heading in the map frame"),
    "v_mps": ("v", "m/s", "forward speed"),
    "omega_radps": ("omega", "rad/s", "turning rate"),
    "v_user_mps": ("v_user", "m/s", "forward speed the user imposed"),
    "omega_user_radps": ("omega_user", "rad/s", "turning rate the user imposed"),
    "s_m": ("s", "m", "arc length of the closest point of the path"),
    "l_y_m": ("l_y", "m", "signed lateral error to the path (closest point)"),
    "e_theta_rad": ("e_theta", "rad", "heading error to the path"),
    "ctrl_l_y_m": ("ctrl.l_y", "m", "the strategy's lateral error (its dynamic frame)"),
    "ctrl_e_theta_rad": ("ctrl.e_theta", "rad", "the strategy's heading error (its dynamic frame)"),
    "distance_m": ("distance", "m", "distance walked"),
    "clearance_m": ("clearance", "m", "footprint clearance to the nearest obstacle (negative: contact)"),
    "authority": ("authority", "1", "the robot's share of the authority, 0 (user) to 1 (robot)"),
    "brake": ("act.brake", "1", "applied brake command: +1 left wheel, -1 right wheel, 0 released"),
    "bracelet": ("act.bracelet", "1", "applied bracelet cue: +1 left, -1 right, 0 off"),
    "motor_left_radps": ("act.motor_left", "rad/s", "applied left rear motor speed reference (0: passive)"),
    "motor_right_radps": ("act.motor_right", "rad/s", "applied right rear motor speed reference (0: passive)"),
    "steer_mode": ("act.steer_mode", "1", "steering motors: 1 rigid (velocity mode), 0 compliant (torque mode)"),
    "steer_rate_radps": ("act.steer_rate", "rad/s", "applied steering rate command"),
    "steer_torque_nm": ("act.steer_torque", "N m", "applied steering torque command"),
    "steer_current_limit_a": ("act.steer_current_limit", "A", "steering current limit"),
    "phi_rad": ("phi", "rad", "steering angle of the virtual front wheel"),
    "mode": ("mode", "1", "group working mode of Fig 9.8: 4 user, 3 robot, 2 braking, 1 robot to the permanent force"),
    "brake_plant": ("brake", "1", "the brake as the walker applied it (the log's hardware column brake: after the "
                                  "actuation delay; a group walker's rear brakes, §9.2.1)"),
}


def signal_schema(fields: list[str]) -> dict[str, Any]:
    """The JSON schema (``sharewalk.Signals``) of the signals messages with ``fields``."""
    props: dict[str, Any] = {"walker": {"type": "integer", "description": "walker index in the batch"},
                             "active": {"type": "boolean", "description": "whether the walker still runs"}}
    for name in fields:
        _, unit, doc = SIGNAL_FIELDS[name]
        props[name] = {"type": ["number", "null"], "description": f"{doc} [{unit}]"}
    return {"title": "sharewalk.Signals", "type": "object",
            "description": "sharewalk per-step signals, SI units (the suffix names the unit)",
            "properties": {"t_s": {"type": "number", "description": "simulated time [s]"},
                           "walkers": {"type": "array", "items": {"type": "object", "properties": props}}},
            "required": ["t_s", "walkers"]}
