import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.robot.sensors import RangeSensorRing
from agents.virtual.raycast import Scene2D
from kinematics import Circle, Polygon, Pose2D


def test_circle_and_polygon_distances():
    scene = Scene2D.of([Circle(2.0, 0.0, 0.5), Polygon([(0, 2), (1, 2), (1, 3), (0, 3)])])
    origins = np.array([[0, 0], [0.5, 0], [2, 0], [0, 0], [-1, -1]], dtype=float)
    directions = np.array([[1, 0], [0, 1], [1, 0], [-1, 0], [0, -1]], dtype=float)
    assert np.allclose(scene.cast(origins, directions, 8.0), [1.5, 2.0, 0.0, 8.0, 8.0])


@settings(max_examples=200)
@given(st.floats(-math.pi, math.pi), st.floats(0.6, 7.0), st.floats(0.1, 0.5))
def test_a_ray_at_a_circle_returns_centre_distance_minus_radius(angle, distance, radius):
    centre = distance * np.array([math.cos(angle), math.sin(angle)])
    scene = Scene2D.of([Circle(*centre, radius)])
    reading = scene.cast(np.zeros((1, 2)), np.array([[math.cos(angle), math.sin(angle)]]), 10.0)[0]
    assert math.isclose(reading, distance - radius, abs_tol=1e-9)


def test_laser_is_an_lms200_and_sees_a_wall():
    laser = RangeSensorRing.laser(Pose2D(0.4, 0.0, 0.0))
    assert len(laser.mounts) == 181
    wall = Polygon([(3.0, -10.0), (3.2, -10.0), (3.2, 10.0), (3.0, 10.0)])
    ranges = Scene2D.of([wall]).read(laser, Pose2D())
    bearings = np.radians(np.arange(-90, 91))
    front = np.abs(bearings) < math.radians(80)
    assert np.allclose(ranges[front], np.minimum(2.6 / np.cos(bearings[front]), 8.0), atol=1e-9)
    assert math.isclose(ranges[90], 2.6)


def test_ultrasonic_ring_faces_outward_and_takes_the_nearest_echo_in_its_cone():
    ring = RangeSensorRing.ultrasonic_ring(24, ((-0.5, 0.5), (-0.34, 0.34)))
    assert len(ring.mounts) == 24 and ring.mounts[0] == Pose2D(0.5, 0.0, 0.0)
    ranges = Scene2D.of([Circle(2.0, 0.3, 0.2)]).read(ring, Pose2D())
    expected = math.hypot(1.5, 0.3) - 0.2  # inside the 25 deg cone of the front ranger
    assert ranges[0] < 1.5 and math.isclose(ranges[0], expected, rel_tol=0.05)
    assert (ranges[6:18] == 3.0).all()  # the side and rear see nothing within range


def test_readings_follow_the_base_pose():
    ring = RangeSensorRing.laser(Pose2D(0.0, 0.0, 0.0))
    scene = Scene2D.of([Circle(0.0, 5.0, 0.5)])
    turned = scene.read(ring, Pose2D(0.0, 0.0, math.pi / 2))  # facing the circle
    assert math.isclose(turned[90], 4.5)
