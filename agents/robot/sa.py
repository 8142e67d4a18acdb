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
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

from agents.control.grasping import GraspCandidate, GraspTest, box_grasps
from agents.control.placement import plan_placement
from agents.errors import ArmPlanningError
from agents.runtime import OPERATORS, Agent, Envelope, Failure, Performative
from kinematics import Pose2D
from kinematics.config import LENGTH_SCALE, MobileManipulatorConfig, load_yaml
from kinematics.frames import homogeneous, quaternion_to_matrix

from .protocol import (
    AbortMission,
    GraspMission,
    GraspObject,
    MissionAccomplished,
    MissionImpossible,
    ObjectGrasped,
    Pose3D,
    ProtectiveStop,
)
from .settings import MapSettings
from .streams import MapState, OdometryReading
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
    accepts = {GraspMission: (OPERATORS,), AbortMission: (OPERATORS,)}

    class Settings(MapSettings):
        """SA's settings."""

        approach: float = Field(default=0.10, ge=0, description="[m]")
        placement_candidates: int = Field(
            default=40, ge=1, description="chosen grasps tried with a base placement, in order"
        )
        mission_timeout: float = Field(default=600.0, gt=0, description="[s]")
        watch: list[str] = Field(default_factory=lambda: list(MISSION_AGENTS))

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.obstacles = [o.obstacle() for o in self.config.obstacles]
        self.mission: Envelope | None = None

    def on_setup(self) -> None:
        """Load the robot; follow the odometry; handlers; watch the mission agents."""
        self.manipulator, self.planner = self.config.load()
        self.arm = self.config.arm_planner(self.manipulator, extra_margin=self.config.grasp_slack)
        config = load_yaml(self.config.robot_config, MobileManipulatorConfig)
        self.stroke = config.gripper.stroke * LENGTH_SCALE[config.gripper.length_unit]
        self.finger_axis = config.gripper.axis
        self._odometry = self.perception.latest(self.bus.key("lmra", "odom"), OdometryReading)
        self.decision.on(GraspMission, self._grasp_mission)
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

    def _grasp_mission(self, request: Envelope, mission: GraspMission) -> None:
        if self.mission is not None:
            self.action.reply(
                request,
                Failure(reason="busy: a mission is running", error="busy"),
                Performative.REFUSE,
            )
            return
        missing = sorted(set(self.config.watch) - self._alive())
        if missing:
            self._refuse(request, f"agents not alive: {', '.join(missing)}")
            return
        if self.odometry is None:
            self._refuse(request, "no odometry from lmra: the base's pose is unknown")
            return
        o = self.odometry
        self.mission = request
        self.activity = "feasibility"
        self.background(
            lambda: self.feasibility(mission, Pose2D(o.x, o.y, o.theta)),
            lambda result: self._decided(request, mission, result),
            lambda exc: self._end(request, f"feasibility check failed: {exc!r}"),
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
            on_reply=lambda grasped: self._grasped(request, grasped),
            on_failure=lambda error: self._end(request, str(error)),
            conversation_id=request.conversation_id,
        )

    def _grasped(self, request: Envelope, grasped: ObjectGrasped) -> None:
        if self.mission is not request:
            return  # already aborted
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
