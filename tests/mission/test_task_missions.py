"""Tasks of several steps end to end on real processes: pick and place, and their refusals.

The shipped pick_place (the paper's cube to a lower table), shelf_to_table and tidy (three
cubes into a bin) are accomplished with every step's outcome in the report, nothing touched
and nothing dropped (``tests.procs.launch`` asserts both), and each object at rest where it
was asked to go by the simulator's truth (the log's last ``sim/objects``), not by the agents'
word; a place under a board too low for the cube is refused before anything moves, naming
the step and the board.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.logs import iter_log
from agents.mission import load_mission
from tests.conftest import MISSIONS
from tests.procs import launch

pytestmark = pytest.mark.long(60)


def final_poses(log) -> dict[str, list[float]]:  # noqa: ANN001
    """The objects' last true positions in the log."""
    last: dict[str, list[float]] = {}
    for message in iter_log(log):
        if message.key.endswith("/sim/objects"):
            last = {o["name"]: o["position"] for o in json.loads(message.data)["objects"]}
    return last


@pytest.mark.parametrize(
    ("name", "where"),
    [
        ("pick_place", {"cube": "table_b"}),
        ("shelf_to_table", {"cube": "table"}),
        ("tidy", {"red": "bin", "green": "bin", "blue": "bin"}),
    ],
)
def test_a_task_is_accomplished_each_object_resting_where_it_was_asked(tmp_path, name, where):
    run = tmp_path / "run"
    code, report, progress = launch(MISSIONS / f"{name}.yaml", run, timeout=900)
    assert code == 0 and report["outcome"] == "accomplished", progress[-3000:]
    steps = report["steps"]
    assert len(steps) == len(load_mission(MISSIONS / f"{name}.yaml").task.steps)
    assert all(s["outcome"] == "accomplished" and s["time_s"] > 0 for s in steps), steps
    assert report["drops"] == 0
    world = load_mission(MISSIONS / f"{name}.yaml").file.world
    poses = final_poses(run / f"{name}.mcap")
    for obj, top_name in where.items():
        x, y, z = poses[obj]
        size = next(o.size for o in world.objects if o.name == obj)
        tops = world.tops(top_name)
        assert any(t.under(x, y) and abs(z - 0.5 * size[2] - t.top) < 0.01 for t in tops), (
            obj,
            poses[obj],
        )
    placed = [s for s in steps if s["step"].startswith("place")]  # the report's, by the truth
    assert np.allclose(
        [s["final_pose"]["position"] for s in placed], [poses[o] for o in where], atol=1e-3
    )


def test_a_place_under_a_low_board_is_refused_before_anything_moves(tmp_path):
    code, report, _ = launch(MISSIONS / "place_under_low_board.yaml", tmp_path / "run", timeout=300)
    assert code == 3 and report["outcome"] == "impossible"
    assert "step 2 (place on low_table)" in report["reason"] and "board" in report["reason"]
    assert report["base_travel_m"] < 1e-6 and report["arm_travel_rad"] < 1e-6
