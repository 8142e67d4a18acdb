"""HARA, the High Manipulator Robot Agent: workspace test, IK, vision correction, gripper.

On :class:`GraspObject` (M1) it tests whether the target is in the arm's current workspace
from the base's odometry pose: a pre-grasp (the target backed off along its approach axis)
clear of everything, and a clear straight line from it to the target
(:class:`~agents.control.arm_planner.ArmPlanner`); if not it asks HMRA to move the base
(:class:`MoveBase`, M2) and waits for :class:`PositionReached` (M4). It then brings the camera
to the pre-grasp on a collision-free path, asks the VSA to locate the object and corrects the
target, plans again, and sends :class:`MoveArm` (to the pre-grasp) + :class:`OpenGripper`
(M5); on :class:`ArmInPosition` + :class:`GripperOpened` (M6) a :class:`MoveArm` along the
approach line, then :class:`CloseGripper` (M7); on :class:`GripperClosed` (M8) holding the
object it lifts and retreats along straight lines and answers :class:`ObjectGrasped` (M9).
Every MoveArm carries a timed trajectory. Anything that fails ends the request with
``failure`` and the reason; :class:`AbortMission` or a lost peer stops the arm and the base.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from pydantic import Field

from agents.control.arm_planner import ArmTrajectory, GraspMotion
from agents.control.collision_model import HeldObject
from agents.control.grasping import ChosenGrasp, GraspCandidate, GraspTest
from agents.control.placing import DOWN
from agents.errors import AgentError, ArmPlanningError, NoReply
from agents.runtime import Agent, Content, Envelope
from kinematics import MobileManipulator, Pose2D
from kinematics.config import MobileManipulatorConfig, load_yaml
from kinematics.frames import homogeneous, quaternion_to_matrix

from .protocol import (
    AbortMission,
    ArmInPosition,
    ArmStowed,
    CancelMove,
    CloseGripper,
    GraspObject,
    GripperClosed,
    GripperOpened,
    HeldBox,
    LocateObject,
    MoveArm,
    MoveBase,
    ObjectGrasped,
    ObjectLocated,
    ObjectPlaced,
    OpenGripper,
    PlaceObject,
    Pose3D,
    PositionReached,
    StowArm,
    TrajectoryPoint,
)
from .robot_state import RobotState
from .settings import WorldSettings
from .world import rearranged

T = TypeVar("T")
log = logging.getLogger(__name__)


def _ignore(_result: object) -> None:
    """A warm-up's result: nothing to do with it."""


@dataclass
class _Job:
    """One request being served: a grasp, a place or a stow."""

    request: Envelope
    target: np.ndarray  # worldMee (4, 4) wanted at the grasp or the place
    goal: GraspObject | PlaceObject | StowArm
    others: list[np.ndarray] = field(default_factory=list)  # a place's alternatives (worldMee)
    base_moves: int = 0
    located: bool = False
    correction: float = 0.0  # [m]
    waiting: set[str] = field(default_factory=set)  # replies of M6 still due
    q: np.ndarray | None = None  # the grasp's joints


