"""Contact: the virtual base cannot enter an obstacle, whatever it is told, and says so."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.robot.world import WorldSpec
from agents.virtual.robot import VirtualRobot
from kinematics import Pose2D
from tests.conftest import ROOT

HOLONOMIC = ROOT / "configs" / "sea_delta_amr.yaml"
DIFFERENTIAL = ROOT / "configs" / "robuter_ulm.yaml"


def _world(post: tuple[float, float], wall_x: float) -> WorldSpec:
    return WorldSpec.model_validate(
        {
            "obstacles": [
                {"type": "circle", "center": list(post), "radius": 0.15},
                {
                    "type": "polygon",
                    "vertices": [[wall_x, -3], [wall_x + 0.2, -3], [wall_x + 0.2, 3], [wall_x, 3]],
                },
            ]
        }
    )


@settings(max_examples=12, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(0.2, 1.0),
    st.floats(-0.5, 0.5),
    st.floats(1.2, 2.0),
)
def test_the_base_never_enters_an_obstacle_and_each_run_in_is_one_contact(heading, speed, wz, wall):
    robot = VirtualRobot.from_config(HOLONOMIC, _world((-1.4, 0.6), wall), Pose2D(0.0, 0.0, 0.0))
    drive = robot.base.drive
    vx, vy = speed * math.cos(heading), speed * math.sin(heading)
    robot.base.command_wheel_rates(drive.inverse(np.array([vx, vy, wz])))
    for _ in range(1000):  # 10 s at 10 ms: far enough to reach whatever lies that way
        robot.step(0.01)
        assert not robot.touches(robot.base.pose)
    assert robot.contacts <= 3  # running along a wall may touch again, never dig in
    if robot.in_contact:
        assert robot.base.speed == 0.0


def test_driving_into_a_wall_stops_at_it_with_one_contact():
    robot = VirtualRobot.from_config(DIFFERENTIAL, _world((5.0, 5.0), 1.5), Pose2D(0.0, 0.0, 0.0))
    robot.base.command_wheel_rates(robot.base.drive.inverse(np.array([0.5, 0.0, 0.0])))
    for _ in range(1000):
        robot.step(0.005)
    front = robot.base.pose.x + robot.footprint[0][1]
    assert robot.contacts == 1 and robot.in_contact
    assert 1.5 - 0.01 < front <= 1.5  # against the wall, not in it
    robot.base.command_wheel_rates(robot.base.drive.inverse(np.array([-0.3, 0.0, 0.0])))
    for _ in range(200):
        robot.step(0.005)
    assert (
        not robot.in_contact and robot.base.pose.x < 1.5 - robot.footprint[0][1] - 0.1
    )  # backs off


def test_range_sensors_see_what_stands_at_their_height_and_the_base_passes_under_a_board():
    ahead = [[1.0, -0.5], [1.4, -0.5], [1.4, 0.5], [1.0, 0.5]]
    board = WorldSpec.model_validate(
        {"obstacles": [{"type": "polygon", "vertices": ahead, "z": [0.95, 0.97]}]}
    )
    table = WorldSpec.model_validate(
        {"obstacles": [{"type": "polygon", "vertices": ahead, "height": 0.645}]}
    )
    under, seen = (VirtualRobot.from_config(DIFFERENTIAL, w, Pose2D()) for w in (board, table))
    front = len(under.read_laser()) // 2  # the beam straight ahead
    assert under.read_laser()[front] == under.laser.max_range
    assert seen.read_laser()[front] == np.float64(seen.read_laser()[front])
    assert abs(seen.read_laser()[front] - 0.5) < 0.02  # the laser sits on the front edge, x 0.5
    assert under.read_ultrasonic().min() == under.ultrasonic.max_range
    assert not under.touches(Pose2D(1.2, 0.0, 0.0))  # the deck is 0.64 m high: under the board
    assert seen.touches(Pose2D(1.2, 0.0, 0.0))


def test_the_arm_driven_into_a_table_is_a_contact_naming_the_pair_and_a_clear_move_is_not():
    from agents.mission.file import load_mission

    mission = load_mission(ROOT / "missions" / "grasp_near.yaml")
    robot = VirtualRobot.from_config(
        DIFFERENTIAL, mission.file.world, Pose2D(), arm_start=np.array(mission.arm_start)
    )
    assert robot.manipulator is not None and robot.arm is not None
    into = mission.target.copy()
    into[:3, 3] = (0.30, -0.75, 0.60)  # 4.5 cm below the table's top, away from the cube
    q = robot.manipulator.reachable(into, Pose2D(), robot.arm.q).q
    above = mission.target.copy()
    above[2, 3] = 0.90
    clear = robot.manipulator.reachable(above, Pose2D(), robot.arm.q).q
    robot.arm.command_positions(clear)
    for _ in range(3000):
        robot.step(0.002)
    assert robot.arm_contacts == 0 and robot.arm_checks > 100
    robot.arm.command_positions(q)
    for _ in range(3000):
        robot.step(0.002)
    assert robot.arm_contacts == 1 and robot.arm_contact is not None
    assert "table" in robot.arm_contact.reason(), robot.arm_contact


def test_the_base_driving_with_the_arm_out_of_its_footprint_is_counted_and_folded_is_not():
    from agents.mission.file import load_mission
    from kinematics.config import MobileManipulatorConfig, load_yaml

    mission = load_mission(ROOT / "missions" / "grasp_object.yaml")
    travel = load_yaml(DIFFERENTIAL, MobileManipulatorConfig).arm.travel
    assert travel is not None
    for q, outs in ((np.array(mission.arm_start), 1), (travel.radians(), 0)):
        robot = VirtualRobot.from_config(DIFFERENTIAL, WorldSpec(), Pose2D(), arm_start=q)
        robot.base.command_wheel_rates(np.array([2.0, 2.0]))  # [rad/s] straight ahead
        for _ in range(500):
            robot.step(0.002)
        assert robot.base.pose.x > 0.1
        assert robot.arm_out_driving == outs  # the paper's start pose reaches 4.6 cm out


def test_a_released_object_rests_on_the_top_below_and_a_fall_over_1_cm_is_a_drop():
    """Let go 5 mm above a table it rests on the table (no drop); 5 cm above, a drop; over the
    floor beside the table, on the floor (a drop). It keeps its orientation."""
    for gap, beside, drops, rests_on in (
        (0.005, False, 0, 0.5),
        (0.05, False, 1, 0.5),
        (0.005, True, 1, 0.0),
    ):
        probe = VirtualRobot.from_config(DIFFERENTIAL, WorldSpec(), Pose2D())
        ee = probe.world_M_ee()
        assert ee is not None
        x, y, z = ee[:3, 3]
        top = z - 0.02 - gap  # the cube's bottom is gap above it
        dy = 0.3 if beside else 0.0  # the table under the tool point, or 15 cm beside it
        table = {
            "type": "polygon",
            "height": top,
            "name": "table",
            "vertices": [
                [x - 0.15, y - 0.15 + dy],
                [x + 0.15, y - 0.15 + dy],
                [x + 0.15, y + 0.15 + dy],
                [x - 0.15, y + 0.15 + dy],
            ],
        }
        cube = {
            "name": "cube",
            "position": [x, y, z],
            "size": [0.04, 0.04, 0.04],
            "euler": {"seq": "ZYX", "deg": [30, 0, 0]},
        }
        world = WorldSpec.model_validate({"obstacles": [table], "objects": [cube]})
        robot = VirtualRobot.from_config(DIFFERENTIAL, world, Pose2D())
        robot.open_gripper()
        for _ in range(600):  # its stroke takes 1 s
            robot.step(0.002)
        robot.close_gripper()
        assert robot.gripper is not None and robot.gripper.held == "cube"
        robot.open_gripper()
        pose = robot.object_poses()["cube"]
        assert robot.drops == drops and robot.dropped == ("cube" if drops else "")
        bottom = pose[2, 3] - 0.02
        assert abs(bottom - (top if rests_on else 0.0)) < 1e-9, (gap, beside, bottom)
        assert math.isclose(math.degrees(math.atan2(pose[1, 0], pose[0, 0])), 30.0, abs_tol=1e-6)
