"""The collision monitor: nothing toward what is near, slower toward what is ahead."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.control.collision import CollisionMonitor

FOOTPRINT = ((-0.3, 0.3), (-0.25, 0.25))


def wall(x: float, y0: float = -2.0, y1: float = 2.0, n: int = 80) -> np.ndarray:
    """Points of a wall at x, along y, in the base frame."""
    return np.column_stack([np.full(n, x), np.linspace(y0, y1, n)])


def test_a_wall_in_the_stop_zone_stops_motion_toward_it_but_not_along_or_away():
    monitor = CollisionMonitor(FOOTPRINT, holonomic=True)
    points = wall(0.33)  # 3 cm ahead of the front edge
    ahead = monitor.limit(np.array([0.25, 0.0, 0.0]), points)
    assert np.allclose(ahead.twist, 0.0) and ahead.scale == 0.0 and "stop" in ahead.reason
    diagonal = monitor.limit(np.array([0.2, 0.2, 0.0]), points)
    assert diagonal.twist[0] <= 1e-9 and math.isclose(diagonal.twist[1], 0.2)  # along it
    away = monitor.limit(np.array([-0.2, 0.0, 0.0]), points)
    assert np.allclose(away.twist, [-0.2, 0.0, 0.0]) and not away.limited


def test_a_differential_base_keeps_only_reversing_and_turning_away():
    monitor = CollisionMonitor(FOOTPRINT, holonomic=False)
    out = monitor.limit(np.array([0.3, 0.0, 0.0]), wall(0.33))
    assert np.allclose(out.twist, 0.0)
    back = monitor.limit(np.array([-0.3, 0.0, 0.0]), wall(0.33))
    assert np.allclose(back.twist, [-0.3, 0.0, 0.0])


def test_approaching_a_wall_slows_so_that_contact_stays_a_second_ahead():
    monitor = CollisionMonitor(FOOTPRINT, holonomic=True, time_to_collision=1.0)
    out = monitor.limit(np.array([0.25, 0.0, 0.0]), wall(0.3 + 0.05 + 0.125))  # 0.5 s ahead
    assert 0.3 < out.scale < 0.6 and "slowed" in out.reason
    assert not monitor.limit(np.array([0.25, 0.0, 0.0]), wall(3.0)).limited  # far: untouched


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(0.05, 0.3),
    st.floats(-0.5, 0.5),
    st.floats(0.36, 1.0),  # the post starts beyond the stop margin
    st.booleans(),
)
def test_a_base_driven_by_the_monitor_never_comes_inside_the_stop_margin(
    heading, speed, wz, distance, holonomic
):
    """Closed loop on a post: whatever is asked, the base ends no nearer than the margin."""
    monitor = CollisionMonitor(FOOTPRINT, holonomic=holonomic, stop_margin=0.05)
    post = np.array([distance + 0.1, 0.1])  # world frame; the base starts at the origin
    angles = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ring = post + 0.1 * np.column_stack([np.cos(angles), np.sin(angles)])
    x = y = theta = 0.0
    asked = np.array([speed * math.cos(heading), speed * math.sin(heading) if holonomic else 0, wz])
    dt = 0.02
    for _ in range(300):
        c, s = math.cos(theta), math.sin(theta)
        local = np.column_stack(
            [
                c * (ring[:, 0] - x) + s * (ring[:, 1] - y),
                -s * (ring[:, 0] - x) + c * (ring[:, 1] - y),
            ]
        )
        vx, vy, w = monitor.limit(asked, local).twist
        x, y = x + (c * vx - s * vy) * dt, y + (s * vx + c * vy) * dt
        theta += w * dt
        gaps = monitor._gaps(local)[0]
        assert gaps.min() > 0.05 - 0.02  # one step's travel at most past the margin
