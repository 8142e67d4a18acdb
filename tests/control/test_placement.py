"""plan_placement: base poses the arm reaches from, ranked by the planned path to them."""

import math

import numpy as np
import pytest

from agents.control.placement import plan_placement
from agents.robot.settings import MapSettings
from kinematics import Circle, Polygon, Pose2D
from kinematics.frames import euler_to_matrix, homogeneous, quaternion_to_matrix, rot_z
from tests.conftest import ROBOT

SETTINGS = MapSettings(robot_config=str(ROBOT))
MANIPULATOR, PLANNER = SETTINGS.load()
PAPER = euler_to_matrix("ZXZ", [-152, -128, -76], degrees=True)


def table(x: float, y: float, turn: float, side: float = 0.4) -> Polygon:
    corners = [
        (-side / 2, -side / 2),
        (side / 2, -side / 2),
        (side / 2, side / 2),
        (-side / 2, side / 2),
    ]
    c, s = math.cos(turn), math.sin(turn)
    return Polygon([(x + c * u - s * v, y + s * u + c * v) for u, v in corners])


def place(target: np.ndarray, obstacles: list, start: Pose2D | None = None):
    return plan_placement(
        MANIPULATOR,
        PLANNER,
        target,
        obstacles,
        start or Pose2D(),
        clearance=SETTINGS.clearance,
        approach=0.1,
        pose_tolerance=SETTINGS.reach_tolerance,
    )


def assert_planned(plan) -> None:
    assert plan.success, plan.reason
    goal = np.array([plan.base_pose.as_tuple()])
    assert not PLANNER.collides(plan.world, goal)[0]  # the planner's own grid: free
    assert plan.path.success and plan.path.poses[-1] == plan.base_pose


def test_a_placement_the_planner_sees_too_close_to_the_table_is_passed_over():
    """Five of the six base poses place_base found beside this table are 5-9 cm clear of it
    by exact geometry and inside the clearance on the planner's grid: the sixth is taken."""
    orientation = quaternion_to_matrix([-0.0437492, -0.89772866, 0.08522179, 0.43000757])
    target = homogeneous(orientation, (1.9017, 6.702, 0.6653))
    floor = [  # bench/layouts.py's open_006
        Circle(2.4209, 3.9876, 0.4499),
        Circle(1.3196, 0.9663, 0.3306),
        Circle(-0.1794, 3.4809, 0.4411),
        Polygon([(1.8425, 6.4254), (2.1783, 6.6428), (1.9608, 6.9786), (1.6251, 6.7611)]),
    ]
    assert_planned(place(target, floor, Pose2D(0.0, 0.0, math.radians(176.41))))


@pytest.mark.parametrize("seed", range(6))
def test_a_table_in_any_direction_gets_a_placement_with_a_path(seed):
    rng = np.random.default_rng(seed)
    distance, bearing, yaw, turn = rng.uniform(2.5, 7), *rng.uniform(-math.pi, math.pi, 3)
    x, y = distance * math.cos(bearing), distance * math.sin(bearing)
    target = homogeneous(rot_z(yaw) @ PAPER, (x, y, 0.6653))
    assert_planned(place(target, [table(x, y, turn)]))
