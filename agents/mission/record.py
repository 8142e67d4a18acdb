"""What a mission's log says about the base: its map, its planned paths, where it really went.

:meth:`BaseRecord.read` gathers from a log (``mobman launch`` records every message) the map
SA refused on or HMRA planned on (``sa/map``, ``hmra/map``), every planned path (``*/path``),
the New Positions sent to LMRA (``MoveTo``), the target (``GraspMission`` or ``MoveBase``), the
places of a task (``PlaceObject``), the simulator's ground truth (``sim/truth``, and each
object's track from ``sim/objects``) and the outcome sent to the launcher. ``mobman plot
mission`` draws it; the layout benchmark counts collisions and measures paths with it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from agents.logs import iter_log
from agents.robot.protocol import GraspMission, MoveBase, MoveTo, PlaceObject, Pose3D
from agents.robot.streams import GroundTruth, MapState, ObjectPoses, PathPlan
from agents.robot.world import ObstacleSpec
from agents.runtime import Key
from kinematics import Circle, Polygon, Pose2D
from kinematics.geometry import Footprint, footprint_clearance, rectangle


@dataclass
class BaseRecord:
    """The base's side of a mission log (see the module's docstring)."""

    obstacles: list[ObstacleSpec] = field(default_factory=list)  # the known map, last sent
    cells: list[tuple[float, float]] = field(default_factory=list)  # sensed cells' centres [m]
    cell: float = 0.05  # [m] their side
    footprint: Footprint | None = None  # the base's [m]
    paths: list[PathPlan] = field(default_factory=list)  # every plan, in order
    goals: list[MoveTo] = field(default_factory=list)  # every MoveTo, in order
    target: Pose3D | None = None  # where the arm is to go (the mission's, or the first MoveBase)
    truth: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (N, 4) t [s], x, y, th
    outcome: str = ""  # the last answer to the launcher: its content kind
    reason: str = ""  # and its reason, if it has one
    places: list[PlaceObject] = field(default_factory=list)  # a task's places, in order
    objects: dict[str, list[tuple[float, float, float, float]]] = field(
        default_factory=dict
    )  # name -> the true track (t [s], x, y, z [m]), a point each time it moved

    @classmethod
    def read(cls, path: str | Path) -> BaseRecord:
        """The record of the log at ``path`` (a cut-short log reads up to where it ends)."""
        record = cls()
        truth: list[tuple[float, float, float, float]] = []
        for message in iter_log(path):
            key = message.key
            try:
                if key.endswith("/sim/truth"):
                    t = GroundTruth.model_validate_json(message.data)
                    truth.append((t.stamp * 1e-9, t.x, t.y, t.theta))
                elif key.endswith(("/hmra/map", "/sa/map")):  # SA's first, then HMRA's
                    state = MapState.model_validate_json(message.data)
                    record.obstacles, record.cells = state.obstacles, state.cells
                    record.cell, record.footprint = state.cell, state.footprint
                elif key.endswith("/path"):
                    record.paths.append(PathPlan.model_validate_json(message.data))
                elif key.endswith("/sim/objects"):
                    record._objects(ObjectPoses.model_validate_json(message.data))
                elif message.inbox:
                    record._envelope(key, message.data)
            except (ValidationError, ValueError):
                continue  # a message the log holds but this record has no use for
        record.truth = np.array(truth).reshape(-1, 4)
        return record

    def _objects(self, poses: ObjectPoses) -> None:
        for pose in poses.objects:
            track = self.objects.setdefault(pose.name, [])
            x, y, z = pose.position
            if (
                not track
                or max(abs(x - track[-1][1]), abs(y - track[-1][2]), abs(z - track[-1][3])) > 1e-4
            ):
                track.append((poses.stamp * 1e-9, x, y, z))

    def _envelope(self, key: str, data: bytes) -> None:
        envelope = json.loads(data)
        content = envelope.get("content") or {}
        kind = content.get("kind")
        receiver = Key.parse(key).agent
        if kind == "MoveTo" and receiver == "lmra":
            self.goals.append(MoveTo.model_validate(content))
        elif kind == "GraspMission" and self.target is None:
            self.target = GraspMission.model_validate(content).target
        elif kind == "MoveBase" and self.target is None:
            self.target = MoveBase.model_validate(content).target
        elif kind == "PlaceObject" and receiver == "hara":
            self.places.append(PlaceObject.model_validate(content))
        elif receiver == "launcher":
            self.outcome, self.reason = str(kind or ""), str(content.get("reason", ""))

    # -- measures ----------------------------------------------------------------------------

    def moved(self) -> float:
        """[m] the farthest the base's true position got from where it started."""
        xy = self.truth[:, 1:3]
        return float(np.hypot(*(xy - xy[0]).T).max()) if len(xy) else 0.0

    def clearances(self, footprint: Footprint, obstacles: list[Circle | Polygon]) -> np.ndarray:
        """(N,) [m] from the footprint rectangle to ``obstacles`` at each ground-truth step."""
        corners = rectangle(*footprint)
        return np.array(
            [
                footprint_clearance(Pose2D(x, y, theta).transform_point(corners), obstacles)
                for _, x, y, theta in self.truth
            ]
        )

    def collisions(self, footprint: Footprint, obstacles: list[Circle | Polygon]) -> int:
        """Ground-truth steps at which the footprint rectangle touches one of ``obstacles``."""
        return int((self.clearances(footprint, obstacles) <= 0.0).sum())


__all__ = ["BaseRecord"]
