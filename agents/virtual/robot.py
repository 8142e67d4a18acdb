"""The virtual robot: every part, stepped together at a fixed time step."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.control.collision_model import ArmCollision, Clearance, HeldObject, deck_height
from agents.control.placing import half_height, resting_height
from agents.robot.sensors import RangeSensorRing, RangeSensors
from agents.robot.world import WorldSpec
from kinematics import DeltaKinematics, MobileManipulator, Pose2D, drive_from_config
from kinematics.config import ANGLE_SCALE, LENGTH_SCALE, SEADeltaAMRConfig, load_robot
from kinematics.frames import homogeneous
from kinematics.geometry import Footprint, NearIndex, footprint_clearance, rectangle

from .arm import VirtualArm, VirtualGripper
from .base import VirtualBase, WheelModel
from .raycast import Scene2D
from .sea import VirtualSEADelta

ARM_CONTACT_DEPTH = 0.001  # [m] the arm entering something deeper than this is a contact
DROP = 0.01  # [m] an object let go that falls more than this to rest is dropped
SINK = 0.005  # [m] an object let go this far into a top stands on it (lifted out)


@dataclass
class VirtualRobot:
    """A base with range sensors, and an arm with a gripper or the SEA delta, in a world."""

    base: VirtualBase
    world: WorldSpec
    footprint: Footprint
    ultrasonic: RangeSensorRing
    laser: RangeSensorRing
    arm: VirtualArm | None = None
    gripper: VirtualGripper | None = None
    manipulator: MobileManipulator | None = None
    sea: VirtualSEADelta | None = None
    ee_M_camera: np.ndarray = field(default_factory=lambda: np.eye(4))  # the camera on the gripper
    base_top: float = float("inf")  # [m] above the floor: the base meets what stands below it
    arm_collision: ArmCollision | None = None  # judges the arm against the world and the base
    finger_axis: int = 1  # the end effector's axis the fingers close along (0: x, 1: y)
    time: int = 0  # [ns] simulation time
    _scenes: dict[str, Scene2D] = field(init=False)

    def __post_init__(self) -> None:
        # each ring sees what stands at its height (a board above it is not there for it)
        self._scenes = {
            name: Scene2D.of(self.world.seen_at(ring.height))
            for name, ring in (("ultrasonic", self.ultrasonic), ("laser", self.laser))
        }
        self._obstacles = tuple(p.shape for p in self.world.prisms() if p.bottom < self.base_top)
        corners = rectangle(*self.footprint)
        self._reach = float(np.linalg.norm(corners, axis=1).max())  # [m] origin to a corner
        self._near = NearIndex(self._obstacles, self._reach)
        self._corners = corners
        self.contacts = 0  # times the base ran into an obstacle (and stopped there)
        self.in_contact = False
        self.arm_contacts = 0  # times the arm (or what it holds) touched something
        self.arm_contact: Clearance | None = None  # the newest arm contact
        self.arm_in_contact = False
        self.arm_checks = 0  # configurations judged
        self.arm_out_driving = 0  # times the base drove with the arm out of its footprint
        self.drops = 0  # objects let go that fell more than DROP to rest
        self.dropped = ""  # the newest of them
        self._arm_out: tuple[object, float] = (None, 0.0)  # (the arm's state, reach out [m])
        self._driving_out = False
        self._judged: tuple[int, Pose2D | None] = (-1, None)  # the arm's version, base pose
        self._judged_pose: Pose2D | None = None  # where the arm's checks were placed
        self._free: tuple[Pose2D | None, bool] = (None, True)  # a pose, and it touches nothing
        self._grasps: dict[str, np.ndarray] = {}  # eeMobject of held objects
        self._held_poses: dict[str, np.ndarray] = {}  # objects put down somewhere new
        self._scans: dict[str, tuple[Pose2D, np.ndarray]] = {}  # ring -> (pose, ranges)

    @classmethod
    def from_config(
        cls,
        path: str | Path,
        world: WorldSpec | None = None,
        start: Pose2D | None = None,
        wheels: dict[str, Any] | None = None,
        arm_start: np.ndarray | None = None,
    ) -> VirtualRobot:
        """A RobuTER/ULM-like (``configs/robuter_ulm.yaml``) or SEA-delta AMR robot."""
        world = world or WorldSpec()
        config = load_robot(path)
        if isinstance(config, SEADeltaAMRConfig):
            amr = config
            base_config = amr.base
            delta = DeltaKinematics.from_schema(amr.delta, amr.sea.stiffness)
            sea = VirtualSEADelta(
                delta,
                encoder_counts=amr.sea.encoder_counts_proximal,
                neutral=amr.delta.neutral * ANGLE_SCALE[amr.delta.angle_unit],
                max_deflection=amr.sea.max_deflection * ANGLE_SCALE[amr.sea.angle_unit],
                handle_mass=amr.sea.handle_mass,
                gravity=tuple(amr.mount.homogeneous()[:3, :3].T @ np.array([0.0, 0.0, -9.81])),
            )
            arm = gripper = manipulator = None
            ee_M_camera = np.eye(4)
            base_top = float("inf")
            arm_collision = None
            finger_axis = 1
        else:
            base_config = config.base
            manipulator = MobileManipulator.from_schema(config)
            arm_model = manipulator.arm
            arm = VirtualArm(arm_model.lower, arm_model.upper, arm_model.max_velocity, arm_start)
            ee_M_camera = config.camera.mount.homogeneous()
            stroke = config.gripper.stroke * LENGTH_SCALE[config.gripper.length_unit]
            gripper = VirtualGripper(stroke, config.gripper.stroke_time)
            sea = None
            base_top = deck_height(config)
            finger_axis = 0 if config.gripper.axis == "x" else 1
            arm_collision = ArmCollision(
                config,
                arm_model,
                world.solids(),
                margin=-ARM_CONTACT_DEPTH,
                between_fingers=[o.name for o in world.objects],
            )
        drive = drive_from_config(base_config)
        model = WheelModel(**{"counts_per_rev": base_config.encoder_counts, **(wheels or {})})
        footprint = base_config.footprint_m()
        ultrasonic, laser = RangeSensors.from_config(config.sensors, footprint)
        return cls(
            base=VirtualBase(drive, model, start or Pose2D()),
            world=world,
            footprint=footprint,
            ultrasonic=ultrasonic,
            laser=laser,
            arm=arm,
            gripper=gripper,
            manipulator=manipulator,
            sea=sea,
            ee_M_camera=ee_M_camera,
            base_top=base_top,
            arm_collision=arm_collision,
            finger_axis=finger_axis,
        )

    def step(self, dt: float) -> None:
        """Advance every part by ``dt`` [s].

        The base cannot enter an obstacle: a step that would take its footprint into one is
        not taken (the wheels turn, slipping, and the encoders count it), and a new contact
        is counted in ``contacts``.
        """
        if self.base.at_rest:  # nothing moves it: no contact test (most of an idle world)
            self.in_contact = self.base.blocked = self._driving_out = False
            self._step_parts(dt)
            self._judge_arm()
            return
        before = self.base.pose
        free = self._free if self._free[0] is before else (before, not self.touches(before))
        self.base.step(dt)
        inside = self.touches(self.base.pose)
        blocked = inside and free[1]
        if blocked:
            self.base.pose = before
            if not self.in_contact:
                self.contacts += 1
        self._free = free if blocked else (self.base.pose, not inside)  # one test a step
        self.in_contact = self.base.blocked = blocked
        self._step_parts(dt)
        self._judge_arm()
        self._judge_travel()

    def _judge_travel(self) -> None:
        """The base moves: a new time the arm (or what it holds) is out of the footprint counts.

        ``arm_out_driving`` counts them: the arm must drive folded inside (HARA's travel pose).
        """
        if self.arm_collision is None or self.arm is None:
            return
        state = (self.arm.version, tuple(self._grasps))  # its reach changes only with these
        if self._arm_out[0] != state:
            self._arm_out = (state, self.arm_collision.beyond_footprint(self.arm.q)[0])
        out = self._arm_out[1] > ARM_CONTACT_DEPTH
        if out and not self._driving_out:
            self.arm_out_driving += 1
        self._driving_out = out

    def _judge_arm(self) -> None:
        """Check the arm where it is now, if it or the base moved: a new contact is counted."""
        if self.arm_collision is None or self.arm is None:
            return
        judged = (self.arm.version, self.base.pose)
        if judged[0] == self._judged[0] and judged[1] is self._judged[1]:
            return
        self._judged = judged
        self.arm_checks += 1
        if judged[1] is not self._judged_pose:
            self.arm_collision.place(self.base.pose)
            self._judged_pose = judged[1]
        result = self.arm_collision.check(self.arm.q)
        if not result.free and not self.arm_in_contact:
            self.arm_contacts += 1
            self.arm_contact = result
        self.arm_in_contact = not result.free

    @property
    def still(self) -> bool:
        """Nothing moves and nothing will until commanded: a step only passes time.

        The SEA delta never is (a spring and a mass ring down, a person may push).
        """
        return (
            self.base.at_rest
            and self.sea is None
            and (self.arm is None or self.arm.settled)
            and (self.gripper is None or not self.gripper.moving)
        )

    def wait(self, steps: int, dt: float) -> None:
        """Let ``steps`` steps of ``dt`` [s] pass while :attr:`still` (as many steps would)."""
        assert self.still, "only a still robot may skip its steps"
        self.in_contact = self.base.blocked = False
        self.time += steps * int(round(dt * 1e9))

    def _step_parts(self, dt: float) -> None:
        """The arm, the gripper, the SEA delta and the clock."""
        if self.arm is not None:
            self.arm.step(dt, self.time)
        if self.gripper is not None:
            self.gripper.step(dt)
        if self.sea is not None:
            self.sea.step(dt)
        self.time += int(round(dt * 1e9))

    def touches(self, pose: Pose2D) -> bool:
        """The footprint at ``pose`` overlaps an obstacle."""
        near = self._near.near(pose.x, pose.y)
        if not near:
            return False
        corners = pose.transform_point(self._corners)
        return any(self._obstacles[i].intersects(corners) for i in near)

    def camera_pose(self) -> np.ndarray:
        """worldMcamera (4, 4), the camera looking along its z axis.

        On the gripper at the config's ``camera.mount``; on a robot without an arm, on the
        base's front at 1 m, looking ahead.
        """
        ee = self.world_M_ee()
        if ee is not None:
            return ee @ self.ee_M_camera
        look_ahead = np.column_stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]])  # camera z = base x
        return self.base.pose.homogeneous(1.0) @ homogeneous(
            look_ahead, (self.footprint[0][1], 0.0, 0.0)
        )

    GRASP_REACH = 0.03  # [m] an object's centre this close to the tool point is between the fingers

    def world_M_ee(self) -> np.ndarray | None:
        """The end effector's true pose in the world (4, 4), for a robot with an arm."""
        if self.manipulator is None or self.arm is None:
            return None
        return self.manipulator.ee_pose(self.base.pose, self.arm.q)

    def object_poses(self) -> dict[str, np.ndarray]:
        """worldMobject of every object; a held one rides with the end effector."""
        poses = {
            spec.name: self._held_poses.get(spec.name, spec.pose()) for spec in self.world.objects
        }
        ee = self.world_M_ee()
        if ee is not None and self.gripper is not None and self.gripper.held in self._grasps:
            poses[self.gripper.held] = ee @ self._grasps[self.gripper.held]
        return poses

    def close_gripper(self) -> None:
        """Close; an object whose centre is at the tool point is caught between the fingers.

        Its width across them, along the end effector's axis the fingers close on (the robot
        file's ``gripper.axis``), stops them.
        """
        assert self.gripper is not None
        ee = self.world_M_ee()
        if ee is not None:
            for name, pose in self.object_poses().items():
                if np.linalg.norm(pose[:3, 3] - ee[:3, 3]) <= self.GRASP_REACH:
                    spec = next(s for s in self.world.objects if s.name == name)
                    axis = ee[:3, self.finger_axis]  # the fingers close along it
                    across = float(np.abs(pose[:3, :3].T @ axis) @ np.asarray(spec.size))
                    if across < self.gripper.opening:
                        self._grasps[name] = np.linalg.inv(ee) @ pose
                        self.gripper.close(name, across)
                        if self.arm_collision is not None:
                            self.arm_collision.hold(HeldObject(name, spec.size, self._grasps[name]))
                        return
        self.gripper.close()

    def open_gripper(self) -> None:
        """Open; a held object comes to rest on what is under it.

        A fall of more than :data:`DROP` is a drop, counted in ``drops``.
        """
        assert self.gripper is not None
        if self.gripper.held is not None:
            name = self.gripper.held
            self._held_poses[name] = self._at_rest(name, self.object_poses())
            self._grasps.pop(name, None)
            if self.arm_collision is not None:
                self.arm_collision.hold(None)
                self.arm_collision.move_solid(name, self._held_poses[name])
        self.gripper.open()

    def _at_rest(self, name: str, poses: dict[str, np.ndarray]) -> np.ndarray:
        """Where object ``name``, let go at ``poses[name]``, comes to rest: straight down.

        On the highest top (an obstacle's or another object's) under its centre and not above
        its bottom (by at most SINK), else on the floor; it keeps its orientation.
        """
        spec = next(s for s in self.world.objects if s.name == name)
        pose = poses[name].copy()
        bottom = float(pose[2, 3]) - half_height(pose[:3, :3], spec.size)
        others = [(o.name, poses[o.name], o.size) for o in self.world.objects if o.name != name]
        height, _ = resting_height(
            float(pose[0, 3]), float(pose[1, 3]), bottom + SINK, self.world.prisms(), others
        )
        if bottom - height > DROP:
            self.drops += 1
            self.dropped = name
        pose[2, 3] -= bottom - height
        return pose

    def read_ultrasonic(self) -> np.ndarray:
        """The ring's ranges [m] at the true pose."""
        return self._ranges("ultrasonic", self.ultrasonic)

    def read_laser(self) -> np.ndarray:
        """The laser's ranges [m] at the true pose."""
        return self._ranges("laser", self.laser)

    def _ranges(self, name: str, ring: RangeSensorRing) -> np.ndarray:
        """A ring's ranges, cast again only once the base has moved (the world stands still)."""
        pose = self.base.pose
        cached = self._scans.get(name)
        if cached is None or cached[0] is not pose:
            cached = self._scans[name] = (pose, self._scenes[name].read(ring, pose))
        return cached[1].copy()

    def clearance(self) -> float:
        """Smallest distance from the true footprint to any obstacle [m] (negative: inside)."""
        corners = self.base.pose.transform_point(
            np.array(
                [
                    [self.footprint[0][0], self.footprint[1][0]],
                    [self.footprint[0][1], self.footprint[1][0]],
                    [self.footprint[0][1], self.footprint[1][1]],
                    [self.footprint[0][0], self.footprint[1][1]],
                ]
            )
        )
        return footprint_clearance(corners, self.world.obstacle_list())
