"""What a mission run reports: its outcome, the messages of Fig. 6, the ground truth, figures."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any


class Outcome(enum.StrEnum):
    """How a mission ended; each has the ``mobman launch`` exit code of :attr:`exit_code`."""

    ACCOMPLISHED = "accomplished"
    IDLE = "idle"  # a swarm started with --idle, stopped by the user
    IMPOSSIBLE = "impossible"  # SA refused it before anything moved
    FAILED = "failed"
    ABORTED = "aborted"

    @property
    def exit_code(self) -> int:
        """0 accomplished or idle, 3 impossible, 4 failed or aborted (2 is a bad input)."""
        return {"accomplished": 0, "idle": 0, "impossible": 3}.get(self.value, 4)


BAD_INPUT = 2  # the exit code of a mission file or option that cannot be used


@dataclass
class MessageRecord:
    """One message into an inbox, as the launcher saw it."""

    label: str  # M1..M9 for the messages of Fig. 6, "" for the others
    kind: str
    performative: str
    sender: str
    receiver: str
    stamp: int  # [ns] on the sender's clock (the robot's)
    conversation_id: str
    clock: int = 0  # Lamport clock: the report is sorted on it, a causal order


@dataclass
class MissionReport:
    """What happened (the ``--json`` summary)."""

    mission: str
    outcome: Outcome
    reason: str
    messages: list[MessageRecord] = field(default_factory=list)
    duration_s: dict[str, float] = field(default_factory=dict)  # sim and wall
    final_base_pose: dict[str, float] = field(default_factory=dict)  # ground truth [m, rad]
    object_grasped: bool = False  # ground truth: the object is between the fingers
    held: str | None = None
    base_travel_m: float = 0.0  # ground truth path length
    arm_travel_rad: float = 0.0  # sum over joints of the ground-truth joint travel
    vision_correction_m: float | None = None  # how far the camera moved the target
    final_q: list[float] | None = None  # [rad] the grasp's joints
    alive_after_s: float | None = None  # [s] from launch until every agent is alive
    ready_after_s: float | None = None  # [s] ... and has heard every stream it follows
    bus_messages: int = 0  # every message on the robot's keys during the mission
    collisions: int = 0  # the simulator's contacts: times the base ran into an obstacle
    arm_collisions: int = 0  # times the arm, or what it held, touched the world or the base
    arm_out_driving: int = 0  # times the base drove with the arm out of its footprint
    drops: int = 0  # objects let go that fell more than 1 cm to rest
    steps: list[dict[str, Any]] = field(default_factory=list)  # a task's, each as it ended
    hri: dict[str, Any] = field(default_factory=dict)  # collaborative: loop and latency figures
    cpu_s: dict[str, float] = field(default_factory=dict)  # [s] per process over the mission
    lost: list[tuple[str, str]] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """0 accomplished (or idle), 3 impossible, 4 failed or aborted."""
        return self.outcome.exit_code


__all__ = ["BAD_INPUT", "MessageRecord", "MissionReport", "Outcome"]
