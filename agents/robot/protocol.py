"""The agents' protocol: every request and answer of the grasp mission (Hentout et al., Fig. 6).

A mission for SA (:class:`GraspMission`) and its outcomes; M1 to M9 between SA, HARA, HMRA,
LMRA and LARA (:data:`FIG6` names each kind's arrow); HARA's dialogue with the VSA; the abort;
and the simulator's scripted person. ``PositionReached`` (M4) is relayed by HMRA as it came.
What streams out of the robot's parts is in :mod:`agents.robot.streams`.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, field_validator

from agents.errors import InvalidValueError
from agents.runtime import Content
from kinematics.frames import homogeneous, matrix_to_quaternion, quaternion_to_matrix

from .streams import ObjectPose


class Pose3D(BaseModel):
    """A pose in the world: position [m] and unit quaternion (x, y, z, w)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @field_validator("quaternion")
    @classmethod
    def _unit(cls, q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        norm = float(np.linalg.norm(q))
        if not 0.5 < norm < 1.5:
            raise InvalidValueError(f"quaternion norm {norm:.3g} is far from 1")
        return (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)

    @classmethod
    def from_matrix(cls, worldMx: np.ndarray) -> Pose3D:  # noqa: N803
        """From a (4, 4) homogeneous matrix."""
        x, y, z, w = (float(v) for v in matrix_to_quaternion(worldMx[:3, :3]))
        p = worldMx[:3, 3]
        return cls(position=(float(p[0]), float(p[1]), float(p[2])), quaternion=(x, y, z, w))

    def matrix(self) -> np.ndarray:
        """worldMx (4, 4)."""
        return homogeneous(quaternion_to_matrix(self.quaternion), self.position)


class GraspMission(Content):
    """A mission for SA: grasp ``object`` with the end effector at ``target`` (world frame).

    ``object`` empty: whatever is at the target. ``search``: the target's position is only
    approximate, the camera must find the object. ``choose``: the target's orientation is not
    given; the robot chooses a grasp of the box (``agents.control.grasping``).
    """

    kind: Literal["GraspMission"] = "GraspMission"
    object: str
    target: Pose3D
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        description="[m] the object's box along its axes"
    )
    object_quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    search: bool = False
    choose: bool = False


class MissionAccomplished(Content):
    """SA's answer: done; where the base and the arm ended."""

    kind: Literal["MissionAccomplished"] = "MissionAccomplished"
    object: str
    base: tuple[float, float, float]  # [m, m, rad] odometry
    q: list[float]  # [rad]
    correction: float = 0.0  # [m] how far vision moved the target
    steps: int = 0  # a task's: steps done (0: the paper's grasp)


class MissionImpossible(Content):
    """SA's refusal before anything moves, with the reason."""

    kind: Literal["MissionImpossible"] = "MissionImpossible"
    reason: str

    def explanation(self) -> str:
        """The reason."""
        return self.reason


class GraspObject(Content):
    """M1, SA to HARA: grasp the object at ``target`` (with its size and orientation).

    ``support``: what it rests on (None: as the world file says); ``moved``: objects that are
    no longer where the world file put them (earlier steps of a task moved them).
    """

    kind: Literal["GraspObject"] = "GraspObject"
    object: str
    target: Pose3D
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]  # [m]
    object_quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    search: bool = False
    support: str | None = Field(default=None, max_length=64)
    moved: list[ObjectPose] = Field(default_factory=list, max_length=100)


MAX_ALTERNATIVES = 32  # of a place's or a MoveBase's other targets


