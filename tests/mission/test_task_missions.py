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
from agents.mission.record import BaseRecord
from agents.tools.plots import plot_mission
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
    record = BaseRecord.read(run / f"{name}.mcap")  # what `mobman plot mission` draws
    assert [p.object for p in record.places] == list(where)
    assert all(len(record.objects[o]) > 2 for o in where)  # each carried: a track
    assert plot_mission(run / f"{name}.mcap", tmp_path / "floor.png").stat().st_size > 10_000
    placed = [s for s in steps if s["step"].startswith("place")]  # the report's, by the truth
    assert np.allclose(
        [s["final_pose"]["position"] for s in placed], [poses[o] for o in where], atol=1e-3
    )


def test_a_place_under_a_low_board_is_refused_before_anything_moves(tmp_path):
    code, report, _ = launch(MISSIONS / "place_under_low_board.yaml", tmp_path / "run", timeout=300)
    assert code == 3 and report["outcome"] == "impossible"
    assert "step 2 (place on low_table)" in report["reason"] and "board" in report["reason"]
    assert report["base_travel_m"] < 1e-6 and report["arm_travel_rad"] < 1e-6


def near_tables(robot: str) -> dict:
    """A cube on a table in the arm's reach, a lower table 2 m away; its own mission a goto."""
    square = [[0.25, -0.5657], [0.55, -0.5657], [0.55, -0.8657], [0.25, -0.8657]]
    arm = {"position": [51.63, -10.85, 66.5], "length_unit": "cm"}
    arm["euler"] = {"seq": "ZXZ", "deg": [-90, -90, -90]}
    return {
        "name": "repl_pick_place",
        "robot": robot,
        "world": {
            "obstacles": [
                {"type": "polygon", "vertices": square, "height": 0.645, "name": "table"},
                {
                    "type": "polygon",
                    "vertices": [[1.6, 0.6], [2.0, 0.6], [2.0, 1.0], [1.6, 1.0]],
                    "height": 0.5,
                    "name": "table_b",
                },
            ],
            "objects": [
                {"name": "cube", "position": [0.4001, -0.7157, 0.6653], "size": [0.04] * 3}
            ],
        },
        "start": {"arm": {"pose": arm}},
        "mission": {"type": "goto", "x": 0, "y": 0},
        "speed": 5,
    }


def test_a_pick_then_a_place_from_the_repl_carry_the_cube_sa_remembering_the_hand(tmp_path):
    """Two missions from the REPL of an idle swarm: SA keeps what the hand holds between them."""
    import signal
    import subprocess
    import sys

    import yaml

    from agents.runtime.swarm import free_port
    from tests.conftest import ROOT
    from tests.slowdown import patience

    mission = tmp_path / "repl_pick_place.yaml"
    mission.write_text(yaml.safe_dump(near_tables(str(ROOT / "configs" / "robuter_ulm.yaml"))))
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    command = [sys.executable, "-m", "agents.tools.cli"]
    run = tmp_path / "run"
    swarm = subprocess.Popen(
        [*command, "launch", str(mission), "--idle", "--endpoint", endpoint, "--run-dir", str(run)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert swarm.stdout is not None
        seen = ""
        while "idle:" not in seen:
            line = swarm.stdout.readline()
            assert line, seen[-2000:]
            seen += line
        repl = subprocess.run(
            [*command, "repl", "--connect", endpoint],
            cwd=ROOT,
            input="place on table_b\npick cube\nplace on table_b\n",
            capture_output=True,
            text=True,
            timeout=patience(400),
        )
    finally:
        swarm.send_signal(signal.SIGINT)
        swarm.communicate(timeout=patience(60))
    said = repl.stdout
    assert "hand holds nothing" in said, said  # nothing picked yet: refused, nothing moved
    assert said.count("Mission accomplished") == 2, said
    (x, y, z) = final_poses(run / "repl_pick_place.mcap")["cube"]
    assert 1.6 < x < 2.0 and 0.6 < y < 1.0 and abs(z - 0.52) < 0.01, (x, y, z)
