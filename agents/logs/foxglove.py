"""Foxglove's own messages: the pieces a view of a robot is built from, and their channels.

A *translator* (:class:`Translator`) turns what arrives on a robot's keys into Foxglove
messages (``foxglove.messages``: FrameTransform, SceneUpdate, LaserScan, RawImage, ...), each
as a :class:`FoxgloveMessage` (topic, message, stamp). The recorder writes them into the log
beside the raw envelopes, with the schemas foxglove-sdk gives (protobuf), and the live view
(``mobman view``) logs them to its WebSocket server. The translator of a mobman robot is
:class:`agents.mission.view.RobotView`; this module knows no robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np
from foxglove.messages import (
    Color,
    FrameTransform,
    Point3,
    Pose,
    Quaternion,
    Timestamp,
    Vector3,
)

from kinematics.frames import matrix_to_quaternion

TF_TOPIC = "/tf"
FOXGLOVE_ENCODING = "protobuf"  # of every Foxglove channel, as foxglove-sdk encodes them


class FoxgloveMessage(NamedTuple):
    """One message for a Foxglove channel: its topic, the message, its stamp [ns]."""

    topic: str
    message: Any  # a foxglove.messages class instance: it has encode() and get_schema()
    stamp: int


class Translator(Protocol):
    """Turns what arrives on a robot's keys into Foxglove messages."""

    def of(self, key: str, payload: bytes) -> list[FoxgloveMessage]:
        """The Foxglove messages a message on ``key`` gives (none for most keys)."""
        ...


def timestamp(stamp: int) -> Timestamp:
    """A Foxglove timestamp of ``stamp`` [ns]."""
    return Timestamp(sec=stamp // 1_000_000_000, nsec=stamp % 1_000_000_000)


def quaternion(rotation: np.ndarray) -> Quaternion:
    """A Foxglove quaternion of a (3, 3) rotation matrix."""
    x, y, z, w = (float(v) for v in matrix_to_quaternion(rotation))
    return Quaternion(x=x, y=y, z=z, w=w)


def yaw_quaternion(theta: float) -> Quaternion:
    """A rotation by ``theta`` [rad] about z."""
    return Quaternion(x=0.0, y=0.0, z=float(np.sin(theta / 2)), w=float(np.cos(theta / 2)))


def vector3(values: Sequence[float] | np.ndarray) -> Vector3:
    """A Foxglove vector of three numbers."""
    return Vector3(x=float(values[0]), y=float(values[1]), z=float(values[2]))


def point3(values: Sequence[float] | np.ndarray) -> Point3:
    """A Foxglove point of three numbers (two: on the floor)."""
    z = float(values[2]) if len(values) > 2 else 0.0
    return Point3(x=float(values[0]), y=float(values[1]), z=z)


def pose(matrix: np.ndarray) -> Pose:
    """A Foxglove pose of a (4, 4) homogeneous matrix."""
    return Pose(position=vector3(matrix[:3, 3]), orientation=quaternion(matrix[:3, :3]))


def planar_pose(x: float, y: float, theta: float, z: float = 0.0) -> Pose:
    """A Foxglove pose at (x, y, z) [m] turned by ``theta`` [rad] about z."""
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=yaw_quaternion(theta))


def color(rgb: Sequence[float], alpha: float = 1.0) -> Color:
    """A Foxglove colour of RGB in 0..255."""
    return Color(r=rgb[0] / 255, g=rgb[1] / 255, b=rgb[2] / 255, a=alpha)


def frame_transform(stamp: int, parent: str, child: str, matrix: np.ndarray) -> FoxgloveMessage:
    """``child``'s pose (4, 4) in ``parent`` on ``/tf``."""
    message = FrameTransform(
        timestamp=timestamp(stamp),
        parent_frame_id=parent,
        child_frame_id=child,
        translation=vector3(matrix[:3, 3]),
        rotation=quaternion(matrix[:3, :3]),
    )
    return FoxgloveMessage(TF_TOPIC, message, stamp)


__all__ = [
    "FOXGLOVE_ENCODING",
    "FoxgloveMessage",
    "TF_TOPIC",
    "Translator",
    "color",
    "frame_transform",
    "planar_pose",
    "point3",
    "pose",
    "quaternion",
    "timestamp",
    "vector3",
    "yaw_quaternion",
]
