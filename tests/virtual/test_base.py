import math

import numpy as np

from agents.virtual.base import VirtualBase, WheelModel
from kinematics import DifferentialDrive, MecanumDrive, Odometry


def run(base: VirtualBase, odometry: Odometry, seconds: float, dt: float = 0.01) -> None:
    last = base.encoder_counts()
    for _ in range(int(round(seconds / dt))):
        base.step(dt)
        counts = base.encoder_counts()
        odometry.update_counts(counts - last)
        last = counts


def test_wheels_lag_and_respect_the_acceleration_limit():
    drive = DifferentialDrive(0.12, 0.29)
    base = VirtualBase(drive, WheelModel(time_constant=0.05, max_acceleration=10.0))
    base.command_wheel_rates(np.array([5.0, 5.0]))
    rates = []
    for _ in range(100):
        previous = base.rates.copy()
        base.step(0.01)
        assert (np.abs(base.rates - previous) <= 10.0 * 0.01 + 1e-12).all()
        rates.append(base.rates[0])
    assert rates[0] < 1.0 and math.isclose(rates[-1], 5.0, rel_tol=1e-3)


def test_odometry_from_encoders_matches_ground_truth_without_noise_and_slip():
    for drive in (DifferentialDrive(0.12, 0.29), MecanumDrive(0.0635, 0.22, 0.20)):
        base = VirtualBase(drive, WheelModel(counts_per_rev=4096))
        odometry = Odometry(drive, counts_per_rev=4096)
        twist = [0.3, 0.1 if drive.holonomic else 0.0, 0.2]
        base.command_wheel_rates(drive.inverse(twist))
        run(base, odometry, 10.0)
        base.command_wheel_rates(drive.inverse([0.2, 0.0, -0.4]))
        run(base, odometry, 5.0)
        assert base.pose.distance(odometry.pose) <= 1e-3
        assert abs(math.remainder(base.pose.theta - odometry.pose.theta, math.tau)) <= 2e-3


def test_slip_makes_odometry_overestimate_travel():
    drive = DifferentialDrive(0.12, 0.29)
    base = VirtualBase(drive, WheelModel(slip=0.1))
    odometry = Odometry(drive, counts_per_rev=4096)
    base.command_wheel_rates(drive.inverse([0.5, 0.0, 0.0]))
    run(base, odometry, 4.0)
    assert math.isclose(odometry.pose.x * 0.9, base.pose.x, rel_tol=1e-2)


def test_bad_commands_stop_the_wheels_and_excess_is_clipped():
    drive = DifferentialDrive(0.12, 0.29)
    base = VirtualBase(drive, WheelModel(max_rate=10.0))
    base.command_wheel_rates(np.array([50.0, -50.0]))
    assert np.array_equal(base.target, [10.0, -10.0])
    base.command_wheel_rates(np.array([math.nan, 1.0]))
    assert np.array_equal(base.target, [0.0, 0.0])
    base.command_wheel_rates(np.array([1.0, 1.0, 1.0]))
    assert np.array_equal(base.target, [0.0, 0.0])


def test_stop_brings_the_base_to_rest():
    drive = DifferentialDrive(0.12, 0.29)
    base = VirtualBase(drive)
    base.command_wheel_rates(drive.inverse([0.5, 0.0, 0.0]))
    for _ in range(100):
        base.step(0.01)
    assert base.speed > 0.45
    base.stop()
    for _ in range(50):
        base.step(0.01)
    assert base.speed < 1e-3
