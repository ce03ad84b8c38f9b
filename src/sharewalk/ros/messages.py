"""The ROS 2 messages of a sharewalk run, built with ``rosbags`` (no ROS installation).

The type store is ``rosbags``' ROS 2 **Jazzy** store (:data:`STORE`): the message
definitions written into every bag are Jazzy's (``visualization_msgs/msg/Marker`` has
Jazzy's texture and mesh fields; the other types used here are the same in Humble).

Conventions (REP-103, REP-105):

* SI units: metres, seconds, radians, m/s, rad/s; yaw as the unit quaternion
  ``(0, 0, sin(theta/2), cos(theta/2))`` about +z, x forward, y left, z up.
* Frames: ``map`` (the world of the scenario: path, obstacles, landmarks), ``odom``
  (the simulator's truth has no drift, so ``map -> odom`` is the identity, on
  ``/tf_static``) and ``base_link`` (the walker: its rear-axle midpoint, the pose the
  simulator integrates, x forward). A batch run prefixes each walker's ``odom`` and
  ``base_link`` with ``walker_<i>/`` (``walker_0/odom``...).
* Stamps: :data:`EPOCH_NS` (a fixed, documented start time, so that exports are
  byte-for-byte reproducible) plus the simulated time ``t`` rounded to the nanosecond.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np

from ..io.run_description import SIM_EPOCH_NS

#: The start time of every exported run [ns since the Unix epoch]: 2024-01-01T00:00:00Z,
#: the epoch the live Foxglove view stamps too (:data:`sharewalk.io.run_description.SIM_EPOCH_NS`).
#: A message logged at simulated time ``t`` [s] is stamped ``EPOCH_NS + round(t * 1e9)``.
EPOCH_NS = SIM_EPOCH_NS

#: The message-definition store of ``rosbags`` the bags are written with.
STORE = "ros2_jazzy"

ODOMETRY = "nav_msgs/msg/Odometry"
PATH = "nav_msgs/msg/Path"
TWIST = "geometry_msgs/msg/Twist"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
TF = "tf2_msgs/msg/TFMessage"
FLOAT64 = "std_msgs/msg/Float64"


@lru_cache(maxsize=1)
def typestore() -> Any:
    """The ``rosbags`` type store of :data:`STORE` (built once); without ``rosbags``, an
    :class:`~sharewalk.errors.InputError` naming the extra."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        from ..errors import InputError

        raise InputError([("", 'ROS 2 bags need rosbags and mcap, from the optional extra \'ros\': '
                               'pip install "sharewalk[ros]"')]) from None

    return get_typestore(Stores(STORE))




