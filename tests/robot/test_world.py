"""The world of a mission: objects moved by earlier steps, in the world and the arm's checks."""

from __future__ import annotations

import numpy as np
import pytest

from agents.control.collision_model import ArmCollision
from agents.errors import InvalidValueError
from agents.robot.streams import ObjectPose
from agents.robot.world import WorldSpec, rearranged
from kinematics import MDHArm, euler_to_matrix
from kinematics.config import MobileManipulatorConfig, load_yaml
from kinematics.frames import homogeneous
from tests.conftest import ROOT

CONFIG = load_yaml(ROOT / "configs" / "robuter_ulm.yaml", MobileManipulatorConfig)
TABLE = [[0.4, -0.5], [0.8, -0.5], [0.8, 0.5], [0.4, 0.5]]


def world() -> WorldSpec:
    return WorldSpec.model_validate(
        {
            "obstacles": [{"type": "polygon", "vertices": TABLE, "height": 0.6, "name": "table"}],
            "objects": [{"name": "cube", "position": [0.6, 0.0, 0.62], "size": [0.04] * 3}],
        }
    )


def test_a_moved_object_stands_where_it_was_put_and_the_world_it_came_from_is_unchanged():
    before = world()
    there = homogeneous(euler_to_matrix("ZYX", (0.5, 0.0, 0.0)), (0.6, 0.3, 0.62))
    after = before.moved("cube", there)
    assert after.objects[0].position == pytest.approx((0.6, 0.3, 0.62))
    assert after.objects[0].pose() == pytest.approx(there)
    assert before.objects[0].position == pytest.approx((0.6, 0.0, 0.62))
    with pytest.raises(InvalidValueError, match="no object 'ghost'"):
        before.moved("ghost", there)


def test_rearranged_moves_the_known_objects_in_the_world_and_the_arm_checks_alike():
    before = world()
    collision = ArmCollision(CONFIG, MDHArm.from_schema(CONFIG), before.solids())
    there = homogeneous(np.eye(3), (0.6, 0.3, 0.62))
    moved = [ObjectPose.of("cube", there), ObjectPose.of("ghost", there)]  # ghost: not here
    after = rearranged(before, collision, moved)
    assert after.objects[0].position == pytest.approx((0.6, 0.3, 0.62))
    assert [o.name for o in after.objects] == ["cube"]
    cube = next(s for s in collision.solids if s.name == "cube")
    assert cube.centre == pytest.approx((0.6, 0.3))
