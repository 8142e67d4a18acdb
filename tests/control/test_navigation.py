"""The path follower on the virtual robot in one process (no bus): arrivals, blocks, recovery."""

import math

import numpy as np
import pytest
import yaml

from agents.control.limits import MotionLimits
from agents.control.navigation import (
    FollowerSettings,
    NavigationStatus,
    PathFollower,
    rectangle_clearance,
)
from agents.control.planner import LatticePlanner
from agents.robot.world import WorldSpec
from agents.virtual.following import follow
from agents.virtual.robot import VirtualRobot
from kinematics import Pose2D
from tests.conftest import MISSIONS, ROBOT

FIG8 = [
    {"type": "circle", "center": [2.0, 0.1], "radius": 0.35},
    {"type": "polygon", "vertices": [[3.2, -1.6], [3.8, -1.6], [3.8, -0.4], [3.2, -0.4]]},
    {"type": "circle", "center": [4.2, 1.0], "radius": 0.3},
]
DOOR = [  # a wall with a 0.9 m door, off the straight line
    {"type": "polygon", "vertices": [[2.8, -6], [3.0, -6], [3.0, 1.55], [2.8, 1.55]]},
    {"type": "polygon", "vertices": [[2.8, 2.45], [3.0, 2.45], [3.0, 6], [2.8, 6]]},
]
UNSEEN = [{"type": "circle", "center": [2.5, 0.0], "radius": 0.4}]  # not on the map


def drive(
    known: list,
    goal: Pose2D,
    unseen: list = (),
    limit: float = 120.0,
    path: list[Pose2D] | None = None,
    track: list[Pose2D] | None = None,
    period: float = 0.05,
    latency: float = 0.0,
    robot_file=ROBOT,
):
    """Plan on ``known`` (or take ``path``), follow on a world that also holds ``unseen``.

    Stepped as LMRA steps it (:func:`agents.virtual.following.follow`), every ``period`` [s],
    its commands ``latency`` [s] late; from the origin, or from ``path``'s start. Returns
    (follower, robot, least clearance); the true poses go to ``track``.
    """
    world = WorldSpec.model_validate({"obstacles": [*known, *unseen]})
    robot = VirtualRobot.from_config(robot_file, world, start=path[0] if path else None)
    if path is None:
        planner = LatticePlanner(robot.footprint, holonomic=robot.base.drive.holonomic)
        known_map = planner.prepare(
            WorldSpec.model_validate({"obstacles": known}).obstacle_list(), [Pose2D(), goal]
        )
        planned = planner.plan(known_map, Pose2D(), goal)
        assert planned.success, planned.reason
        path = list(planned.poses)
    run = follow(robot, path, period, latency, limit, keep_track=track is not None)
    if track is not None:
        track.extend(run.track)
    return run.follower, robot, run.least


@pytest.mark.parametrize(
    ("known", "goal"),
    [(FIG8, Pose2D(6.0, 0.0, 0.0)), (DOOR, Pose2D(5.0, 0.0, math.pi / 2))],
    ids=["past three obstacles", "through a doorway"],
)
def test_follows_the_path_to_the_goal_and_stops_there(known, goal):
    follower, robot, least = drive(known, goal)
    assert follower.status is NavigationStatus.REACHED, follower.reason
    pose = robot.base.pose
    assert pose.distance(goal) <= 0.03
    assert abs(math.remainder(pose.theta - goal.theta, math.tau)) <= math.radians(3)
    assert least > 0.03  # never closer to anything than a few centimetres
    for _ in range(100):  # at rest when it says so: a second later it has not moved
        robot.step(0.01)
    assert robot.base.pose.distance(pose) < 1e-3


def test_the_last_corner_before_the_goal_is_not_cut():
    """A last leg shorter than the straight approach: the base still goes round the corner
    the planner checked (0.25 m to the side), not straight at the goal across it."""
    goal = Pose2D(2.0, -0.25, 0.0)
    path = [Pose2D(), Pose2D(2.0, 0.0, 0.0), Pose2D(2.0, 0.0, -math.pi / 2), goal]
    track: list[Pose2D] = []
    follower, _, _ = drive([], goal, path=path, track=track)
    assert follower.status is NavigationStatus.REACHED, follower.reason
    assert min(pose.distance(Pose2D(2.0, 0.0, 0.0)) for pose in track) < 0.04


