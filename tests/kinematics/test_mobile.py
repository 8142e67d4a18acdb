import math

import numpy as np
import pytest

from kinematics import Circle, InvalidInputError, Polygon, Pose2D
from kinematics.frames import euler_to_matrix, homogeneous, pose_error, rot_z
from kinematics.geometry import point_in_polygon, rectangle


def test_ee_pose_composes_eqs_23_to_25(robot, rng):
    q = rng.uniform(robot.arm.lower, robot.arm.upper)
    base = Pose2D(1.0, -2.0, 0.7)
    worldMbase = homogeneous(rot_z(0.7), (1.0, -2.0, 0.12))  # eq. 24, ZB = 12 cm
    baseMarm = homogeneous(None, (0.03, 0.0, 0.52))  # eq. 25, XM = 3 cm, ZM = 52 cm
    assert np.allclose(robot.ee_pose(base, q), worldMbase @ baseMarm @ robot.arm.fk(q))


def test_reachable_from_the_base_pose_that_made_the_target(robot, rng):
    q = rng.uniform(robot.arm.lower, robot.arm.upper)
    base = Pose2D(3.0, 1.0, -2.0)
    target = robot.ee_pose(base, q).copy()
    result = robot.reachable(target, base)
    assert result.success
    assert max(pose_error(robot.ee_pose(base, result.q), target)) < 1e-4
    assert not robot.reachable(target, Pose2D(0, 0, 0)).success


def scattered_obstacles(rng, targets, clear: float, count: int = 60):
    obstacles = []
    while len(obstacles) < count:
        x, y = rng.uniform(-9.5, 9.5, 2)
        if min(math.hypot(x - t[0, 3], y - t[1, 3]) for t in targets) < clear:
            continue
        if len(obstacles) % 2:
            obstacles.append(Circle(x, y, rng.uniform(0.1, 0.4)))
        else:
            size = rng.uniform(0.2, 0.5)
            obstacles.append(Polygon([(x - size, y - size), (x + size, y), (x, y + size)]))
    return obstacles


def grid_targets(robot, rng):
    targets = []
    for distance in range(1, 9):
        for angle in np.linspace(0, 2 * math.pi, 6, endpoint=False) + 0.3 * distance:
            q = rng.uniform(robot.arm.lower, robot.arm.upper)
            armMee = robot.arm.fk(q)
            z = robot.ee_pose(Pose2D(), q)[2, 3]
            orientation = rot_z(rng.uniform(-math.pi, math.pi)) @ armMee[:3, :3]
            targets.append(
                homogeneous(
                    orientation, (distance * math.cos(angle), distance * math.sin(angle), z)
                )
            )
    return targets


def test_place_base_on_a_grid_with_obstacles(robot, rng):
    targets = grid_targets(robot, rng)
    obstacles = scattered_obstacles(rng, targets, clear=1.0)
    placed = 0
    for target in targets:
        placement = robot.place_base(target, obstacles, Pose2D())
        if not placement.success:
            assert placement.reason and placement.base_pose is None
            continue
        placed += 1
        assert not robot.collides(placement.base_pose, obstacles, clearance=0.05)
        assert robot.arm.within_limits(placement.q)
        assert max(pose_error(robot.ee_pose(placement.base_pose, placement.q), target)) < 1e-4
    assert placed >= 0.95 * len(targets), f"{placed}/{len(targets)} placed"


def test_place_base_prefers_short_travel_and_is_deterministic(robot):
    target = homogeneous(euler_to_matrix("ZXZ", [0, 180, 0], degrees=True), (3.0, 0.0, 0.75))
    a = robot.place_base(target, (), Pose2D())
    b = robot.place_base(target, (), Pose2D())
    assert a.success and a.base_pose == b.base_pose and np.array_equal(a.q, b.q)
    assert 1.8 < a.base_pose.distance(Pose2D()) < 3.0  # stays on the near side of the target


def test_place_base_refuses_a_target_3_m_up(robot):
    target = homogeneous(None, (2.0, 0.0, 3.0))
    placement = robot.place_base(target, (), Pose2D())
    assert not placement.success and placement.base_pose is None and placement.q is None
    assert "vertical reach" in placement.reason and "3.000 m" in placement.reason


def test_place_base_refuses_an_enclosed_target(robot):
    centre = np.array([2.0, 1.0])
    ring = [
        Circle(*(centre + 0.9 * np.array([math.cos(a), math.sin(a)])), 0.3)
        for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)
    ]
    target = homogeneous(euler_to_matrix("ZXZ", [0, 180, 0], degrees=True), (*centre, 0.75))
    placement = robot.place_base(target, ring, Pose2D())
    assert not placement.success
    assert "clear of obstacles" in placement.reason
    assert placement.candidates > 0 and placement.collision_free == 0


def test_place_base_bad_target(robot):
    with pytest.raises(InvalidInputError, match="worldMtarget"):
        robot.place_base(np.full((4, 4), np.nan))


def test_footprint_and_obstacle_geometry(robot):
    square = rectangle((-1, 1), (-1, 1))
    assert point_in_polygon(np.array([[0, 0], [2, 0]]), square).tolist() == [True, False]
    assert Circle(1.2, 0, 0.25).intersects(square) and not Circle(1.3, 0, 0.25).intersects(square)
    assert Circle(0, 0, 0.1).intersects(square)  # wholly inside
    assert Polygon([(0.5, 0.5), (3, 0.5), (3, 3)]).intersects(square)
    assert Polygon([(-5, -5), (5, -5), (0, 5)]).intersects(square)  # encloses it
    assert not Polygon([(2, 2), (3, 2), (3, 3)]).intersects(square)
    pose = Pose2D(5, 5, math.pi / 2)
    corners = robot.footprint_polygon(pose)
    assert np.allclose(corners.min(axis=0), [5 - 0.34, 4.5]) and np.allclose(
        corners.max(axis=0), [5.34, 5.5]
    )
    with pytest.raises(InvalidInputError):
        Circle(0, 0, -1)


def test_place_base_with_a_tolerance_reaches_from_wherever_the_base_stops(robot, rng):
    """Grasp targets as missions give them: the base stops off its goal in x, y and heading
    at once (within the follower's 2 cm, 2 deg), and both the target and the pre-grasp stay
    reachable from there."""
    paper = euler_to_matrix("ZXZ", [-152, -128, -76], degrees=True)
    stops = reached = 0
    for _ in range(20):
        distance, bearing, yaw = rng.uniform(2.5, 7), *rng.uniform(-math.pi, math.pi, 2)
        position = (distance * math.cos(bearing), distance * math.sin(bearing), 0.7)
        target = homogeneous(rot_z(yaw) @ paper, position)
        pregrasp = target.copy()
        pregrasp[:3, 3] -= 0.1 * target[:3, 2]
        placement = robot.place_base(
            target, (), Pose2D(), approach=0.1, pose_tolerance=(0.03, 0.05)
        )
        assert placement.success, placement.reason
        for _ in range(10):
            stop = placement.base_pose @ Pose2D(
                *rng.uniform(-0.02, 0.02, 2), rng.uniform(-0.035, 0.035)
            )
            grasp = robot.reachable(target, stop, placement.q)
            stops += 1
            reached += grasp.success and robot.reachable(pregrasp, stop, grasp.q).success
    assert reached == stops, f"{reached}/{stops} stops reach"