def quaternion(theta: float) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of the yaw ``theta`` [rad] about +z (REP-103)."""
    return 0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta)


def yaw(q: Any) -> float:
    """The yaw [rad] of a ``geometry_msgs/msg/Quaternion`` about +z (in (-pi, pi])."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class Builder:
    """Builds the messages from plain numbers (one type store, its classes looked up once)."""

    def __init__(self) -> None:
        self.store = typestore()
        t = self.store.types
        self._time = t["builtin_interfaces/msg/Time"]
        self._duration = t["builtin_interfaces/msg/Duration"]
        self._header = t["std_msgs/msg/Header"]
        self._point = t["geometry_msgs/msg/Point"]
        self._quat = t["geometry_msgs/msg/Quaternion"]
        self._vec = t["geometry_msgs/msg/Vector3"]
        self._pose = t["geometry_msgs/msg/Pose"]
        self._pose_cov = t["geometry_msgs/msg/PoseWithCovariance"]
        self._twist = t[TWIST]
        self._twist_cov = t["geometry_msgs/msg/TwistWithCovariance"]
        self._odom = t[ODOMETRY]
        self._pose_stamped = t["geometry_msgs/msg/PoseStamped"]
        self._path = t[PATH]
        self._transform = t["geometry_msgs/msg/Transform"]
        self._tf_stamped = t["geometry_msgs/msg/TransformStamped"]
        self._tf = t[TF]
        self._float = t[FLOAT64]
        self._marker = t["visualization_msgs/msg/Marker"]
        self._markers = t[MARKER_ARRAY]
        self._color = t["std_msgs/msg/ColorRGBA"]
        self._image = t["sensor_msgs/msg/CompressedImage"]
        self._mesh = t["visualization_msgs/msg/MeshFile"]
        self._zeros36 = np.zeros(36)

    def serialize(self, msg: Any) -> bytes:
        return bytes(self.store.serialize_cdr(msg, msg.__msgtype__))

    def header(self, ns: int, frame: str) -> Any:
        return self._header(stamp=self._time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=frame)

    def pose(self, x: float, y: float, theta: float) -> Any:
        qx, qy, qz, qw = quaternion(theta)
        return self._pose(position=self._point(x=x, y=y, z=0.0), orientation=self._quat(x=qx, y=qy, z=qz, w=qw))

    def twist(self, v: float, omega: float) -> Any:
        return self._twist(linear=self._vec(x=v, y=0.0, z=0.0), angular=self._vec(x=0.0, y=0.0, z=omega))

    def odometry(self, ns: int, frame: str, child: str, x: float, y: float, theta: float, v: float,
                 omega: float, covariance: np.ndarray | None = None) -> Any:
        """``nav_msgs/msg/Odometry``: the pose in ``frame``, the twist in ``child``; the
        pose covariance is row-major over (x, y, z, roll, pitch, yaw) (zeros: the truth)."""
        cov = self._zeros36 if covariance is None else covariance
        return self._odom(header=self.header(ns, frame), child_frame_id=child,
                          pose=self._pose_cov(pose=self.pose(x, y, theta), covariance=cov),
                          twist=self._twist_cov(twist=self.twist(v, omega), covariance=self._zeros36))

    def path(self, ns: int, frame: str, x: np.ndarray, y: np.ndarray, theta: np.ndarray) -> Any:
        header = self.header(ns, frame)
        return self._path(header=header, poses=[self._pose_stamped(header=header, pose=self.pose(float(a), float(b),
                                                                                                  float(c)))
                                                for a, b, c in zip(x, y, theta, strict=True)])

    def transform(self, ns: int, parent: str, child: str, x: float, y: float, theta: float) -> Any:
        qx, qy, qz, qw = quaternion(theta)
        return self._tf_stamped(header=self.header(ns, parent), child_frame_id=child,
                                transform=self._transform(translation=self._vec(x=x, y=y, z=0.0),
                                                          rotation=self._quat(x=qx, y=qy, z=qz, w=qw)))

    def tf(self, transforms: list[Any]) -> Any:
        return self._tf(transforms=transforms)

    def float64(self, value: float) -> Any:
        return self._float(data=value)

    def marker(self, ns: int, frame: str, namespace: str, ident: int, kind: str, points: np.ndarray,
               scale: float, rgba: tuple[float, float, float, float]) -> Any:
        """A ``LINE_STRIP`` (a closed polygon outline) or ``SPHERE_LIST`` (points) marker
        in ``frame``; ``scale`` [m] is the line width or the sphere diameter."""
        kinds = {"line_strip": self._marker.LINE_STRIP, "sphere_list": self._marker.SPHERE_LIST}
        header = self.header(ns, frame)
        return self._marker(
            header=header, ns=namespace, id=ident, type=kinds[kind], action=self._marker.ADD,
            pose=self.pose(0.0, 0.0, 0.0), scale=self._vec(x=scale, y=scale, z=scale),
            color=self._color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            lifetime=self._duration(sec=0, nanosec=0), frame_locked=False,
            points=[self._point(x=float(px), y=float(py), z=0.0) for px, py in points], colors=[],
            texture_resource="", texture=self._image(header=header, format="", data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=self._mesh(filename="", data=np.zeros(0, dtype=np.uint8)), mesh_use_embedded_materials=False)

    def marker_array(self, markers: list[Any]) -> Any:
        return self._markers(markers=markers)
