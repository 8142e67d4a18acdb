"""SA's planner of a task's steps: each pick, place and goto judged from where the last leaves it.

A :class:`TaskState` is what SA knows of the robot between steps: the base's pose, the world
with the objects where the steps have put them, and what the hand holds (the object's box and
its pose in the end effector's frame). :class:`StepPlanner` judges one step from a state: the
request to send for it (a :class:`GraspObject`, a :class:`PlaceObject` or a :class:`DriveTo`)
and the state it leaves, or :class:`~agents.errors.TaskError` saying why it cannot be done.
SA runs it over every step before anything moves, from the predicted states, and again for
each step as it comes, from the state the robot is really in.

- **pick**: the grasp given, or the first of the grasps the robot chooses
  (:func:`~agents.control.grasping.box_grasps`) that passes from the base where it is, else
  from a base placement with a path (:func:`~agents.control.placement.plan_placement`).
- **place**: the places on the named top (:func:`~agents.control.placing.place_candidates`)
  or the exact pose (turned about the vertical too, if the file gave no orientation), each
  with the hand coming straight down onto it holding the object, from where the base is or
  from a base placement. The carried object must fit inside the footprint in the travel pose
  if the base is to move.
- **goto**: a path on the known map, the arm (and what it holds) inside the footprint.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from itertools import islice

import numpy as np

from agents.control.arm_planner import ArmPlanner
from agents.control.collision_model import HeldObject
from agents.control.grasping import GraspCandidate, GraspTest, box_grasps
from agents.control.placement import plan_placement, planning_map
from agents.control.placing import (
    DOWN,
    YAWS,
    PlaceCandidate,
    half_height,
    place_candidates,
    resting_height,
    way_down_blocked,
)
from agents.control.planner import LatticePlanner
from agents.errors import TaskError
from agents.runtime import Content
from kinematics import Circle, MobileManipulator, Polygon, Pose2D
from kinematics.frames import homogeneous, matrix_to_quaternion, rot_z

from .protocol import (
    DriveTo,
    GotoStep,
    GraspObject,
    PickStep,
    PlaceObject,
    PlaceStep,
    Pose3D,
    TaskStep,
)
from .streams import ObjectPose
from .world import WorldSpec

PLACE_CLEARANCE = 0.02  # [m] a place keeps from every solid but its top (place_candidates')
ALTERNATIVES = 8  # other places sent with a place, for HARA and HMRA to fall back on
PICK_OPTIONS = 6  # grasps tried for a pick, each with the place after it
FROM_HERE = 24  # places tried from where the base stands before a base placement is looked for


class NoRoomError(TaskError):
    """No place on the top is clear for the object, whatever the grasp."""


@dataclass(frozen=True)
class TaskState:
    """The robot between two steps, as SA knows it or predicts it."""

    pose: Pose2D  # the base's [m, m, rad]
    world: WorldSpec  # with the objects where the steps put them
    holding: HeldObject | None = None  # the object in the hand, at eeMobject
    upright: np.ndarray | None = None  # worldRobject (3, 3) of the held object as it stood
    moved: dict[str, np.ndarray] = field(default_factory=dict)  # name -> worldMobject (4, 4)

    def moved_list(self) -> list[ObjectPose]:
        """The objects no longer where the world file put them, for the requests."""
        return [ObjectPose.of(name, pose) for name, pose in self.moved.items()]

    def placed(self, name: str, worldMobject: np.ndarray) -> TaskState:  # noqa: N803
        """The state once ``name`` stands at ``worldMobject`` and the hand is empty."""
        return replace(
            self,
            world=self.world.moved(name, worldMobject),
            holding=None,
            upright=None,
            moved={**self.moved, name: worldMobject},
        )


@dataclass(frozen=True)
class PlannedStep:
    """A step judged from a state: its request, and the state it leaves."""

    request: Content
    after: TaskState
    how: str  # what was chosen, for logs


class StepPlanner:
    """Judges the steps of a task for SA (the same tests HARA and HMRA make as they do them).

    Args:
        manipulator, planner, arm: the robot, its base's planner, the arm's planner (with
            the placement's slack on its margin).
        obstacles: the known map; ``travel``: the arm's travel pose [rad] (None: none).
        stroke, finger_axis: the gripper's; ``approach`` [m]: the back-off before a grasp
            and above a place; ``candidates``, ``place_candidates``: the grasps and places
            tried with a base placement, in order; the rest as SA's settings.
    """

    def __init__(
        self,
        manipulator: MobileManipulator,
        planner: LatticePlanner,
        arm: ArmPlanner,
        obstacles: Sequence[Circle | Polygon],
        *,
        travel: np.ndarray | None,
        stroke: float,
        finger_axis: str,
        approach: float,
        clearance: float,
        reach_tolerance: tuple[float, float],
        candidates: int,
        place_candidates: int = 8,
    ) -> None:
        """Keep the parts."""
        self.manipulator, self.planner, self.arm = manipulator, planner, arm
        self.obstacles = list(obstacles)
        self.travel = travel
        self.stroke, self.finger_axis = stroke, finger_axis
        self.approach, self.clearance = approach, clearance
        self.reach_tolerance = reach_tolerance
        self.candidates = candidates
        self.place_candidates = place_candidates

    def plan(self, step: TaskStep, state: TaskState, q: np.ndarray) -> PlannedStep:
        """The step from ``state``, the arm at ``q`` [rad].

        Raises:
            TaskError: why it cannot be done.
        """
        self._sync(state)
        if isinstance(step, PickStep):
            return self.pick(step, state, q)
        if isinstance(step, PlaceStep):
            return self.place(step, state, q)
        return self.goto(step, state)

    def _sync(self, state: TaskState) -> None:
        """The arm's collision model on the state's world: every object where it stands."""
        collision = self.arm.collision
        for spec in state.world.objects:  # all: a check before may have moved any
            collision.move_solid(spec.name, spec.pose())
        collision.hold(state.holding)

    # -- pick ------------------------------------------------------------------------------

    def pick(self, step: PickStep, state: TaskState, q: np.ndarray) -> PlannedStep:
        """Grasp ``step.object`` where it stands in ``state``: the first grasp that passes."""
        return next(self.pick_options(step, state, q))

    def pick_options(
        self, step: PickStep, state: TaskState, q: np.ndarray
    ) -> Iterator[PlannedStep]:
        """The grasps of ``step.object`` that pass, in order, each judged as it is asked for.

        Raises:
            TaskError: (once none is left to try and none passed) why.
        """
        if state.holding is not None:
            raise TaskError(f"the hand holds {state.holding.name}: place it before a pick")
        index = state.world.index_of(step.object)
        if index is None:
            raise TaskError(f"no object {step.object!r} in the world")
        spec = state.world.objects[index]
        worldMobject = spec.pose()  # noqa: N806
        support = state.world.support_name(step.object)
        if step.target is not None:
            targets = [GraspCandidate("given", step.target.matrix())]
        else:
            targets = box_grasps(
                worldMobject,
                spec.size,
                self.stroke,
                self.finger_axis,
                toward=(state.pose.x, state.pose.y),
            )
            if not targets:
                raise TaskError(
                    f"{step.object} is wider than the gripper's stroke ({self.stroke:.3f} m) "
                    "across every pair of its side faces"
                )
        test = GraspTest(self.manipulator, self.arm, self.approach, step.object, support)
        quaternion = tuple(float(v) for v in matrix_to_quaternion(worldMobject[:3, :3]))
        for worldMee, base, how in self._reaches(  # noqa: N806
            test, targets, state, q, self.approach, self.candidates
        ):
            request = GraspObject(
                object=step.object,
                target=Pose3D.from_matrix(worldMee),
                size=spec.size,
                object_quaternion=quaternion,  # type: ignore[arg-type]
                search=step.search,
                support=support,
                moved=state.moved_list(),
            )
            held = HeldObject(step.object, spec.size, np.linalg.inv(worldMee) @ worldMobject)
            after = replace(state, pose=base, holding=held, upright=worldMobject[:3, :3])
            yield PlannedStep(request, after, how)

    # -- place -----------------------------------------------------------------------------

    def place(self, step: PlaceStep, state: TaskState, q: np.ndarray) -> PlannedStep:
        """Put what the hand holds on ``step.on`` (where the robot chooses) or at ``step.pose``."""
        held = state.holding
        if held is None:
            raise TaskError("the hand holds nothing: a place comes after a pick")
        upright = np.eye(3) if state.upright is None else state.upright
        world = state.world
        solids = [s for s in world.solids() if s.name != held.name]
        refusals: Counter[str] = Counter()
        if step.pose is None:
            tops = world.tops(step.on)
            if not tops:
                raise TaskError(f"no obstacle named {step.on!r} in the world")
            places: Iterator[PlaceCandidate] = (
                c
                for top in tops
                for c in place_candidates(
                    top,
                    held.size,
                    upright,
                    solids,
                    clearance=PLACE_CLEARANCE,
                    toward=(state.pose.x, state.pose.y),
                    refusals=refusals,
                )
            )
            support: str | None = step.on
        else:
            pose = step.pose.matrix()
            bottom = float(pose[2, 3]) - half_height(pose[:3, :3], held.size)
            support = resting_height(pose[0, 3], pose[1, 3], bottom, world.prisms())[1]
            kept = []
            for candidate in _turned(step, upright):
                hit = way_down_blocked(
                    candidate.worldMobject, held.size, solids, support or "", self.approach
                )
                if hit is None:
                    kept.append(candidate)
                else:
                    refusals[hit] += 1
            if not kept:  # whatever the grasp: the object itself cannot come down there
                raise NoRoomError(
                    f"the way down of {held.name}, the last {self.approach:.2f} m above its "
                    f"place, passes through {refusals.most_common(1)[0][0]}"
                )
            places = iter(kept)
        candidates = list(islice(places, FROM_HERE))
        if not candidates:
            near = (
                f"; most often within {PLACE_CLEARANCE} m of {refusals.most_common(1)[0][0]}"
                if refusals
                else ""
            )
            raise NoRoomError(f"no room for {held.name} on {step.on}{near}")
        inverse = np.linalg.inv(held.eeMobject)
        targets = [GraspCandidate(c.name, c.worldMobject @ inverse) for c in candidates]
        test = GraspTest(self.manipulator, self.arm, self.approach, None, support, DOWN)
        reaches = self._reaches(test, targets, state, q, 0.0, self.place_candidates)
        worldMee, base, how = next(reaches)  # noqa: N806
        worldMobject = worldMee @ held.eeMobject  # noqa: N806
        others = [c.worldMobject for c in candidates if c.name != how][:ALTERNATIVES]
        request = PlaceObject(
            object=held.name,
            pose=Pose3D.from_matrix(worldMobject),
            support=support or "",
            moved=state.moved_list(),
            alternatives=[Pose3D.from_matrix(pose) for pose in others],
        )
        after = replace(state.placed(held.name, worldMobject), pose=base)
        return PlannedStep(request, after, how)

    # -- goto ------------------------------------------------------------------------------

    def goto(self, step: GotoStep, state: TaskState) -> PlannedStep:
        """A path on the known map from the state's pose to the step's."""
        goal = Pose2D(step.x, step.y, step.theta)
        self._fits_travel(state)
        world = planning_map(
            self.manipulator, self.planner, self.obstacles, state.pose, goal, (), self.clearance
        )
        path = self.planner.plan(world, state.pose, goal)
        if not path.success:
            raise TaskError(f"no path to ({goal.x:.2f}, {goal.y:.2f}): {path.reason}")
        request = DriveTo(x=goal.x, y=goal.y, theta=goal.theta)
        return PlannedStep(request, replace(state, pose=goal), f"a path of {path.length:.2f} m")

    def _fits_travel(self, state: TaskState) -> None:
        """The hand's object fits inside the footprint in the travel pose (else TaskError)."""
        if state.holding is None or self.travel is None:
            return
        out, what = self.arm.collision.beyond_footprint(self.travel)
        if out > 0.0:
            raise TaskError(
                f"carrying {state.holding.name}, the {what} reaches {out:.3f} m out of the "
                "base's footprint in the travel pose: the base cannot drive with it"
            )

    # -- both ------------------------------------------------------------------------------

    def _reaches(
        self,
        test: GraspTest,
        targets: Sequence[GraspCandidate],
        state: TaskState,
        q: np.ndarray,
        approach: float,
        placements: int,
    ) -> Iterator[tuple[np.ndarray, Pose2D, str]]:
        """The targets the arm reaches, in order: from the base's pose, then from placements.

        Each as (the end effector's pose, the base's, the candidate's name), judged as it is
        asked for (the collision model set to ``state`` again each time: a caller may have
        judged something else meanwhile).

        Raises:
            TaskError: (once none is left and none was reached) the reason of the first
                placement's failure, or what the arm met most often.
        """
        reached: set[str] = set()
        for candidate in targets[:FROM_HERE]:
            self._sync(state)
            if not test.passes(candidate.worldMee, state.pose, q):
                continue
            reached.add(candidate.name)
            yield candidate.worldMee, state.pose, candidate.name
        self._fits_travel(state)
        reasons: list[str] = []
        for candidate in targets[:placements]:
            if candidate.name in reached:
                continue
            self._sync(state)
            plan = plan_placement(
                self.manipulator,
                self.planner,
                candidate.worldMee,
                self.obstacles,
                state.pose,
                clearance=self.clearance,
                approach=approach,
                pose_tolerance=self.reach_tolerance,
                accept=test.accepts(candidate.worldMee),
            )
            if plan.success and plan.base_pose is not None:
                reached.add(candidate.name)
                yield candidate.worldMee, plan.base_pose, candidate.name
            else:
                reasons.append(plan.reason)
        if reached:
            return
        arm = test.most_often()
        if arm is not None and any("refused it" in r for r in reasons):
            raise TaskError(f"no way in passes; most often: {arm}")
        raise TaskError(reasons[0] if reasons else "nothing to try")

    # -- a task ----------------------------------------------------------------------------

    def plan_steps(
        self, steps: Sequence[TaskStep], state: TaskState, q: np.ndarray, first: int = 0
    ) -> list[PlannedStep]:
        """The steps in order, each from the state the one before leaves.

        A pick followed by a place is chosen with the place in view: of the grasps that pass,
        the first (of :data:`PICK_OPTIONS`) with which the place passes too (a tilted grasp
        may leave the hand no way down into a bin). ``first``: the first step's index in its
        task (for the reasons' numbers).

        Raises:
            TaskError: the first step that cannot be done, named ("step 2 (place on bin)"),
                and why.
        """
        planned: list[PlannedStep] = []
        i = 0
        while i < len(steps):
            step = steps[i]
            then = steps[i + 1] if i + 1 < len(steps) else None
            if isinstance(step, PickStep) and isinstance(then, PlaceStep):
                planned += self._pick_and_place(step, then, state, q, first + i)
                i += 2
            else:
                try:
                    planned.append(self.plan(step, state, q))
                except TaskError as exc:
                    raise TaskError(f"step {first + i + 1} ({step.describe()}): {exc}") from None
                i += 1
            state = planned[-1].after
        return planned

    def _pick_and_place(
        self, pick: PickStep, place: PlaceStep, state: TaskState, q: np.ndarray, index: int
    ) -> list[PlannedStep]:
        """A grasp with which the place after it passes, and that place."""
        reason: TaskError | None = None
        try:
            for k, option in enumerate(self.pick_options(pick, state, q)):
                if k == PICK_OPTIONS:
                    break
                try:
                    return [option, self.plan(place, option.after, q)]
                except NoRoomError as exc:
                    reason = exc  # whatever the grasp, no place there
                    break
                except TaskError as exc:
                    reason = reason or exc  # the first grasp's: the one the robot would take
        except TaskError as exc:
            if reason is None:
                raise TaskError(f"step {index + 1} ({pick.describe()}): {exc}") from None
        raise TaskError(f"step {index + 2} ({place.describe()}): {reason}")


def _turned(step: PlaceStep, upright: np.ndarray) -> list[PlaceCandidate]:
    """An exact place: the pose given, and turned about the vertical if the turn is free."""
    assert step.pose is not None
    pose = step.pose.matrix()
    if not step.turn:
        return [PlaceCandidate("the pose given", pose)]
    return [
        PlaceCandidate(
            f"the pose given, turned {yaw:g} deg",
            homogeneous(rot_z(math.radians(yaw)) @ upright, pose[:3, 3]),
        )
        for yaw in YAWS
    ]


__all__ = ["PlannedStep", "StepPlanner", "TaskState"]
