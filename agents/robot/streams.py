"""Messages of the robot's parts: commands and telemetry streams, and the low-level requests.

Streams (published on ``mm/<robot>/<agent>/<stream>``) carry the time of the reading
``stamp`` [ns] on the robot's clock. Requests follow the grasp mission's names (DESIGN.md).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from agents.runtime.envelope import Content

# -- commands to the robot's parts (virtual or physical) --------------------------------------


class WheelCommand(Content):
    """Wheel rate targets [rad/s], from LMRA to the base."""

    kind: Literal["WheelCommand"] = "WheelCommand"
    stamp: int
    rates: list[float]
    source_stamp: int | None = None  # [ns] the sensor sample it came from (HRI latency)


class JointCommand(Content):
    """Joint position targets [rad], from LARA to the arm."""

    kind: Literal["JointCommand"] = "JointCommand"
    stamp: int
    q: list[float]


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


class VelocityCommand(Content):
    """A body twist for LMRA's velocity mode (teleoperation, HRI) [m/s, rad/s]."""

    kind: Literal["VelocityCommand"] = "VelocityCommand"
    stamp: int
    vx: float
    vy: float = 0.0
    wz: float = 0.0
    source_stamp: int | None = None  # [ns] the sensor sample it came from (HRI latency)


# -- low-level requests (Fig. 6) ----------------------------------------------------------------


class MoveTo(Content):
    """M3, HMRA to LMRA: drive the base to (x, y, theta) in the world [m, rad]."""

    kind: Literal["MoveTo"] = "MoveTo"
    x: float
    y: float
    theta: float
    position_tolerance: float = Field(default=0.02, gt=0)
    heading_tolerance: float = Field(default=0.0349, gt=0)


class PositionReached(Content):
    """M4, LMRA to HMRA: the base is at the goal (odometry), with the residual errors."""

    kind: Literal["PositionReached"] = "PositionReached"
    x: float
    y: float
    theta: float
    position_error: float
    heading_error: float


class CancelMove(Content):
    """Stop the current MoveTo (it then fails with reason 'cancelled')."""

    kind: Literal["CancelMove"] = "CancelMove"


class MoveArm(Content):
    """M5, HARA to LARA: move the arm to joint angles q [rad]."""

    kind: Literal["MoveArm"] = "MoveArm"
    q: list[float]
    tolerance: float = Field(default=0.005, gt=0, description="[rad] per joint")


class ArmInPosition(Content):
    """M6, LARA to HARA: the arm is at q [rad] within tolerance."""

    kind: Literal["ArmInPosition"] = "ArmInPosition"
    q: list[float]
    error: float  # [rad] largest joint error


class OpenGripper(Content):
    """M5, HARA to LARA."""

    kind: Literal["OpenGripper"] = "OpenGripper"


class GripperOpened(Content):
    """M6, LARA to HARA."""

    kind: Literal["GripperOpened"] = "GripperOpened"
    opening: float  # [m]


class CloseGripper(Content):
    """M7, HARA to LARA."""

    kind: Literal["CloseGripper"] = "CloseGripper"


class GripperClosed(Content):
    """M8, LARA to HARA: closed, and on what."""

    kind: Literal["GripperClosed"] = "GripperClosed"
    opening: float  # [m]
    held: str | None = None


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


class HRIState(Content):
    """One step of LARA's HRI loop, on ``lara/hri``: what it read and what it commanded."""

    kind: Literal["HRIState"] = "HRIState"
    stamp: int  # [ns] the step
    source_stamp: int  # [ns] the SEA sample used
    displacement: tuple[float, float, float]  # [m] base frame
    force: tuple[float, float, float]  # [N] the springs' estimate
    heading: float = 0.0  # [rad] the odometry heading the step used
    twist: tuple[float, float, float]  # [m/s, m/s, rad/s] commanded
    stopped: bool = False  # a protective stop holds the base
    reason: str = ""


class StartPerson(Content):
    """To the simulator: start the scripted person's profile now (answered with the time)."""

    kind: Literal["StartPerson"] = "StartPerson"


class PersonStarted(Content):
    """The simulator's answer: the profile started at ``stamp`` [ns] and lasts ``duration``."""

    kind: Literal["PersonStarted"] = "PersonStarted"
    stamp: int
    duration: float  # [s]
    releases: list[float] = Field(default_factory=list)  # [s] after the start
