"""SA, the Supervisory Agent: feasibility, the plan, its tracking, the outcome.

On :class:`GraspMission` it decides feasibility before anything moves: the target must be in
the arm's workspace from the base's current pose, or some collision-free base placement must
reach it (``MobileManipulator.place_base`` on the known map). A mission it cannot do is
refused with :class:`MissionImpossible` and the reason. Otherwise the plan is one operation,
:class:`GraspObject` (M1) to HARA, tracked until :class:`ObjectGrasped` (M9), and answered
:class:`MissionAccomplished`. A mission agent lost on the way aborts the mission: the
intermediate agents are told (:class:`AbortMission`) and the mission fails with the reason. Any
failed mission, whoever failed it, ends with a :class:`ProtectiveStop` from SA to LMRA and LARA
directly, so the base stops even when the agent between them is the one that died.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

from agents.control.arm_planner import ArmPlanner
from agents.control.collision_model import HeldObject
from agents.control.grasping import GraspCandidate, GraspTest, box_grasps
from agents.control.placement import plan_placement
from agents.control.planner import LatticePlanner
from agents.errors import AgentError, ArmPlanningError, TaskError
from agents.runtime import OPERATORS, Agent, Envelope, Failure, Performative
from kinematics import MobileManipulator, Pose2D
from kinematics.config import LENGTH_SCALE, MobileManipulatorConfig, load_yaml
from kinematics.frames import homogeneous, quaternion_to_matrix

from .protocol import (
    AbortMission,
    ArmStowed,
    DriveTo,
    GraspMission,
    GraspObject,
    MissionAccomplished,
    MissionImpossible,
    ObjectGrasped,
    ObjectPlaced,
    PlaceObject,
    Pose3D,
    PositionReached,
    ProtectiveStop,
    StowArm,
    TaskMission,
)
from .settings import MapSettings
from .streams import MapState, OdometryReading
from .tasks import PlannedStep, StepPlanner, TaskState
from .world import WorldSpec

MISSION_AGENTS = ("hmra", "hara", "vsa", "lmra", "lara")
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Feasibility:
    """SA's decision: None (it can be done) or why not; the grasp's pose if SA chose it."""

    reason: str | None
    target: np.ndarray | None = None  # worldMee (4, 4) at the grasp
    candidate: str = "given"


def _object_at(world: WorldSpec, target: np.ndarray) -> str | None:
    index = world.object_at((float(target[0, 3]), float(target[1, 3]), float(target[2, 3])))
    return None if index is None else world.objects[index].name


class SA(Agent):
    """The supervisory agent.

    Settings: ``robot_config``; ``obstacles`` (the known map); ``clearance`` [m] (0.05);
    ``approach`` [m] (0.10, the pre-grasp back-off HARA will need); ``mission_timeout`` [s]
    (600, robot's clock); ``watch`` (the agents whose loss aborts a mission).
    """

    kind = "sa"
    accepts = {
        GraspMission: (OPERATORS,),
        TaskMission: (OPERATORS,),
        AbortMission: (OPERATORS,),
    }

    class Settings(MapSettings):
        """SA's settings."""

        approach: float = Field(default=0.10, ge=0, description="[m]")
        placement_candidates: int = Field(
            default=40, ge=1, description="chosen grasps tried with a base placement, in order"
        )
        place_candidates: int = Field(
            default=8, ge=1, description="places on a top tried with a base placement, in order"
        )
        mission_timeout: float = Field(default=600.0, gt=0, description="[s]")
        watch: list[str] = Field(default_factory=lambda: list(MISSION_AGENTS))

        def step_planner(
            self, manipulator: MobileManipulator, planner: LatticePlanner, arm: ArmPlanner
        ) -> StepPlanner:
            """The judge of a task's steps: these settings, the robot file's gripper and travel."""
            config = load_yaml(self.robot_config, MobileManipulatorConfig)
            travel = config.arm.travel
            return StepPlanner(
                manipulator,
                planner,
                arm,
                [o.obstacle() for o in self.obstacles],
                travel=None if travel is None else np.asarray(travel.radians()),
                stroke=config.gripper.stroke * LENGTH_SCALE[config.gripper.length_unit],
                finger_axis=config.gripper.axis,
                approach=self.approach,
                clearance=self.clearance,
                reach_tolerance=self.reach_tolerance,
                candidates=self.placement_candidates,
                place_candidates=self.place_candidates,
            )

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.obstacles = [o.obstacle() for o in self.config.obstacles]
        self.mission: Envelope | None = None
        self.last: tuple[str, list[float]] = ("", [])  # the newest object handled, the arm's q

    def on_setup(self) -> None:
        """Load the robot; follow the odometry; handlers; watch the mission agents."""
        self.manipulator, self.planner = self.config.load()
        self.arm = self.config.arm_planner(self.manipulator, extra_margin=self.config.grasp_slack)
        self.steps = self.config.step_planner(self.manipulator, self.planner, self.arm)
        self.stroke, self.finger_axis = self.steps.stroke, self.steps.finger_axis
        self._odometry = self.perception.latest(self.bus.key("lmra", "odom"), OdometryReading)
        self.world_now = self.config.world()  # the objects where the missions have put them
        self.moved: dict[str, np.ndarray] = {}  # of those, the ones not where the file said
        self.holding: HeldObject | None = None  # what the hand holds, since its grasp
        self.upright: np.ndarray | None = None  # worldRobject (3, 3) of it as it stood
        self.decision.on(GraspMission, self._grasp_mission)
        self.decision.on(TaskMission, self._task_mission)
        self.decision.on(AbortMission, self._abort_request)
        self.watch_peers(self._lost, while_serving=True)
        self.background(lambda: self.manipulator.workspace, lambda _workspace: None)  # warm up
        self.activity = "idle"

    @property
    def odometry(self) -> OdometryReading | None:
        """LMRA's newest odometry (None before the first)."""
        return self._odometry.get()

    # -- decision --------------------------------------------------------------------------

    def feasibility(self, mission: GraspMission, current: Pose2D) -> Feasibility:
        """Whether the grasp can be done: from ``current``, or from a base pose with a path.

        A grasp passes from a base pose if its pre-grasp is clear of everything and the line
        from there to the target is clear too (:class:`~agents.control.grasping.GraspTest`,
        the one HARA and HMRA use). The mission's orientation is used as given; without one
        (``choose``), the grasps of :func:`~agents.control.grasping.box_grasps` are tried in
        order and the first that passes is chosen. Else the reason: nothing reaches from any
        base pose, no path to any that does, or what every grasp collides with.
        """
        world = self.config.world()
        target = mission.target.matrix()
        name = mission.object or _object_at(world, target)
        test = GraspTest(
            self.manipulator, self.arm, self.config.approach, name, world.support_name(name or "")
        )
        if mission.choose:
            obj = homogeneous(quaternion_to_matrix(mission.object_quaternion), target[:3, 3])
            targets = box_grasps(
                obj, mission.size, self.stroke, self.finger_axis, toward=(current.x, current.y)
            )
            if not targets:
                return Feasibility(
                    f"{name or 'the object'} is wider than the gripper's stroke "
                    f"({self.stroke:.3f} m) across every pair of its side faces"
                )
        else:
            targets = [GraspCandidate("given", target)]
        q = self.manipulator.arm.seeds[0]
        try:
            chosen = test.first(targets, current, q)
            return Feasibility(None, chosen.worldMtarget, chosen.candidate)
        except ArmPlanningError as exc:
            here = str(exc)
        reasons: list[str] = []
        for candidate in targets[: self.config.placement_candidates]:
            plan = plan_placement(
                self.manipulator,
                self.planner,
                candidate.worldMee,
                self.obstacles,
                current,
                clearance=self.config.clearance,
                approach=self.config.approach,
                pose_tolerance=self.config.reach_tolerance,
                accept=test.accepts(candidate.worldMee),
            )
            if plan.success:
                return Feasibility(None, candidate.worldMee, candidate.name)
            reasons.append(plan.reason)
        grasp = test.most_often()
        if grasp is not None and any("refused it" in r for r in reasons):  # reached, collides
            return Feasibility(f"no collision-free grasp of {name or 'the object'}: {grasp}")
        log.debug("sa: no grasp from where the base is (%s)", here)
        return Feasibility(reasons[0])

    def _start(self, request: Envelope) -> Pose2D | None:
        """The base's pose if a mission can start now (it is then SA's); else refused, None."""
        if self.mission is not None:
            self.action.reply(
                request,
                Failure(reason="busy: a mission is running", error="busy"),
                Performative.REFUSE,
            )
            return None
        missing = sorted(set(self.config.watch) - self._alive())
        if missing:
            self._refuse(request, f"agents not alive: {', '.join(missing)}")
            return None
        o = self.odometry
        if o is None:
            self._refuse(request, "no odometry from lmra: the base's pose is unknown")
            return None
        self.mission = request
        self.activity = "feasibility"
        return Pose2D(o.x, o.y, o.theta)

    def _grasp_mission(self, request: Envelope, mission: GraspMission) -> None:
        if (pose := self._start(request)) is None:
            return
        self.background(
            lambda: self.feasibility(mission, pose),
            lambda result: self._decided(request, mission, result),
            lambda exc: self._end(request, f"feasibility check failed: {exc!r}"),
        )

    # -- tasks of several steps --------------------------------------------------------------

    def task_state(self, pose: Pose2D) -> TaskState:
        """What SA knows of the robot now, the base at ``pose``."""
        return TaskState(pose, self.world_now, self.holding, self.upright, dict(self.moved))

    def check_task(self, mission: TaskMission, state: TaskState) -> list[PlannedStep]:
        """Every step judged from the state the steps before it leave, before anything moves.

        Raises:
            TaskError: the first step that cannot be done, named, and why.
        """
        return self.steps.plan_steps(mission.steps, state, self.manipulator.arm.seeds[0])

    def _task_mission(self, request: Envelope, mission: TaskMission) -> None:
        if (pose := self._start(request)) is None:
            return

        def impossible(exc: BaseException) -> None:
            if self.mission is not request:
                return
            if not isinstance(exc, TaskError):
                self._end(request, f"the task's check failed: {exc!r}")
                return
            self.mission, self.activity = None, "idle"
            self._publish_map()
            self._refuse(request, str(exc))

        def checked(planned: list[PlannedStep]) -> None:
            if self.mission is not request:
                return
            self.supervision.count("tasks_checked")
            for i, step in enumerate(planned):
                log.info("sa: step %d (%s): %s", i + 1, mission.steps[i].describe(), step.how)
            self._run_step(request, mission, 0, planned[0])

        self.background(
            lambda: self.check_task(mission, self.task_state(pose)), checked, impossible
        )

    def _next_step(self, request: Envelope, mission: TaskMission, index: int) -> None:
        """Step ``index`` judged again from where the robot really is, then done."""
        if self.mission is not request:
            return
        if index == len(mission.steps):
            self._task_done(request, mission)
            return
        o = self.odometry
        assert o is not None
        state = self.task_state(Pose2D(o.x, o.y, o.theta))
        ahead = mission.steps[index : index + 2]  # a pick is chosen with its place in view
        q = self.manipulator.arm.seeds[0]
        self.activity = f"step {index + 1}: planning"
        self.background(
            lambda: self.steps.plan_steps(ahead, state, q, first=index)[0],
            lambda planned: self._run_step(request, mission, index, planned),
            lambda exc: self._end(request, str(exc)),
        )

    def _run_step(
        self, request: Envelope, mission: TaskMission, index: int, planned: PlannedStep
    ) -> None:
        """Ask for step ``index``: HARA picks or places, HMRA drives (the arm stowed first)."""
        if self.mission is not request:
            return
        step = mission.steps[index]
        self.activity = f"step {index + 1}: {step.describe()}"
        conversation = request.conversation_id

        def failed(error: AgentError) -> None:
            self._end(request, f"step {index + 1} ({step.describe()}): {error}")

        def then(update: Callable[[Any], None]) -> Callable[[Any], None]:
            def done(reply: Any) -> None:
                if self.mission is request:
                    update(reply)
                    self.supervision.count("steps_done")
                    self._next_step(request, mission, index + 1)

            return done

        content = planned.request
        timeout = self.config.mission_timeout
        if isinstance(content, GraspObject):
            predicted = planned.after

            def picked(grasped: ObjectGrasped) -> None:
                held = predicted.holding
                assert held is not None
                grip = held.eeMobject if grasped.grip is None else grasped.grip.matrix()
                self.holding = HeldObject(held.name, held.size, grip)
                self.upright = predicted.upright
                self.last = (grasped.object, grasped.q)

            self.action.ask(
                "hara",
                content,
                ObjectGrasped,
                timeout,
                on_reply=then(picked),
                on_failure=failed,
                conversation_id=conversation,
            )
        elif isinstance(content, PlaceObject):

            def placed(done: ObjectPlaced) -> None:
                pose = done.pose.matrix()
                self.world_now = self.world_now.moved(done.object, pose)
                self.moved[done.object] = pose
                self.holding = self.upright = None
                self.last = (done.object, done.q)

            self.action.ask(
                "hara",
                content,
                ObjectPlaced,
                timeout,
                on_reply=then(placed),
                on_failure=failed,
                conversation_id=conversation,
            )
        else:
            assert isinstance(content, DriveTo)

            def drive(_stowed: ArmStowed) -> None:
                self.action.ask(
                    "hmra",
                    content,
                    PositionReached,
                    timeout,
                    on_reply=then(lambda _reached: None),
                    on_failure=failed,
                    conversation_id=conversation,
                )

            self.action.ask(
                "hara",
                StowArm(),
                ArmStowed,
                timeout,
                on_reply=lambda stowed: drive(stowed) if self.mission is request else None,
                on_failure=failed,
                conversation_id=conversation,
            )

    def _task_done(self, request: Envelope, mission: TaskMission) -> None:
        self.mission = None
        self.activity = "idle"
        self.supervision.count("accomplished")
        o = self.odometry
        base = (0.0, 0.0, 0.0) if o is None else (o.x, o.y, o.theta)
        name, q = self.last
        self.action.reply(
            request,
            MissionAccomplished(object=name, base=base, q=q, steps=len(mission.steps)),
        )

    def _publish_map(self) -> None:
        """The known map on ``sa/map`` (no sensed cells: SA plans on the mission's world)."""
        self.action.publish(
            "map",
            MapState(
                stamp=self.clock.now(),
                obstacles=list(self.config.obstacles),
                cells=[],
                cell=self.planner.resolution,
                footprint=self.manipulator.footprint,
            ),
        )

    def _refuse(self, request: Envelope, reason: str) -> None:
        self.supervision.count("impossible")
        self.action.reply(
            request, MissionImpossible(reason=f"Mission impossible: {reason}"), Performative.REFUSE
        )

    def _decided(self, request: Envelope, mission: GraspMission, result: Feasibility) -> None:
        """Feasibility known: refuse, or M1 to HARA (with the grasp chosen, if it was SA's)."""
        if self.mission is not request:
            return  # aborted meanwhile
        reason = result.reason
        if reason is not None:
            self.mission = None
            self.activity = "idle"
            self._publish_map()  # what it was refused on, for the log and its plot
            self._refuse(request, reason)
            return
        self.activity = f"grasping {mission.object}"
        if mission.choose:
            self.supervision.count("grasps_chosen")
            log.info("sa: the grasp of %s chosen: %s", mission.object, result.candidate)
        self.action.ask(
            "hara",
            GraspObject(
                object=mission.object,
                target=mission.target
                if result.target is None
                else Pose3D.from_matrix(result.target),
                size=mission.size,
                object_quaternion=mission.object_quaternion,
                search=mission.search,
            ),
            ObjectGrasped,
            self.config.mission_timeout,
            on_reply=lambda grasped: self._grasped(request, mission, grasped),
            on_failure=lambda error: self._end(request, str(error)),
            conversation_id=request.conversation_id,
        )

    def _grasped(self, request: Envelope, mission: GraspMission, grasped: ObjectGrasped) -> None:
        if self.mission is not request:
            return  # already aborted
        if grasped.grip is not None:  # held: a task's place may follow (from the REPL)
            self.holding = HeldObject(grasped.object, mission.size, grasped.grip.matrix())
            self.upright = quaternion_to_matrix(mission.object_quaternion)
        self.last = (grasped.object, grasped.q)
        self.mission = None
        self.activity = "idle"
        self.supervision.count("accomplished")
        self.action.reply(
            request,
            MissionAccomplished(
                object=grasped.object,
                base=grasped.base,
                q=grasped.q,
                correction=grasped.correction,
            ),
        )

    def _end(self, request: Envelope, reason: str) -> None:
        if self.mission is not request:
            return
        self.mission = None
        self.activity = "idle"
        self.supervision.count("failed")
        self._stop_robot(reason)  # whoever failed, nothing keeps moving for a failed mission
        self.action.fail(request, reason, "mission_failed")

    def _stop_robot(self, reason: str) -> None:
        """A protective stop to LMRA (the base brakes) and LARA (the arm holds), directly."""
        for name in ("lmra", "lara"):
            self.bus.tell(name, ProtectiveStop(reason=f"mission failed: {reason}"[:500]))

    # -- supervision -----------------------------------------------------------------------

    def _alive(self) -> set[str]:
        return set() if self._directory is None else self._directory.alive()

    def abort(self, reason: str) -> None:
        """Safe stop: the base stops, the intermediate agents drop the mission, it fails."""
        request = self.mission
        if request is None:
            return
        self.supervision.count("aborts")
        for name in ("hara", "hmra"):
            self.bus.tell(name, AbortMission(reason=reason))
        self._end(request, f"aborted: {reason}")

    def _abort_request(self, request: Envelope, abort: AbortMission) -> None:
        self.abort(f"requested by {request.sender}: {abort.reason}")

    def _lost(self, name: str, reason: str) -> None:
        if name in self.config.watch:
            self.abort(f"{name} lost ({reason})")
