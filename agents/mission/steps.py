"""The steps of a task as the launcher sees them: each one's outcome, time and result by the truth.

:class:`StepWatch` follows SA's requests in the mission's conversation (a pick starts with
``GraspObject``, a place with ``PlaceObject``, a goto with ``StowArm``) and their answers,
and judges each place from the simulator's truth: within :data:`PLACE_TOLERANCE` of the pose
asked for (an exact place), or resting on the top asked for; and no drop. A place the truth
refutes fails the step (``on_failed`` is called to end the mission), whatever the agents say.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.control.placing import half_height
from agents.robot.protocol import (
    GraspObject,
    ObjectGrasped,
    ObjectPlaced,
    PlaceObject,
    PlaceStep,
    PositionReached,
    StowArm,
    TaskMission,
)
from agents.robot.streams import Contact, ObjectPoses
from agents.robot.world import WorldSpec
from agents.runtime import Envelope, Performative
from kinematics.frames import matrix_to_quaternion

PLACE_TOLERANCE = (0.01, math.radians(5.0))  # [m, rad] of an exact place, by the truth
ON_TOLERANCE = 0.01  # [m] an object's bottom this close to a top rests on it


@dataclass
class StepRecord:
    """One step of a task: what, how it ended, when, and where its object ended (truth)."""

    index: int  # from 1
    step: str  # e.g. "place on table_b"
    outcome: str = "pending"  # pending, running, accomplished, failed
    reason: str = ""
    started: int | None = None  # [ns] robot time
    ended: int | None = None
    object: str = ""
    final_pose: dict[str, Any] = field(default_factory=dict)  # position [m], quaternion

    @property
    def time_s(self) -> float | None:
        """[s] of robot time the step took."""
        if self.started is None or self.ended is None:
            return None
        return (self.ended - self.started) * 1e-9

    def as_dict(self) -> dict[str, Any]:
        """For the report's JSON."""
        return {
            "index": self.index,
            "step": self.step,
            "outcome": self.outcome,
            "reason": self.reason,
            "time_s": self.time_s,
            "object": self.object,
            "final_pose": self.final_pose,
        }


