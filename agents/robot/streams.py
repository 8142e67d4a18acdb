"""The streams of the robot: commands to its parts, their readings, and the agents' telemetry.

Streams (published on ``mm/<robot>/<agent>/<stream>``) carry the time of the reading
``stamp`` [ns] on the robot's clock. The requests between agents are in
:mod:`agents.robot.protocol`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from agents.control.planner import PlannedPath
from agents.runtime import Content
from kinematics import Pose2D
from kinematics.frames import homogeneous, matrix_to_quaternion, quaternion_to_matrix

from .world import ObstacleSpec


def vector3(values: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """Three numbers (an array (3,)) as the tuple of floats a message field takes."""
    return float(values[0]), float(values[1]), float(values[2])


# -- commands to the robot's parts (virtual or physical) --------------------------------------


class WheelCommand(Content):
    """Wheel rate targets [rad/s], from LMRA to the base."""

    kind: Literal["WheelCommand"] = "WheelCommand"
    stamp: int
    rates: list[float]
    source_stamp: int | None = None  # [ns] the sensor sample it came from (HRI latency)


class JointCommand(Content):
    """Joint position targets [rad], from LARA to the arm.

    ``q`` alone: go there. With ``times`` [s] and ``path`` (one row of joint angles per
    time, ending at q): follow it, the servos' target at ``stamp`` + t the path's at t
    (linear between rows), as a joint trajectory controller does.
    """

    kind: Literal["JointCommand"] = "JointCommand"
    stamp: int
    q: list[float]
    times: list[float] = Field(default_factory=list, max_length=5000)
    path: list[list[float]] = Field(default_factory=list, max_length=5000)


class GripperCommand(Content):
    """Open or close the gripper."""

    kind: Literal["GripperCommand"] = "GripperCommand"
    stamp: int
    action: Literal["open", "close"]


class YokeCommand(Content):
    """Yoke servo targets of the SEA delta [rad]."""

    kind: Literal["YokeCommand"] = "YokeCommand"
    stamp: int
    theta: list[float] = Field(min_length=3, max_length=3)


class HumanForce(Content):
    """The force a (scripted) person applies to the delta's end effector [N]."""

    kind: Literal["HumanForce"] = "HumanForce"
    stamp: int
    force: tuple[float, float, float]


# -- readings ---------------------------------------------------------------------------------


class EncoderReading(Content):
    """Cumulative wheel encoder counts."""

    kind: Literal["EncoderReading"] = "EncoderReading"
    stamp: int
    counts: list[int]


class RangeScan(Content):
    """Ranges [m]: the ``ultrasonic`` ring around the base, or the ``laser`` (right to left)."""

    kind: Literal["RangeScan"] = "RangeScan"
    stamp: int
    sensor: Literal["ultrasonic", "laser"]
    ranges: list[float]


class JointState(Content):
    """Joint positions [rad] and velocities [rad/s]."""

    kind: Literal["JointState"] = "JointState"
    stamp: int
    q: list[float]
    v: list[float]


class GripperState(Content):
    """Finger opening [m] and the object held, if any."""

    kind: Literal["GripperState"] = "GripperState"
    stamp: int
    opening: float
    moving: bool
    held: str | None = None
    opening_commanded: bool = False  # the last command the gripper took: open (True) or close


class SEAReading(Content):
    """The SEA delta's encoders [rad], and what the kinematics makes of them [m], [N]."""

    kind: Literal["SEAReading"] = "SEAReading"
    stamp: int
    yoke: list[float]
    proximal: list[float]
    displacement: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)


class GroundTruth(Content):
    """The simulator's true base pose: for tests and logs, never for the agents' control."""

    kind: Literal["GroundTruth"] = "GroundTruth"
    stamp: int
    x: float
    y: float
    theta: float
    speed: float


class ObjectPose(BaseModel):
    """One object's true pose: position [m] and unit quaternion (x, y, z, w)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    name: str = Field(max_length=64)
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]

    @classmethod
    def of(cls, name: str, worldMobject: np.ndarray) -> ObjectPose:  # noqa: N803
        """From a (4, 4) pose."""
        x, y, z = (float(v) for v in worldMobject[:3, 3])
        qx, qy, qz, qw = (float(v) for v in matrix_to_quaternion(worldMobject[:3, :3]))
        return cls(name=name, position=(x, y, z), quaternion=(qx, qy, qz, qw))

    def matrix(self) -> np.ndarray:
        """worldMobject (4, 4)."""
        q = np.asarray(self.quaternion, dtype=float)
        return homogeneous(quaternion_to_matrix(q / np.linalg.norm(q)), self.position)


class ObjectPoses(Content):
    """The simulator's objects where they are (a held one rides with the gripper).

    On ``sim/objects``: for tests and logs, never for the agents' control.
    """

    kind: Literal["ObjectPoses"] = "ObjectPoses"
    stamp: int
    objects: list[ObjectPose] = Field(max_length=100)


class Contact(Content):
    """The simulator's base ran into an obstacle, or its arm touched something, on ``sim/contact``.

    The base stops at an obstacle (``contacts`` goes up); the arm, or what it holds, is judged
    against the world and the base (``arm_contacts`` goes up, ``what`` names the pair), and
    while the base moves, against its footprint (``arm_out_driving`` goes up); an object let go
    that falls more than 1 cm to rest is a drop (``drops`` goes up, ``dropped`` names it).
    """

    kind: Literal["Contact"] = "Contact"
    stamp: int
    x: float  # [m, m, rad] the true pose at contact
    y: float
    theta: float
    contacts: int  # in all since the start
    arm_contacts: int = 0  # in all since the start: the arm (or what it holds) touched something
    what: str = Field(default="", max_length=200)  # the newest arm contact's pair
    arm_out_driving: int = 0  # in all: times the base drove with the arm out of its footprint
    drops: int = 0  # in all: objects let go that fell more than 1 cm to rest
    dropped: str = Field(default="", max_length=64)  # the newest dropped object


class OdometryReading(Content):
    """The base pose estimated by LMRA from its encoders [m, rad], and its twist."""

    kind: Literal["OdometryReading"] = "OdometryReading"
    stamp: int
    x: float
    y: float
    theta: float
    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0
    held: str = Field(default="", max_length=200)  # what the collision monitor holds back


class VelocityCommand(Content):
    """A body twist for LMRA's velocity mode (teleoperation, HRI) [m/s, rad/s]."""

    kind: Literal["VelocityCommand"] = "VelocityCommand"
    stamp: int
    vx: float
    vy: float = 0.0
    wz: float = 0.0
    source_stamp: int | None = None  # [ns] the sensor sample it came from (HRI latency)
    stop: bool = False  # a protective stop: LMRA brakes at once, without its ramp


