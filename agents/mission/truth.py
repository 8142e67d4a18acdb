"""The simulator's ground truth of a run, as the report and the HRI trace use it."""

from __future__ import annotations

import math
import threading

import numpy as np

from agents.robot.streams import GripperState, JointState
from agents.robot.streams import GroundTruth as BasePose


class Truth:
    """Ground truth from the simulator's streams, for the report (never for control).

    The base's pose and path length, the arm's joint travel, the gripper; fed from the
    transport's threads (``on_*``), read under ``lock``.
    """

    def __init__(self) -> None:
        self.pose: BasePose | None = None
        self.travel = 0.0
        self.q: np.ndarray | None = None
        self.arm_travel = 0.0
        self.gripper: GripperState | None = None
        self.speeds: list[tuple[int, float]] = []  # (stamp [ns], speed [m/s])
        self.poses: list[tuple[int, float, float, float]] = []  # (stamp [ns], x, y [m], theta)
        self.lock = threading.Lock()

    def on_pose(self, _key: str, truth: BasePose) -> None:
        """The simulator's true base pose."""
        with self.lock:
            if self.pose is not None:
                self.travel += math.hypot(truth.x - self.pose.x, truth.y - self.pose.y)
            self.pose = truth
            self.speeds.append((truth.stamp, truth.speed))
            self.poses.append((truth.stamp, truth.x, truth.y, truth.theta))

    def on_joints(self, _key: str, joints: JointState) -> None:
        """The arm's true joints."""
        q = np.array(joints.q)
        with self.lock:
            if self.q is not None and len(q) == len(self.q):
                self.arm_travel += float(np.abs(q - self.q).sum())
            self.q = q

    def on_gripper(self, _key: str, state: GripperState) -> None:
        """The gripper's true state."""
        self.gripper = state


__all__ = ["Truth"]
