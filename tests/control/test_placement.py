"""plan_placement: base poses the arm reaches from, ranked by the planned path to them."""

import math

import numpy as np
import pytest

from agents.control.placement import WAY_IN_CLEARANCE, plan_placement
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


def test_a_way_in_the_lattice_sweeps_too_near_is_replaced_by_a_straight_last_leg():
    """bench/tasks.py's room_006, its third step: the one base pose that reaches the cube on
    the shelf's lower board stands beside the shelf's end; from where the base backed out of
    the bin, the lattice came into it turning past that end within 3 cm. The way in comes
    from a staging pose behind it, straight along its heading, clear by exact geometry."""
    orientation = quaternion_to_matrix([0.0241843, 0.9235629, -0.0100175, 0.3825523])
    target = homogeneous(orientation, (2.8138, -0.7574, 0.5814))
    room = [  # the table, the bin and its walls, the shelf, its board and its end panels
        Polygon(vertices)
        for vertices in (
            [(1.2701, 1.2095), (1.5334, 1.5715), (1.0231, 1.9428), (0.7598, 1.5808)],
            [(-0.3852, -2.2385), (-0.4175, -2.6747), (0.0187, -2.707), (0.051, -2.2708)],
            [(-0.416, -2.6548), (-0.4175, -2.6747), (0.0187, -2.707), (0.0202, -2.6871)],
            [(-0.3852, -2.2385), (-0.3867, -2.2584), (0.0496, -2.2908), (0.051, -2.2708)],
            [(0.0296, -2.2893), (0.0002, -2.6856), (0.0202, -2.6871), (0.0496, -2.2908)],
            [(-0.3867, -2.2584), (-0.416, -2.6548), (-0.3961, -2.6562), (-0.3667, -2.2599)],
            [(2.6133, -1.1177), (2.9995, -1.2216), (3.2075, -0.4491), (2.8212, -0.3452)],
            [(2.6133, -1.1177), (2.9995, -1.2216), (3.2075, -0.4491), (2.8212, -0.3452)],
            [(2.8212, -0.3452), (3.2075, -0.4491), (3.2126, -0.4298), (2.8264, -0.3258)],
            [(2.6081, -1.137), (2.9943, -1.2409), (2.9995, -1.2216), (2.6133, -1.1177)],
        )
    ]
    start = Pose2D(0.5627010821830831, -1.5883027746750935, 1.4966201192556765)  # backed out
    plan = place(target, room, start)
    assert plan.success, plan.reason
    staging, goal = plan.path.poses[-2:]
    assert goal.as_tuple() == pytest.approx(plan.base_pose.as_tuple())
    assert staging.theta == pytest.approx(goal.theta)
    ahead = (goal.x - staging.x) * math.cos(goal.theta) + (goal.y - staging.y) * math.sin(
        goal.theta
    )
    assert abs(ahead) == pytest.approx(staging.distance(goal)) and abs(ahead) >= 0.5
    leg = [Pose2D(*p) for p in PLANNER.move_poses(staging, goal)]
    assert MANIPULATOR.clear_poses(leg, room, WAY_IN_CLEARANCE) == leg
