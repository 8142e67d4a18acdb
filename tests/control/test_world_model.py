"""HMRA's world model: sensed points become obstacles only with evidence, near the target."""

import numpy as np

from agents.control.world_model import ObstacleMap
from kinematics import Circle, Pose2D


def test_a_point_seen_twice_is_an_obstacle_once_is_noise():
    world = ObstacleMap(known=[Circle(5.0, 5.0, 0.3)])
    world.add_points(
        Pose2D(1.0, 0.0, np.pi / 2), np.array([[0.55, -0.05]])
    )  # (1.05, 0.55) in the world
    assert world.sensed() == []
    world.add_points(Pose2D(1.0, 0.0, np.pi / 2), np.array([[0.56, -0.04]]))
    (cell,) = world.sensed()
    assert abs(cell.x - 1.05) < 1e-9 and abs(cell.y - 0.55) < 1e-9  # the 10 cm cell's centre
    assert cell.radius >= world.cell / 2 * np.sqrt(2) - 1e-12  # covers its cell
    assert len(world.obstacles()) == 2  # known + sensed
    assert world.obstacles(near=(5.0, 5.0), radius=1.0) == [world.known[0]]


def test_no_points_change_nothing():
    world = ObstacleMap()
    world.add_points(Pose2D(), np.zeros((0, 2)))
    assert world.hits == {}
