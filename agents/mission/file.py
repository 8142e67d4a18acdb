"""Mission files: their schema, and loading one into a resolved :class:`Mission`.

A mission file (YAML, :class:`MissionFile`) names the robot file, the world (floor obstacles,
objects), the initial state (base pose, arm joints or an arm pose solved by IK), the task (a
grasp, or the collaborative mode with a scripted person) and its timing. :func:`load_mission`
validates it (errors name the file, the line and the field); :func:`find_mission` takes a path
or the name of a shipped mission. :mod:`agents.mission.swarm` turns one into a swarm spec and
:mod:`agents.mission.run` runs it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from agents import shipped
from agents.control.collision_model import travel_problem
from agents.errors import FileError, InvalidValueError, MissionFileError, UnknownNameError
from agents.robot.protocol import (
    GotoStep,
    GraspMission,
    PickStep,
    PlaceStep,
    Pose3D,
    TaskMission,
    TaskStep,
)
from agents.robot.world import EulerSpec, WorldSpec
from agents.virtual.person import Segment
from kinematics import JointLimitError, MDHArm, euler_to_matrix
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

NAME_PATTERN = r"^[a-z0-9_-]{1,64}$"  # a mission's name: a file name, never a path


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
            raise InvalidValueError("give euler or quaternion, not both")
        return self

    @property
    def oriented(self) -> bool:
        """An orientation is given (else a grasp's is the robot's to choose)."""
        return self.euler is not None or self.quaternion is not None

    def matrix(self) -> np.ndarray:
        """(4, 4) in SI units (no orientation given: the identity)."""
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
            raise InvalidValueError(
                "give exactly one of q (joint angles) or pose (in the arm frame)"
            )
        return self


class Start(_Schema):
    """The initial state."""

    base: BaseStart = BaseStart()
    arm: ArmStart | None = None  # default: all joints at zero (clipped to the limits)


class GraspTask(_Schema):
    """Grasp ``object`` with the end effector at ``target`` (world frame).

    ``target`` without an orientation, or no target at all (the object's centre): the robot
    chooses the grasp. ``search``: the target's position is a guess, the camera must find
    the object.
    """

    type: Literal["grasp"]
    object: str
    target: PoseSpec | None = None
    search: bool = False


class PlaceTarget(_Schema):
    """Where to put the held object: ``on`` a named top, or at an exact ``position``.

    ``on``: the robot chooses where on that top. ``position``: the object's centre (in
    ``length_unit``), its bottom on a top; without ``euler`` its turn about the vertical is the
    robot's to choose.
    """

    on: str | None = Field(default=None, min_length=1, max_length=64)
    position: tuple[float, float, float] | None = None
    length_unit: LengthUnit = "m"
    euler: EulerSpec | None = None

    @model_validator(mode="after")
    def _on_or_position(self) -> PlaceTarget:
        if (self.on is None) == (self.position is None):
            raise InvalidValueError("give exactly one of on (a named top) or position")
        if self.euler is not None and self.position is None:
            raise InvalidValueError("euler goes with position, not with on")
        return self

    def matrix(self, rotation: np.ndarray) -> np.ndarray:
        """worldMobject (4, 4) in SI units, at ``rotation`` (3, 3) if no euler is given."""
        assert self.position is not None
        position = np.asarray(self.position) * LENGTH_SCALE[self.length_unit]
        if self.euler is not None:
            rotation = euler_to_matrix(self.euler.seq, self.euler.deg, degrees=True)
        return homogeneous(rotation, position)


class PickTask(_Schema):
    """A step of a sequence: grasp ``object`` and hold it.

    ``target``: the end effector's pose at the grasp, with its orientation; none: the robot
    chooses the grasp of the object where it is.
    """

    type: Literal["pick"]
    object: str
    target: PoseSpec | None = None
    search: bool = False


class PlaceTask(PlaceTarget):
    """Put down what the hand holds (after a pick)."""

    type: Literal["place"]


class PickPlaceTask(_Schema):
    """Grasp ``object`` (as :class:`PickTask`) and put it down at ``place``."""

    type: Literal["pick_place"]
    object: str
    target: PoseSpec | None = None
    search: bool = False
    place: PlaceTarget


class GotoTask(_Schema):
    """Drive the base to a pose (the arm folded, what it holds kept)."""

    type: Literal["goto"]
    x: float  # [m]
    y: float  # [m]
    theta: float = 0.0
    angle_unit: AngleUnit = "deg"


StepSpec = Annotated[PickTask | PlaceTask | PickPlaceTask | GotoTask, Field(discriminator="type")]


class SequenceTask(_Schema):
    """Steps done in order; SA checks them all before anything moves."""

    type: Literal["sequence"]
    steps: list[StepSpec] = Field(min_length=1, max_length=50)


class SequenceFile(_Schema):
    """A file of steps alone (the REPL's ``run FILE``), done in the running swarm's world."""

    description: str = Field(default="", max_length=2000)
    steps: list[StepSpec] = Field(min_length=1, max_length=50)


def task_of(steps: list[StepSpec]) -> TaskMission:
    """Steps as SA takes them, unchecked: the running swarm's SA checks them in its world.

    A pick_place is a pick and a place; an exact place without ``euler`` keeps the object's
    orientation and leaves its turn to the robot.
    """
    out: list[TaskStep] = []
    for step in steps:
        if isinstance(step, PickTask | PickPlaceTask):
            pose = None if step.target is None else Pose3D.from_matrix(step.target.matrix())
            out.append(PickStep(object=step.object, target=pose, search=step.search))
        place = step.place if isinstance(step, PickPlaceTask) else step
        if isinstance(place, PlaceTarget):
            if place.on is not None:
                out.append(PlaceStep(on=place.on))
            else:
                pose = Pose3D.from_matrix(place.matrix(np.eye(3)))
                out.append(PlaceStep(pose=pose, turn=place.euler is None))
        if isinstance(step, GotoTask):
            theta = step.theta * ANGLE_SCALE[step.angle_unit]
            out.append(GotoStep(x=step.x, y=step.y, theta=theta))
    return TaskMission(steps=out)


def load_sequence(path: str | Path) -> TaskMission:
    """A sequence file's steps, or a task mission file's (its steps only).

    Raises:
        MissionFileError: naming the file, the line and the field.
    """
    path = Path(path)
    try:
        keys = set(load_yaml(path, _TopKeys).model_extra or {})
        if "mission" not in keys:
            return task_of(load_yaml(path, SequenceFile).steps)
        task = load_yaml(path, MissionFile).mission
    except ConfigError as exc:
        raise MissionFileError.from_config(exc) from None
    if isinstance(task, SequenceTask):
        return task_of(task.steps)
    if isinstance(task, PickPlaceTask | PlaceTask | GotoTask):
        return task_of([task])
    raise mission_file_error(path, ("mission", "type"), f"a {task.type} mission has no steps")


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

    name: str = Field(
        pattern=NAME_PATTERN,
        description="[a-z0-9_-], at most 64: names the run directory and the log under runs/",
    )
    description: str = Field(default="", max_length=2000)
    robot: Path = Field(description="robot file, relative to the mission file")
    world: WorldSpec = WorldSpec()
    start: Start = Start()
    mission: Annotated[
        GraspTask | CollaborateTask | PickPlaceTask | PlaceTask | GotoTask | SequenceTask,
        Field(discriminator="type"),
    ]
    speed: float = Field(default=5.0, ge=0, description="x real time (0: as fast as it can)")
    timeout: float = Field(default=600.0, gt=0, description="[s] on the robot's clock")
    agents: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="settings per agent, over the defaults"
    )


class _TopKeys(BaseModel):
    """A file's top-level keys, whatever they hold (which schema reads it)."""

    model_config = ConfigDict(extra="allow")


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
    choose: bool = False  # the grasp's orientation is the robot's to choose
    task: TaskMission | None = None  # a pick_place, goto or sequence mission's, resolved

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
            choose=self.choose,
        )


