"""Mission files: their schema, loading, and the swarm that runs them.

A mission file (YAML, :class:`MissionFile`) names the robot file, the world (floor obstacles,
objects), the initial state (base pose, arm joints or an arm pose solved by IK), the task (a
grasp, or the collaborative mode with a scripted person) and its timing. :func:`load_mission`
validates it (errors name the file, the line and the field); :func:`swarm_for` turns it into a
swarm spec. :mod:`agents.mission_run` runs it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from agents.robot.protocol import GraspMission, Pose3D
from agents.robot.world import EulerSpec, WorldSpec
from agents.runtime.swarm import SwarmSpec
from agents.virtual.person import Segment
from kinematics import MDHArm, euler_to_matrix
from kinematics.config import (
    ANGLE_SCALE,
    LENGTH_SCALE,
    AngleUnit,
    HRIConfig,
    LengthUnit,
    MobileManipulatorConfig,
    SEADeltaAMRConfig,
    field_error,
    load_robot,
    load_yaml,
)
from kinematics.errors import ConfigError
from kinematics.frames import homogeneous, matrix_to_quaternion, quaternion_to_matrix

EXIT_CODES = {
    "accomplished": 0,
    "idle": 0,
    "bad_input": 2,
    "impossible": 3,
    "failed": 4,
    "aborted": 4,
}


class _Schema(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class PoseSpec(_Schema):
    """A pose: position (in ``length_unit``) and an orientation with its sequence named."""

    position: tuple[float, float, float]
    length_unit: LengthUnit = "m"
    euler: EulerSpec | None = None
    quaternion: tuple[float, float, float, float] | None = None  # (x, y, z, w)

    @model_validator(mode="after")
    def _one_orientation(self) -> PoseSpec:
        if self.euler is not None and self.quaternion is not None:
            raise ValueError("give euler or quaternion, not both")
        return self

    def matrix(self) -> np.ndarray:
        """(4, 4) in SI units."""
        position = np.asarray(self.position) * LENGTH_SCALE[self.length_unit]
        if self.quaternion is not None:
            return homogeneous(quaternion_to_matrix(self.quaternion), position)
        euler = self.euler or EulerSpec()
        return homogeneous(euler_to_matrix(euler.seq, euler.deg, degrees=True), position)


class BaseStart(_Schema):
    """The base's initial pose in the world."""

    x: float = 0.0  # [m]
    y: float = 0.0  # [m]
    theta: float = 0.0
    angle_unit: AngleUnit = "deg"

    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) [m, m, rad]."""
        return (self.x, self.y, self.theta * ANGLE_SCALE[self.angle_unit])


class ArmStart(_Schema):
    """The arm's initial state: joint angles, or an end-effector pose in the arm frame R_M."""

    q: list[float] | None = None
    angle_unit: AngleUnit = "deg"
    pose: PoseSpec | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> ArmStart:
        if (self.q is None) == (self.pose is None):
            raise ValueError("give exactly one of q (joint angles) or pose (in the arm frame)")
        return self


class Start(_Schema):
    """The initial state."""

    base: BaseStart = BaseStart()
    arm: ArmStart | None = None  # default: all joints at zero (clipped to the limits)


class GraspTask(_Schema):
    """Grasp ``object`` with the end effector at ``target`` (world frame).

    ``search``: the target's position is a guess, the camera must find the object.
    """

    type: Literal["grasp"]
    object: str
    target: PoseSpec
    search: bool = False


class CollaborateTask(_Schema):
    """Collaborative mode (Sutthi et al.): a scripted person pushes the SEA delta's handle.

    ``hri`` overrides the robot file's ``hri`` section (strategy, gains, limits); ``settle``
    [s] is the time after the profile for the base to come to rest.
    """

    type: Literal["collaborate"]
    person: list[Segment] = Field(min_length=1)
    hri: dict[str, Any] = Field(default_factory=dict)
    settle: float = Field(default=3.0, ge=0, description="[s]")


class MissionFile(_Schema):
    """A mission file: robot, world, initial state, task, timing."""

    name: str
    description: str = ""
    robot: Path = Field(description="robot file, relative to the mission file")
    world: WorldSpec = WorldSpec()
    start: Start = Start()
    mission: Annotated[GraspTask | CollaborateTask, Field(discriminator="type")]
    speed: float = Field(default=5.0, ge=0, description="x real time (0: as fast as it can)")
    timeout: float = Field(default=600.0, gt=0, description="[s] on the robot's clock")
    agents: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="settings per agent, over the defaults"
    )


@dataclass(frozen=True)
class Mission:
    """A validated mission file, resolved: paths absolute, angles in radians."""

    file: MissionFile
    path: Path
    robot_path: Path
    robot_name: str
    arm_start: list[float] | None = None  # [rad]
    target: np.ndarray | None = None  # worldMee (4, 4) of a grasp
    object_size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    object_quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    hri: HRIConfig | None = None  # a collaborative mission's, resolved

    @property
    def collaborative(self) -> bool:
        """A collaborative-mode mission (no grasp)."""
        return isinstance(self.file.mission, CollaborateTask)

    def grasp(self) -> GraspMission:
        """The request for SA."""
        assert isinstance(self.file.mission, GraspTask) and self.target is not None
        return GraspMission(
            object=self.file.mission.object,
            target=Pose3D.from_matrix(self.target),
            size=self.object_size,
            object_quaternion=self.object_quaternion,
            search=self.file.mission.search,
        )