class HARA(Agent):
    """The high manipulator agent.

    Settings: ``robot_config``; ``approach`` [m] (0.10) pre-grasp back-off; ``vision`` (True):
    locate the object with the VSA before grasping; ``max_correction`` [m] (0.15) the most
    vision may move the target; ``base_moves`` (2) MoveBase requests per grasp; timeouts [s]
    on the robot's clock.
    """

    kind = "hara"
    accepts = {
        GraspObject: ("sa",),
        PlaceObject: ("sa",),
        StowArm: ("sa",),
        AbortMission: ("sa",),
    }

    class Settings(WorldSettings):
        """HARA's settings."""

        approach: float = Field(default=0.10, ge=0, description="[m] pre-grasp back-off")
        vision: bool = True
        max_correction: float = Field(default=0.15, gt=0, description="[m]")
        base_moves: int = Field(default=2, ge=0)
        base_timeout: float = Field(default=300.0, gt=0, description="[s]")
        arm_timeout: float = Field(default=60.0, gt=0, description="[s]")
        vision_timeout: float = Field(default=10.0, gt=0, description="[s]")
        lift: float = Field(default=0.08, ge=0, description="[m] straight up after closing")
        retreat: float = Field(default=0.10, ge=0, description="[m] then back, horizontally")
        line_speed: float = Field(default=0.05, gt=0, description="[m/s] of the tool on a line")

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.job: _Job | None = None
        self.held: HeldObject | None = None  # what the hand holds since its grasp
        self.tracking = 0.0  # [rad] the largest joint error LARA saw along a trajectory

    def on_setup(self) -> None:
        """Load the robot and the world's collision model; follow odometry and joints."""
        config = load_yaml(self.config.robot_config, MobileManipulatorConfig)
        self.manipulator = MobileManipulator.from_schema(config)
        self.world = self.config.world()
        self.planner = self.config.arm_planner(self.manipulator, self.config.line_speed)
        self.collision = self.planner.collision
        self.travel = None if config.arm.travel is None else config.arm.travel.radians()
        self.background(self._warm_up, _ignore)
        self.robot_state = RobotState(self)
        self.decision.on(GraspObject, self._grasp)
        self.decision.on(PlaceObject, self._place)
        self.decision.on(StowArm, self._stow)
        self.decision.on(AbortMission, self._abort)
        self.watch_peers(self._lost, while_serving=True)
        self.activity = "idle"

    def _warm_up(self) -> None:
        """Sample the workspace and load the timing library before the first grasp needs them."""
        self.manipulator.workspace  # noqa: B018 (a lazy property: built on first use)
        self.planner.warm_up()

    # -- the mission -----------------------------------------------------------------------

    def _ready(self, request: Envelope) -> Pose2D | None:
        """The base's pose if a new request can be served now; else it is failed, and None."""
        if self.job is not None:
            self.action.fail(request, "busy with another request", "busy")
            return None
        o = self.robot_state.odometry
        if o is None or self.robot_state.joints is None:
            self.action.fail(request, "no odometry or joint state yet", "not_ready")
            return None
        return Pose2D(o.x, o.y, o.theta)

    def _grasp(self, request: Envelope, goal: GraspObject) -> None:
        if (pose := self._ready(request)) is None:
            return
        if self.held is not None and self.held.name != goal.object:
            self.action.fail(request, f"the hand holds {self.held.name}", "holding")
            return
        self.held = None
        self.world = rearranged(self.world, self.collision, goal.moved)
        self.job = _Job(request, goal.target.matrix(), goal)
        self._plan(pose)

    def _place(self, request: Envelope, goal: PlaceObject) -> None:
        """Put the held object down at ``goal.pose``: from above, on a straight line."""
        if (pose := self._ready(request)) is None:
            return
        if self.held is None or self.held.name != goal.object:
            holds = "nothing" if self.held is None else self.held.name
            self.action.fail(request, f"the hand holds {holds}, not {goal.object}", "not_held")
            return
        self.world = rearranged(self.world, self.collision, goal.moved)
        inverse = np.linalg.inv(self.held.eeMobject)
        target = goal.pose.matrix() @ inverse
        others = [alternative.matrix() @ inverse for alternative in goal.alternatives]
        self.job = _Job(request, target, goal, others)
        self._plan(pose)

    def _stow(self, request: Envelope, goal: StowArm) -> None:
        """The arm (and what it holds) into the travel pose, if it reaches out of the footprint."""
        if self._ready(request) is None:
            return
        job = self.job = _Job(request, np.eye(4), goal)

        def stowed() -> None:
            self.job, self.activity = None, "idle"
            self.action.reply(job.request, ArmStowed(q=self._q().tolist()))

        self.collision.hold(self.held)
        self._fold(stowed)

    def _q(self) -> np.ndarray:
        joints = self.robot_state.joints
        assert joints is not None
        return np.array(joints.q)

    def _plan(self, pose: Pose2D) -> None:
        """The grasp's motion from ``pose`` (on the worker thread), then :meth:`_planned`.

        A pre-grasp clear of everything and a clear straight line from it to the target;
        without them, the base moves (MoveBase) or the grasp fails with the reason.
        """
        g = self.job
        assert g is not None
        self.activity = "workspace test"
        target, q = g.target.copy(), self._q()
        test = self._test(g)
        held = self.held
        candidates = [GraspCandidate("given", target)]
        candidates += [GraspCandidate(f"alternative {i + 1}", o) for i, o in enumerate(g.others)]

        def plan() -> ChosenGrasp:
            self.collision.hold(held)
            if len(candidates) == 1:
                return ChosenGrasp(target, test.motion(target, pose, q), "given")
            return test.first(candidates, pose, q)  # a place: its alternatives, in order

        def planned(chosen: ChosenGrasp) -> None:
            g.target = chosen.worldMtarget
            g.others = [c.worldMee for c in candidates if c.name != chosen.candidate]
            self._planned(pose, chosen.motion)

        self.background(
            plan,
            self._guarded(g, planned),
            self._guarded(g, lambda exc: self._no_grasp(exc)),
        )

    def _test(self, g: _Job) -> GraspTest:
        """The test of the grasp (along the tool's z) or of the place (straight down)."""
        approach = self.config.approach
        if isinstance(g.goal, PlaceObject):
            support = g.goal.support or None
            return GraspTest(self.manipulator, self.planner, approach, None, support, DOWN)
        name = self._object(g)
        support = self._support(g)
        return GraspTest(self.manipulator, self.planner, approach, name, support)

    def _support(self, g: _Job) -> str | None:
        """What the grasp's object rests on: the request's word, else the world file's."""
        if isinstance(g.goal, GraspObject) and g.goal.support is not None:
            return g.goal.support or None
        return self.world.support_name(self._object(g) or "")

    def _object(self, g: _Job) -> str | None:
        """The object grasped: the goal's, or (none named) the one at the target."""
        assert not isinstance(g.goal, StowArm)
        if g.goal.object:
            return g.goal.object
        world = self.world
        index = world.object_at(tuple(float(v) for v in g.target[:3, 3]))  # type: ignore[arg-type]
        return None if index is None else world.objects[index].name

    def _planned(self, pose: Pose2D, motion: GraspMotion) -> None:
        """Look from the pre-grasp, or grasp."""
        g = self.job
        assert g is not None
        if isinstance(g.goal, PlaceObject):
            self._put_down(pose, motion)
        elif self.config.vision and not g.located:
            self._look(pose, motion)
        else:
            self._close_in(pose, motion)

    def _no_grasp(self, error: BaseException) -> None:
        """No grasp from here: ask HMRA for a new base pose, or fail saying why."""
        g = self.job
        assert g is not None
        if not isinstance(error, ArmPlanningError):
            self._fail(f"workspace test failed: {error!r}")
            return
        if g.base_moves >= self.config.base_moves:
            self._fail(
                f"the target is out of the arm's workspace after {g.base_moves} base moves: {error}"
            )
            return
        g.base_moves += 1
        self.collision.hold(self.held)
        self._fold(self._move_base)

    def _fold(self, then: Callable[[], None]) -> None:
        """Fold the arm into its travel pose if it reaches out of the footprint, then ``then``.

        The base drives with the arm inside its footprint: the robot file's ``arm.travel``.
        """
        g = self.job
        assert g is not None
        out, what = self.collision.beyond_footprint(self._q())
        if out <= 0.0:
            then()
            return
        if self.travel is None:
            self._fail(
                f"the {what} reaches {out:.3f} m out of the base's footprint, and the robot "
                "file gives no arm.travel pose to drive in"
            )
            return
        self.activity = "folding the arm"
        travel = g.request.conversation_id + ".travel"  # not an arrow of Fig. 6
        self._move(self._free_to(self.travel), lambda _at: then(), travel)

    def _move_base(self) -> None:
        """M2: a New Position for the grasp; on M4, the workspace test from there."""
        g = self.job
        assert g is not None
        self.activity = "moving the base"
        if isinstance(g.goal, PlaceObject):
            assert self.held is not None
            move = MoveBase(
                target=Pose3D.from_matrix(g.target),
                alternatives=[Pose3D.from_matrix(o) for o in g.others],
                approach=self.config.approach,
                direction=DOWN,
                held=HeldBox(
                    name=self.held.name,
                    size=self.held.size,
                    grip=Pose3D.from_matrix(self.held.eeMobject),
                ),
                support=g.goal.support,
                moved=g.goal.moved,
            )
        else:
            assert isinstance(g.goal, GraspObject)
            move = MoveBase(
                target=Pose3D.from_matrix(g.target),
                approach=self.config.approach if self.config.vision else 0.0,
                object=self._object(g) or "",
                support=g.goal.support,
                moved=g.goal.moved,
            )
        self.action.ask(
            "hmra",
            move,
            PositionReached,
            self.config.base_timeout,
            on_reply=self._guarded(g, lambda at: self._plan(Pose2D(at.x, at.y, at.theta))),
            on_failure=self._guarded(g, self._failed),
            conversation_id=g.request.conversation_id,
        )

    def _move(
        self,
        path: Callable[[], list[np.ndarray]],
        on_arrived: Callable[[ArmInPosition], None],
        conversation_id: str,
        *,
        line: bool = False,
    ) -> None:
        """Plan ``path`` and time it (worker thread), then MoveArm with the trajectory."""
        g = self.job
        assert g is not None

        def arrived(at: ArmInPosition) -> None:
            self.tracking = max(self.tracking, at.tracking_error)
            on_arrived(at)

        def send(trajectory: ArmTrajectory) -> None:
            points = [
                TrajectoryPoint(t=float(t), q=q.tolist())
                for t, q in zip(trajectory.t, trajectory.q, strict=True)
            ]
            self.action.ask(
                "lara",
                MoveArm(q=trajectory.q[-1].tolist(), trajectory=points),
                ArmInPosition,
                self.config.arm_timeout + trajectory.duration,
                on_reply=self._guarded(g, arrived),
                on_failure=self._guarded(g, self._failed),
                conversation_id=conversation_id,
            )

        self.background(
            lambda: self.planner.timed(path(), line=line),
            self._guarded(g, send),
            self._guarded(g, lambda exc: self._fail(f"no arm motion: {exc}")),
        )

    def _free_to(self, goal: np.ndarray) -> Callable[[], list[np.ndarray]]:
        """A collision-free path from where the arm is to ``goal`` (planned when called)."""
        start = self._q()

        def path() -> list[np.ndarray]:
            self.collision.approach()
            return self.planner.free(start, goal)

        return path

    def _look(self, pose: Pose2D, motion: GraspMotion) -> None:
        """Camera to the pre-grasp pose, then ask the VSA where the object is."""
        g = self.job
        assert g is not None
        self.activity = "pre-grasp"
        look = g.request.conversation_id + ".look"  # not an arrow of Fig. 6 (ASIDES)

        assert isinstance(g.goal, GraspObject)
        goal = g.goal

        def at_pregrasp(_arm: ArmInPosition) -> None:
            self.activity = "locating"
            x, y, z = (float(v) for v in g.target[:3, 3])
            self.action.ask(
                "vsa",
                LocateObject(
                    object=goal.object,
                    prior=(x, y, z),
                    size=goal.size,
                    object_quaternion=goal.object_quaternion,
                ),
                ObjectLocated,
                self.config.vision_timeout,
                on_reply=self._guarded(g, lambda found: self._located(pose, found)),
                on_failure=self._guarded(g, lambda error: self._not_located(pose, error)),
                conversation_id=look,
            )

        self._move(self._free_to(motion.pre), at_pregrasp, look)

    def _not_located(self, pose: Pose2D, error: AgentError) -> None:
        """The camera did not find it: a search fails; otherwise grasp at the given target.

        A VSA that does not answer at all fails the grasp.
        """
        g = self.job
        assert g is not None and isinstance(g.goal, GraspObject)
        if isinstance(error, NoReply):
            self._fail(str(error))
            return
        if g.goal.search:
            self._fail(f"the camera did not find {g.goal.object}: {error}")
            return
        self.supervision.count("vision_misses")
        g.located = True
        self._plan(pose)

    def _located(self, pose: Pose2D, found: ObjectLocated) -> None:
        g = self.job
        assert g is not None and isinstance(g.goal, GraspObject)
        position = np.array(found.position)
        g.correction = float(np.linalg.norm(position - g.target[:3, 3]))
        if g.correction > self.config.max_correction:
            self._fail(
                f"vision puts {g.goal.object} {g.correction:.3f} m from the target "
                f"(more than max_correction {self.config.max_correction} m)"
            )
            return
        g.target[:3, 3] = position
        g.located = True
        self._plan(pose)

    def _close_in(self, pose: Pose2D, motion: GraspMotion) -> None:
        """M5 (the arm to the pre-grasp, the gripper open), M6, the line to the grasp, M7."""
        g = self.job
        assert g is not None
        g.q, g.waiting = motion.grasp, {"ArmInPosition", "GripperOpened"}
        self.activity = "moving the arm"
        conversation = g.request.conversation_id

        def approach() -> None:
            self.activity = "approaching"
            self._move(
                lambda: motion.approach, lambda _at: self._close(pose), conversation, line=True
            )

        def done(reply: Content) -> None:
            g.waiting.discard(reply.kind)
            if not g.waiting:
                approach()

        self._move(self._free_to(motion.pre), done, conversation)
        self.action.ask(
            "lara",
            OpenGripper(),
            GripperOpened,
            self.config.arm_timeout,
            on_reply=self._guarded(g, done),
            on_failure=self._guarded(g, self._failed),
            conversation_id=conversation,
        )

    def _close(self, pose: Pose2D) -> None:
        g = self.job
        assert g is not None and isinstance(g.goal, GraspObject)
        goal = g.goal
        self.activity = "closing the gripper"

        def closed(content: GripperClosed) -> None:
            if content.held is None or (goal.object and content.held != goal.object):
                self._fail(f"the gripper closed on {content.held or 'nothing'}")
                return
            self._lift(pose, content.held)

        self.action.ask(
            "lara",
            CloseGripper(),
            GripperClosed,
            self.config.arm_timeout,
            on_reply=self._guarded(g, closed),
            on_failure=self._guarded(g, self._failed),
            conversation_id=g.request.conversation_id,
        )

    def _lift(self, pose: Pose2D, held: str) -> None:
        """Lift the object and retreat along straight lines, then M9."""
        g = self.job
        assert g is not None and g.q is not None and isinstance(g.goal, GraspObject)
        self.activity = "lifting"
        q_grasp = g.q
        worldMobject = homogeneous(  # noqa: N806
            quaternion_to_matrix(g.goal.object_quaternion), g.target[:3, 3]
        )
        eeMobject = np.linalg.inv(self.manipulator.ee_pose(pose, q_grasp)) @ worldMobject  # noqa: N806
        support = self._support(g)
        self.held = HeldObject(held, g.goal.size, eeMobject)

        def path() -> list[np.ndarray]:
            """Lift as high as the world lets it (a board above: less), then retreat."""
            self.collision.hold(self.held)
            lift, retreat = self.config.lift, self.config.retreat
            for up in (lift, 0.5 * lift, 0.25 * lift):
                try:
                    return self.planner.lift(q_grasp, up, retreat, support)
                except ArmPlanningError as exc:
                    reason = exc
            self.supervision.count("lifts_refused")
            log.info("hara: no lift of %s: %s", held, reason)
            return [q_grasp]

        def grasped(_at: ArmInPosition | None = None) -> None:
            self.job = None
            self.activity = "idle"
            self.action.reply(
                g.request,
                ObjectGrasped(
                    object=held,
                    base=(pose.x, pose.y, pose.theta),
                    q=q_grasp.tolist(),
                    correction=g.correction,
                    grip=Pose3D.from_matrix(eeMobject),
                ),
            )

        if self.config.lift <= 0 and self.config.retreat <= 0:
            grasped()
            return
        self._move(path, grasped, g.request.conversation_id, line=True)

    def _put_down(self, pose: Pose2D, motion: GraspMotion) -> None:
        """Above the place, straight down onto it, open (the object is let go), straight up."""
        g = self.job
        assert g is not None and isinstance(g.goal, PlaceObject) and self.held is not None
        goal, held = g.goal, self.held
        conversation = g.request.conversation_id
        self.activity = "moving the arm"

        def released(_opened: GripperOpened) -> None:
            q = self._q()
            worldMobject = self.manipulator.ee_pose(pose, q) @ held.eeMobject  # noqa: N806
            self.held = None
            self.collision.hold(None)
            self.collision.move_solid(held.name, worldMobject)
            self.world = self.world.moved(held.name, worldMobject)
            self.activity = "rising"

            def path() -> list[np.ndarray]:
                for up in (self.config.lift, 0.5 * self.config.lift, 0.25 * self.config.lift):
                    try:
                        return self.planner.lift(q, up, 0.0, goal.support or None, held.name)
                    except ArmPlanningError as exc:
                        reason = exc
                self.supervision.count("rises_refused")
                log.info("hara: no way up from %s: %s", held.name, reason)
                return [q]

            def placed(_at: ArmInPosition) -> None:
                self.job, self.activity = None, "idle"
                self.action.reply(
                    g.request,
                    ObjectPlaced(
                        object=held.name,
                        pose=Pose3D.from_matrix(worldMobject),
                        base=(pose.x, pose.y, pose.theta),
                        q=q.tolist(),
                    ),
                )

            self._move(path, placed, conversation, line=True)

        def release(_at: ArmInPosition) -> None:
            self.activity = "releasing"
            self.action.ask(
                "lara",
                OpenGripper(),
                GripperOpened,
                self.config.arm_timeout,
                on_reply=self._guarded(g, released),
                on_failure=self._guarded(g, self._failed),
                conversation_id=conversation,
            )

        def down(_at: ArmInPosition) -> None:
            self.activity = "coming down"
            self._move(lambda: motion.approach, release, conversation, line=True)

        self._move(self._free_to(motion.pre), down, conversation)

    # -- failures and aborts ---------------------------------------------------------------

    def _guarded(self, g: _Job, callback: Callable[[T], None]) -> Callable[[T], None]:
        """``callback`` only while ``g`` is still the grasp being served (late replies drop)."""

        def run(arg: T) -> None:
            if self.job is g:
                callback(arg)
            else:
                self.supervision.count("late_replies")

        return run

    def _failed(self, error: AgentError) -> None:
        """A peer did not do what was asked (its answer, or its silence, says why)."""
        self._fail(str(error))

    def _fail(self, reason: str, error: str = "grasp_failed") -> None:
        g, self.job = self.job, None
        self.activity = "idle"
        if g is not None:
            self.supervision.count("failures")
            self.action.fail(g.request, reason, error)

    def _hold(self) -> None:
        """Bring the arm to rest where it is and stop the base."""
        if (joints := self.robot_state.joints) is not None:
            self.action.ask("lara", MoveArm(q=joints.q, tolerance=0.05), ArmInPosition, 5.0)
        self.bus.tell("hmra", CancelMove())

    def _abort(self, _request: Envelope, abort: AbortMission) -> None:
        if self.job is not None:
            self._hold()
            self._fail(f"aborted: {abort.reason}", "aborted")

    def _lost(self, name: str, reason: str) -> None:
        if self.job is not None and name in ("sa", "hmra", "lara", "lmra", "vsa"):
            self.supervision.count("peer_lost_stops")
            self._hold()
            self._fail(f"{name} lost ({reason})", "aborted")
