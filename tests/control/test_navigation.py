"""The navigator on the virtual robot in one process (no bus): arrivals, blocked goals, limits."""

import math

import numpy as np
import pytest

from agents.control.navigation import DynamicWindow, Navigator, free_distance, points_from_ranges
from agents.robot.world import WorldSpec
from agents.virtual.robot import VirtualRobot
from kinematics import Odometry, Pose2D
from tests.conftest import ROBOT

FIG8 = [
    {"type": "circle", "center": [2.0, 0.1], "radius": 0.35},
    {"type": "polygon", "vertices": [[3.2, -1.6], [3.8, -1.6], [3.8, -0.4], [3.2, -0.4]]},
    {"type": "circle", "center": [4.2, 1.0], "radius": 0.3},
]
BOX = [  # four walls around (4, 0)
    {"type": "polygon", "vertices": [[2, -1.5], [6, -1.5], [6, -1.3], [2, -1.3]]},
    {"type": "polygon", "vertices": [[2, 1.3], [6, 1.3], [6, 1.5], [2, 1.5]]},
    {"type": "polygon", "vertices": [[2, -1.5], [2.2, -1.5], [2.2, 1.5], [2, 1.5]]},
    {"type": "polygon", "vertices": [[5.8, -1.5], [6, -1.5], [6, 1.5], [5.8, 1.5]]},
]


def drive_to(obstacles, goal: Pose2D, limit: float = 120.0):
    robot = VirtualRobot.from_config(ROBOT, WorldSpec.model_validate({"obstacles": obstacles}))
    drive = robot.base.drive
    odometry = Odometry(drive, counts_per_rev=robot.base.model.counts_per_rev)
    navigator = Navigator(DynamicWindow(radius=0.62))
    navigator.start(goal, 0.0)
    dt, last, v, w, closest = 0.01, robot.base.encoder_counts(), 0.0, 0.0, math.inf
    for k in range(int(limit / dt)):
        if k % 10 == 0:
            points = np.vstack(
                [
                    points_from_ranges(
                        robot.read_laser(), list(robot.laser.mounts), robot.laser.max_range
                    ),
                    points_from_ranges(
                        robot.read_ultrasonic(),
                        list(robot.ultrasonic.mounts),
                        robot.ultrasonic.max_range,
                    ),
                ]
            )
            v, w = navigator.step(odometry.pose, (v, w), points, k * dt)
            robot.base.command_wheel_rates(drive.inverse([v, 0.0, w]))
        robot.step(dt)
        counts = robot.base.encoder_counts()
        odometry.update_counts(counts - last)
        last = counts
        closest = min(closest, robot.clearance())
        if navigator.status in ("reached", "failed"):
            break
    return navigator, robot, odometry, closest, k * dt


def test_reaches_the_goal_past_the_obstacles():
    navigator, robot, odometry, closest, elapsed = drive_to(FIG8, Pose2D(6.0, 0.0, 0.0))
    assert navigator.status == "reached", navigator.reason
    assert robot.base.pose.distance(Pose2D(6.0, 0.0, 0.0)) <= 0.03 and closest > 0.05
    assert robot.base.pose.distance(odometry.pose) <= 1e-3 and elapsed < 60


@pytest.mark.parametrize(
    ("obstacles", "goal"),
    [(FIG8, Pose2D(2.0, 0.1, 0.0)), (BOX, Pose2D(4.0, 0.0, 0.0))],
    ids=["goal inside an obstacle", "goal walled off"],
)
def test_blocked_goals_fail_in_bounded_time_without_touching(obstacles, goal):
    navigator, robot, odometry, closest, elapsed = drive_to(obstacles, goal)
    assert navigator.status == "failed" and "blocked" in navigator.reason
    assert closest > 0.0 and elapsed < 60


def test_free_distance_along_a_corridor():
    points = np.array([[2.0, 0.0], [1.0, 1.0]])
    free = free_distance(points, np.array([0.0, math.pi / 4, math.pi]), half_width=0.5)
    assert math.isclose(free[0], 1.5)  # the point dead ahead, less the corridor's half width
    assert math.isclose(free[1], math.sqrt(2) - 0.5)
    assert free[2] == math.inf
