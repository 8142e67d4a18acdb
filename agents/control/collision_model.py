"""The robot's collision model from the robot file: one source for planning, sim, view, URDF.

The mobile manipulator is one Pinocchio model: a planar joint for the base (x, y, theta), the
arm's MDH joints on it at ``baseMarm``. Its shapes (``CollisionConfig``): a capsule along each
MDH link (row k's two segments, ``a`` along x_{k-1} then ``d`` along z_k, both fixed in frame
k-1, so they move with the joint before row k), a box for the gripper with its fingers and one
for the camera in the end-effector frame, and a box for the base. The last link's capsule stops
where the gripper's box begins, so that it does not reach the object between the fingers.

:class:`ArmCollision` checks configurations against themselves (adjacent links excluded: two
links with no shape-bearing link between them), against the base and against the world's
solids, and a held object against the world and the base, all with a margin, on Pinocchio's
``GeometryModel`` and coal (``computeCollisions``: a pair collides if its shapes come nearer
than the pair's ``security_margin``). Only the solids within the arm's reach of the base's pose
are paired, so a world of a thousand obstacles costs what its nearby ones cost.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from kinematics import MDHArm, Pose2D
from kinematics.config import BoxShape, MobileManipulatorConfig
from kinematics.frames import matrix_to_rpy, rpy_to_matrix

from .solids import Solid

BASE_JOINT = 1  # the planar joint of the base in the composed model
BASE_FRAME = "base_link"
HELD = "held "  # the name of a held object's shape: "held cube"
TOOL = ("fingers", "palm", "camera")
RESTING = -0.005  # [m] a held object may start this far into its support (world validation's)


@dataclass(frozen=True)
class RobotShape:
    """One collision shape of the robot, fixed to a frame of the composed model."""

    name: str  # e.g. "link2:a" (a segment of the link in frame link2), "gripper", "base"
    frame: str  # the model's frame it moves with
    geometry: coal.ShapeBase
    frameMshape: np.ndarray  # noqa: N815 (4, 4)

    @property
    def capsule(self) -> tuple[float, float] | None:
        """(radius, length) [m] of a capsule, None for a box."""
        g = self.geometry
        return (g.radius, 2 * g.halfLength) if isinstance(g, coal.Capsule) else None


def _along(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """The pose (4, 4) of a capsule from ``start`` to ``end``: its z along the segment."""
    axis = end - start
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = 0.5 * (start + end)
    return pose


def _box(spec: BoxShape, si: float, swap: bool = False) -> tuple[coal.Box, np.ndarray]:
    """A box and its pose (4, 4) in its frame; ``swap``: x and y exchanged."""
    pose = np.eye(4)
    pose[:3, :3] = rpy_to_matrix(np.asarray(spec.rpy))
    pose[:3, 3] = np.asarray(spec.center) * si
    size = np.asarray(spec.size) * si
    if swap:
        size, pose[[0, 1], 3] = size[[1, 0, 2]], pose[[1, 0], 3]
    return coal.Box(*size), pose


def deck_height(config: MobileManipulatorConfig) -> float:
    """[m] above the floor of the base box's top: the file's ``deck``, or the arm's mount."""
    c = config.collision
    if c.deck is not None:
        return c.si(c.deck)
    return config.base.si(config.base.height) + float(config.mount.homogeneous()[2, 3])


