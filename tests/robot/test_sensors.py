"""The range sensors' layout comes from the robot file, the same for LMRA and the simulator."""

from __future__ import annotations

import math

import yaml

from agents.robot.sensors import RangeSensors
from agents.virtual.robot import VirtualRobot
from kinematics import Pose2D
from kinematics.config import SensorsConfig, load_robot
from tests.conftest import ROBOT

FOOTPRINT = ((-0.5, 0.5), (-0.34, 0.34))


def test_the_defaults_are_robuters_24_rangers_and_a_front_lms200():
    sensors = RangeSensors.from_config(SensorsConfig(), FOOTPRINT)
    assert len(sensors.ultrasonic.mounts) == 24 and sensors.ultrasonic.max_range == 3.0
    assert math.isclose(sensors.ultrasonic.beam_width, math.radians(25))
    assert len(sensors.laser.mounts) == 181 and sensors.laser.max_range == 8.0
    assert sensors.laser.mounts[90] == Pose2D(0.5, 0.0, 0.0)  # mid front edge, looking ahead


def test_a_robot_file_states_its_own_sensors_in_its_units(tmp_path):
    data = yaml.safe_load(ROBOT.read_text())
    data["sensors"] = {
        "ultrasonic": {"count": 8, "max_range": 250, "length_unit": "cm", "beam_width": 30},
        "laser": {"fov": 270, "step": 0.5, "max_range": 10, "mount": [0.2, 0.0, 0]},
    }
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    config = load_robot(path)
    sensors = RangeSensors.from_config(config.sensors, config.base.footprint_m())
    assert len(sensors.ultrasonic.mounts) == 8 and math.isclose(sensors.ultrasonic.max_range, 2.5)
    assert len(sensors.laser.mounts) == 541 and sensors.laser.max_range == 10
    assert math.isclose(sensors.laser.mounts[270].x, 0.2)
    robot = VirtualRobot.from_config(path)  # the simulator casts from the same poses
    assert robot.laser == sensors.laser and robot.ultrasonic == sensors.ultrasonic
    assert len(robot.read_laser()) == 541 and len(robot.read_ultrasonic()) == 8
