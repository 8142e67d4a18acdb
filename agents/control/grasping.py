"""Grasps the robot chooses for a box-shaped object, and the test SA, HMRA and HARA share.

:func:`box_grasps` lists end-effector poses for a two-finger gripper on a box: the fingers
close across a pair of the box's faces narrower than the stroke (less a clearance), the tool
point at the box's centre, the approach axis z_E at right angles to the fingers' axis: first
top-down, then tilted down from the side by 60, 45 and 30 degrees, then level from the side;
each with the fingers' axis both ways (the wrist may reach one and not the other). A pair of
faces one above the other is not closed on: the lower finger would go under the object, into
what it rests on.

:class:`GraspTest` is the one test of a grasp from a base pose: a pre-grasp clear of
everything, a clear straight approach line to the grasp
(:meth:`~agents.control.arm_planner.ArmPlanner.grasp`), for the given orientation or the
first candidate that passes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from agents.errors import ArmPlanningError
from kinematics import MobileManipulator, Pose2D

from .arm_planner import ArmPlanner, GraspMotion

TILTS = (90.0, 60.0, 45.0, 30.0, 0.0)  # [deg] of the approach below the horizontal


@dataclass(frozen=True)
class GraspCandidate:
    """An end-effector pose worldMee (4, 4) at the grasp, and what it is, for logs."""

    name: str
    worldMee: np.ndarray  # noqa: N815


def box_grasps(
    worldMobject: np.ndarray,  # noqa: N803
    size: Sequence[float],
    stroke: float,
    finger_axis: str = "y",
    *,
    clearance: float = 0.01,
    tilts: Sequence[float] = TILTS,
    toward: Sequence[float] | None = None,
) -> list[GraspCandidate]:
    """Grasp poses for a box of ``size`` [m] at ``worldMobject``, in the order to try them.

    ``stroke`` [m]: the fingers' full opening; a pair of faces counts if the box is at most
    ``stroke - clearance`` across it. ``toward`` (x, y) [m]: where the robot is; among
    approaches of one tilt, those leading away from it come first (the arm reaches forward).
    """
    up = np.array([0.0, 0.0, 1.0])
    centre = worldMobject[:3, 3]
    out: list[GraspCandidate] = []
    seen: list[np.ndarray] = []
    reach = np.zeros(2) if toward is None else centre[:2] - np.asarray(toward, dtype=float)
    for tilt in tilts:
        level: list[tuple[float, GraspCandidate]] = []
        for i in range(3):
            across = worldMobject[:3, i]
            if abs(across @ up) > 0.3 or size[i] > stroke - clearance:
                continue  # one face above the other, or too wide for the fingers
            side = np.cross(across, up)
            side /= np.linalg.norm(side)
            for sign in (1.0, -1.0):
                phi = math.radians(tilt)
                approach = math.cos(phi) * sign * side - math.sin(phi) * up
                for flip in (1.0, -1.0):
                    fingers = flip * across
                    rotation = _frame(approach, fingers, finger_axis)
                    if any(np.abs(rotation - r).max() < 1e-6 for r in seen):
                        continue
                    seen.append(rotation)
                    pose = np.eye(4)
                    pose[:3, :3], pose[:3, 3] = rotation, centre
                    name = f"tilt {tilt:g} deg, across the object's {'xyz'[i]}"
                    ahead = float(approach[:2] @ reach)  # along the way from the robot
                    level.append((-ahead, GraspCandidate(name, pose)))
        out += [candidate for _, candidate in sorted(level, key=lambda item: item[0])]
    return out


def _frame(approach: np.ndarray, fingers: np.ndarray, finger_axis: str) -> np.ndarray:
    """worldRee with z along ``approach`` and the fingers' axis (x or y) along ``fingers``."""
    z = approach / np.linalg.norm(approach)
    f = fingers - (fingers @ z) * z
    f /= np.linalg.norm(f)
    if finger_axis == "y":
        return np.column_stack([np.cross(f, z), f, z])
    return np.column_stack([f, np.cross(z, f), z])


@dataclass(frozen=True)
class ChosenGrasp:
    """A grasp that passes from a base pose: the target pose and the arm's motion."""

    worldMtarget: np.ndarray  # noqa: N815
    motion: GraspMotion
    candidate: str  # "given", or the candidate's name


