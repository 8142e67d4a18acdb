"""What a person sees of a mobman robot in Foxglove: its messages as Foxglove's own.

:class:`RobotView` is the translator (:class:`agents.logs.foxglove.Translator`) of a robot's
keys, shared by the recorder (Foxglove channels in every log) and the live view
(``mobman view``). It validates each input with the stream's own model, like any receiver, and
gives:

- ``/tf``: world -> base -> arm_base -> link1..n -> ee -> camera (laser on the base; on the
  collaborative robot base -> delta -> handle);
- ``/scene`` (SceneUpdate): obstacles (prisms), objects (boxes in their colours; a held object
  rides with the gripper), the base, one primitive per arm link, the fingers at their opening,
  the New Position, and on the collaborative robot the person's force and the commanded twist as
  arrows at the handle;
- ``/map`` (Grid), ``/path`` (PosesInFrame), ``/laser`` and ``/sonar`` (LaserScan), ``/camera``
  (CompressedImage, the PNG as it came) and ``/camera_info`` (CameraCalibration), ``/joints``
  (JointStates), ``/odom`` and ``/truth`` (PoseInFrame), ``/mission`` (Log: each Fig. 6
  message and each activity line).

What is not on the bus (the robot's geometry, the world) comes from a :class:`SceneDescription`:
the swarm file's, or a log's metadata. Camera and scene go out at most every
:data:`MIN_PERIOD` [ns] of robot time; the whole scene again every :data:`SCENE_PERIOD`, for
a viewer that joins late (in robot time, or in the wall time a live view gives).
"""

from __future__ import annotations

import base64
import math
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import mapbox_earcut
import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    CameraCalibration,
    CompressedImage,
    CubePrimitive,
    CylinderPrimitive,
    Grid,
    JointStates,
    LaserScan,
    Log,
    LogLevel,
    PackedElementField,
    PackedElementFieldNumericType,
    PoseInFrame,
    PosesInFrame,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    TriangleListPrimitive,
    Vector2,
    Vector3,
)
from foxglove.messages import JointState as FoxgloveJoint
from pydantic import BaseModel, ConfigDict, ValidationError

from agents.control.collision_model import shape_placements
from agents.errors import LogError
from agents.logs.foxglove import (
    FoxgloveMessage,
    color,
    frame_transform,
    planar_pose,
    point3,
    pose,
    timestamp,
)
from agents.robot.protocol import FIG6
from agents.robot.sensors import RangeSensors
from agents.robot.streams import (
    CameraImage,
    GripperState,
    GroundTruth,
    HRIState,
    JointState,
    MapState,
    OdometryReading,
    PathPlan,
    RangeScan,
)
from agents.robot.world import CircleSpec, ObjectSpec, WorldSpec, extent_points
from agents.runtime import Envelope, Heartbeat, SwarmSpec
from kinematics import MDHArm, Pose2D
from kinematics.config import (
    LENGTH_SCALE,
    MobileManipulatorConfig,
    SEADeltaAMRConfig,
    load_robot,
)
from kinematics.frames import matrix_to_quaternion, quaternion_to_matrix

from .file import GraspTask, Mission