def robot_shapes(config: MobileManipulatorConfig, arm: MDHArm) -> list[RobotShape]:
    """The robot's collision shapes, as the robot file gives them or by default."""
    c = config.collision
    si = c.si(1.0)
    shapes: list[RobotShape] = []
    swap = config.gripper.axis == "x"  # the default boxes are for fingers closing along y
    tool = [
        (name, *_box(box, si, swap)) for name, box in (("fingers", c.fingers), ("palm", c.palm))
    ]
    back = min(float(pose[2, 3] - box.halfSide[2]) for _, box, pose in tool)  # [m] on z_E
    frames = ["arm_base"]  # the frame each row's segments are fixed in: row k's is frames[k-1]
    joints_seen = 0
    for k, row in enumerate(arm.rows, start=1):
        frame = frames[-1]
        radius = c.links.get(frame, c.link_radius / si) * si
        corner = np.array([row.a, 0.0, 0.0])
        z_k = np.array([0.0, -math.sin(row.alpha), math.cos(row.alpha)])
        end = corner + row.d * z_k
        last = k == len(arm.rows)
        if last:  # stop at the gripper's back: R_E is the last row's frame (tool = identity)
            end = corner + max(0.0, row.d + back) * z_k
        segments = [("a", np.zeros(3), corner), ("d", corner, end)]
        for label, start, stop in segments:
            length = float(np.linalg.norm(stop - start))
            if radius > 0 and length > 1e-9:
                shapes.append(
                    RobotShape(
                        f"{frame}:{label}", frame, coal.Capsule(radius, length), _along(start, stop)
                    )
                )
        if row.joint is None:
            frames.append(f"row{k}")
        else:
            joints_seen += 1
            frames.append(f"link{joints_seen}")
    shapes += [RobotShape(name, MDHArm.EE, box, pose) for name, box, pose in tool]
    if c.camera is not None:
        camera, eeMcamera = _box(c.camera, si)  # noqa: N806
    else:
        eeMcamera = config.camera.mount.homogeneous()  # noqa: N806
        camera = coal.Box(0.05, 0.04, 0.06)
    shapes.append(RobotShape("camera", MDHArm.EE, camera, eeMcamera))
    (x0, x1), (y0, y1) = config.base.footprint_m()
    floor = -config.base.si(config.base.height)  # R_B is on the axle, above the floor
    deck = deck_height(config)
    base_pose = np.eye(4)
    base_pose[:3, 3] = (0.5 * (x0 + x1), 0.5 * (y0 + y1), floor + 0.5 * deck)
    shapes.append(RobotShape("base", BASE_FRAME, coal.Box(x1 - x0, y1 - y0, deck), base_pose))
    return shapes


def urdf_collisions(shapes: Sequence[RobotShape]) -> dict[str, list[str]]:
    """``<collision>`` elements per frame, for ``MDHArm.to_urdf``; the base's left out.

    Boxes as boxes; a capsule as a cylinder and a sphere at each end (URDF has no capsule).
    """
    out: dict[str, list[str]] = {}

    def element(name: str, pose: np.ndarray, geometry: str) -> str:
        xyz = " ".join(f"{v:.9g}" for v in pose[:3, 3])
        rpy = " ".join(f"{v:.9g}" for v in matrix_to_rpy(pose[:3, :3]))
        return (
            f'    <collision name="{name}"><origin xyz="{xyz}" rpy="{rpy}"/>'
            f"<geometry>{geometry}</geometry></collision>"
        )

    for shape in shapes:
        if shape.frame == BASE_FRAME:
            continue
        elements = out.setdefault(shape.frame, [])
        pose = shape.frameMshape
        if (capsule := shape.capsule) is not None:
            radius, length = capsule
            elements.append(
                element(
                    shape.name, pose, f'<cylinder radius="{radius:.9g}" length="{length:.9g}"/>'
                )
            )
            for end in (-0.5, 0.5):
                tip = pose.copy()
                tip[:3, 3] = pose[:3, 3] + end * length * pose[:3, 2]
                elements.append(element(shape.name, tip, f'<sphere radius="{radius:.9g}"/>'))
        else:
            size = " ".join(f"{2 * v:.9g}" for v in shape.geometry.halfSide)
            elements.append(element(shape.name, pose, f'<box size="{size}"/>'))
    return out


def mobile_model(config: MobileManipulatorConfig, arm: MDHArm) -> pin.Model:
    """The base's planar joint and the arm on it at ``baseMarm``: q = (x, y, cos, sin, q_arm)."""
    base = pin.Model()
    base.name = "mobile_manipulator"
    axle = pin.SE3(np.eye(3), np.array([0.0, 0.0, config.base.si(config.base.height)]))
    joint = base.addJoint(0, pin.JointModelPlanar(), axle, "base")  # R_B on the axle
    base.lowerVelocityLimit = -base.upperVelocityLimit
    body = base.addBodyFrame(BASE_FRAME, joint, pin.SE3.Identity(), base.addJointFrame(joint, 0))
    arm_model = arm.model.copy()
    arm_model.lowerVelocityLimit = -arm_model.upperVelocityLimit  # pin 4.1 leaves it +inf
    baseMarm = pin.SE3(config.mount.homogeneous())  # noqa: N806
    return pin.appendModel(base, arm_model, body, baseMarm)