class _TaskResolver:
    """Turns a mission's steps into a :class:`TaskMission`, checking what a file can show.

    It follows what the hand holds (a place needs a pick before it, a pick an empty hand)
    and where the objects stand: an exact place must rest on a top and enter no solid, with
    the objects placed by the steps before it where they put them (an object put ``on`` a
    top leaves the checks: where on it is the robot's choice).
    """

    def __init__(self, path: Path, world: WorldSpec) -> None:
        self.path, self.world = path, world
        self.names = [o.name for o in world.objects]
        self.holding: str | None = None
        self.steps: list[TaskStep] = []

    def error(self, loc: tuple[int | str, ...], problem: str) -> MissionFileError:
        return mission_file_error(self.path, loc, problem)

    def pick(
        self, loc: tuple[int | str, ...], object_name: str, target: PoseSpec | None, search: bool
    ) -> None:
        if object_name not in self.names:
            raise self.error(
                (*loc, "object"), f"no object {object_name!r} in world.objects {self.names}"
            )
        if self.holding is not None:
            raise self.error(
                (*loc, "object"), f"the hand holds {self.holding} here: place it before a pick"
            )
        if target is not None and not target.oriented:
            raise self.error(
                (*loc, "target"),
                "give the grasp's orientation (euler or quaternion), or no target: the robot "
                "then chooses the grasp",
            )
        pose = None if target is None else Pose3D.from_matrix(target.matrix())
        self.steps.append(PickStep(object=object_name, target=pose, search=search))
        self.holding = object_name

    def place(self, loc: tuple[int | str, ...], place: PlaceTarget) -> None:
        if self.holding is None:
            raise self.error(
                loc,
                "the hand holds nothing here: a place comes after a pick (in a sequence, or "
                "after the REPL's pick)",
            )
        name = self.holding
        index = self.world.index_of(name)
        if place.on is not None:
            tops = self.world.obstacle_names()
            if place.on not in tops:
                raise self.error((*loc, "on"), f"no obstacle named {place.on!r}; named: {tops}")
            self.steps.append(PlaceStep(on=place.on))
            if index is not None:  # where on the top is the robot's: out of later checks
                self.world = self.world.model_copy(
                    update={"objects": [o for o in self.world.objects if o.name != name]}
                )
        else:
            spec = (
                next(o for o in self.world.objects if o.name == name) if index is not None else None
            )
            size = spec.size if spec is not None else (0.0, 0.0, 0.0)
            rotation = spec.pose()[:3, :3] if spec is not None else np.eye(3)
            pose = place.matrix(rotation)
            if spec is not None:
                problem = self.world.pose_problem(name, size, pose)
                if problem is not None:
                    raise self.error((*loc, "position"), problem)
                self.world = self.world.moved(name, pose)
            self.steps.append(PlaceStep(pose=Pose3D.from_matrix(pose), turn=place.euler is None))
        self.holding = None

    def goto(self, goto: GotoTask) -> None:
        theta = goto.theta * ANGLE_SCALE[goto.angle_unit]
        self.steps.append(GotoStep(x=goto.x, y=goto.y, theta=theta))

    def add(
        self, loc: tuple[int | str, ...], step: PickTask | PlaceTask | PickPlaceTask | GotoTask
    ) -> None:
        if isinstance(step, PickTask | PickPlaceTask):
            self.pick(loc, step.object, step.target, step.search)
        if isinstance(step, PickPlaceTask):
            self.place((*loc, "place"), step.place)
        elif isinstance(step, PlaceTask):
            self.place(loc, step)
        elif isinstance(step, GotoTask):
            self.goto(step)


