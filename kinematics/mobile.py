"""The mobile manipulator (Hentout et al. eqs. 23-25) and its base placement ("New Position")."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .config import MobileManipulatorConfig, load_yaml
from .errors import InvalidInputError
from .frames import Pose2D, check_homogeneous, inverse, inverse_batch, wrap_angle
from .geometry import Obstacle, near_obstacles, rectangle
from .mdh import IKResult, MDHArm
from .workspace import ArmWorkspace


@dataclass(frozen=True)
class BasePlacement:
    """Outcome of :meth:`MobileManipulator.place_base`.

    ``success`` is True only with a collision-free ``base_pose`` whose IK solution ``q``
    (within limits, within tolerance) reaches the target; otherwise ``reason`` says why.
    """

    success: bool
    base_pose: Pose2D | None
    q: np.ndarray | None  # (n,) [rad]
    reason: str
    ik: IKResult | None = None
    candidates: int = 0  # base poses generated around the target
    collision_free: int = 0  # of those examined, how many were clear of obstacles
    ik_tried: int = 0
    options: tuple[tuple[Pose2D, np.ndarray], ...] = ()  # every solution found, best first


class MobileManipulator:
    """A wheeled base carrying an arm.

    worldMee = worldMbase(x, y, theta) . baseMarm . armMee(q)   (eq. 23)

    with worldMbase = Rz(theta) and translation (x, y, ZB) (eq. 24) and baseMarm the fixed
    mount (XM, YM, ZM) (eq. 25).
    """

    def __init__(
        self,
        arm: MDHArm,
        baseMarm: np.ndarray,  # noqa: N803
        base_height: float,
        footprint: tuple[tuple[float, float], tuple[float, float]] = ((-0.5, 0.5), (-0.34, 0.34)),
    ) -> None:
        """Compose.

        Args:
            arm: the arm.
            baseMarm: (4, 4) pose of the arm frame R_M in the base frame R_B.
            base_height: ZB, height of the base frame origin above the floor [m].
            footprint: ((x_min, x_max), (y_min, y_max)) rectangle of the base in R_B [m].
        """
        self.arm = arm
        self.baseMarm = check_homogeneous("baseMarm", baseMarm)
        if not (math.isfinite(base_height) and base_height >= 0):
            raise InvalidInputError("base_height", f"must be finite and >= 0, got {base_height}")
        self.base_height = float(base_height)
        self.footprint = footprint

    @classmethod
    def from_config(cls, path: str | Path) -> MobileManipulator:
        """From a config file such as ``configs/robuter_ulm.yaml``."""
        return cls.from_schema(load_yaml(path, MobileManipulatorConfig))

    @classmethod
    def from_schema(cls, config: MobileManipulatorConfig) -> MobileManipulator:
        """From a validated config."""
        base = config.base
        assert base.footprint is not None  # required by the schema
        return cls(
            MDHArm.from_schema(config),
            config.mount.homogeneous(),
            base.si(base.height),
            base.footprint_m(),
        )

    @cached_property
    def workspace(self) -> ArmWorkspace:
        """The arm's sampled workspace (computed once, deterministic)."""
        return ArmWorkspace.sample(self.arm)

    # -- frames ------------------------------------------------------------------------------

    def world_M_base(self, base_pose: Pose2D) -> np.ndarray:
        """WorldMbase (4, 4) of a planar base pose (eq. 24)."""
        return base_pose.homogeneous(self.base_height)

    def world_M_arm(self, base_pose: Pose2D) -> np.ndarray:
        """WorldMarm (4, 4): the arm frame R_M in the world for a base pose."""
        return self.world_M_base(base_pose) @ self.baseMarm

    def ee_pose(self, base_pose: Pose2D, q: object) -> np.ndarray:
        """WorldMee (4, 4) for a base pose and arm joints ``q`` [rad] (eq. 23)."""
        return self.world_M_arm(base_pose) @ self.arm.fk(q)

    def arm_target(self, worldMtarget: np.ndarray, base_pose: Pose2D) -> np.ndarray:  # noqa: N803
        """ArmMtarget (4, 4): a world target expressed in the arm frame for a base pose."""
        return inverse(self.world_M_arm(base_pose)) @ check_homogeneous(
            "worldMtarget", worldMtarget
        )

    def reachable(
        self,
        worldMtarget: np.ndarray,
        base_pose: Pose2D,
        q0: object | None = None,
        **ik_options: float,
    ) -> IKResult:  # noqa: N803
        """IK of a world target from a fixed base pose (success means reachable from there)."""
        return self.arm.ik(self.arm_target(worldMtarget, base_pose), q0, **ik_options)  # type: ignore[arg-type]

    def footprint_polygon(self, base_pose: Pose2D, clearance: float = 0.0) -> np.ndarray:
        """Corners (4, 2) of the base footprint in the world, grown by ``clearance`` [m]."""
        return base_pose.transform_point(rectangle(*self.footprint, margin=clearance))

    def world_M_arm_batch(self, poses: Sequence[Pose2D]) -> np.ndarray:
        """worldMarm (N, 4, 4) for N base poses, vectorised."""
        xyt = np.array([pose.as_tuple() for pose in poses]).reshape(-1, 3)
        c, s = np.cos(xyt[:, 2]), np.sin(xyt[:, 2])
        world_M_base = np.zeros((len(xyt), 4, 4))
        world_M_base[:, 0, 0], world_M_base[:, 0, 1] = c, -s
        world_M_base[:, 1, 0], world_M_base[:, 1, 1] = s, c
        world_M_base[:, :2, 3] = xyt[:, :2]
        world_M_base[:, 2, 2], world_M_base[:, 3, 3] = 1.0, 1.0
        world_M_base[:, 2, 3] = self.base_height
        return world_M_base @ self.baseMarm

    def clear_poses(
        self, poses: Sequence[Pose2D], obstacles: Sequence[Obstacle], clearance: float = 0.0
    ) -> list[Pose2D]:
        """The poses whose footprint (grown by ``clearance`` [m]) hits no obstacle.

        A bounding-circle test over all pairs first, the exact test only where it fails.
        """
        radius = float(np.linalg.norm(self.footprint_polygon(Pose2D(), clearance), axis=1).max())
        centres = np.array([(p.x, p.y) for p in poses]).reshape(-1, 2)
        near = near_obstacles(centres, radius, tuple(obstacles))
        return [
            pose
            for pose, close in zip(poses, near, strict=True)
            if not close.any()
            or not self.collides(
                pose, [o for o, c in zip(obstacles, close, strict=True) if c], clearance
            )
        ]

    def collides(
        self, base_pose: Pose2D, obstacles: Iterable[Obstacle], clearance: float = 0.0
    ) -> bool:
        """True if the footprint (grown by ``clearance``) overlaps any obstacle."""
        polygon = self.footprint_polygon(base_pose, clearance)
        return any(obstacle.intersects(polygon) for obstacle in obstacles)

    # -- base placement ----------------------------------------------------------------------

    def base_candidates(
        self,
        worldMtarget: np.ndarray,  # noqa: N803
        rings: int = 4,
        around: int = 24,
        bearings: tuple[float, ...] = (0.0, 0.5, -0.5, 1.0, -1.0, 1.4, -1.4),
        tilt: float = 0.3,
        height: float = 0.08,
        inverse_reach: int = 300,
    ) -> list[Pose2D]:
        """Base poses from which the arm may reach the target; empty if it is out of reach.

        Two sources. Rings: the arm frame's origin on ``rings`` circles around the target
        (radii inside the reach at the target's height), ``around`` points each, the base
        turned so the target appears at each of ``bearings`` [rad] from the arm's x axis.
        Inverse reachability: for each sampled arm pose armMee_i of the workspace whose
        height is within ``height`` [m] of the target's and whose orientation differs from
        it by a rotation about z and at most ``tilt`` [rad] more, the base pose that puts
        armMee_i on the target, worldMarm = worldMtarget armMee_i^-1 projected on SE(2)
        (the best ``inverse_reach`` of them).
        """
        target = worldMtarget[:3, 3]
        mount = self.baseMarm[:3, 3]
        arm_height = self.base_height + mount[2]  # the mount does not tilt R_M
        radial = self.workspace.radial_range(target[2] - arm_height)
        if radial is None:
            return []

        def base_of_arm(x: float, y: float, theta: float) -> Pose2D:
            c, s = math.cos(theta), math.sin(theta)
            return Pose2D(
                x - (c * mount[0] - s * mount[1]), y - (s * mount[0] + c * mount[1]), theta
            )

        out = []
        ee_M_arm = self.workspace.inverse_poses  # (N, 4, 4)
        row_z = worldMtarget[2] @ ee_M_arm  # (N, 4): third row of worldMarm for each sample
        mismatch = np.abs(row_z[:, 3] - arm_height) / height + (1.0 - row_z[:, 2]) / (
            1.0 - math.cos(tilt)
        )
        best = np.argsort(mismatch, kind="stable")[:inverse_reach]
        for i, m in zip(best, worldMtarget @ ee_M_arm[best], strict=True):
            if mismatch[i] > 1.0:
                break
            out.append(base_of_arm(m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0])))
        r_min, r_max = radial
        radii = np.linspace(r_min + 0.15 * (r_max - r_min), r_max - 0.1 * (r_max - r_min), rings)
        for radius in radii:
            for phi in np.linspace(-math.pi, math.pi, around, endpoint=False):
                x = target[0] + radius * math.cos(phi)
                y = target[1] + radius * math.sin(phi)
                out.extend(base_of_arm(x, y, phi + math.pi - bearing) for bearing in bearings)
        return out

    def place_base(
        self,
        worldMtarget: object,  # noqa: N803
        obstacles: Iterable[Obstacle] = (),
        current_base: Pose2D | None = None,
        *,
        clearance: float = 0.05,
        heading_weight: float = 0.3,
        margin_weight: float = 0.5,
        max_ik: int = 150,
        solutions: int = 3,
        reach_weight: float = 10.0,
        prune_distance: float = 0.3,
        approach: float = 0.0,
        pose_tolerance: tuple[float, float] = (0.0, 0.0),
        accept: Callable[[Pose2D, np.ndarray], bool] | None = None,
    ) -> BasePlacement:
        """Find a base pose from which the arm reaches ``worldMtarget`` (4, 4).

        Candidates (:meth:`base_candidates`) are examined in order of travel from
        ``current_base``, cost = distance [m] + heading_weight * |heading change| [m/rad],
        plus reach_weight times the distance from the target (in the arm frame) to the
        nearest sampled arm pose, a cheap reachability estimate. Candidates farther than
        ``prune_distance`` from any sample are skipped, so are those whose footprint, grown
        by ``clearance`` [m], hits an obstacle. IK, seeded with the nearest sample, is
        solved on the rest until ``solutions`` succeed or ``max_ik`` have been tried.
        The winner minimises cost - margin_weight * joint-limit margin (a fraction of the
        joint range, so poses away from the limits win ties). With ``approach`` [m] > 0, a
        base pose counts only if the pre-grasp pose, the target backed off by ``approach``
        along its z (approach) axis, is reachable from it too. With ``pose_tolerance``
        (dxy [m], dtheta [rad]) nonzero, it counts only if both stay reachable from the pose
        moved by +-dxy along the base's x or y and turned by +-dtheta at the same time: a
        base that stops anywhere within its goal tolerance still reaches. ``accept(pose, q)``,
        if given, must also pass (a caller's own test, e.g. a collision-free grasp from
        there, seeded with the target's joints q), from the pose and from the same shifted
        poses. Deterministic.
        """
        target = check_homogeneous("worldMtarget", worldMtarget)
        pregrasp = target.copy()
        pregrasp[:3, 3] -= approach * target[:3, 2]
        current = current_base if current_base is not None else Pose2D()
        obstacles = tuple(obstacles)
        candidates = self.base_candidates(target)
        if not candidates:
            lo, hi = self.workspace.z_range
            floor = self.base_height + self.baseMarm[2, 3]
            return BasePlacement(
                False,
                None,
                None,
                f"target height {target[2, 3]:.3f} m is out of the arm's vertical reach "
                f"[{lo + floor:.3f}, {hi + floor:.3f}] m above the floor from any base pose",
            )

        def travel(pose: Pose2D) -> float:
            return current.distance(pose) + heading_weight * abs(
                wrap_angle(pose.theta - current.theta)
            )

        # Rank by travel plus distance to the nearest sampled arm pose (a cheap reachability
        # estimate: the target's orientation rules out whole headings and radii).
        poses = self.clear_poses(candidates, obstacles, clearance)
        free = len(poses)
        world_M_arm = self.world_M_arm_batch(poses)
        arm_targets = inverse_batch(world_M_arm) @ target
        seeds, distances = self.workspace.nearest_batch(arm_targets)
        cost = np.array([travel(pose) for pose in poses])
        order = [
            i
            for i in np.argsort(cost + reach_weight * distances, kind="stable")
            if distances[i] <= prune_distance
        ]
        tried = refused = 0
        found: list[tuple[float, Pose2D, IKResult]] = []
        dxy, dtheta = pose_tolerance
        # a base stops off its goal in position and heading at once: each shift along x or y
        # is taken with either turn (a shift along one at a time misses a corner that fails)
        offsets = ((dxy, 0.0), (-dxy, 0.0), (0.0, dxy), (0.0, -dxy)) if dxy else ((0.0, 0.0),)
        turns = (dtheta, -dtheta) if dtheta else (0.0,)
        shifts = [Pose2D(x, y, t) for x, y in offsets for t in turns if x or y or t]

        def reaches(pose: Pose2D, q: np.ndarray) -> bool:
            """The pre-grasp (if any) from ``pose``, then the target from the shifted poses."""
            if approach > 0:
                pre = self.arm.ik(self.arm_target(pregrasp, pose), q, restarts=0, max_iterations=40)
                if not pre.success:
                    return False
            for shift in shifts:
                moved = pose @ shift
                for goal in (target, pregrasp) if approach > 0 else (target,):
                    near = self.arm.ik(
                        self.arm_target(goal, moved), q, restarts=0, max_iterations=40
                    )
                    if not near.success:
                        return False
            return True

        for i in order:
            pose = poses[i]
            tried += 1
            result = self.arm.ik(arm_targets[i], seeds[i], restarts=0, max_iterations=25)
            ok = result.success and reaches(pose, result.q)
            if ok and accept is not None:  # from the pose, and from where within tolerance
                if not all(accept(p, result.q) for p in (pose, *(pose @ s for s in shifts))):
                    refused, ok = refused + 1, False
            if ok:
                score = cost[i] - margin_weight * self.arm.limit_margin(result.q)
                found.append((score, pose, result))
                if len(found) >= solutions:
                    break
            if tried >= max_ik:
                break
        if found:
            found.sort(key=lambda item: item[0])
            _, pose, result = found[0]
            options = tuple((p, r.q) for _, p, r in found)
            return BasePlacement(
                True, pose, result.q, "ok", result, len(candidates), free, tried, options
            )
        if free == 0:
            reason = (
                f"no base pose within reach is clear of obstacles ({len(candidates)} candidates "
                f"around the target, clearance {clearance:.2f} m)"
            )
        elif refused:
            reason = (
                f"{refused} base poses reach the target, and the test of each refused it "
                f"({tried} IK tried on {free} collision-free base poses)"
            )
        else:
            reason = (
                f"no IK solution within the joint limits: {tried} IK tried on {free} "
                f"collision-free base poses (of {len(candidates)} candidates)"
            )
        return BasePlacement(False, None, None, reason, None, len(candidates), free, tried)
