import math

import numpy as np
import pytest
from pydantic import ValidationError

from agents.robot.world import ObjectSpec, WorldSpec
from agents.virtual.arm import VirtualArm, VirtualGripper
from agents.virtual.camera import CameraRenderer, PinholeCamera
from agents.virtual.sea import VirtualSEADelta
from kinematics import Circle, DeltaKinematics, MDHArm, Polygon
from kinematics.frames import homogeneous
from tests.conftest import ROBOT, ROOT


def test_arm_servos_respect_speed_limits_and_reach_the_target():
    arm_model = MDHArm.from_config(ROBOT)
    arm = VirtualArm(arm_model.lower, arm_model.upper, arm_model.max_velocity)
    target = np.radians([-53, 9, 30, 30, 14, -10])
    assert arm.command_positions(target)
    steps = 0
    while arm.moving:
        before = arm.positions()
        arm.step(0.01)
        assert (np.abs(arm.positions() - before) <= arm_model.max_velocity * 0.01 + 1e-12).all()
        steps += 1
    assert np.allclose(arm.positions(), target) and steps * 0.01 < 3.0


@pytest.mark.parametrize("bad", [[math.nan] * 6, [0, 0, 0, 0, 0, 3.0], [0, 0, 0]])
def test_arm_refuses_bad_targets_and_does_not_move(bad):
    arm_model = MDHArm.from_config(ROBOT)
    arm = VirtualArm(arm_model.lower, arm_model.upper, arm_model.max_velocity)
    start = arm.positions()
    assert not arm.command_positions(np.array(bad, dtype=float))
    arm.step(0.1)
    assert np.array_equal(arm.positions(), start)


def test_gripper_stroke_time_and_holding():
    gripper = VirtualGripper(stroke=0.08, stroke_time=1.0)
    gripper.open()
    for _ in range(99):
        gripper.step(0.01)
    assert gripper.moving
    gripper.step(0.01)
    assert gripper.is_open and math.isclose(gripper.opening, 0.08)
    gripper.close("cube", width=0.04)
    for _ in range(200):
        gripper.step(0.01)
    assert gripper.held == "cube" and math.isclose(gripper.opening, 0.04) and not gripper.moving
    gripper.open()
    assert gripper.held is None


def test_sea_settles_where_the_kinematics_says():
    delta = DeltaKinematics.from_config(ROOT / "configs" / "sea_delta_amr.yaml")
    sea = VirtualSEADelta(delta)
    push = np.array([10.0, 0.0, 0.0])  # a person pushes forward with 10 N
    sea.apply_force(push)
    for _ in range(5000):  # 10 s at 2 ms: the damped spring settles
        sea.step(0.002)
    yoke, proximal = sea.yoke, sea.proximal
    assert np.abs(sea.rate).max() < 1e-6
    displacement = delta.displacement(yoke, proximal)
    assert displacement[0] > 0.005  # pushed forward by several mm
    assert np.allclose(
        delta.sea_force(yoke, proximal), -push, atol=1e-6
    )  # springs balance the hand
    encoder_yoke, encoder_proximal = sea.encoders()
    assert np.abs(encoder_proximal - proximal).max() <= 2 * math.pi / 16384
    assert np.allclose(delta.displacement(encoder_yoke, encoder_proximal), displacement, atol=5e-4)


def test_sea_released_swings_back_past_rest():
    delta = DeltaKinematics.from_config(ROOT / "configs" / "sea_delta_amr.yaml")
    sea = VirtualSEADelta(delta)
    sea.apply_force(np.array([15.0, 0.0, 0.0]))
    for _ in range(3000):
        sea.step(0.002)
    sea.apply_force(np.zeros(3))
    xs = []
    for _ in range(1000):
        sea.step(0.002)
        xs.append(delta.displacement(sea.yoke, sea.proximal)[0])
    assert min(xs) < 0 < xs[0]  # the overshoot after release the P controller's swing comes from


def test_camera_renders_an_object_at_its_pinhole_projection():
    renderer = CameraRenderer(PinholeCamera.default(), noise=2.0)
    worldMcamera = homogeneous(
        np.column_stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]]), (0.0, 0.0, 1.0)
    )
    for position in [(1.5, 0.2, 0.8), (2.0, -0.3, 1.1), (1.2, 0.0, 0.7)]:
        cube = ObjectSpec(
            name="cube", position=position, size=(0.03, 0.03, 0.03), color=(230, 20, 20)
        )
        image = renderer.render(worldMcamera, [cube])
        mask = (image[..., 0] > 150) & (image[..., 1] < 90)
        ys, xs = np.nonzero(mask)
        centroid = np.array([xs.mean() + 0.5, ys.mean() + 0.5])
        expected = renderer.camera.project(worldMcamera, np.array([position]))[0]
        assert np.abs(centroid - expected).max() <= 1.0, (centroid, expected)


def test_world_spec():
    world = WorldSpec.model_validate(
        {
            "obstacles": [
                {"type": "circle", "center": [1, 2], "radius": 0.3},
                {"type": "polygon", "vertices": [[0, 0], [1, 0], [0, 1]]},
            ],
            "objects": [
                {
                    "name": "cup",
                    "position": [1, 1, 0.7],
                    "size": [0.05, 0.05, 0.1],
                    "euler": {"seq": "ZYX", "deg": [90, 0, 0]},
                }
            ],
        }
    )
    circle, polygon = world.obstacle_list()
    assert isinstance(circle, Circle) and isinstance(polygon, Polygon)
    assert np.allclose(world.objects[0].pose()[:3, 0], [0, 1, 0])
    with pytest.raises(ValidationError):
        WorldSpec.model_validate(
            {"obstacles": [{"type": "circle", "center": [0, 0], "radius": -1}]}
        )