def _resolve_task(path: Path, spec: MissionFile) -> TaskMission:
    """The mission's steps as SA takes them (raises MissionFileError naming the field)."""
    resolver = _TaskResolver(path, spec.world)
    task = spec.mission
    if isinstance(task, SequenceTask):
        for i, step in enumerate(task.steps):
            resolver.add(("mission", "steps", i), step)
    else:
        assert isinstance(task, PickPlaceTask | PlaceTask | GotoTask)
        resolver.add(("mission",), task)
    return TaskMission(steps=resolver.steps)


def mission_file_error(path: Path, loc: tuple[int | str, ...], problem: str) -> MissionFileError:
    """A MissionFileError for the entry at ``loc`` of ``path`` (its line looked up)."""
    return MissionFileError.from_config(field_error(path, loc, problem))


def find_mission(name_or_path: str | Path) -> Path:
    """A mission file: a path that exists, else the shipped mission of that name.

    Raises:
        MissionFileError: neither a file nor a shipped mission (the message lists those).
    """
    path = Path(name_or_path)
    if path.is_file() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return path  # a path: load_mission names it if it cannot be read
    try:
        return shipped.mission(str(name_or_path))
    except UnknownNameError as exc:
        raise MissionFileError(str(path), None, None, f"no such file, and {exc}") from None


