"""Places on a top: stable, clear and upright, whatever the top and what stands on it."""

from __future__ import annotations

import math
from itertools import islice

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.control.placing import (
    INSET,
    REST,
    half_height,
    place_candidates,
    resting_height,
    stands_on,
    way_down_blocked,
)
from agents.control.solids import box_solid, prism_solids, signed_distance
from kinematics import Circle, Polygon, Prism
from kinematics.frames import euler_to_matrix, homogeneous


def _table(x: float, y: float, w: float, d: float, top: float, name: str = "table") -> Prism:
    return Prism(Polygon([(x, y), (x + w, y), (x + w, y + d), (x, y + d)]), 0.0, top, name)


@settings(max_examples=40, deadline=None)
@given(
    w=st.floats(0.2, 1.2),
    d=st.floats(0.2, 0.8),
    top=st.floats(0.05, 1.5),
    size=st.tuples(st.floats(0.02, 0.12), st.floats(0.02, 0.12), st.floats(0.02, 0.2)),
    yaw=st.floats(-180, 180),
    blockers=st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), max_size=4),
)
def test_every_place_stands_on_the_top_upright_and_clear(w, d, top, size, yaw, blockers):
    table = _table(1.0, -0.5, w, d, top)
    boxes = [
        box_solid(
            f"box{i}",
            (0.05, 0.05, 0.05),
            homogeneous(np.eye(3), (1 + u * w, -0.5 + v * d, top + 0.025)),
        )
        for i, (u, v) in enumerate(blockers)
    ]
    solids = prism_solids(table) + boxes
    rotation = euler_to_matrix("ZYX", (yaw, 0.0, 0.0), degrees=True)
    places = list(islice(place_candidates(table, size, rotation, solids), 30))
    for place in places:
        pose = place.worldMobject
        assert stands_on(table, pose, size, 0.01 - 1e-9)
        assert math.isclose(pose[2, 3] - half_height(pose[:3, :3], size), top, abs_tol=1e-3)
        assert np.allclose(pose[:3, 2], rotation[:3, 2], atol=1e-9)  # turned about z only
        placed = box_solid("placed", size, pose)
        for box in boxes:
            assert signed_distance(placed, box) >= 0.02 - 1e-6
        for piece in prism_solids(table):
            assert signed_distance(placed, piece) >= -1e-3  # on it, not in it
    if not blockers and min(w, d) > math.hypot(size[0], size[1]) + 0.1:
        assert places, "an empty table with room has a place"


def test_places_come_a_hand_in_from_the_edge_nearest_the_robot_first_and_none_on_a_full_top():
    table = _table(0.0, 0.0, 1.2, 0.6, 0.7)
    size = (0.04, 0.04, 0.04)
    places = list(place_candidates(table, size, np.eye(3), prism_solids(table), toward=(0.6, -2)))
    first = places[0].worldMobject[:2, 3]
    assert abs(first[1] - INSET) < 0.05 and abs(first[0] - 0.6) < 0.05  # the near side, a hand in
    assert len({tuple(p.worldMobject[:2, 3].round(3)) for p in places[:8]}) >= 4  # spread out
    small = _table(0.0, 0.0, 0.4, 0.4, 0.7)
    cover = box_solid("cover", (0.4, 0.4, 0.2), homogeneous(np.eye(3), (0.2, 0.2, 0.8)))
    assert [*place_candidates(small, size, np.eye(3), [*prism_solids(small), cover])] == []


def test_a_round_top_and_a_box_too_big_for_it():
    stool = Prism(Circle(0.0, 0.0, 0.15), 0.0, 0.45, "stool")
    assert next(place_candidates(stool, (0.05, 0.05, 0.05), np.eye(3), prism_solids(stool)))
    assert [*place_candidates(stool, (0.3, 0.3, 0.05), np.eye(3), prism_solids(stool))] == []


def test_a_released_box_rests_on_the_highest_top_below_it():
    table = _table(0.0, 0.0, 0.4, 0.4, 0.7)
    shelf = Prism(Polygon([(0, 0), (0.4, 0), (0.4, 0.4), (0, 0.4)]), 1.2, 1.22, "board")
    cube = ("cube", homogeneous(np.eye(3), (0.1, 0.1, 0.72)), (0.04, 0.04, 0.04))
    assert resting_height(0.2, 0.2, 0.9, [table, shelf]) == (0.7, "table")
    assert resting_height(0.2, 0.2, 1.5, [table, shelf]) == (1.22, "board")
    assert resting_height(0.6, 0.2, 0.9, [table, shelf]) == (0.0, None)  # off the edge
    height, name = resting_height(0.1, 0.1, 0.9, [table], [cube])
    assert name == "cube" and math.isclose(height, 0.74)


@settings(max_examples=30, deadline=None)
@given(gap=st.floats(0.0, 0.2), yaw=st.floats(-180, 180))
def test_a_board_lower_than_the_way_down_blocks_the_place_and_a_higher_one_does_not(gap, yaw):
    """A cube set down on a table under a board ``gap`` above its top: its last 10 cm straight
    down pass through the board if and only if the gap is less than those 10 cm."""
    table = _table(0.0, 0.0, 0.6, 0.6, 0.5)
    board = Prism(table.shape, 0.54 + gap, 0.56 + gap, "board")
    solids = [*prism_solids(table), *prism_solids(board)]
    place = homogeneous(euler_to_matrix("ZYX", (yaw, 0.0, 0.0), degrees=True), (0.3, 0.3, 0.5201))
    blocked = way_down_blocked(place, (0.04, 0.04, 0.04), solids, "table", 0.10)
    if gap < 0.1 - 0.005:  # less than the way down, by the sampling's step
        assert blocked == "board"
    elif gap > 0.1 + REST:  # the cube stands REST above the top: its top is that much higher
        assert blocked is None
    assert way_down_blocked(place, (0.04, 0.04, 0.04), solids[:1], "table", 0.10) is None