SHELF = yaml.safe_load((MISSIONS / "grasp_shelf.yaml").read_text())["world"]["obstacles"]
SHELF_PATH = [  # HMRA's path to the grasp's base pose, from a fresh clone's CI log: forward,
    # then backing up (its rear toward the shelf's right panel) three legs into the goal
    (0.0, 0.0, 0.0), (-0.075, -0.0222, 0.0), (3.325, -0.0222, 0.0), (3.325, -0.0222, 1.5708),
    (3.325, -0.1222, 1.5708), (3.325, -0.1222, 2.3562), (3.525, -0.3222, 2.3562),
    (3.6954, -0.4443, 2.8502),
]  # fmt: skip
TILTED_SHELF = [  # bench/grasps.py's shelf_007: a shelf at 14 degrees, its two side panels
    {"type": "polygon", "vertices": [[-1.1524, -2.903], [-1.2511, -3.2906], [-0.4759, -3.4881],
                                     [-0.3771, -3.1005]], "height": 0.645},
    {"type": "polygon", "vertices": [[-0.3771, -3.1005], [-0.4759, -3.4881], [-0.4565, -3.493],
                                     [-0.3578, -3.1054]], "height": 1.0262},
    {"type": "polygon", "vertices": [[-1.1718, -2.898], [-1.2705, -3.2856], [-1.2511, -3.2906],
                                     [-1.1524, -2.903]], "height": 1.0262},
]  # fmt: skip
TILTED_PATH = [  # down, back along the shelf, and a last leg backing 0.19 m beside it
    (0.0, 0.0, 0.0), (0.1133, -2.5178, -1.5258), (-0.4867, -2.5178, -3.1416),
    (-0.3162, -2.6078, 2.9270),
]  # fmt: skip


@pytest.mark.parametrize(
    ("known", "waypoints"),
    [(SHELF, SHELF_PATH), (TILTED_SHELF, TILTED_PATH)],
    ids=["grasp_shelf", "shelf_007"],
)
@pytest.mark.parametrize(
    ("period", "latency"), [(0.05, 0.0), (0.2, 0.1)], ids=["20 Hz", "loaded: 5 Hz, 0.1 s late"]
)
def test_beside_a_shelf_it_follows_the_path_leg_by_leg(known, waypoints, period, latency):
    """A path that backs up beside a shelf's panel, as planned: each leg's end reached and the
    turn made there in place; neither the follower's checks nor the monitor hold it back, on
    time or on a loaded machine (commands late, 4 times rarer)."""
    path = [Pose2D(*p) for p in waypoints]
    track: list[Pose2D] = []
    follower, robot, least = drive(
        known, path[-1], path=path, track=track, period=period, latency=latency, limit=60.0
    )
    assert follower.status is NavigationStatus.REACHED, follower.reason
    assert robot.base.pose.distance(path[-1]) <= 0.03
    assert follower.recovered == 0 and least > 0.02
    for corner in path[2:-1]:  # the legs' ends, not cut (the first is the start's join)
        assert min(pose.distance(corner) for pose in track) < 0.04, corner


CLUTTER = [  # bench/follower.py's clutter_009: boxes around a goal 0.1 m from the nearest
    {"type": "polygon", "vertices": [[-1.3292, 0.6318], [-1.1098, 0.7273], [-1.2055, 0.9473],
                                     [-1.425, 0.8518]]},
    {"type": "polygon", "vertices": [[-1.0616, 1.2751], [-1.3045, 1.4159], [-1.4509, 1.1633],
                                     [-1.2079, 1.0225]]},
    {"type": "polygon", "vertices": [[0.5117, -1.18], [0.6378, -0.8746], [0.2078, -0.6971],
                                     [0.0817, -1.0025]]},
    {"type": "polygon", "vertices": [[0.7247, -0.3348], [0.566, -0.1835], [0.3205, -0.4408],
                                     [0.4792, -0.5921]]},
    {"type": "polygon", "vertices": [[1.6219, 1.0332], [1.7685, 1.4617], [1.3588, 1.6019],
                                     [1.2121, 1.1734]]},
    {"type": "polygon", "vertices": [[0.7248, -0.9741], [0.4507, -0.6455], [0.1226, -0.9192],
                                     [0.3966, -1.2478]]},
]  # fmt: skip
CLUTTER_PATH = [  # the planner's: 3.4 m turning 80 degrees, then 0.18 m turning 178 degrees
    (0.6298, 4.3148, -1.8567), (0.4662, 0.9144, -0.4636), (0.638, 0.976, 2.6425)
]  # fmt: skip