def check_robot(path: Path) -> MobileManipulatorConfig | SEADeltaAMRConfig:
    """Read and validate a robot file, its arm's travel pose too.

    Raises:
        FileError: naming the file, the line and the field.
    """
    try:
        config = load_robot(path)
    except ConfigError as exc:
        raise FileError.from_config(exc) from None
    if isinstance(config, MobileManipulatorConfig):
        problem = travel_problem(config, MDHArm.from_schema(config))
        if problem is not None:
            raise FileError.from_config(field_error(path, ("arm", "travel", "values"), problem))
    return config


def _arm_start(
    path: Path, spec: MissionFile, config: MobileManipulatorConfig
) -> list[float] | None:
    """The arm's initial joints [rad] (None: the default), checked against the limits."""
    if spec.start.arm is None:
        return None
    arm = MDHArm.from_schema(config)
    if spec.start.arm.q is not None:
        q = np.asarray(spec.start.arm.q) * ANGLE_SCALE[spec.start.arm.angle_unit]
        if len(q) != arm.nq:
            raise mission_file_error(
                path, ("start", "arm", "q"), f"needs {arm.nq} joint angles, got {len(q)}"
            )
    else:
        assert spec.start.arm.pose is not None
        result = arm.ik(spec.start.arm.pose.matrix())
        if not result.success:
            raise mission_file_error(
                path,
                ("start", "arm", "pose"),
                f"the arm cannot reach this pose (IK residual {result.position_error:.3g} m)",
            )
        q = result.q
    try:
        arm.check_limits(q)
    except JointLimitError as exc:
        raise mission_file_error(path, ("start", "arm"), str(exc)) from None
    return [float(v) for v in q]


def load_mission(path: str | Path) -> Mission:
    """Read, validate and resolve a mission file.

    Raises:
        MissionFileError: naming the file, the line and the field.
        FileError: the robot file it names is invalid (naming that file's line and field).
    """
    path = Path(path)
    try:
        spec = load_yaml(path, MissionFile)
    except ConfigError as exc:
        raise MissionFileError.from_config(exc) from None
    for index, problem in spec.world.object_problems():
        raise mission_file_error(path, ("world", "objects", index, "position"), problem)
    robot_path = (path.parent / spec.robot).resolve()
    if not robot_path.is_file():
        raise mission_file_error(path, ("robot",), f"no robot file at {robot_path}")
    config = check_robot(robot_path)
    task = spec.mission
    if isinstance(task, CollaborateTask):
        if not isinstance(config, SEADeltaAMRConfig):
            raise mission_file_error(
                path, ("robot",), "a collaborative mission needs the SEA delta AMR"
            )
        try:
            hri = HRIConfig.model_validate({**config.hri.model_dump(), **task.hri})
        except ValidationError as exc:
            first = exc.errors(include_url=False)[0]
            where = ("mission", "hri", *first["loc"])
            raise mission_file_error(path, where, first["msg"]) from None
        return Mission(spec, path, robot_path, config.name, hri=hri)
    if not isinstance(config, MobileManipulatorConfig):
        raise mission_file_error(path, ("robot",), f"a {task.type} mission needs an arm on a base")
    arm_start = _arm_start(path, spec, config)
    if not isinstance(task, GraspTask):
        return Mission(
            spec, path, robot_path, config.name, arm_start, task=_resolve_task(path, spec)
        )
    names = [o.name for o in spec.world.objects]
    if task.object not in names:
        raise mission_file_error(
            path, ("mission", "object"), f"no object {task.object!r} in world.objects {names}"
        )
    obj = spec.world.objects[names.index(task.object)]
    object_quaternion = tuple(matrix_to_quaternion(obj.pose()[:3, :3]).tolist())
    if task.target is None:  # the object's centre, the grasp the robot's to choose
        target, choose = obj.pose(), True
    else:
        target, choose = task.target.matrix(), not task.target.oriented
    return Mission(
        spec,
        path,
        robot_path,
        config.name,
        arm_start,
        target,
        obj.size,
        object_quaternion,
        choose=choose,
    )


__all__ = [
    "ArmStart",
    "BaseStart",
    "CollaborateTask",
    "GotoTask",
    "GraspTask",
    "PickPlaceTask",
    "PickTask",
    "PlaceTarget",
    "PlaceTask",
    "SequenceFile",
    "SequenceTask",
    "Mission",
    "MissionFile",
    "PoseSpec",
    "Start",
    "find_mission",
    "load_mission",
    "load_sequence",
    "task_of",
]