class CameraImage(Content):
    """A camera frame: PNG bytes in base64, with the camera's pose and intrinsics."""

    kind: Literal["CameraImage"] = "CameraImage"
    stamp: int
    width: int
    height: int
    png_base64: str
    world_M_camera: list[float] = Field(
        min_length=16, max_length=16, description="row-major (4, 4)"
    )
    fx: float
    fy: float
    cx: float
    cy: float


class CameraTrigger(Content):
    """A frame stamped after ``stamp`` [ns], asked of the camera (VSA's software trigger).

    A camera in a still world says an unchanged frame only once a keepalive (as every quiet
    reading does); a trigger brings a new frame at once. A free-running camera ignores it.
    """

    kind: Literal["CameraTrigger"] = "CameraTrigger"
    stamp: int


class HRIState(Content):
    """One step of LARA's HRI loop, on ``lara/hri``: what it read and what it commanded."""

    kind: Literal["HRIState"] = "HRIState"
    stamp: int  # [ns] the step
    source_stamp: int  # [ns] the SEA sample used
    displacement: tuple[float, float, float]  # [m] base frame, less the handle at rest (tared)
    force: tuple[float, float, float]  # [N] the springs' estimate, tared
    heading: float = 0.0  # [rad] the odometry heading the step used
    twist: tuple[float, float, float]  # [m/s, m/s, rad/s] commanded
    stopped: bool = False  # a protective stop holds the base
    reason: str = ""


class ObstaclePoints(Content):
    """LMRA's range readings as points in the base frame [m], with the odometry pose."""

    kind: Literal["ObstaclePoints"] = "ObstaclePoints"
    stamp: int
    pose: tuple[float, float, float]  # [m, m, rad] odometry at the reading
    points: list[tuple[float, float]]


class PathPlan(Content):
    """A planned path of the base (world frame) and how it was found, on ``<agent>/path``.

    Published by the agent that planned it (HMRA for a New Position, LMRA for a MoveTo that
    came without one) and recorded with everything else.
    """

    kind: Literal["Path"] = "Path"
    stamp: int  # [ns]
    poses: list[tuple[float, float, float]]  # [m, m, rad] waypoints, the start first
    goal: tuple[float, float, float]
    success: bool
    reason: str = ""
    length: float = 0.0  # [m]
    cost: float = 0.0  # [m] the planner's (length, turns, nearness)
    planning_time: float = 0.0  # [s] wall
    expansions: int = 0
    purpose: str = ""  # "New Position", "replan 2", "goto"


def path_message(
    path: PlannedPath,
    stamp: int,
    start: Pose2D,
    goal: tuple[float, float, float],
    purpose: str,
) -> PathPlan:
    """The :class:`PathPlan` of a planner's answer (its waypoints, or why there are none)."""
    poses = [p.as_tuple() for p in path.poses] if path.success else [start.as_tuple()]
    return PathPlan(
        stamp=stamp,
        poses=poses,
        goal=goal,
        success=path.success,
        reason=path.reason[:500],
        length=path.length,
        cost=path.cost,
        planning_time=path.planning_time,
        expansions=path.expansions,
        purpose=purpose,
    )


class MapState(Content):
    """The map a plan was made on, on ``<agent>/map``: known obstacles and sensed cells."""

    kind: Literal["MapState"] = "MapState"
    stamp: int  # [ns]
    obstacles: list[ObstacleSpec]  # known (the mission's world)
    cells: list[tuple[float, float]]  # [m] centres of sensed obstacle cells
    cell: float  # [m] their side
    footprint: tuple[tuple[float, float], tuple[float, float]] | None = None  # the base's [m]


__all__ = [
    "MapState",
    "PathPlan",
    "CameraImage",
    "CameraTrigger",
    "Contact",
    "ObjectPose",
    "ObjectPoses",
    "EncoderReading",
    "GripperCommand",
    "GripperState",
    "GroundTruth",
    "HRIState",
    "HumanForce",
    "JointCommand",
    "JointState",
    "ObstaclePoints",
    "OdometryReading",
    "RangeScan",
    "SEAReading",
    "VelocityCommand",
    "WheelCommand",
    "path_message",
    "vector3",
    "YokeCommand",
]