class GraspTest:
    """Whether the arm grasps a target from a base pose: the test SA, HMRA and HARA share.

    Args:
        manipulator: the robot's kinematics.
        planner: the arm planner on the world's collision model.
        approach: [m] the pre-grasp's back-off along the approach axis.
        target: the object's name (it may lie between the fingers); ``support``: what it rests on.
        direction: the approach's line in the world (unit (3,), into the target); None: the
            tool's z axis (a grasp). A place comes down: (0, 0, -1), the planner's collision
            model holding the object, ``target`` None and ``support`` the top.
    """

    def __init__(
        self,
        manipulator: MobileManipulator,
        planner: ArmPlanner,
        approach: float,
        target: str | None = None,
        support: str | None = None,
        direction: Sequence[float] | None = None,
    ) -> None:
        """Keep the parts."""
        self.manipulator = manipulator
        self.planner = planner
        self.approach = approach
        self.target = target
        self.support = support
        self.direction = None if direction is None else np.asarray(direction, dtype=float)
        self.refusals: dict[str, int] = {}  # reason -> how often a placement's test gave it

    def pregrasp(self, worldMtarget: np.ndarray) -> np.ndarray:  # noqa: N803
        """The target backed off along the approach (4, 4): its z axis, or ``direction``."""
        out = worldMtarget.copy()
        axis = worldMtarget[:3, 2] if self.direction is None else self.direction
        out[:3, 3] -= self.approach * axis
        return out

    def motion(
        self,
        worldMtarget: np.ndarray,  # noqa: N803
        pose: Pose2D,
        q: np.ndarray,
        seeds: int | None = None,
    ) -> GraspMotion:
        """The grasp's motion from base ``pose``, the arm at ``q``.

        Raises:
            ArmPlanningError: why not.
        """
        arm = self.manipulator.arm_target
        armMgrasp, armMpre = arm(worldMtarget, pose), arm(self.pregrasp(worldMtarget), pose)  # noqa: N806
        workspace = self.manipulator.workspace
        for armMgoal in (armMgrasp, armMpre):  # noqa: N806 (a cheap test first)
            x, y, z = armMgoal[:3, 3]
            radial = workspace.radial_range(float(z))
            if radial is None or not radial[0] <= math.hypot(x, y) <= radial[1]:
                raise ArmPlanningError("the target is out of the arm's reach from here")
        self.planner.collision.place(pose)
        hints, _ = workspace.nearest_batch(armMpre[None])  # a sampled pose near the pre-grasp
        return self.planner.grasp(
            armMgrasp, armMpre, q, self.target, self.support, seeds=seeds, hints=list(hints)
        )

    def accepts(self, worldMtarget: np.ndarray) -> Callable[[Pose2D, np.ndarray], bool]:  # noqa: N803
        """A base placement's test (``place_base(accept=...)``): the grasp passes from there.

        A few IK seeds only (the placement's own solution first); refusals are counted in
        :attr:`refusals` by reason.
        """
        return lambda pose, q: self.passes(worldMtarget, pose, q, seeds=3)

    def passes(
        self,
        worldMtarget: np.ndarray,  # noqa: N803
        pose: Pose2D,
        q: np.ndarray,
        seeds: int | None = None,
    ) -> bool:
        """Whether the grasp (4, 4) passes from the base's ``pose``, its refusal counted if not."""
        try:
            self.motion(worldMtarget, pose, q, seeds)
        except ArmPlanningError as exc:
            self.refusals[str(exc)] = self.refusals.get(str(exc), 0) + 1
            return False
        return True

    def most_often(self) -> str | None:
        """The reason refusals gave most often, None if none."""
        if not self.refusals:
            return None
        return max(self.refusals, key=lambda r: self.refusals[r])

    def first(
        self,
        targets: Sequence[GraspCandidate],
        pose: Pose2D,
        q: np.ndarray,
        seeds: int | None = None,
    ) -> ChosenGrasp:
        """The first of ``targets`` that passes from ``pose``.

        Raises:
            ArmPlanningError: none passes; the reason seen most often among them.
        """
        reasons: dict[str, int] = {}
        for candidate in targets:
            try:
                motion = self.motion(candidate.worldMee, pose, q, seeds)
            except ArmPlanningError as exc:
                reasons[str(exc)] = reasons.get(str(exc), 0) + 1
                continue
            return ChosenGrasp(candidate.worldMee, motion, candidate.name)
        if not reasons:
            raise ArmPlanningError("no grasp to try")
        reason = max(reasons, key=lambda r: reasons[r])
        if len(targets) == 1:
            raise ArmPlanningError(reason)
        raise ArmPlanningError(f"none of {len(targets)} grasps passes; most often: {reason}")


__all__ = ["ChosenGrasp", "GraspCandidate", "GraspTest", "TILTS", "box_grasps"]
