"""LARA against the virtual robot, real processes: the arm, the gripper and a grasp; the SEA."""

import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.robot.protocol import CloseGripper, MoveArm, OpenGripper
from agents.robot.streams import HumanForce, JointState, SEAReading
from agents.runtime import Performative
from agents.runtime.swarm import Swarm, load_swarm
from kinematics import DeltaKinematics, MobileManipulator, Pose2D, matrix_to_euler
from tests.conftest import ROBOT, ROOT
from tests.slowdown import patience

# they share what a module fixture starts: one worker runs them; long: their seconds in all
pytestmark = [pytest.mark.xdist_group("lara_swarm"), pytest.mark.long(30)]

AMR = ROOT / "configs" / "sea_delta_amr.yaml"
GRASP_Q = [-0.9, 0.4, 0.8, 0.3, -0.4, 0.2]  # [rad] within the limits


def start(tmp_path: Path, robot: str, config: Path, world: dict) -> Swarm:
    path = tmp_path / f"{robot}.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "robot": robot,
                "clock": "sim",
                "agents": [
                    {
                        "name": "sim",
                        "kind": "sim",
                        "settings": {"robot_config": str(config), "speed": 5, "world": world},
                    },
                    {"name": "lara", "kind": "lara", "settings": {"robot_config": str(config)}},
                ],
            }
        )
    )
    swarm = Swarm(load_swarm(path), path)
    assert swarm.start(patience(20)).alive_after is not None
    return swarm


@pytest.fixture(scope="module")
def arm_swarm(tmp_path_factory):
    robot = MobileManipulator.from_config(ROBOT)
    ee = robot.ee_pose(Pose2D(), np.array(GRASP_Q))
    euler = {"seq": "ZYX", "deg": matrix_to_euler("ZYX", ee[:3, :3], degrees=True).tolist()}
    cube = {
        "name": "cube",
        "position": ee[:3, 3].tolist(),
        "euler": euler,
        "size": [0.04, 0.04, 0.04],
    }  # aligned
    swarm = start(Path(tmp_path_factory.mktemp("lara")), "ulm", ROBOT, {"objects": [cube]})
    joints: list[JointState] = []
    swarm.bus.subscribe("mm/ulm/lara/joints", JointState, lambda key, m: joints.append(m))
    yield swarm, joints
    swarm.stop()


def test_bad_targets_are_refused_naming_the_joint_and_nothing_moves(arm_swarm):
    swarm, joints = arm_swarm
    time.sleep(0.5)
    before = joints[-1].q
    reply = swarm.bus.ask(
        "lara", MoveArm(q=[0, 0, 0, 0, 2.0, 0]), timeout=patience(5.0)
    )  # q5 upper limit is 40 deg
    assert reply.performative == Performative.FAILURE and "joint q5" in reply.content.reason
    reply = swarm.bus.ask("lara", MoveArm(q=[0, 0, 0]), timeout=patience(5.0))
    assert reply.performative == Performative.FAILURE and "6 joint angles" in reply.content.reason
    time.sleep(0.3)
    assert np.allclose(joints[-1].q, before)


def test_move_open_and_grasp(arm_swarm):
    swarm, joints = arm_swarm
    assert (
        swarm.bus.ask("lara", OpenGripper(), timeout=patience(10.0)).content.kind == "GripperOpened"
    )
    reply = swarm.bus.ask("lara", MoveArm(q=GRASP_Q), timeout=patience(30.0))
    assert reply.performative == Performative.INFORM and reply.content.kind == "ArmInPosition"
    assert np.abs(np.array(reply.content.q) - GRASP_Q).max() <= 0.005
    assert max(np.abs(j.v).max() for j in joints) > 0.1  # LARA streams the servos' real speed
    closed = swarm.bus.ask("lara", CloseGripper(), timeout=patience(10.0)).content
    assert (
        closed.kind == "GripperClosed"
        and closed.held == "cube"
        and math.isclose(closed.opening, 0.04, abs_tol=1e-3)
    )


def test_sea_readings_match_the_kinematics_at_equilibrium(tmp_path):
    swarm = start(tmp_path, "amr", AMR, {})
    delta = DeltaKinematics.from_config(AMR)
    try:
        readings: list[SEAReading] = []
        swarm.bus.subscribe("mm/amr/lara/sea", SEAReading, lambda key, m: readings.append(m))
        push = (12.0, -5.0, 0.0)
        for _ in range(60):  # 6 s of sim time with the force held
            swarm.bus.publish("mm/amr/launcher/human_force", HumanForce(stamp=0, force=push))
            time.sleep(0.02)
        last = readings[-1]
        expected_displacement = delta.displacement(np.array(last.yoke), np.array(last.proximal))
        assert np.allclose(last.displacement, expected_displacement, atol=1e-12)
        weight = np.array([0.0, 0.0, -0.6 * 9.81])  # the handle's 0.6 kg (the robot file)
        assert np.allclose(last.force, -(np.array(push) + weight), atol=0.4)  # hand and weight
        assert last.displacement[0] > 0.003 and last.displacement[1] < -0.001
    finally:
        swarm.stop()


def test_the_gripper_camera_sees_the_held_cube(arm_swarm):
    import base64

    import cv2

    from agents.robot.streams import CameraImage

    swarm, joints = arm_swarm
    assert (
        swarm.bus.ask("lara", MoveArm(q=GRASP_Q), timeout=patience(30.0)).content.kind
        == "ArmInPosition"
    )
    frames: list[CameraImage] = []
    swarm.bus.subscribe("mm/ulm/sim/camera", CameraImage, lambda key, m: frames.append(m))
    deadline = time.monotonic() + patience(5)
    while not frames and time.monotonic() < deadline:
        time.sleep(0.05)
    frame = frames[-1]
    image = cv2.imdecode(
        np.frombuffer(base64.b64decode(frame.png_base64), np.uint8), cv2.IMREAD_COLOR
    )[..., ::-1]
    assert image.shape == (frame.height, frame.width, 3)
    world_M_camera = np.array(frame.world_M_camera).reshape(4, 4)
    robot = MobileManipulator.from_config(ROBOT)
    cube_centre = robot.ee_pose(Pose2D(), np.array(GRASP_Q))[:3, 3]  # held at the tool point
    camera_point = np.linalg.inv(world_M_camera) @ np.r_[cube_centre, 1.0]
    u = frame.fx * camera_point[0] / camera_point[2] + frame.cx
    v = frame.fy * camera_point[1] / camera_point[2] + frame.cy
    red = image[int(v), int(u)]
    assert red[0] > 150 and red[1] < 100, (u, v, red)
