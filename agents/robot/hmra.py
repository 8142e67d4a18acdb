"""HMRA, the High Mobile Robot Agent: the base's New Position, its path, LMRA's orders, the map.

Requests: :class:`MoveBase` (M2, from HARA): it finds the New Position with the cheapest path
(:func:`~agents.control.placement.plan_placement` on the known map plus what LMRA's sensors
have seen), sends :class:`MoveTo` (M3) with that path to LMRA and relays its
:class:`PositionReached` (M4). When LMRA gives up blocked, HMRA replans from where the base
stands on the map as it is now, up to ``replans`` times (another New Position if the goal
itself is cut off), and only then answers ``failure`` saying what was tried;
:class:`CancelMove` and :class:`AbortMission` stop the base. Streams in: ``lmra/odom``,
``lmra/obstacles``; out: ``hmra/path`` (every plan, found or not) and ``hmra/map``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from pydantic import Field

from agents.control.collision_model import HeldObject
from agents.control.grasping import GraspTest
from agents.control.placement import PlacementPlan, plan_placement, planning_map
from agents.control.planner import PlannedPath, PlanningMap, leg_start, way_back
from agents.control.world_model import ObstacleMap
from agents.errors import AgentError, ReplyError
from agents.runtime import Agent, Envelope
from kinematics import Circle, Polygon, Pose2D
from kinematics.frames import wrap_angle

from .protocol import AbortMission, CancelMove, DriveTo, MoveBase, MoveTo, PositionReached
from .settings import MapSettings
from .streams import MapState, ObstaclePoints, OdometryReading, path_message
from .world import rearranged

RETRACE_NEAR = (0.05, 0.1)  # [m, rad] a base this near its last goal retraces its way in


class HMRA(Agent):
    """The high mobile agent.

    Settings: ``robot_config``; ``obstacles`` (the known map, as in a mission's world);
    ``clearance`` [m] (0.05) around the footprint; ``move_timeout`` [s] (300, robot's clock);
    ``replans`` after LMRA gives up blocked; ``placements``, the New Positions weighed by path.
    """

    kind = "hmra"
    accepts = {
        MoveBase: ("hara",),
        DriveTo: ("sa",),
        CancelMove: ("hara", "sa"),
        AbortMission: ("sa",),
    }

    class Settings(MapSettings):
        """HMRA's settings."""

        move_timeout: float = Field(default=300.0, gt=0, description="[s]")
        position_tolerance: float = Field(default=0.02, gt=0, description="[m]")
        heading_tolerance: float = Field(default=0.035, gt=0, description="[rad]")
        replans: int = Field(default=3, ge=0, description="after LMRA gives up blocked")
        placements: int = Field(default=6, ge=1, description="New Positions weighed by path")

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.world = ObstacleMap([o.obstacle() for o in self.config.obstacles])
        self.move: _Move | None = None  # the MoveBase being served
        self.arrival: tuple[Pose2D, Pose2D] | None = None  # the last goal, the leg's start
        self.readings = 0  # obstacle readings taken in so far

    def on_setup(self) -> None:
        """Load the robot; follow LMRA; handlers."""
        self.manipulator, self.planner = self.config.load()
        self.arm = self.config.arm_planner(self.manipulator, extra_margin=self.config.grasp_slack)
        self._odometry = self.perception.latest(self.bus.key("lmra", "odom"), OdometryReading)
        self.perception.follow(self.bus.key("lmra", "obstacles"), ObstaclePoints, self._points)
        self.decision.on(MoveBase, self._move_base)
        self.decision.on(DriveTo, self._drive_to)
        self.decision.on(CancelMove, self._cancel)
        self.decision.on(AbortMission, self._abort)
        self.watch_peers(self._lost, while_serving=True)
        self.background(lambda: self.manipulator.workspace, lambda _workspace: None)  # warm up

    # -- perception ------------------------------------------------------------------------

    @property
    def odometry(self) -> OdometryReading | None:
        """LMRA's newest odometry (None before the first)."""
        return self._odometry.get()

    def _points(self, _key: str, reading: ObstaclePoints) -> None:
        self.world.add_points(Pose2D(*reading.pose), np.array(reading.points).reshape(-1, 2))
        self.readings += 1
        move = self.move
        if move is not None and move.waiting and self.readings >= self.world.min_hits:
            move.waiting = False
            self._place(move)

    def base_pose(self) -> Pose2D | None:
        """The base's pose from LMRA's odometry (None before the first reading)."""
        o = self.odometry
        return None if o is None else Pose2D(o.x, o.y, o.theta)

    # -- decision --------------------------------------------------------------------------

    def _move_base(self, request: Envelope, move: MoveBase) -> None:
        if self.base_pose() is None:
            self._fail(request, "no odometry from lmra yet", "no_odometry")
            return
        if self.move is not None:
            self._fail(request, "busy: already moving the base", "busy")
            return
        self.move = _Move(request, move.target.matrix(), move.approach, move.object, base=move)
        # place once the sensors have looked twice (what they see at rest is then the same
        # whatever the timing), or at once if no obstacle readings come at all
        self.move.waiting = 0 < self.readings < self.world.min_hits
        if not self.move.waiting:
            self._place(self.move)

    def _drive_to(self, request: Envelope, drive: DriveTo) -> None:
        """A base pose from SA (a task's goto): its path on the map, then M3."""
        current = self.base_pose()
        if current is None:
            self._fail(request, "no odometry from lmra yet", "no_odometry")
            return
        if self.move is not None:
            self._fail(request, "busy: already moving the base", "busy")
            return
        move = self.move = _Move(
            request, np.eye(4), 0.0, goal=Pose2D(drive.x, drive.y, drive.theta)
        )
        goal = move.goal
        assert goal is not None
        current, move.lead = self._start()
        known, cells = self.world.known, self.world.cells()
        self.activity = "path"

        def plan() -> PlannedPath:
            world = self._map(known, current, goal, cells)
            return self.planner.plan(world, current, goal)

        def planned(path: PlannedPath) -> None:
            if self.move is not move:
                return
            self._publish_map()
            self._publish_path(path, current, goal.as_tuple(), "goto")
            if not path.success:
                self._moved_failed(f"no path to ({goal.x:.2f}, {goal.y:.2f}): {path.reason}")
                return
            self._drive(move, path)

        self.background(plan, planned, lambda exc: self._moved_failed(f"path: {exc!r}"))

    def _start(self) -> tuple[Pose2D, Pose2D | None]:
        """Where a new drive's plan starts, and the pose the base stands at if not there.

        A base still where its last drive left it (beside the table it grasped from, nearer
        it than the clearance) first retraces the last half metre of the way it came in
        (:func:`~agents.control.planner.way_back`): a turn in place or a lattice motion from
        there may sweep the footprint into the table, the way in did not.
        """
        current = self.base_pose()
        assert current is not None
        if self.arrival is None:
            return current, None
        at, came_from = self.arrival
        if (
            current.distance(at) > RETRACE_NEAR[0]
            or abs(wrap_angle(current.theta - at.theta)) > RETRACE_NEAR[1]
        ):
            return current, None
        back = way_back(at, came_from, self.planner.holonomic)
        return (current, None) if back is None else (back, current)

    def _place(self, move: _Move) -> None:
        """The New Position and its path (on the worker thread), then :meth:`_placed`."""
        current, move.lead = self._start()
        known = self.world.known
        cells = self.world.cells()
        self.activity = "New Position"
        request = move.base
        assert request is not None
        world = rearranged(self.config.world(), self.arm.collision, request.moved)
        target = move.target
        held = request.held
        if held is None:
            at = world.object_at((float(target[0, 3]), float(target[1, 3]), float(target[2, 3])))
            name = move.object or (None if at is None else world.objects[at].name)
            support = (
                request.support if request.support is not None else world.support_name(name or "")
            )
            hand = None
        else:  # a place: the hand holds the object, and comes down onto the top
            name, support = None, request.support or None
            hand = HeldObject(held.name, held.size, held.grip.matrix())
        test = GraspTest(
            self.manipulator, self.arm, move.approach, name, support, request.direction
        )  # the New Position counts the arm: a collision-free grasp (or place) from there
        approach = move.approach if request.direction is None else 0.0

        targets = [move.target, *(o.matrix() for o in request.alternatives)]

        def plan() -> PlacementPlan:
            """The first target, in order, with a New Position (a place's alternatives)."""
            self.arm.collision.hold(hand)
            plans: list[PlacementPlan] = []
            for target in targets:
                plan = plan_placement(
                    self.manipulator,
                    self.planner,
                    target,
                    known,
                    current,
                    cells=cells,
                    clearance=self.config.clearance,
                    approach=approach,
                    pose_tolerance=self.config.reach_tolerance,
                    solutions=self.config.placements,
                    accept=test.accepts(target),
                )
                if plan.success:
                    return plan
                plans.append(plan)
            return plans[0]  # none: the first one's reason

        self.background(
            plan,
            lambda plan: self._placed(move, current, plan),
            lambda exc: self._moved_failed(f"base placement failed: {exc!r}"),
        )

    def _placed(self, move: _Move, start: Pose2D, plan: PlacementPlan) -> None:
        """M3: the New Position and its path to LMRA (or the reason there is none)."""
        if self.move is not move:
            return  # cancelled meanwhile
        self.supervision.count("placements")
        self._publish_map()
        target = plan.base_pose.as_tuple() if plan.base_pose is not None else start.as_tuple()
        if plan.path is not None:
            self._publish_path(plan.path, start, target, "New Position")
        if not plan.success or plan.base_pose is None or plan.path is None:
            self.move, self.activity = None, ""
            self._fail(move.request, f"no New Position: {plan.reason}", "unreachable")
            return
        move.goal = plan.base_pose
        self._drive(move, plan.path)

    def _drive(self, move: _Move, path: PlannedPath) -> None:
        goal = move.goal
        assert goal is not None
        if move.lead is not None:  # from where the base stands, back to where the plan starts
            path = replace(path, poses=(move.lead, *path.poses))
            move.lead = None
        move.path = path
        self.activity = f"moving to ({goal.x:.2f}, {goal.y:.2f}, {goal.theta:.2f})"
        self.action.ask(
            "lmra",
            MoveTo(
                x=goal.x,
                y=goal.y,
                theta=goal.theta,
                position_tolerance=self.config.position_tolerance,
                heading_tolerance=self.config.heading_tolerance,
                path=[p.as_tuple() for p in path.poses],
            ),
            PositionReached,
            self.config.move_timeout,
            on_reply=lambda reached: self._reached(move, reached),
            on_failure=lambda error: self._not_reached(move, error),
            conversation_id=move.request.conversation_id,
        )

    def _reached(self, move: _Move, reached: PositionReached) -> None:
        if self.move is not move:
            return
        self.move, self.activity = None, ""
        came_from = None if move.path is None else leg_start(move.path.poses)
        self.arrival = None if came_from is None or move.goal is None else (move.goal, came_from)
        self.action.reply(move.request, reached)  # M4, relayed to HARA (or SA, for a goto)

    def _not_reached(self, move: _Move, error: AgentError) -> None:
        """LMRA gave up: replan on the map as it is now, or fail saying what was tried."""
        if self.move is not move:
            return
        blocked = isinstance(error, ReplyError) and error.code == "blocked"
        move.tries.append(str(error))
        if not blocked or move.replans >= self.config.replans:
            tried = (
                f" (after {move.replans} replan{'s' if move.replans != 1 else ''}: "
                + "; ".join(move.tries[:-1])
                + ")"
                if move.replans
                else ""
            )
            self._moved_failed(f"{error}{tried}")
            return
        move.replans += 1
        self.supervision.count("replans")
        current = self.base_pose()
        assert current is not None and move.goal is not None
        goal = move.goal
        known, cells = self.world.known, self.world.cells()
        self.activity = f"replanning ({move.replans})"

        def replan() -> PlannedPath:
            world = self._map(known, current, goal, cells)
            return self.planner.plan(world, current, goal)

        def replanned(path: PlannedPath) -> None:
            if self.move is not move:
                return
            self._publish_map()
            self._publish_path(path, current, goal.as_tuple(), f"replan {move.replans}")
            if path.success:
                self._drive(move, path)
            elif move.base is None:  # a goto's pose is given: no other to look for
                self._moved_failed(f"{error}; replanned: no path: {path.reason}")
            else:  # the goal is cut off now: look for another New Position from here
                move.tries.append(f"no path to the New Position: {path.reason}")
                self._place(move)

        self.background(replan, replanned, lambda exc: self._moved_failed(f"replan: {exc!r}"))

    def _map(
        self,
        known: Sequence[Circle | Polygon],
        start: Pose2D,
        goal: Pose2D,
        cells: Sequence[tuple[float, float, float]],
    ) -> PlanningMap:
        """The planner's map from ``start`` to ``goal``, cleared where the base must stand."""
        return planning_map(
            self.manipulator, self.planner, known, start, goal, cells, self.config.clearance
        )

    def _publish_path(
        self, path: PlannedPath, start: Pose2D, goal: tuple[float, float, float], purpose: str
    ) -> None:
        self.action.publish("path", path_message(path, self.clock.now(), start, goal, purpose))

    def _publish_map(self) -> None:
        self.action.publish(
            "map",
            MapState(
                stamp=self.clock.now(),
                obstacles=list(self.config.obstacles),
                cells=[(x, y) for x, y, _ in self.world.cells()],
                cell=self.world.cell,
                footprint=self.manipulator.footprint,
            ),
        )

    def _moved_failed(self, reason: str) -> None:
        move, self.move = self.move, None
        self.activity = ""
        if move is not None:
            self._fail(move.request, reason, "move_failed")

    def _fail(self, request: Envelope, reason: str, error: str) -> None:
        self.supervision.count("failures")
        self.action.fail(request, reason, error)

    def _stop_base(self, reason: str) -> None:
        self.bus.tell("lmra", CancelMove())
        self._moved_failed(reason)

    def _cancel(self, _request: Envelope, cancel: CancelMove) -> CancelMove:
        self._stop_base("cancelled")
        return cancel

    def _abort(self, _request: Envelope, abort: AbortMission) -> None:
        self._stop_base(f"aborted: {abort.reason}")

    def _lost(self, name: str, reason: str) -> None:
        """The agent that asked for the move is gone: stop the base rather than drive blind."""
        if self.move is not None and name in (self.move.request.sender, "sa"):
            self.supervision.count("peer_lost_stops")
            self._stop_base(f"{name} lost ({reason})")


@dataclass
class _Move:
    """A MoveBase being served."""

    request: Envelope
    target: np.ndarray  # worldMee (4, 4) the arm must reach from the New Position
    approach: float  # [m] pre-grasp back-off
    object: str = ""  # what the arm grasps there (it may lie between the fingers)
    goal: Pose2D | None = None  # the New Position, once placed (a goto's: given)
    base: MoveBase | None = None  # the request, for a New Position (None: a goto)
    lead: Pose2D | None = None  # where the base stands, if the plan starts on its way back
    path: PlannedPath | None = None  # what LMRA was sent
    waiting: bool = False  # for the sensors' second look before placing
    replans: int = 0
    tries: list[str] = field(default_factory=list)  # what each failed move said
