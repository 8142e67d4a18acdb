"""Foxglove's view of a log: the robot's frames as ``FrameTransform`` messages on ``/tf``.

world -> base from the base's pose, base -> arm_base -> link_k from the arm's joints, so that
a 3D panel shows the robot move (the recorder writes them beside the raw envelopes).
"""

from __future__ import annotations

import json

import numpy as np

from kinematics import MDHArm, Pose2D
from kinematics.frames import matrix_to_quaternion

TF_TOPIC = "/tf"

FRAME_TRANSFORM_SCHEMA = {
    "title": "foxglove.FrameTransform",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
        },
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": {
            "type": "object",
            "properties": {k: {"type": "number"} for k in "xyz"},
        },
        "rotation": {
            "type": "object",
            "properties": {k: {"type": "number"} for k in "xyzw"},
        },
    },
}


def frame_transform(stamp: int, parent: str, child: str, pose: np.ndarray) -> bytes:
    """A Foxglove FrameTransform (JSON) of ``pose`` (4, 4): ``child`` in ``parent``."""
    x, y, z, w = (float(v) for v in matrix_to_quaternion(pose[:3, :3]))
    return json.dumps(
        {
            "timestamp": {"sec": stamp // 1_000_000_000, "nsec": stamp % 1_000_000_000},
            "parent_frame_id": parent,
            "child_frame_id": child,
            "translation": dict(zip("xyz", (float(v) for v in pose[:3, 3]), strict=True)),
            "rotation": {"x": x, "y": y, "z": z, "w": w},
        },
        separators=(",", ":"),
    ).encode()


class Transforms:
    """Foxglove transforms of a mobile manipulator from its pose and joint streams.

    ``pose_key`` carries the base's pose in the world (``x``, ``y``, ``theta``, ``stamp``: the
    simulator's ground truth, or a localisation's), ``joints_key`` the arm's joints (``q``).
    """

    def __init__(
        self,
        arm: MDHArm | None,
        base_M_arm: np.ndarray | None,
        base_height: float,
        pose_key: str,
        joints_key: str,
    ) -> None:
        """``arm`` None: only world -> base; ``base_height`` [m] of the base frame's origin."""
        self.arm, self.base_M_arm, self.base_height = arm, base_M_arm, base_height
        self.pose_key, self.joints_key = pose_key, joints_key

    def of(self, key: str, payload: bytes) -> list[tuple[int, bytes]]:
        """The transforms a message on ``key`` gives, as (stamp, JSON)."""
        if key == self.pose_key:
            truth = json.loads(payload)
            pose = Pose2D(truth["x"], truth["y"], truth["theta"]).homogeneous(self.base_height)
            out = [(truth["stamp"], frame_transform(truth["stamp"], "world", "base", pose))]
            if self.base_M_arm is not None:
                out.append(
                    (
                        truth["stamp"],
                        frame_transform(truth["stamp"], "base", "arm_base", self.base_M_arm),
                    )
                )
            return out
        if key == self.joints_key and self.arm is not None:
            joints = json.loads(payload)
            frames = self.arm.link_poses(joints["q"])
            return [
                (joints["stamp"], frame_transform(joints["stamp"], "arm_base", f"link{k}", pose))
                for k, pose in enumerate(frames, start=1)
            ]
        return []


__all__ = ["FRAME_TRANSFORM_SCHEMA", "TF_TOPIC", "Transforms", "frame_transform"]
