"""HMRA, the High Mobile Robot Agent: the base's New Position, LMRA's orders, the world model.

Requests: :class:`MoveBase` (M2, from HARA): it places the base (``place_base`` on the known
map plus what LMRA's sensors have seen), sends :class:`MoveTo` (M3) to LMRA and relays its
:class:`PositionReached` (M4), or answers ``failure`` with the reason; :class:`CancelMove`
and :class:`AbortMission` stop the base. Streams in: ``lmra/odom``, ``lmra/obstacles``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from agents.control.world_model import ObstacleMap
from agents.errors import AgentError
from agents.runtime import Agent, Envelope
from kinematics import MobileManipulator, Pose2D
from kinematics.config import MobileManipulatorConfig, load_yaml
from kinematics.mobile import BasePlacement

from .protocol import AbortMission, CancelMove, MoveBase, MoveTo, PositionReached
from .settings import MapSettings
from .streams import ObstaclePoints, OdometryReading


class HMRA(Agent):
    """The high mobile agent.

    Settings: ``robot_config``; ``obstacles`` (the known map, as in a mission's world);
    ``clearance`` [m] (0.05) around the footprint; ``move_timeout`` [s] (300, robot's clock);
    ``sensed_radius`` [m] (2.0) of sensed obstacles considered around a target.
    """

    kind = "hmra"

    class Settings(MapSettings):
        """HMRA's settings."""

        move_timeout: float = Field(default=300.0, gt=0, description="[s]")
        sensed_radius: float = Field(default=2.0, ge=0, description="[m]")
        position_tolerance: float = Field(default=0.02, gt=0, description="[m]")
        heading_tolerance: float = Field(default=0.035, gt=0, description="[rad]")

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.world = ObstacleMap([o.obstacle() for o in self.config.obstacles])
        self.request: Envelope | None = None  # the MoveBase being served
        self.odometry: OdometryReading | None = None

    def on_setup(self) -> None:
        """Load the robot; follow LMRA; handlers."""
        config = load_yaml(self.config.robot_config, MobileManipulatorConfig)
        self.manipulator = MobileManipulator.from_schema(config)
        self.perception.follow(self.bus.key("lmra", "odom"), OdometryReading, self._odom)
        self.perception.follow(self.bus.key("lmra", "obstacles"), ObstaclePoints, self._points)
        self.decision.on(MoveBase, self._move_base)
        self.decision.on(CancelMove, self._cancel)
        self.decision.on(AbortMission, self._abort)
        self.watch_peers(self._lost)
        self.background(lambda: self.manipulator.workspace, lambda _workspace: None)  # warm up

    # -- perception ------------------------------------------------------------------------

    def _odom(self, _key: str, reading: OdometryReading) -> None:
        self.odometry = reading

    def _points(self, _key: str, reading: ObstaclePoints) -> None:
        self.world.add_points(Pose2D(*reading.pose), np.array(reading.points).reshape(-1, 2))

    def base_pose(self) -> Pose2D | None:
        """The base's pose from LMRA's odometry (None before the first reading)."""
        o = self.odometry
        return None if o is None else Pose2D(o.x, o.y, o.theta)

    # -- decision --------------------------------------------------------------------------

    def _move_base(self, request: Envelope, move: MoveBase) -> None:
        current = self.base_pose()
        if current is None:
            self._fail(request, "no odometry from lmra yet", "no_odometry")
            return
        if self.request is not None:
            self._fail(request, "busy: already moving the base", "busy")
            return
        target = move.target.matrix()
        obstacles = self.world.obstacles(
            (float(target[0, 3]), float(target[1, 3])), self.config.sensed_radius
        )
        self.request = request
        self.activity = "New Position"
        self.background(
            lambda: self.manipulator.place_base(
                target, obstacles, current, clearance=self.config.clearance, approach=move.approach
            ),
            lambda placement: self._placed(request, placement),
            lambda exc: self._moved_failed(f"base placement failed: {exc!r}"),
        )

    def _placed(self, request: Envelope, placement: BasePlacement) -> None:
        """M3: the New Position to LMRA (or the reason there is none)."""
        if self.request is not request:
            return  # cancelled meanwhile
        self.supervision.count("placements")
        if not placement.success or placement.base_pose is None:
            self.request = None
            self.activity = ""
            self._fail(request, f"no New Position: {placement.reason}", "unreachable")
            return
        goal = placement.base_pose
        self.activity = f"moving to ({goal.x:.2f}, {goal.y:.2f}, {goal.theta:.2f})"
        self.action.ask(
            "lmra",
            MoveTo(
                x=goal.x,
                y=goal.y,
                theta=goal.theta,
                position_tolerance=self.config.position_tolerance,
                heading_tolerance=self.config.heading_tolerance,
            ),
            PositionReached,
            self.config.move_timeout,
            on_reply=self._reached,
            on_failure=self._not_reached,
            conversation_id=request.conversation_id,
        )

    def _reached(self, reached: PositionReached) -> None:
        request, self.request = self.request, None
        self.activity = ""
        if request is not None:
            self.action.reply(request, reached)  # M4, relayed to HARA

    def _not_reached(self, error: AgentError) -> None:
        self._moved_failed(str(error))

    def _moved_failed(self, reason: str) -> None:
        request, self.request = self.request, None
        self.activity = ""
        if request is not None:
            self._fail(request, reason, "move_failed")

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
        if self.request is not None and name in (self.request.sender, "sa"):
            self.supervision.count("peer_lost_stops")
            self._stop_base(f"{name} lost ({reason})")