def shape_placements(
    config: MobileManipulatorConfig, arm: MDHArm
) -> list[tuple[RobotShape, int, np.ndarray]]:
    """Each robot shape, the arm joint it moves with (0: the base) and its pose (4, 4) there.

    A joint's frame is the MDH frame R_k of its row (the arm's ``link<k>``); the base's is R_B.
    """
    model = mobile_model(config, arm)
    out = []
    for shape in robot_shapes(config, arm):
        frame = model.frames[model.getFrameId(shape.frame)]
        placement = (frame.placement * pin.SE3(shape.frameMshape)).homogeneous
        out.append((shape, frame.parentJoint - BASE_JOINT, placement))
    return out


@dataclass(frozen=True)
class Clearance:
    """The outcome of a check: free, or the first pair nearer than its margin and by how much."""

    free: bool
    pair: tuple[str, str] | None = None
    distance: float = math.inf  # [m] of that pair (or the nearest pair, from distance())

    def reason(self) -> str:
        """A sentence for a log or a refusal."""
        if self.pair is None:
            return "clear"
        a, b = self.pair
        if self.distance <= 0.0:
            return f"the {a} and the {b} touch or overlap"
        return f"the {a} and the {b} are only {self.distance:.3f} m apart"


@dataclass(frozen=True, eq=False)
class HeldObject:
    """An object between the fingers: a box of ``size`` [m] at ``eeMobject`` (4, 4).

    Two are the same only if they are one (its pose is an array: no value equality).
    """

    name: str
    size: tuple[float, float, float]
    eeMobject: np.ndarray  # noqa: N815


