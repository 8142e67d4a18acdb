import math

import numpy as np

from agents.control.limits import MotionLimits, TwistLimiter
from kinematics.config import HRIConfig


def test_twist_limiter_never_exceeds_its_limits():
    limiter = TwistLimiter(
        MotionLimits(
            max_speed=0.5, max_turn=1.0, max_acceleration=0.5, max_angular_acceleration=2.0
        )
    )
    rng = np.random.default_rng(3)
    previous = np.zeros(3)
    for _ in range(500):
        out = limiter(rng.normal(0, 3, 3), 0.05)
        assert math.hypot(out[0], out[1]) <= 0.5 + 1e-12 and abs(out[2]) <= 1.0 + 1e-12
        assert math.hypot(*(out[:2] - previous[:2])) <= 0.5 * 0.05 + 1e-12
        assert abs(out[2] - previous[2]) <= 2.0 * 0.05 + 1e-12
        previous = out
    assert np.array_equal(limiter(np.array([math.nan, 0.0, 0.0]), 10.0), np.zeros(3))


def test_the_collaborative_limits_come_from_the_hri_section():
    config = HRIConfig(max_speed=0.2, max_angular_speed=0.4, max_acceleration=0.3)
    assert MotionLimits.of_hri(config) == MotionLimits(0.2, 0.4, 0.3, 0.8)