class HeldBox(BaseModel):
    """What the gripper holds: a box of ``size`` [m] at ``grip`` (eeMobject)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    name: str = Field(max_length=64)
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]
    grip: Pose3D


class MoveBase(Content):
    """M2, HARA to HMRA: bring the base where the arm reaches ``target`` (and its approach).

    ``direction``: the approach's last line in the world (a unit vector; None: the tool's z
    axis, a grasp's); a place comes straight down. ``held``: what the hand carries there;
    ``support``: what the tool reaches down to (None: what ``object`` rests on, by the world
    file); ``moved``: objects no longer where the world file put them; ``alternatives``: other
    targets, tried in order if ``target`` has no New Position.
    """

    kind: Literal["MoveBase"] = "MoveBase"
    target: Pose3D
    approach: float = Field(default=0.0, ge=0, description="[m] pre-grasp back-off")
    object: str = Field(default="", max_length=64, description="what is grasped (empty: unknown)")
    direction: tuple[float, float, float] | None = None
    held: HeldBox | None = None
    support: str | None = Field(default=None, max_length=64)
    moved: list[ObjectPose] = Field(default_factory=list, max_length=100)
    alternatives: list[Pose3D] = Field(default_factory=list, max_length=MAX_ALTERNATIVES)

    @field_validator("direction")
    @classmethod
    def _unit_direction(
        cls, d: tuple[float, float, float] | None
    ) -> tuple[float, float, float] | None:
        if d is None:
            return None
        norm = float(np.linalg.norm(d))
        if not 0.5 < norm < 1.5:
            raise InvalidValueError(f"direction norm {norm:.3g} is far from 1")
        return (d[0] / norm, d[1] / norm, d[2] / norm)


class LocateObject(Content):
    """HARA to VSA: find the box of ``size`` whose centre lies near ``prior`` on z = prior[2]."""

    kind: Literal["LocateObject"] = "LocateObject"
    object: str
    prior: tuple[float, float, float]  # [m] world
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]  # [m]
    object_quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


class ObjectLocated(Content):
    """VSA's answer: the object's centre in the world, 1-sigma uncertainty, the 2D blob."""

    kind: Literal["ObjectLocated"] = "ObjectLocated"
    object: str
    position: tuple[float, float, float]  # [m]
    uncertainty: float  # [m]
    centroid: tuple[float, float]  # [px]
    bbox: tuple[int, int, int, int]  # [px] x, y, width, height
    area: int  # [px]
    image_stamp: int  # [ns]


class ObjectGrasped(Content):
    """M9, HARA to SA: the object is between the fingers, held at ``grip`` (eeMobject)."""

    kind: Literal["ObjectGrasped"] = "ObjectGrasped"
    object: str
    base: tuple[float, float, float]  # [m, m, rad]
    q: list[float]  # [rad]
    correction: float = 0.0  # [m] how far vision moved the target
    grip: Pose3D | None = None  # the object in the end effector's frame R_E


class AbortMission(Content):
    """SA to the intermediate agents: stop what you do for the mission, bring the robot to rest."""

    kind: Literal["AbortMission"] = "AbortMission"
    reason: str

    def explanation(self) -> str:
        """The reason."""
        return self.reason


# -- tasks of several steps: pick, place, goto ---------------------------------------------


class _Step(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class PickStep(_Step):
    """Grasp ``object`` and hold it (``target`` None: where it is, the grasp the robot's)."""

    type: Literal["pick"] = "pick"
    object: str = Field(min_length=1, max_length=64)
    target: Pose3D | None = None
    search: bool = False

    def describe(self) -> str:
        """For logs and reasons."""
        return f"pick {self.object}"


class PlaceStep(_Step):
    """Put what the hand holds ``on`` a named top (where: the robot's choice), or at ``pose``.

    ``pose``: the object's centre once it stands; ``turn``: its orientation about the vertical
    is the robot's to choose (the file gave none).
    """

    type: Literal["place"] = "place"
    on: str = Field(default="", max_length=64)
    pose: Pose3D | None = None
    turn: bool = False

    def describe(self) -> str:
        """For logs and reasons."""
        if self.pose is None:
            return f"place on {self.on}"
        x, y, z = self.pose.position
        return f"place at ({x:.3f}, {y:.3f}, {z:.3f})"


class GotoStep(_Step):
    """Drive the base to (x, y, theta) [m, m, rad] in the world, the arm folded."""

    type: Literal["goto"] = "goto"
    x: float
    y: float
    theta: float

    def describe(self) -> str:
        """For logs and reasons."""
        return f"goto ({self.x:.2f}, {self.y:.2f}, {math.degrees(self.theta):.0f} deg)"


TaskStep = Annotated[PickStep | PlaceStep | GotoStep, Field(discriminator="type")]
MAX_STEPS = 100  # of a task


class TaskMission(Content):
    """A mission for SA of several steps done in order: picks, places and gotos.

    SA checks every step before anything moves (each grasp and place reachable, each base pose
    with a path) and refuses the task with :class:`MissionImpossible` naming the step; a step
    that fails while the task runs ends it with that step's reason.
    """

    kind: Literal["TaskMission"] = "TaskMission"
    steps: list[TaskStep] = Field(min_length=1, max_length=MAX_STEPS)


class PlaceObject(Content):
    """SA to HARA: put the held ``object`` down at ``pose`` (worldMobject), on ``support``.

    The hand comes down onto it from above in a straight line, opens, and rises again;
    ``moved``: objects no longer where the world file put them; ``alternatives``: other
    places on the same top, tried in order if ``pose`` cannot be reached (what the robot's
    sensors found may close a way SA's map left open).
    """

    kind: Literal["PlaceObject"] = "PlaceObject"
    object: str = Field(max_length=64)
    pose: Pose3D
    support: str = Field(max_length=64)
    moved: list[ObjectPose] = Field(default_factory=list, max_length=100)
    alternatives: list[Pose3D] = Field(default_factory=list, max_length=MAX_ALTERNATIVES)


class ObjectPlaced(Content):
    """HARA to SA: the object was let go at ``pose`` (worldMobject, by the arm's joints)."""

    kind: Literal["ObjectPlaced"] = "ObjectPlaced"
    object: str
    pose: Pose3D
    base: tuple[float, float, float]  # [m, m, rad]
    q: list[float]  # [rad]


class StowArm(Content):
    """SA to HARA: bring the arm (and what it holds) into the travel pose inside the footprint."""

    kind: Literal["StowArm"] = "StowArm"


class ArmStowed(Content):
    """HARA to SA: the arm is inside the footprint, at q [rad]."""

    kind: Literal["ArmStowed"] = "ArmStowed"
    q: list[float]


class DriveTo(Content):
    """SA to HMRA: drive the base to (x, y, theta) [m, m, rad] (answered PositionReached)."""

    kind: Literal["DriveTo"] = "DriveTo"
    x: float
    y: float
    theta: float


# -- the low-level requests (Fig. 6: M3 to M8) and the simulator's person ------------------


class MoveTo(Content):
    """M3, HMRA to LMRA: drive the base to (x, y, theta) in the world [m, rad].

    ``path``: the waypoints to follow there (world, [m, m, rad]; see
    :class:`~agents.control.planner.PlannedPath`); empty, LMRA plans on what it has sensed.
    """

    kind: Literal["MoveTo"] = "MoveTo"
    x: float
    y: float
    theta: float
    position_tolerance: float = Field(default=0.02, gt=0)
    heading_tolerance: float = Field(default=0.0349, gt=0)
    path: list[tuple[float, float, float]] = Field(default_factory=list, max_length=10_000)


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


class ProtectiveStop(Content):
    """To LMRA and LARA: stop now, drop the current move (it fails with the reason).

    LMRA brakes fully and then follows no velocity command until :class:`ResumeMotion` or a new
    :class:`MoveTo` (a deliberate command); LARA holds the arm where it is. Answered with itself.
    """

    kind: Literal["ProtectiveStop"] = "ProtectiveStop"
    reason: str = Field(default="", max_length=500)


class ResumeMotion(Content):
    """To LMRA: follow velocity commands again after a :class:`ProtectiveStop`."""

    kind: Literal["ResumeMotion"] = "ResumeMotion"


MAX_TRAJECTORY_POINTS = 5000  # of a MoveArm: 100 s at 50 points a second


class TrajectoryPoint(BaseModel):
    """Joint angles q [rad] at t [s] from a trajectory's start."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    t: float = Field(ge=0)
    q: list[float] = Field(max_length=64)


class MoveArm(Content):
    """M5, HARA to LARA: move the arm to joint angles q [rad].

    With a ``trajectory`` (time-stamped waypoints, the first where the arm is, the last q) the
    arm follows it, all joints together; without one, each servo goes to q at its own speed.
    """

    kind: Literal["MoveArm"] = "MoveArm"
    q: list[float]
    tolerance: float = Field(default=0.005, gt=0, description="[rad] per joint")
    trajectory: list[TrajectoryPoint] = Field(
        default_factory=list, max_length=MAX_TRAJECTORY_POINTS
    )


class ArmInPosition(Content):
    """M6, LARA to HARA: the arm is at q [rad] within tolerance."""

    kind: Literal["ArmInPosition"] = "ArmInPosition"
    q: list[float]
    error: float  # [rad] largest joint error
    tracking_error: float = 0.0  # [rad] largest joint error along a trajectory, as it was followed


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


class StartPerson(Content):
    """To the simulator: start the scripted person's profile now (answered with the time)."""

    kind: Literal["StartPerson"] = "StartPerson"


class PersonStarted(Content):
    """The simulator's answer: the profile started at ``stamp`` [ns] and lasts ``duration``."""

    kind: Literal["PersonStarted"] = "PersonStarted"
    stamp: int
    duration: float  # [s]
    releases: list[float] = Field(default_factory=list)  # [s] after the start


FIG6 = {
    "GraspObject": "M1",
    "MoveBase": "M2",
    "MoveTo": "M3",
    "PositionReached": "M4",
    "MoveArm": "M5",
    "OpenGripper": "M5",
    "ArmInPosition": "M6",
    "GripperOpened": "M6",
    "CloseGripper": "M7",
    "GripperClosed": "M8",
    "ObjectGrasped": "M9",
}  # content kind -> its arrow in Fig. 6
ASIDES = (".look", ".travel")  # HARA's dialogues beside Fig. 6 (conversation id + suffix)
TASK_ARROWS = {
    "PlaceObject": "P1",
    "ObjectPlaced": "P2",
    "StowArm": "S1",
    "ArmStowed": "S2",
    "DriveTo": "D1",
}  # a task's own requests and answers, labelled as Fig. 6's are (the rest reuse M2-M8)


__all__ = [
    "ASIDES",
    "ArmStowed",
    "DriveTo",
    "GotoStep",
    "HeldBox",
    "MAX_STEPS",
    "ObjectPlaced",
    "PickStep",
    "PlaceObject",
    "PlaceStep",
    "StowArm",
    "TASK_ARROWS",
    "TaskMission",
    "TaskStep",
    "AbortMission",
    "ArmInPosition",
    "CancelMove",
    "CloseGripper",
    "FIG6",
    "GraspMission",
    "GraspObject",
    "GripperClosed",
    "GripperOpened",
    "LocateObject",
    "MissionAccomplished",
    "MissionImpossible",
    "MoveArm",
    "MoveBase",
    "MoveTo",
    "ObjectGrasped",
    "ObjectLocated",
    "OpenGripper",
    "PersonStarted",
    "Pose3D",
    "PositionReached",
    "ProtectiveStop",
    "ResumeMotion",
    "StartPerson",
]