class ArmCollision:
    """Configurations of the arm on the base, checked with a margin against everything.

    Call :meth:`place` with the base's pose (pairs the solids within reach), optionally
    :meth:`hold` and :meth:`approach`, then :meth:`check` (first pair within its margin) or
    :meth:`distance` (the nearest pair, exactly) for joint angles q [rad].
    """

    def __init__(
        self,
        config: MobileManipulatorConfig,
        arm: MDHArm,
        solids: Sequence[Solid] = (),
        margin: float | None = None,
        between_fingers: Iterable[str] = (),
    ) -> None:
        """Build the model, its shapes and the world's solids (fixed in the world).

        ``margin``: default the robot file's; ``between_fingers``: solids the fingers' box may
        always hold (a simulator that judges contact: what lies in the open hand is not hit).
        """
        self.between_fingers = frozenset(between_fingers)
        self.arm = arm
        self.config = config
        self.margin = config.collision.si(config.collision.margin) if margin is None else margin
        self.approach_margin = config.collision.si(config.collision.approach_margin)
        self.model = mobile_model(config, arm)
        self.data = self.model.createData()
        self.shapes = robot_shapes(config, arm)
        self.solids = tuple(solids)
        self._q: np.ndarray = np.array(pin.neutral(self.model))
        self._held: HeldObject | None = None
        self._relaxed: tuple[str | None, str | None] = (None, None)
        self._pose = Pose2D()
        self.reach = self._reach()
        self.always_near: frozenset[tuple[str, str]] = frozenset()
        self._build()
        self.always_near = self._always_near()
        self._centres = np.array([s.centre for s in self.solids]).reshape(-1, 2)
        self._radii = np.array([s.radius for s in self.solids])
        self._build()
        self.place(Pose2D())

    def _reach(self) -> float:
        """[m] from the base's origin, in the plane, beyond which no arm shape ever goes."""
        mount = np.hypot(*self.config.mount.homogeneous()[:2, 3])
        links = sum(abs(row.a) + abs(row.d) for row in self.arm.rows[1:])
        extent = max(
            float(np.linalg.norm(s.frameMshape[:3, 3])) + _size(s.geometry)
            for s in self.shapes
            if s.frame == MDHArm.EE
        )
        radius = max((s.capsule or (0.0, 0.0))[0] for s in self.shapes)
        return float(mount + links + extent + radius + self.margin + 0.05)

    # -- building ----------------------------------------------------------------------------

    ALWAYS = 0.95  # a pair of the robot's own within the margin this often is the model's own
    SAMPLES = 200

    @staticmethod
    def _names_of(geometry: pin.GeometryModel, a: int, b: int) -> tuple[str, str]:
        return (geometry.geometryObjects[a].name, geometry.geometryObjects[b].name)

    def _always_near(self) -> frozenset[tuple[str, str]]:
        """The robot's own pairs within the margin in nearly every configuration.

        Shapes that approximate one mechanism (the camera beside the wrist, on a spherical
        wrist) cannot be told apart by a check; as MoveIt's setup assistant does with pairs
        "always in collision", they are left out, found by sampling the joint ranges (fixed
        seed: the same model always leaves out the same pairs).
        """
        rng = np.random.default_rng(7)
        samples = rng.uniform(self.arm.lower, self.arm.upper, size=(self.SAMPLES, self.arm.nq))
        pairs = self.geometry.collisionPairs
        own = range(self._first_world_pair)
        counts = np.zeros(len(pairs))
        for q in samples:
            pin.computeCollisions(
                self.model,
                self.data,
                self.geometry,
                self.geometry_data,
                self.configuration(q),
                False,
            )
            counts[list(own)] += [self.geometry_data.collisionResults[k].isCollision() for k in own]
        return frozenset(
            self._names_of(self.geometry, pairs[k].first, pairs[k].second)
            for k in own
            if counts[k] >= self.ALWAYS * self.SAMPLES
        )

    def _build(self) -> None:
        """The GeometryModel: robot shapes, a held object (if any), the solids; the pairs."""
        model, geometry = self.model, pin.GeometryModel()
        self._robot: list[int] = []
        kinds: dict[int, str] = {}
        for shape in self.shapes:
            frame = model.getFrameId(shape.frame)
            f = model.frames[frame]
            placement = f.placement * pin.SE3(shape.frameMshape)
            index = geometry.addGeometryObject(
                pin.GeometryObject(shape.name, f.parentJoint, frame, placement, shape.geometry)
            )
            self._robot.append(index)
            tool = shape.frame == MDHArm.EE
            kinds[index] = "base" if shape.name == "base" else "tool" if tool else "arm"
        self._held_index: int | None = None
        if self._held is not None:
            ee = model.getFrameId(MDHArm.EE)
            f = model.frames[ee]
            self._held_index = geometry.addGeometryObject(
                pin.GeometryObject(
                    HELD + self._held.name,
                    f.parentJoint,
                    ee,
                    f.placement * pin.SE3(self._held.eeMobject),
                    coal.Box(*self._held.size),
                )
            )
        self._solid_index = [
            geometry.addGeometryObject(
                pin.GeometryObject(s.name, 0, 0, pin.SE3(s.worldMsolid), s.shape)
            )
            for s in self.solids
        ]
        joint_of = {i: geometry.geometryObjects[i].parentJoint for i in self._robot}
        bearing = sorted(set(joint_of.values()))
        self._pairs_of_solid: list[list[int]] = [[] for _ in self.solids]
        pairs: list[tuple[int, int]] = []
        link = {i: bearing.index(joint_of[i]) for i in self._robot}  # counts shape-bearing links
        for a_pos, a in enumerate(self._robot):  # the arm with itself and with the base
            pairs += [
                (a, b)
                for b in self._robot[a_pos + 1 :]
                if abs(link[a] - link[b]) > 1
                and (self._names_of(geometry, a, b) not in self.always_near)
            ]
        if self._held_index is not None:  # not with the fingers nor the link that carries them
            pairs += [(a, self._held_index) for a in self._robot if link[a] < len(bearing) - 2]
        self._first_world_pair = len(pairs)
        movers = [i for i in self._robot if kinds[i] != "base"]
        if self._held_index is not None:
            movers.append(self._held_index)
        for s_pos, s in enumerate(self._solid_index):
            for m in movers:
                self._pairs_of_solid[s_pos].append(len(pairs))
                pairs.append((m, s))
        for a, b in pairs:
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        self.geometry = geometry
        self.geometry_data = pin.GeometryData(geometry)
        # coal's dynamic AABB tree over the same pairs, margins and active flags: the same
        # answers as testing every pair (a test holds it), in 0.65 of the time
        self._broadphase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(
            model, geometry, self.geometry_data
        )
        for request in self.geometry_data.collisionRequests:
            request.security_margin = self.margin
        self._active_solids: np.ndarray = np.zeros(len(self.solids), dtype=bool)
        for k in range(self._first_world_pair, len(pairs)):
            self.geometry_data.deactivateCollisionPair(k)
        self._names = [o.name for o in geometry.geometryObjects]
        self._apply_relaxed()

    # -- the situation -----------------------------------------------------------------------

    def place(self, pose: Pose2D) -> None:
        """Put the base at ``pose``: pair the arm with the solids within its reach."""
        self._pose = pose
        self._q[:4] = (pose.x, pose.y, math.cos(pose.theta), math.sin(pose.theta))
        self._activate()

    def _activate(self) -> None:
        """Pair the solids within reach of the base, but not a held object's old place."""
        if not len(self.solids):
            return
        gap = np.hypot(*(self._centres - (self._pose.x, self._pose.y)).T) - self._radii
        held = self._held.name if self._held is not None else None
        active = (gap < self.reach) & np.array([s.name != held for s in self.solids])
        for s in np.flatnonzero(active != self._active_solids):
            for k in self._pairs_of_solid[s]:
                if active[s]:
                    self.geometry_data.activateCollisionPair(k)
                else:
                    self.geometry_data.deactivateCollisionPair(k)
        self._active_solids = active

    def move_solid(self, name: str, worldMsolid: np.ndarray) -> None:  # noqa: N803
        """Put the solid ``name`` (an object) somewhere else in the world (4, 4)."""
        for s_pos, solid in enumerate(self.solids):
            if solid.name == name:
                self.solids = (
                    *self.solids[:s_pos],
                    Solid(
                        name,
                        solid.shape,
                        worldMsolid,
                        (worldMsolid[0, 3], worldMsolid[1, 3]),
                        solid.radius,
                    ),
                    *self.solids[s_pos + 1 :],
                )
                self.geometry.geometryObjects[self._solid_index[s_pos]].placement = pin.SE3(
                    worldMsolid
                )
                self._centres[s_pos] = worldMsolid[:2, 3]
        self._activate()

    def hold(self, held: HeldObject | None) -> None:
        """The object between the fingers (None: nothing); its pairs join the checks.

        Its own solid in the world (where it stood) leaves the checks while it is held.
        """
        if held != self._held:
            self._held = held
            self._build()
            self._active_solids[:] = False
            self._activate()

    def approach(self, target: str | None = None, support: str | None = None) -> None:
        """Grasping ``target`` from ``support``, or (None, None) back to every margin.

        The fingers may touch the target (it is between them), and the tool's shapes may come
        as near as ``approach_margin`` to the target and its support (the fingers reach down
        beside the object); a held object may rest on its support (from ``RESTING``).
        """
        self._relaxed = (target, support)
        self._apply_relaxed()

    def _apply_relaxed(self) -> None:
        """The margins of the pairs with the grasp's target and support (see approach)."""
        requests = self.geometry_data.collisionRequests
        target, support = self._relaxed
        for s_pos, solid in enumerate(self.solids):
            for k in self._pairs_of_solid[s_pos]:
                mover = self._names[self.geometry.collisionPairs[k].first]
                margin = self.margin
                if mover == "fingers" and (
                    solid.name == target or solid.name in self.between_fingers
                ):
                    margin = -1.0  # an object between the fingers is no contact
                elif solid.name in (target, support) and mover in TOOL:
                    margin = self.approach_margin
                elif solid.name == support and mover.startswith(HELD):
                    margin = RESTING
                requests[k].security_margin = margin

    # -- checks ------------------------------------------------------------------------------

    def configuration(self, q: Iterable[float]) -> np.ndarray:
        """The composed model's configuration for arm joints ``q`` at the placed base."""
        self._q[4:] = np.asarray(q, dtype=float)
        return self._q

    def free(self, q: Iterable[float]) -> bool:
        """No active pair comes nearer than its margin (:meth:`check` without the reason)."""
        full = self.configuration(q)
        return not pin.computeCollisions(self.model, self.data, self._broadphase, full, True)

    def check(self, q: Iterable[float]) -> Clearance:
        """Free if no active pair comes nearer than its margin; else the first that does."""
        if self.free(q):
            return Clearance(True)
        full = self.configuration(q)
        if not pin.computeCollisions(
            self.model, self.data, self.geometry, self.geometry_data, full, True
        ):
            return Clearance(True)  # (unreachable: the broad phase found one, pairs hold it)
        # pairs are tested in order and the test stops at the first collision: the first active
        # pair with a collision is this call's (later ones may hold an older call's result)
        data = self.geometry_data
        active = data.activeCollisionPairs
        for k, result in enumerate(data.collisionResults):
            if active[k] and result.isCollision():
                pair = self.geometry.collisionPairs[k]
                names = (self._names[pair.first], self._names[pair.second])
                # coal's lower bound is measured from the margin: add it back
                margin = data.collisionRequests[k].security_margin
                return Clearance(False, names, float(result.distance_lower_bound + margin))
        return Clearance(False)  # (unreachable: computeCollisions found one, a pair holds it)

    def beyond_footprint(self, q: Iterable[float]) -> tuple[float, str]:
        """How far [m] the arm reaches out of the base's footprint in the plane, and with what.

        The largest depth of any shape of the arm (and of a held object) beyond the
        footprint's sides, from coal's signed distance to each side's outer half-space;
        negative: the arm stays that far inside. The base's pose does not matter.
        """
        full = self._q.copy()
        full[:4] = (0.0, 0.0, 1.0, 0.0)
        full[4:] = np.asarray(q, dtype=float)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data, full)
        request, identity = coal.DistanceRequest(), coal.Transform3s()
        worst, what = -math.inf, ""
        movers = [i for i in self._robot if self._names[i] != "base"]
        if self._held_index is not None:
            movers.append(self._held_index)
        for i in movers:
            placement = self.geometry_data.oMg[i]
            shape = coal.Transform3s(placement.rotation, placement.translation)
            for outside in self._outside:
                result = coal.DistanceResult()
                depth = -coal.distance(
                    self.geometry.geometryObjects[i].geometry,
                    shape,
                    outside,
                    identity,
                    request,
                    result,
                )
                if depth > worst:
                    worst, what = depth, self._names[i]
        return float(worst), what

    @property
    def _outside(self) -> list[coal.Halfspace]:
        """The four half-spaces beyond the footprint's sides (n . x < d: outside)."""
        (x0, x1), (y0, y1) = self.config.base.footprint_m()
        return [
            coal.Halfspace(np.array([-1.0, 0.0, 0.0]), -x1),
            coal.Halfspace(np.array([1.0, 0.0, 0.0]), x0),
            coal.Halfspace(np.array([0.0, -1.0, 0.0]), -y1),
            coal.Halfspace(np.array([0.0, 1.0, 0.0]), y0),
        ]

    def distance(self, q: Iterable[float]) -> Clearance:
        """The nearest active pair and its exact distance [m] (negative: overlapping)."""
        full = self.configuration(q)
        pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, full)
        best, best_pair = math.inf, None
        active = self.geometry_data.activeCollisionPairs
        for k, result in enumerate(self.geometry_data.distanceResults):
            if active[k] and result.min_distance < best:
                best, best_pair = result.min_distance, self.geometry.collisionPairs[k]
        if best_pair is None:
            return Clearance(True)
        pair = (self._names[best_pair.first], self._names[best_pair.second])
        return Clearance(best >= self.margin, pair, float(best))