def load_mission(path: str | Path) -> Mission:
    """Read, validate and resolve a mission file.

    Raises:
        ConfigError: naming the file, the line and the field.
    """
    path = Path(path)
    spec = load_yaml(path, MissionFile)
    robot_path = (path.parent / spec.robot).resolve()
    if not robot_path.is_file():
        raise field_error(path, ("robot",), f"no robot file at {robot_path}")
    config = load_robot(robot_path)
    task = spec.mission
    if isinstance(task, CollaborateTask):
        if not isinstance(config, SEADeltaAMRConfig):
            raise field_error(path, ("robot",), "a collaborative mission needs the SEA delta AMR")
        try:
            hri = HRIConfig.model_validate({**config.hri.model_dump(), **task.hri})
        except ValidationError as exc:
            first = exc.errors(include_url=False)[0]
            where = ("mission", "hri", *first["loc"])
            raise field_error(path, where, first["msg"]) from None
        return Mission(spec, path, robot_path, config.name, hri=hri)
    if not isinstance(config, MobileManipulatorConfig):
        raise field_error(path, ("robot",), "a grasp mission needs an arm on a base")
    names = [o.name for o in spec.world.objects]
    if task.object not in names:
        raise field_error(
            path, ("mission", "object"), f"no object {task.object!r} in world.objects {names}"
        )
    obj = spec.world.objects[names.index(task.object)]
    arm_start = None
    if spec.start.arm is not None:
        arm = MDHArm.from_schema(config)
        if spec.start.arm.q is not None:
            q = np.asarray(spec.start.arm.q) * ANGLE_SCALE[spec.start.arm.angle_unit]
            if len(q) != arm.nq:
                raise field_error(
                    path, ("start", "arm", "q"), f"needs {arm.nq} joint angles, got {len(q)}"
                )
        else:
            assert spec.start.arm.pose is not None
            result = arm.ik(spec.start.arm.pose.matrix())
            if not result.success:
                raise field_error(
                    path,
                    ("start", "arm", "pose"),
                    f"the arm cannot reach this pose (IK residual {result.position_error:.3g} m)",
                )
            q = result.q
        try:
            arm.check_limits(q)
        except ValueError as exc:
            raise field_error(path, ("start", "arm"), str(exc)) from None
        arm_start = [float(v) for v in q]
    object_quaternion = tuple(matrix_to_quaternion(obj.pose()[:3, :3]).tolist())
    return Mission(
        spec,
        path,
        robot_path,
        config.name,
        arm_start,
        task.target.matrix(),
        obj.size,
        object_quaternion,
    )


def swarm_for(mission: Mission, speed: float | None = None, profile: str = "local") -> SwarmSpec:
    """The swarm of a mission: the simulator and the six agents on the robot's clock."""
    spec = mission.file
    robot = str(mission.robot_path)
    obstacles = [o.model_dump() for o in spec.world.obstacles]
    start = spec.start.base.pose()
    defaults: dict[str, tuple[str, dict[str, Any]]] = {
        "sim": (
            "sim",
            {
                "robot_config": robot,
                "world": spec.world.model_dump(),
                "start": start,
                "arm_start": mission.arm_start,
                "speed": spec.speed if speed is None else speed,
                "command_timeout": 0.2,
            },
        ),
        "lmra": ("lmra", {"robot_config": robot, "start": start}),
        "lara": ("lara", {"robot_config": robot}),
        "hmra": ("hmra", {"robot_config": robot, "obstacles": obstacles}),
        "hara": ("hara", {"robot_config": robot}),
        "vsa": ("vsa", {"robot_config": robot}),
        "sa": ("sa", {"robot_config": robot, "obstacles": obstacles}),
    }
    if mission.hri is not None:  # collaborative: the simulator, LMRA, LARA and the person
        assert isinstance(spec.mission, CollaborateTask)
        hri = mission.hri
        sim = defaults["sim"][1]
        sim.update(
            person=[segment.model_dump() for segment in spec.mission.person],
            rates={"truth": hri.rate},
        )
        del sim["arm_start"]
        defaults = {
            "sim": defaults["sim"],
            "lmra": (
                "lmra",
                {
                    "robot_config": robot,
                    "start": start,
                    "control_rate": hri.rate,  # the loop's twists reach the wheels at once
                    "max_speed": hri.max_speed,
                    "max_turn": hri.max_angular_speed,
                    "max_acceleration": hri.max_acceleration,
                    "max_angular_acceleration": 2.0 * hri.max_angular_speed,
                },
            ),
            "lara": ("lara", {"robot_config": robot, "hri": spec.mission.hri}),
        }
    unknown = sorted(set(spec.agents) - set(defaults))
    if unknown:
        raise field_error(
            mission.path, ("agents", unknown[0]), f"no such agent; known: {sorted(defaults)}"
        )
    agents = [
        {"name": name, "kind": kind, "settings": {**settings, **spec.agents.get(name, {})}}
        for name, (kind, settings) in defaults.items()
    ]
    try:
        return SwarmSpec.model_validate(
            {"robot": mission.robot_name, "profile": profile, "clock": "sim", "agents": agents}
        )
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        index = first["loc"][1] if len(first["loc"]) > 1 else 0
        name = agents[int(index)]["name"] if isinstance(index, int) else "?"
        raise field_error(
            mission.path, ("agents", str(name)), first["msg"].removeprefix("Value error, ")
        ) from None


__all__ = [
    "EXIT_CODES",
    "CollaborateTask",
    "ConfigError",
    "GraspTask",
    "Mission",
    "MissionFile",
    "load_mission",
    "swarm_for",
]
