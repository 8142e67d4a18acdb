"""The launcher's watch of a task's steps: each place judged by the simulator's truth."""

from __future__ import annotations

import pytest

from agents.mission.steps import StepWatch
from agents.robot.protocol import ObjectPlaced, PlaceObject, PlaceStep, Pose3D, TaskMission
from agents.robot.streams import ObjectPose, ObjectPoses
from agents.robot.world import WorldSpec
from agents.runtime import Envelope, Performative
from kinematics import euler_to_matrix
from kinematics.frames import homogeneous

WORLD = WorldSpec.model_validate(
    {
        "obstacles": [
            {"type": "polygon", "vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "height": 0.5}
        ],
        "objects": [{"name": "cube", "position": [0.2, 0.2, 0.52], "size": [0.04, 0.04, 0.06]}],
    }
)
AT = (0.5, 0.5, 0.5301)


def turned(yaw: float) -> Pose3D:
    """The place at AT, turned ``yaw`` [deg] about the vertical."""
    return Pose3D.from_matrix(homogeneous(euler_to_matrix("ZYX", (yaw, 0, 0), degrees=True), AT))


def envelope(sender: str, receiver: str, content, seq: int) -> Envelope:
    return Envelope(
        performative=Performative.REQUEST if sender == "sa" else Performative.INFORM,
        sender=sender,
        receiver=receiver,
        conversation_id="task",
        stamp=seq * 1_000_000_000,
        seq=seq,
        content=content,
    )


def watch_place(truth_yaw: float, alternatives: list[float]) -> tuple[str, str]:
    """An exact place whose turn is free, asked at 0 deg, the object found at ``truth_yaw``."""
    place = PlaceStep(pose=Pose3D(position=AT), turn=True)
    failed: list[str] = []
    watch = StepWatch(TaskMission(steps=[place]), WORLD, failed.append)
    asked = PlaceObject(
        object="cube",
        pose=turned(0.0),
        support="",
        alternatives=[turned(a) for a in alternatives],
    )
    watch.on_message(envelope("sa", "hara", asked, 1))
    truth = homogeneous(euler_to_matrix("ZYX", (truth_yaw, 0, 0), degrees=True), AT)
    watch.on_objects("sim/objects", ObjectPoses(stamp=2, objects=[ObjectPose.of("cube", truth)]))
    placed = ObjectPlaced(object="cube", pose=turned(truth_yaw), base=(0.0, 0.0, 0.0), q=[0.0])
    watch.on_message(envelope("hara", "sa", placed, 3))
    record = watch.records()[0]
    return record["outcome"], record["reason"]


def test_a_place_at_one_of_the_turns_offered_stands_where_it_was_asked():
    """Seed 26's room_000: HARA took the second turn SA offered; the watch judged the first."""
    assert watch_place(90.0, [90.0, -90.0, 180.0]) == ("accomplished", "")


@pytest.mark.parametrize(("yaw", "nearest"), [(30.0, 30.0), (-135.0, 45.0)])
def test_a_place_turned_unlike_every_pose_offered_is_refuted_by_the_truth(yaw, nearest):
    """Judged against the nearest of the poses offered (here 0, 90 and -90 deg)."""
    outcome, reason = watch_place(yaw, [90.0, -90.0])
    assert outcome == "failed"
    assert f"0.0 mm and {nearest:.1f} deg from the pose asked for (the truth" in reason