def travel_problem(config: MobileManipulatorConfig, arm: MDHArm) -> str | None:
    """Why the robot file's ``arm.travel`` will not do to drive in, None if it will (or none).

    It must be within the joint limits, clear of the robot itself by the margin and inside
    the base's footprint.
    """
    if config.arm.travel is None:
        return None
    q = config.arm.travel.radians()
    for name, value, lower, upper in zip(arm.joint_names, q, arm.lower, arm.upper, strict=True):
        if not lower - 1e-9 <= value <= upper + 1e-9:
            return (
                f"joint {name} at {math.degrees(value):.1f} deg is outside its limits "
                f"[{math.degrees(lower):.1f}, {math.degrees(upper):.1f}] deg"
            )
    collision = ArmCollision(config, arm)
    clear = collision.check(q)
    if not clear.free:
        return f"the arm is not clear of itself there: {clear.reason()}"
    out, what = collision.beyond_footprint(q)
    if out > 0.0:
        return f"the {what} reaches {out:.3f} m out of the base's footprint there"
    return None


def _size(shape: coal.ShapeBase) -> float:
    """Half the diagonal of a box, or a capsule's half length plus radius [m]."""
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(shape.halfSide))
    if isinstance(shape, coal.Capsule):
        return float(shape.halfLength + shape.radius)
    return 0.0


__all__ = [
    "ArmCollision",
    "Clearance",
    "HeldObject",
    "RobotShape",
    "deck_height",
    "mobile_model",
    "robot_shapes",
    "shape_placements",
    "travel_problem",
    "urdf_collisions",
]
