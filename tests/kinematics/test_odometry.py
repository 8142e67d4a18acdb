import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinematics import (
    DifferentialDrive,
    Encoder,
    InvalidInputError,
    MecanumDrive,
    Odometry,
    OmniDrive,
    Pose2D,
    integrate_twist,
)

DIFF = DifferentialDrive(0.12, 0.29)


def closed_form(v: float, w: float, t: float, start: Pose2D | None = None) -> Pose2D:
    """The arc of constant (v, w) for t seconds, written out."""
    start = start if start is not None else Pose2D()
    if w == 0:
        return start @ Pose2D(v * t, 0.0, 0.0)
    radius = v / w
    return start @ Pose2D(radius * math.sin(w * t), radius * (1 - math.cos(w * t)), w * t)


def drive_for(odometry: Odometry, rates: np.ndarray, duration: float, steps: int) -> Pose2D:
    for _ in range(steps):
        odometry.update(rates * duration / steps)
    return odometry.pose


def close(a: Pose2D, b: Pose2D, tol: float) -> bool:
    return a.distance(b) <= tol and abs(math.remainder(a.theta - b.theta, math.tau)) <= tol


@settings(max_examples=200)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(0.1, 10), st.integers(1, 500))
def test_constant_rates_land_on_the_closed_form_arc(left, right, duration, steps):
    odometry = Odometry(DIFF, Pose2D(1.0, -2.0, 0.4))
    pose = drive_for(odometry, np.array([left, right]), duration, steps)
    twist = DIFF.forward([left, right])
    assert close(pose, closed_form(twist.vx, twist.wz, duration, Pose2D(1.0, -2.0, 0.4)), 1e-9)


@pytest.mark.parametrize("right", [1.0, 1.0 + 1e-12, 1.0 - 1e-9, -1.0])
def test_equal_or_nearly_equal_wheels_do_not_blow_up(right):
    pose = drive_for(Odometry(DIFF), np.array([1.0, right]), 2.0, 7)
    twist = DIFF.forward([1.0, right])
    assert close(pose, closed_form(twist.vx, twist.wz, 2.0), 1e-9)


def test_paper_cases_straight_clockwise_anticlockwise():
    straight = Odometry(DIFF).update([1.0, 1.0])
    assert straight == Pose2D(0.12, 0.0, 0.0)
    clockwise = Odometry(DIFF).update([1.0, 0.5])  # left faster: turns right
    anticlockwise = Odometry(DIFF).update([0.5, 1.0])
    assert clockwise.theta < 0 < anticlockwise.theta and clockwise.y < 0 < anticlockwise.y
    assert math.isclose(anticlockwise.theta, 0.12 * 0.5 / (2 * 0.29))  # eq. (5)


def test_closed_square_returns_to_start():
    odometry = Odometry(DIFF, Pose2D(0.5, 0.5, 0.3))
    side, quarter = 2.0 / 0.12, (math.pi / 2) * 0.29 / 0.12  # wheel angles: 2 m, a 90 deg spin
    for _ in range(4):
        drive_for(odometry, np.array([side, side]), 1.0, 13)
        drive_for(odometry, np.array([-quarter, quarter]), 1.0, 5)
    assert close(odometry.pose, Pose2D(0.5, 0.5, 0.3), 1e-9)


@pytest.mark.parametrize("drive", [DIFF, MecanumDrive(0.0635, 0.22, 0.2), OmniDrive(0.05, 0.22)])
def test_closed_circle_returns_to_start(drive):
    twist = [0.4, 0.0, 0.8]
    rates = drive.inverse(twist)
    pose = drive_for(Odometry(drive), rates, 2 * math.pi / 0.8, 1000)
    assert close(pose, Pose2D(), 1e-9)


@pytest.mark.parametrize("drive", [MecanumDrive(0.0635, 0.22, 0.2), OmniDrive(0.05, 0.22)])
def test_holonomic_straight_strafe_spin_and_constant_twist(drive):
    assert close(
        drive_for(Odometry(drive), drive.inverse([0.3, 0, 0]), 2.0, 10), Pose2D(0.6, 0, 0), 1e-12
    )
    assert close(
        drive_for(Odometry(drive), drive.inverse([0, -0.2, 0]), 2.0, 10), Pose2D(0, -0.4, 0), 1e-12
    )
    assert close(
        drive_for(Odometry(drive), drive.inverse([0, 0, 1.0]), 2.0, 10), Pose2D(0, 0, 2.0), 1e-12
    )
    # a constant twist with all three components: the SE(2) exponential, any step count
    one = drive_for(Odometry(drive), drive.inverse([0.3, 0.2, 0.5]), 3.0, 1)
    many = drive_for(Odometry(drive), drive.inverse([0.3, 0.2, 0.5]), 3.0, 333)
    assert close(one, many, 1e-9)
    assert close(one, integrate_twist(0.9, 0.6, 1.5), 1e-12)


def test_counts_and_reset():
    odometry = Odometry(DIFF, counts_per_rev=2000)
    pose = odometry.update_counts([1000, 1000])  # half a revolution each: pi r forward
    assert math.isclose(pose.x, math.pi * 0.12)
    odometry.reset(Pose2D(1, 2, 3))
    assert odometry.pose == Pose2D(1, 2, 3)
    encoder = Encoder(16384)
    assert encoder.counts(encoder.angle(12345)) == 12345
    with pytest.raises(InvalidInputError, match="without an encoder resolution"):
        Odometry(DIFF).update_counts([1, 1])
    with pytest.raises(InvalidInputError, match="counts_per_rev"):
        Encoder(0)


def test_bad_input():
    with pytest.raises(InvalidInputError, match=r"shape \(2,\)"):
        Odometry(DIFF).update([1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match="not finite"):
        Odometry(DIFF).update([math.nan, 0.0])
    with pytest.raises(InvalidInputError, match="counts"):
        Encoder(100).angle([math.inf])