MIN_PERIOD = 100_000_000  # [ns] camera and scene updates: at most 10 Hz of robot time
SCENE_PERIOD = 1_000_000_000  # [ns] the whole scene again (a viewer that joins late sees it)
POSE_PERIOD = 50_000_000  # [ns] /odom and /truth: 20 Hz
FRAME_PERIOD = 20_000_000  # [ns] the moving frames (base, arm) and /joints: 50 Hz
OBSTACLE_HEIGHT = 0.8  # [m] prisms of the floor obstacles (a mission gives none)
MAX_GRID_SIDE = 1000  # cells: a map wider is drawn with larger cells
FORCE_SCALE = 0.005  # [m/N] of the force arrow (100 N: 0.5 m)
TWIST_SCALE = 1.0  # [m per m/s] of the twist arrow
METADATA = "mobman.scene"  # the log's metadata record with the scene description

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class SceneDescription(BaseModel):
    """What a view needs that is not on the bus: the robot's name and geometry, its world."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    robot: str
    config: MobileManipulatorConfig | SEADeltaAMRConfig
    world: WorldSpec = WorldSpec()
    grasps: dict[str, tuple[float, float, float, float]] = {}  # object -> gripper quaternion

    def grasp_rotation(self, name: str) -> np.ndarray:
        """The gripper's orientation (3, 3) for grasping ``name``: the mission's, else none."""
        q = self.grasps.get(name)
        return np.eye(3) if q is None else quaternion_to_matrix(q)

    def write(self, path: Path) -> Path:
        """Into a file (the launcher's ``runs/<run>/scene.json``)."""
        path.write_text(self.model_dump_json(indent=1), encoding="utf-8")
        return path

    @classmethod
    def of_swarm(cls, spec: SwarmSpec) -> SceneDescription:
        """From a swarm file: the robot file of its agents, the simulator's world if any.

        Raises:
            ConfigError: the robot file named there is missing or invalid.
            LogError: no agent names a robot file.
        """
        settings = [a.settings for a in spec.agents]
        robot_file = next((s["robot_config"] for s in settings if "robot_config" in s), None)
        if robot_file is None:
            raise LogError(f"no agent of swarm {spec.robot!r} names a robot file (robot_config)")
        world = next((s["world"] for s in settings if "world" in s), None)
        if world is None:  # no simulator: the known obstacles a planner was given
            obstacles: list[Any] = next((s["obstacles"] for s in settings if "obstacles" in s), [])
            world = {"obstacles": obstacles}
        return cls(
            robot=spec.robot, config=load_robot(robot_file), world=WorldSpec.model_validate(world)
        )

    @classmethod
    def of_mission(cls, mission: Mission, spec: SwarmSpec) -> SceneDescription:
        """From a mission and its swarm: with the mission's grasp of its object."""
        scene = cls.of_swarm(spec)
        task = mission.file.mission
        if isinstance(task, GraspTask) and mission.target is not None:
            x, y, z, w = (float(v) for v in matrix_to_quaternion(mission.target[:3, :3]))
            scene = scene.model_copy(update={"grasps": {task.object: (x, y, z, w)}})
        return scene

    def metadata(self) -> dict[str, dict[str, str]]:
        """As a log's metadata record."""
        return {METADATA: {"scene": self.model_dump_json()}}

    @classmethod
    def from_metadata(cls, metadata: dict[str, dict[str, str]], source: str) -> SceneDescription:
        """From a log's metadata (``source`` names the log in errors).

        Raises:
            LogError: the log has no scene, or an invalid one.
        """
        record = metadata.get(METADATA, {}).get("scene")
        if record is None:
            raise LogError(f"{source}: the log describes no scene (recorded before mobman 0.16?)")
        try:
            return cls.model_validate_json(record)
        except ValidationError as exc:
            raise LogError(
                f"{source}: the log's scene is invalid: {exc.errors()[0]['msg']}"
            ) from None


def load_scene(path: Path) -> SceneDescription:
    """A scene file (:meth:`SceneDescription.write`).

    Raises:
        LogError: it cannot be read or is invalid.
    """
    try:
        return SceneDescription.model_validate_json(path.read_bytes())
    except OSError as exc:
        raise LogError(f"{path}: cannot read the scene: {exc.strerror or exc}") from None
    except ValidationError as exc:
        raise LogError(f"{path}: not a scene: {exc.errors()[0]['msg']}") from None


def _prism(
    vertices: list[tuple[float, float]], top: float, bottom: float = 0.0
) -> list[tuple[float, float, float]]:
    """Triangles (as a flat list of corners) of a polygon extruded from ``bottom`` to ``top``."""
    ring = np.asarray(vertices, dtype=np.float64)
    faces = mapbox_earcut.triangulate_float64(ring, np.array([len(ring)], dtype=np.uint32))
    corners: list[tuple[float, float, float]] = []
    for z in (bottom, top):
        corners += [(float(ring[i, 0]), float(ring[i, 1]), z) for i in faces]
    for i in range(len(ring)):
        (x0, y0), (x1, y1) = ring[i], ring[(i + 1) % len(ring)]
        a, b, c, d = (x0, y0, bottom), (x1, y1, bottom), (x1, y1, top), (x0, y0, top)
        corners += [a, b, c, a, c, d]
    return corners


def _arrow(vector: np.ndarray, scale: float, rgb: tuple[int, int, int]) -> ArrowPrimitive | None:
    """An arrow from the frame's origin along ``vector`` (x, y) scaled [m per unit]."""
    length = float(np.hypot(vector[0], vector[1])) * scale
    if length < 1e-3:
        return None
    heading = math.atan2(vector[1], vector[0])
    return ArrowPrimitive(
        pose=planar_pose(0.0, 0.0, heading),
        shaft_length=length * 0.8,
        shaft_diameter=0.02,
        head_length=length * 0.2,
        head_diameter=0.05,
        color=color(rgb),
    )


class RobotView:
    """The Foxglove messages of one robot's keys (see the module's docstring).

    ``rejected`` counts inputs that failed their model's validation; the translator goes on.
    """

    def __init__(
        self,
        scene: SceneDescription,
        simulator: str = "sim",
        pace: Callable[[], int] | None = None,
    ) -> None:
        """``simulator``: the name whose ground truth, joints and sensors are preferred.

        ``pace``: the clock [ns] the output rates are kept on; default the messages' stamps
        (a log: rates of robot time); a live view gives wall time, so that a mission at
        ``--speed 5`` reaches the viewer no faster than one at 1x.
        """
        self.scene, self.config = scene, scene.config
        self._pace = pace
        self.prefix = f"mm/{scene.robot}/"
        self.rejected = 0
        config = self.config
        self.base_height = config.base.si(config.base.height)
        self.footprint = config.base.footprint_m()
        self.base_M_mount = config.mount.homogeneous()
        self.arm = (
            MDHArm.from_schema(config) if isinstance(config, MobileManipulatorConfig) else None
        )
        sensors = RangeSensors.from_config(config.sensors, self.footprint)
        beams = sensors.laser.mounts  # one origin; the frame along the first beam
        self.laser_mount = beams[0]
        self.laser_sweep = beams[-1].theta - beams[0].theta  # [rad] first to last beam
        self.sonar_offsets = [math.hypot(m.x, m.y) for m in sensors.ultrasonic.mounts]
        self.objects: dict[str, np.ndarray] = {o.name: o.pose() for o in scene.world.objects}
        self._specs: dict[str, ObjectSpec] = {o.name: o for o in scene.world.objects}
        self._held: tuple[str, np.ndarray] | None = None  # name, eeMobject
        self._base: GroundTruth | OdometryReading | None = None
        self._q: list[float] | None = None
        self._opening = 0.0
        self._intrinsics: tuple[float, ...] = ()  # of the last CameraCalibration sent
        self._hri: HRIState | None = None
        self._goal: tuple[float, float, float] | None = None
        self._goal_name = "goal"  # the plan's purpose: "New Position", "goto", ...
        self._activity: dict[str, str] = {}
        self._last: dict[str, int] = {}  # topic -> stamp of its last message
        self._truth_seen = self._sim_joints_seen = False
        self.now = 0  # [ns] the latest stamp seen
        self._static = self._static_parts()
        self._handlers: dict[str, Callable[[bytes], list[FoxgloveMessage]]] = {
            f"{simulator}/truth": self._truth,
            "lmra/odom": self._odom,
            f"{simulator}/joints": self._sim_joints,
            "lara/joints": self._lara_joints,
            f"{simulator}/gripper": self._gripper,
            f"{simulator}/laser": self._laser,
            f"{simulator}/ultrasonic": self._sonar,
            f"{simulator}/camera": self._camera,
            "lara/hri": self._hri_step,
        }
        self._input_periods: dict[str, tuple[tuple[str, int], ...]] = {  # input -> its outputs
            f"{simulator}/truth": (("/tf base", FRAME_PERIOD), ("/truth", POSE_PERIOD)),
            f"{simulator}/joints": (("/tf arm", FRAME_PERIOD),),
            f"{simulator}/laser": (("/laser", POSE_PERIOD),),
            f"{simulator}/ultrasonic": (("/sonar", POSE_PERIOD),),
            f"{simulator}/camera": (("/camera", MIN_PERIOD),),
        }

    # -- the translator ----------------------------------------------------------------------

    def keys(self) -> list[str]:
        """The key expressions it reads (a live view subscribes to these, not to the clock)."""
        streams = [self.prefix + rest for rest in self._handlers]
        shared = ["*/inbox/*", "*/status", "*/path", "*/map"]
        return streams + [self.prefix + rest for rest in shared]

    def of(self, key: str, payload: bytes) -> list[FoxgloveMessage]:
        """The Foxglove messages of one message on ``key`` (none for most keys).

        Raises:
            ValueError: the payload fails its model's validation (counted in ``rejected``).
        """
        if not key.startswith(self.prefix):
            return []
        rest = key[len(self.prefix) :]
        agent, _, stream = rest.partition("/")
        try:
            handler = self._handlers.get(rest)
            if handler is not None:
                if self._skip(rest):
                    return []
                return handler(payload)
            if stream.startswith("inbox"):
                return self._envelope(payload)
            if stream == "status":
                return self._status(payload)
            if stream == "path":
                return self._path(payload)
            if stream == "map":
                return self._map(payload)
        except ValidationError:
            self.rejected += 1
            raise
        return []

    def input_rates(self) -> dict[str, float]:
        """Key -> the messages per second [Hz] a live view takes of it.

        1.5 times its fastest output's rate: arrival jitter must not halve that rate.
        """
        return {
            self.prefix + rest: 1.5e9 / min(p for _, p in periods)
            for rest, periods in self._input_periods.items()
        }

    def _skip(self, rest: str) -> bool:
        """On a live view's clock: an input none of whose outputs is due, dropped unread.

        (It is not used, so not validated; what is used is.) A log's translator reads all.
        """
        periods = self._input_periods.get(rest)
        if self._pace is None or periods is None:
            return False
        now = self._pace()
        return all(now - self._last.get(topic, -(1 << 62)) < p for topic, p in periods)

    def _due(self, topic: str, stamp: int, period: int) -> bool:
        """True (and noted) when ``topic`` last went out ``period`` [ns] ago or more."""
        now = stamp if self._pace is None else self._pace()
        last = self._last.get(topic)
        if last is not None and 0 <= now - last < period:
            return False
        self._last[topic] = now
        return True

    def _stamped(self, stamp: int) -> int:
        self.now = max(self.now, stamp)
        return stamp

    # -- the base ----------------------------------------------------------------------------

    def _base_frames(self, stamp: int, x: float, y: float, theta: float) -> list[FoxgloveMessage]:
        world_M_base = Pose2D(x, y, theta).homogeneous(self.base_height)
        out = [frame_transform(stamp, "world", "base", world_M_base)]
        if self._due("/tf fixed", stamp, SCENE_PERIOD):  # the frames that never move, at 1 Hz
            out += self._fixed_frames(stamp)
        return out + self._scene(stamp)

    def _fixed_frames(self, stamp: int) -> list[FoxgloveMessage]:
        """The base's fixed frames: laser, arm_base (or delta), camera on the end effector."""
        out = [frame_transform(stamp, "base", "laser", self.laser_mount.homogeneous(0.0))]
        mount = "arm_base" if self.arm is not None else "delta"
        out.append(frame_transform(stamp, "base", mount, self.base_M_mount))
        if isinstance(self.config, MobileManipulatorConfig):
            camera = self.config.camera.mount.homogeneous()
            out.append(frame_transform(stamp, "ee", "camera", camera))
        return out

    def _truth(self, payload: bytes) -> list[FoxgloveMessage]:
        truth = GroundTruth.model_validate_json(payload)
        stamp = self._stamped(truth.stamp)
        self._truth_seen, self._base = True, truth
        out = []
        if self._due("/tf base", stamp, FRAME_PERIOD):
            out = self._base_frames(stamp, truth.x, truth.y, truth.theta)
        if self._due("/truth", stamp, POSE_PERIOD):
            out.append(self._pose("/truth", stamp, truth.x, truth.y, truth.theta))
        return out

    def _odom(self, payload: bytes) -> list[FoxgloveMessage]:
        odom = OdometryReading.model_validate_json(payload)
        stamp = self._stamped(odom.stamp)
        out = []
        if not self._truth_seen:  # a physical robot: the odometry places the base
            self._base = odom
            if self._due("/tf base", stamp, FRAME_PERIOD):
                out = self._base_frames(stamp, odom.x, odom.y, odom.theta)
        if self._due("/odom", stamp, POSE_PERIOD):
            out.append(self._pose("/odom", stamp, odom.x, odom.y, odom.theta))
        return out

    def _pose(self, topic: str, stamp: int, x: float, y: float, theta: float) -> FoxgloveMessage:
        message = PoseInFrame(
            timestamp=timestamp(stamp),
            frame_id="world",
            pose=planar_pose(x, y, theta, self.base_height),
        )
        return FoxgloveMessage(topic, message, stamp)

    # -- the arm, the gripper, the handle ----------------------------------------------------

    def _sim_joints(self, payload: bytes) -> list[FoxgloveMessage]:
        self._sim_joints_seen = True
        return self._joints(payload)

    def _lara_joints(self, payload: bytes) -> list[FoxgloveMessage]:
        return [] if self._sim_joints_seen else self._joints(payload)

    def _joints(self, payload: bytes) -> list[FoxgloveMessage]:
        joints = JointState.model_validate_json(payload)
        stamp = self._stamped(joints.stamp)
        if self.arm is None or len(joints.q) != self.arm.nq:
            return []
        self._q = list(joints.q)
        if not self._due("/tf arm", stamp, FRAME_PERIOD):
            return []
        links = self.arm.link_poses(joints.q)
        out = [
            frame_transform(stamp, "arm_base", f"link{k}", link)
            for k, link in enumerate(links, start=1)
        ]
        out.append(frame_transform(stamp, "arm_base", "ee", self.arm.fk(joints.q)))
        states = [
            FoxgloveJoint(name=f"q{k}", position=q, velocity=v)
            for k, (q, v) in enumerate(zip(joints.q, joints.v, strict=False), start=1)
        ]
        message = JointStates(timestamp=timestamp(stamp), joints=states)
        return [*out, FoxgloveMessage("/joints", message, stamp)]

    def _world_M_ee(self) -> np.ndarray | None:
        if self.arm is None or self._base is None or self._q is None:
            return None
        b = self._base
        world_M_base = Pose2D(b.x, b.y, b.theta).homogeneous(self.base_height)
        return world_M_base @ self.base_M_mount @ self.arm.fk(self._q)

    def _gripper(self, payload: bytes) -> list[FoxgloveMessage]:
        gripper = GripperState.model_validate_json(payload)
        stamp = self._stamped(gripper.stamp)
        self._opening = gripper.opening
        held = self._held[0] if self._held is not None else None
        if gripper.held != held:
            world_M_ee = self._world_M_ee()
            if held is not None and world_M_ee is not None:  # let go: it stays where it is
                self.objects[held] = world_M_ee @ self._held[1]  # type: ignore[index]
            self._held = None
            if gripper.held in self.objects and world_M_ee is not None:
                ee_M_object = np.linalg.inv(world_M_ee) @ self.objects[gripper.held]
                self._held = (gripper.held, ee_M_object)
            return self._scene(stamp, force=True)
        return self._scene(stamp, dynamic=gripper.moving)

    def _hri_step(self, payload: bytes) -> list[FoxgloveMessage]:
        step = HRIState.model_validate_json(payload)
        stamp = self._stamped(step.stamp)
        self._hri = step
        if not self._due("/tf handle", stamp, MIN_PERIOD // 2):
            return []
        handle = np.eye(4)
        handle[:3, 3] = step.displacement
        return [
            frame_transform(stamp, "delta", "handle", handle),
            *self._scene(stamp, dynamic=True),
        ]

    # -- the sensors -------------------------------------------------------------------------

    def _laser(self, payload: bytes) -> list[FoxgloveMessage]:
        scan = RangeScan.model_validate_json(payload)
        stamp = self._stamped(scan.stamp)
        if not self._due("/laser", stamp, POSE_PERIOD):
            return []
        return [_scan("/laser", stamp, "laser", self.laser_sweep, scan.ranges)]

    def _sonar(self, payload: bytes) -> list[FoxgloveMessage]:
        """The ring as one scan from the base centre (each ranger faces out on its bearing)."""
        scan = RangeScan.model_validate_json(payload)
        stamp = self._stamped(scan.stamp)
        n = len(self.sonar_offsets)
        if len(scan.ranges) != n or not self._due("/sonar", stamp, POSE_PERIOD):
            return []
        ranges = [r + offset for r, offset in zip(scan.ranges, self.sonar_offsets, strict=True)]
        return [_scan("/sonar", stamp, "base", 2 * math.pi * (n - 1) / n, ranges)]

    def _camera(self, payload: bytes) -> list[FoxgloveMessage]:
        frame = CameraImage.model_validate_json(payload)
        stamp = self._stamped(frame.stamp)
        if not self._due("/camera", stamp, MIN_PERIOD):
            return []
        png = base64.b64decode(frame.png_base64)
        if png[:8] != PNG_MAGIC or struct.unpack(">II", png[16:24]) != (frame.width, frame.height):
            self.rejected += 1  # not a PNG of the size it says (IHDR: width, height)
            return []
        # as it came: decoding it to a RawImage cost 5x the bytes and ~4 % of the mission's time
        image = CompressedImage(
            timestamp=timestamp(stamp), frame_id="camera", format="png", data=png
        )
        fx, fy, cx, cy = frame.fx, frame.fy, frame.cx, frame.cy
        calibration = CameraCalibration(
            timestamp=timestamp(stamp),
            frame_id="camera",
            width=frame.width,
            height=frame.height,
            distortion_model="plumb_bob",
            D=[0.0] * 5,
            K=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            P=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        )
        out = [FoxgloveMessage("/camera", image, stamp)]
        intrinsics = (frame.width, frame.height, fx, fy, cx, cy)
        if intrinsics != self._intrinsics or self._due("/camera_info", stamp, SCENE_PERIOD):
            self._intrinsics = intrinsics  # the calibration when it changes, and once a second
            out.append(FoxgloveMessage("/camera_info", calibration, stamp))
        return out

    # -- plans and maps ----------------------------------------------------------------------

    def _path(self, payload: bytes) -> list[FoxgloveMessage]:
        plan = PathPlan.model_validate_json(payload)
        stamp = self._stamped(plan.stamp)
        poses = [planar_pose(x, y, theta, 0.02) for x, y, theta in plan.poses]
        message = PosesInFrame(timestamp=timestamp(stamp), frame_id="world", poses=poses)
        self._goal, self._goal_name = plan.goal, plan.purpose or "goal"
        return [FoxgloveMessage("/path", message, stamp), *self._scene(stamp, force=True)]

    def _map(self, payload: bytes) -> list[FoxgloveMessage]:
        state = MapState.model_validate_json(payload)
        stamp = self._stamped(state.stamp)
        xy = list(state.cells) + extent_points(state.obstacles)
        if not xy:
            return []
        points = np.asarray(xy, dtype=np.float64)
        lo, hi = points.min(axis=0) - 1.0, points.max(axis=0) + 1.0
        cell = max(state.cell, float((hi - lo).max()) / MAX_GRID_SIDE)
        columns, rows = (int(v) + 1 for v in np.ceil((hi - lo) / cell))
        grid = np.zeros((rows, columns), dtype=np.uint8)

        def pixels(vertices: Any) -> np.ndarray:
            return np.round((np.asarray(vertices) - lo) / cell).astype(np.int32)

        for spec in state.obstacles:
            if isinstance(spec, CircleSpec):
                ((cx, cy),) = pixels([spec.center])
                cv2.circle(grid, (int(cx), int(cy)), int(round(spec.radius / cell)), 100, -1)
            else:
                cv2.fillPoly(grid, [pixels(spec.vertices)], 100)
        if state.cells:
            sensed = np.clip(pixels(state.cells), 0, [columns - 1, rows - 1])
            grid[sensed[:, 1], sensed[:, 0]] = np.maximum(grid[sensed[:, 1], sensed[:, 0]], 60)
        message = Grid(
            timestamp=timestamp(stamp),
            frame_id="world",
            pose=planar_pose(float(lo[0]), float(lo[1]), 0.0, 0.005),
            column_count=columns,
            cell_size=Vector2(x=cell, y=cell),
            row_stride=columns,
            cell_stride=1,
            fields=[
                PackedElementField(
                    name="occupancy", offset=0, type=PackedElementFieldNumericType.Uint8
                )
            ],
            data=grid.tobytes(),
        )
        return [FoxgloveMessage("/map", message, stamp)]

    # -- the mission's messages --------------------------------------------------------------

    def _envelope(self, payload: bytes) -> list[FoxgloveMessage]:
        envelope = Envelope.from_json(payload)
        kind = envelope.content.kind
        if kind in ("StatusRequest", "Status", "ClockAck"):
            return []
        stamp = self._stamped(envelope.stamp)
        label = FIG6.get(kind, "")
        performative = envelope.performative.value
        text = (
            f"{label:>3} {envelope.sender} -> {envelope.receiver} {kind} ({performative})".strip()
        )
        bad = performative in ("failure", "refuse")
        return [self._log(stamp, LogLevel.Error if bad else LogLevel.Info, envelope.sender, text)]

    def _status(self, payload: bytes) -> list[FoxgloveMessage]:
        beat = Heartbeat.model_validate_json(payload)
        if not beat.activity or self._activity.get(beat.agent) == beat.activity or not self.now:
            return []  # (a heartbeat has no stamp: its line waits for the robot's time)
        self._activity[beat.agent] = beat.activity
        return [self._log(self.now, LogLevel.Info, beat.agent, f"{beat.agent}: {beat.activity}")]

    def _log(self, stamp: int, level: LogLevel, name: str, text: str) -> FoxgloveMessage:
        message = Log(timestamp=timestamp(stamp), level=level, message=text, name=name)
        return FoxgloveMessage("/mission", message, stamp)

    # -- the scene ---------------------------------------------------------------------------

    def _scene(
        self, stamp: int, *, dynamic: bool = False, force: bool = False
    ) -> list[FoxgloveMessage]:
        """The scene when due: everything every SCENE_PERIOD, what moves every MIN_PERIOD."""
        if force or self._due("/scene all", stamp, SCENE_PERIOD):
            self._last["/scene"] = self._last["/scene all"] = (
                stamp if self._pace is None else self._pace()
            )
            entities = self._static_entities(stamp) + self._moving_entities(stamp)
        elif dynamic and self._due("/scene", stamp, MIN_PERIOD):
            entities = self._moving_entities(stamp)
        else:
            return []
        return [FoxgloveMessage("/scene", SceneUpdate(entities=entities), stamp)]

    def _entity(self, stamp: int, frame: str, id: str, **primitives: Any) -> SceneEntity:
        return SceneEntity(
            timestamp=timestamp(stamp), frame_id=frame, id=id, frame_locked=True, **primitives
        )

    def _static_entities(self, stamp: int) -> list[SceneEntity]:
        """What never changes (obstacles, base, arm links), stamped now."""
        return [self._entity(stamp, frame, id, **parts) for frame, id, parts in self._static]

    def _static_parts(self) -> list[tuple[str, str, dict[str, Any]]]:
        """(frame, id, primitives) of what never changes; built once."""
        out: list[tuple[str, str, dict[str, Any]]] = []
        grey = color((150, 150, 160), 0.9)
        for i, spec in enumerate(self.scene.world.obstacles):
            bottom, top = spec.z_range
            if spec.z is None and spec.height is None:
                top = OBSTACLE_HEIGHT  # floor to ceiling: drawn low, to see over
            if isinstance(spec, CircleSpec):
                cylinder = CylinderPrimitive(
                    pose=planar_pose(spec.center[0], spec.center[1], 0.0, (bottom + top) / 2),
                    size=Vector3(x=2 * spec.radius, y=2 * spec.radius, z=top - bottom),
                    bottom_scale=1.0,
                    top_scale=1.0,
                    color=grey,
                )
                out.append(("world", f"obstacle/{i}", {"cylinders": [cylinder]}))
            else:
                corners = _prism(list(spec.vertices), top, bottom)
                triangles = TriangleListPrimitive(
                    pose=planar_pose(0.0, 0.0, 0.0), points=[point3(c) for c in corners], color=grey
                )
                out.append(("world", f"obstacle/{i}", {"triangles": [triangles]}))
        (x0, x1), (y0, y1) = self.footprint
        top = float(self.base_M_mount[2, 3])
        base = CubePrimitive(
            pose=planar_pose((x0 + x1) / 2, (y0 + y1) / 2, 0.0, (top - self.base_height) / 2),
            size=Vector3(x=x1 - x0, y=y1 - y0, z=top + self.base_height),
            color=color((60, 90, 160), 0.8),
        )
        out.append(("base", "robot/base", {"cubes": [base]}))
        return out + self._arm_parts() + self._collision_parts()

    def _collision_parts(self) -> list[tuple[str, str, dict[str, Any]]]:
        """The robot file's collision shapes, what planning and the simulator check.

        Each is in the frame it moves with: capsules as a cylinder and two spheres, boxes as
        cubes.
        """
        if self.arm is None or not isinstance(self.config, MobileManipulatorConfig):
            return []
        tint = color((220, 60, 60), 0.25)
        out: list[tuple[str, str, dict[str, Any]]] = []
        for shape, joint, jointMshape in shape_placements(self.config, self.arm):  # noqa: N806
            frame = "base" if joint == 0 else f"link{joint}"
            parts: dict[str, Any]
            if shape.capsule is not None:
                radius, length = shape.capsule
                ends = [jointMshape @ (0.0, 0.0, z, 1.0) for z in (-length / 2, length / 2)]
                parts = {
                    "cylinders": [
                        CylinderPrimitive(
                            pose=pose(jointMshape),
                            size=Vector3(x=2 * radius, y=2 * radius, z=length),
                            bottom_scale=1.0,
                            top_scale=1.0,
                            color=tint,
                        )
                    ],
                    "spheres": [
                        SpherePrimitive(
                            pose=planar_pose(float(end[0]), float(end[1]), 0.0, float(end[2])),
                            size=Vector3(x=2 * radius, y=2 * radius, z=2 * radius),
                            color=tint,
                        )
                        for end in ends
                    ],
                }
            else:
                side = 2 * np.asarray(shape.geometry.halfSide)
                parts = {
                    "cubes": [
                        CubePrimitive(
                            pose=pose(jointMshape),
                            size=Vector3(x=side[0], y=side[1], z=side[2]),
                            color=tint,
                        )
                    ]
                }
            out.append((frame, f"robot/collision/{shape.name}", parts))
        return out

    def _arm_parts(self) -> list[tuple[str, str, dict[str, Any]]]:
        """One cylinder per link, from its joint's frame to the next (constant in that frame)."""
        if self.arm is None:
            disc = CylinderPrimitive(
                pose=planar_pose(0.0, 0.0, 0.0),
                size=Vector3(x=0.3, y=0.3, z=0.02),
                bottom_scale=1.0,
                top_scale=1.0,
                color=color((90, 90, 90)),
            )
            return [("delta", "robot/delta", {"cylinders": [disc]})]
        q0 = np.zeros(self.arm.nq)
        frames = [np.eye(4), *self.arm.link_poses(q0), self.arm.fk(q0)]
        names = ["arm_base", *(f"link{k}" for k in range(1, self.arm.nq + 1))]
        out: list[tuple[str, str, dict[str, Any]]] = []
        for k, name in enumerate(names):
            offset = (np.linalg.inv(frames[k]) @ frames[k + 1])[:3, 3]
            length = float(np.linalg.norm(offset))
            if length < 1e-4:
                continue
            axis = offset / length
            segment = np.eye(4)
            segment[:3, 3] = offset / 2
            segment[:3, :3] = _z_to(axis)
            cylinder = CylinderPrimitive(
                pose=pose(segment),
                size=Vector3(x=0.06, y=0.06, z=length),
                bottom_scale=1.0,
                top_scale=1.0,
                color=color((230, 150, 40)),
            )
            out.append((name, f"robot/{name}", {"cylinders": [cylinder]}))
        return out

    def _moving_entities(self, stamp: int) -> list[SceneEntity]:
        out = []
        for name, world_M_object in self.objects.items():
            if self._held is not None and self._held[0] == name:
                continue
            out.append(self._object(stamp, "world", name, world_M_object))
        if self._held is not None:
            out.append(self._object(stamp, "ee", self._held[0], self._held[1]))
        if self.arm is not None:
            assert isinstance(self.config, MobileManipulatorConfig)
            g = self.config.gripper
            stroke = g.stroke * LENGTH_SCALE[g.length_unit]
            half = min(max(self._opening, 0.0), max(stroke, 1e-3)) / 2
            fingers = [
                CubePrimitive(
                    pose=planar_pose(0.0, side * (half + 0.005), 0.0, 0.02),
                    size=Vector3(x=0.02, y=0.01, z=0.05),
                    color=color((40, 40, 40)),
                )
                for side in (-1, 1)
            ]
            out.append(self._entity(stamp, "ee", "robot/fingers", cubes=fingers))
        if self._goal is not None:
            x, y, theta = self._goal
            arrow = ArrowPrimitive(
                pose=planar_pose(x, y, theta, 0.05),
                shaft_length=0.4,
                shaft_diameter=0.04,
                head_length=0.15,
                head_diameter=0.1,
                color=color((40, 200, 80)),
            )
            text = TextPrimitive(
                pose=planar_pose(x, y, 0.0, 0.4),
                billboard=True,
                font_size=14,
                scale_invariant=True,
                color=color((40, 200, 80)),
                text=self._goal_name,
            )
            out.append(self._entity(stamp, "world", "goal", arrows=[arrow], texts=[text]))
        if self._hri is not None:
            arrows = [
                a
                for a in (
                    _arrow(np.asarray(self._hri.force), FORCE_SCALE, (220, 60, 60)),
                    _arrow(np.asarray(self._hri.twist), TWIST_SCALE, (60, 120, 220)),
                )
                if a is not None
            ]
            out.append(self._entity(stamp, "handle", "hri/arrows", arrows=arrows))
        return out

    def _object(self, stamp: int, frame: str, name: str, matrix: np.ndarray) -> SceneEntity:
        spec = self._specs[name]
        size = Vector3(x=spec.size[0], y=spec.size[1], z=spec.size[2])
        cube = CubePrimitive(pose=pose(matrix), size=size, color=color(spec.color))
        return self._entity(stamp, frame, f"object/{name}", cubes=[cube])


def _scan(topic: str, stamp: int, frame: str, sweep: float, ranges: list[float]) -> FoxgloveMessage:
    """A LaserScan in ``frame``: ``ranges`` [m] evenly from 0 to ``sweep`` [rad] about z."""
    message = LaserScan(
        timestamp=timestamp(stamp),
        frame_id=frame,
        pose=planar_pose(0.0, 0.0, 0.0),
        start_angle=0.0,
        end_angle=sweep,
        ranges=ranges,
    )
    return FoxgloveMessage(topic, message, stamp)


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) that takes z onto the unit vector ``axis``."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, axis)
    s, c = float(np.linalg.norm(v)), float(np.dot(z, axis))
    if s < 1e-9:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / s
    angle = math.atan2(s, c)
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


__all__ = ["RobotView", "SceneDescription", "load_scene"]