@pytest.mark.parametrize(
    ("period", "latency"), [(0.05, 0.0), (0.2, 0.1)], ids=["20 Hz", "loaded: 5 Hz, 0.1 s late"]
)
def test_a_holonomic_base_turns_in_step_with_its_path(period, latency):
    """A mecanum base turns as it goes, as the planner swept it: 178 degrees over the last
    0.18 m among boxes, turned on the way (not at the goal, not the other way round), reached
    without a recovery, nowhere near a box."""
    path = [Pose2D(*p) for p in CLUTTER_PATH]
    track: list[Pose2D] = []
    follower, robot, least = drive(
        CLUTTER, path[-1], path=path, track=track, period=period, latency=latency,
        limit=60.0, robot_file=ROBOT.with_name("robuter_ulm_mecanum.yaml"),
    )  # fmt: skip
    assert follower.status is NavigationStatus.REACHED, follower.reason
    assert robot.base.pose.distance(path[-1]) <= 0.03
    assert follower.recovered == 0 and least > 0.06
    a, b = path[1], path[2]  # on the last leg, the heading as far along the turn as the way
    turn = math.remainder(b.theta - a.theta, math.tau)
    for pose in track:
        along = np.dot((pose.x - a.x, pose.y - a.y), (b.x - a.x, b.y - a.y)) / a.distance(b) ** 2
        on_leg = pose.distance(Pose2D(a.x + along * (b.x - a.x), a.y + along * (b.y - a.y))) < 0.03
        if 0.2 < along < 0.8 and on_leg:
            planned = a.theta + along * turn
            assert abs(math.remainder(pose.theta - planned, math.tau)) < 0.35, (along, pose)


def test_a_path_that_passes_its_goal_before_it_comes_back_is_followed_to_its_end():
    """bench/tasks.py (seed 26) room_013: the base backs out of a place along a straight leg
    that passes 1 cm beside the next goal, which it must face the other way: the plan turns it
    round where there is room. Taken for arrival there, the turn in place beside the table
    was blocked, four times. Now the goal counts on the path's last leg only."""
    path = [
        Pose2D(*p)
        for p in (
            (1.435, 0.284, -1.759), (1.341, -0.207, -1.759), (1.344, -0.182, -1.107),
            (1.344, -0.182, -0.785), (1.244, -0.082, -0.785), (1.244, -0.082, 1.571),
            (1.244, 0.218, 1.571), (1.244, 0.218, 1.107), (1.344, 0.418, 1.107),
            (1.4213, 0.1591, 1.537),
        )
    ]  # fmt: skip
    follower = PathFollower(MotionLimits(), ((-0.5, 0.5), (-0.34, 0.34)), holonomic=False)
    follower.start(path, 0.0)
    pose, now, lowest, dt = path[0], 0.0, math.inf, 0.02  # stepped every 20 ms, exactly
    for _ in range(5000):
        twist = follower.step(pose, np.zeros((0, 2)), now)
        if follower.status.done:
            break
        pose, now = pose @ Pose2D(twist[0] * dt, 0.0, twist[2] * dt), now + dt
        lowest = min(lowest, pose.y)
    assert follower.status is NavigationStatus.REACHED, follower.reason
    assert lowest < -0.15  # it went down the leg to where the plan turns it round
    assert pose.distance(path[-1]) < 0.03


def test_an_obstacle_off_the_map_blocks_it_and_it_says_what_it_tried():
    follower, robot, least = drive([], Pose2D(5.0, 0.0, 0.0), unseen=UNSEEN, limit=90.0)
    assert follower.status is NavigationStatus.FAILED
    assert "blocked" in follower.reason and "turning in place" in follower.reason
    assert "backing up" in follower.reason and follower.recovered == 2
    assert least > 0.0  # it stopped short: no contact


def test_a_command_is_checked_with_the_rectangle_along_its_arc():
    follower = PathFollower(MotionLimits(), ((-0.5, 0.5), (-0.34, 0.34)), holonomic=False)
    ahead = np.array([[1.5, 0.0]])  # 1.0 m beyond the front edge
    close = np.array([[0.52, 0.0]])  # 2 cm beyond it
    beside = np.array([[0.0, 0.40]])  # 6 cm off the left side
    forward = np.array([0.5, 0.0, 0.0])
    assert follower.safe(forward, np.zeros((0, 2))) == math.inf
    assert follower.safe(forward, ahead, horizon=1.0) == pytest.approx(0.5, abs=0.01)
    assert follower.safe(forward, close, horizon=1.0) == 0.0
    assert follower.safe(-forward, close, horizon=1.0) > 0.02  # backing away opens the gap
    assert follower.safe(np.array([0.0, 0.0, 1.0]), beside, horizon=1.0) == 0.0  # a corner swings


def test_the_rectangle_clearance_is_the_distance_to_its_edge():
    footprint = ((-0.5, 0.5), (-0.34, 0.34))
    points = np.array([[1.0, 0.0], [0.0, -0.84], [0.8, 0.74]])
    zero = np.zeros((1, 1))
    assert rectangle_clearance(footprint, zero, zero, zero, points[:1]) == pytest.approx([0.5])
    assert rectangle_clearance(footprint, zero, zero, zero, points[1:2]) == pytest.approx([0.5])
    assert rectangle_clearance(footprint, zero, zero, zero, points[2:]) == pytest.approx([0.5])


def test_settings_are_checked():
    with pytest.raises(ValueError, match="lookahead"):
        FollowerSettings(lookahead=0.0)