class StepWatch:
    """Follows a task's steps in its conversation and judges each place by the truth."""

    STARTS = (GraspObject, PlaceObject, StowArm)  # SA's first request of a pick, place, goto

    def __init__(
        self,
        task: TaskMission,
        world: WorldSpec,
        on_failed: Callable[[str], None] = lambda _reason: None,
    ) -> None:
        """Nothing has started; ``on_failed(reason)`` when the truth fails a step."""
        self.task, self.world, self.on_failed = task, world, on_failed
        self.steps = [StepRecord(i + 1, s.describe()) for i, s in enumerate(task.steps)]
        self.objects: dict[str, np.ndarray] = {}  # truth, worldMobject
        self.drops = 0
        self.dropped = ""
        self._current = -1
        self._asked: PlaceObject | None = None
        self._drops_before = 0
        self._lock = threading.Lock()

    # -- the truth -------------------------------------------------------------------------

    def on_objects(self, _key: str, poses: ObjectPoses) -> None:
        """The simulator's true object poses."""
        with self._lock:
            self.objects = {o.name: o.matrix() for o in poses.objects}

    def on_contact(self, _key: str, contact: Contact) -> None:
        """The simulator's counts: drops."""
        with self._lock:
            self.drops, self.dropped = max(self.drops, contact.drops), contact.dropped

    # -- the conversation ------------------------------------------------------------------

    def on_message(self, envelope: Envelope) -> None:
        """A message of the mission's conversation (into any inbox)."""
        content = envelope.content
        with self._lock:
            if envelope.sender == "sa" and isinstance(content, self.STARTS):
                self._start(envelope, content)
                return
            if self._current < 0 or envelope.receiver != "sa":
                return
            record = self.steps[self._current]
            if envelope.performative in (Performative.FAILURE, Performative.REFUSE):
                record.outcome, record.ended = "failed", envelope.stamp
                record.reason = content.explanation()
                return
            if isinstance(content, ObjectGrasped | ObjectPlaced | PositionReached):
                if isinstance(content, PositionReached) and envelope.sender != "hmra":
                    return
                self._end(record, envelope, content)

    def _start(self, envelope: Envelope, content: Any) -> None:
        if self._current + 1 >= len(self.steps):
            return
        self._current += 1
        record = self.steps[self._current]
        record.outcome, record.started = "running", envelope.stamp
        if isinstance(content, GraspObject | PlaceObject):
            record.object = content.object
        self._asked = content if isinstance(content, PlaceObject) else None
        self._drops_before = self.drops

    def _end(self, record: StepRecord, envelope: Envelope, content: Any) -> None:
        record.ended = envelope.stamp
        name = record.object
        truth = self.objects.get(name) if name else None
        if truth is not None:
            record.final_pose = _pose_dict(truth)
        failure = None
        if isinstance(content, ObjectPlaced):
            failure = self._place_failure(record, truth)
        if failure is None:
            record.outcome = "accomplished"
            return
        record.outcome, record.reason = "failed", failure
        self.on_failed(f"step {record.index} ({record.step}): {failure}")

    def _place_failure(self, record: StepRecord, truth: np.ndarray | None) -> str | None:
        """Why the truth refutes the place just reported, None if it confirms it."""
        if self.drops > self._drops_before:
            return f"{self.dropped or record.object} was dropped (the truth)"
        asked, step = self._asked, self.task.steps[record.index - 1]
        if truth is None or asked is None or not isinstance(step, PlaceStep):
            return None if truth is not None else f"no truth of {record.object}"
        if step.pose is not None:  # the pose asked for, or (a turn left free) a turn of it
            off, angle = min(
                (_offset(truth, pose.matrix()) for pose in (asked.pose, *asked.alternatives)),
                key=lambda o: (o[0] > PLACE_TOLERANCE[0] or o[1] > PLACE_TOLERANCE[1], o),
            )
            if off > PLACE_TOLERANCE[0] or angle > PLACE_TOLERANCE[1]:
                return (
                    f"{record.object} stands {off * 1000:.1f} mm and {math.degrees(angle):.1f} deg "
                    "from the pose asked for (the truth; tolerance 10 mm, 5 deg)"
                )
            return None
        size = next((o.size for o in self.world.objects if o.name == record.object), None)
        if size is None:
            return None
        bottom = float(truth[2, 3]) - half_height(truth[:3, :3], size)
        x, y = float(truth[0, 3]), float(truth[1, 3])
        if any(
            abs(top.top - bottom) <= ON_TOLERANCE and top.under(x, y)
            for top in self.world.tops(step.on)
        ):
            return None
        return (
            f"{record.object} is not on {step.on} (the truth: its centre at ({x:.3f}, {y:.3f}), "
            f"bottom {bottom:.3f} m)"
        )

    def records(self) -> list[dict[str, Any]]:
        """Every step, for the report."""
        with self._lock:
            return [s.as_dict() for s in self.steps]


def _offset(truth: np.ndarray, wanted: np.ndarray) -> tuple[float, float]:
    """How far (4, 4) ``truth`` is from ``wanted``: [m] between their origins, [rad] of turn."""
    rotation = wanted[:3, :3].T @ truth[:3, :3]
    angle = math.acos(max(-1.0, min(1.0, (float(np.trace(rotation)) - 1.0) / 2.0)))
    return float(np.linalg.norm(truth[:3, 3] - wanted[:3, 3])), angle


def _pose_dict(pose: np.ndarray) -> dict[str, Any]:
    return {
        "position": [round(float(v), 4) for v in pose[:3, 3]],
        "quaternion": [round(float(v), 5) for v in matrix_to_quaternion(pose[:3, :3])],
    }


__all__ = ["ON_TOLERANCE", "PLACE_TOLERANCE", "StepRecord", "StepWatch"]
