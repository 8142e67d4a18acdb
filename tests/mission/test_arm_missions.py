"""Grasp missions in a world with heights, end to end on real processes.

Each shipped mission of a table of another height, a shelf under a board, a table against a
wall, a fenced table and a post on the floor is accomplished with the grasp the robot chose,
the base and the arm touching nothing (``tests.procs.launch`` asserts both for every mission
test), and the object lifted (the log's ``sim/objects``); a board too low for the gripper and
a closed box are refused before anything moves, naming what is in the way.
"""

from __future__ import annotations

import json

import pytest

from agents.logs import iter_log
from tests.conftest import MISSIONS
from tests.procs import launch

pytestmark = pytest.mark.long(40)


@pytest.mark.parametrize(
    "name", ["grasp_high_table", "grasp_shelf", "grasp_near_wall", "grasp_fenced", "grasp_floor"]
)
def test_a_grasp_the_robot_chooses_is_accomplished_touching_nothing(tmp_path, name):
    run = tmp_path / "run"
    code, report, progress = launch(MISSIONS / f"{name}.yaml", run, timeout=400)
    assert code == 0 and report["outcome"] == "accomplished", progress[-3000:]
    assert report["arm_collisions"] == 0 and report["object_grasped"]
    heights = [
        pose["position"][2]
        for message in iter_log(run / f"{name}.mcap")
        if message.key.endswith("/sim/objects")
        for pose in json.loads(message.data)["objects"]
    ]
    assert heights and max(heights) - heights[0] > 0.015  # lifted (under a board, by less)


@pytest.mark.parametrize(
    ("name", "names"), [("grasp_under_low_board", "board"), ("grasp_closed_box", "box")]
)
def test_no_room_for_the_gripper_is_refused_before_anything_moves(tmp_path, name, names):
    code, report, _ = launch(MISSIONS / f"{name}.yaml", tmp_path / "run", timeout=300)
    assert code == 3 and report["outcome"] == "impossible"
    assert "no collision-free grasp" in report["reason"] and names in report["reason"]
    assert report["base_travel_m"] < 1e-6 and report["arm_travel_rad"] < 1e-6
