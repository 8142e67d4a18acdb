"""Grasp missions that need the base's global planner, end to end on real processes.

The doorway and the U-trap are accomplished without the footprint touching anything (from the
log's ground truth); the walled-in table is refused before the base moves; the same mission
file gives the same placement and the same path twice; ``mobman plot mission`` draws a log;
the paper's mission runs on a mecanum base too.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from agents.mission import load_mission
from agents.mission.record import BaseRecord
from tests.conftest import MISSIONS, ROOT
from tests.procs import launch
from tests.slowdown import patience

# they share what a module fixture starts: one worker runs them; long: their seconds in all
pytestmark = [pytest.mark.xdist_group("u_trap_runs"), pytest.mark.long(110)]

FOOTPRINT = ((-0.50, 0.50), (-0.34, 0.34))


def obstacles(name: str):
    return load_mission(MISSIONS / f"{name}.yaml").file.world.obstacle_list()


@pytest.fixture(scope="module")
def u_trap_runs(tmp_path_factory):
    """The U-trap mission, run twice: (exit code, report, record) of each."""
    runs = []
    for n in range(2):
        run_dir = tmp_path_factory.mktemp(f"u_trap_{n}")
        code, report, progress = launch(MISSIONS / "grasp_u_trap.yaml", run_dir)
        assert code == 0, progress[-3000:]
        runs.append((report, BaseRecord.read(run_dir / "grasp_u_trap.mcap"), run_dir))
    return runs


def test_the_u_trap_is_gone_round_without_touching_anything(u_trap_runs):
    report, record, _ = u_trap_runs[0]
    assert report["outcome"] == "accomplished" and report["arm_collisions"] == 0
    assert record.collisions(FOOTPRINT, obstacles("grasp_u_trap")) == 0
    (plan,) = [p for p in record.paths if p.purpose == "New Position"]
    assert plan.success and plan.length > 5.5  # round an arm of the U, not into it
    assert max(abs(y) for _, y, _ in plan.poses) > 1.3  # past the arms' line, y = +-1.3 m


def test_the_same_mission_gives_the_same_placement_and_path(u_trap_runs):
    (_, first, _), (_, second, _) = u_trap_runs
    assert [g.model_dump() for g in first.goals] == [g.model_dump() for g in second.goals]
    assert [p.poses for p in first.paths] == [p.poses for p in second.paths]


def test_plot_mission_draws_the_floor(u_trap_runs, tmp_path):
    _, _, run_dir = u_trap_runs[0]
    figure = tmp_path / "floor.png"
    done = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "plot", "mission"]
        + [str(run_dir / "grasp_u_trap.mcap"), "-o", str(figure)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(120),
    )
    assert done.returncode == 0, done.stderr
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_room_is_entered_by_its_side_door(tmp_path):
    code, report, progress = launch(MISSIONS / "grasp_doorway.yaml", tmp_path / "run")
    assert code == 0, progress[-3000:]
    record = BaseRecord.read(tmp_path / "run" / "grasp_doorway.mcap")
    assert record.collisions(FOOTPRINT, obstacles("grasp_doorway")) == 0
    assert report["arm_collisions"] == 0
    x, y = record.truth[:, 1], record.truth[:, 2]
    crossed = np.nonzero(np.diff(np.sign(y + 1.125)))[0]  # the south wall's line, y = -1.125
    inside = [i for i in crossed if 3.0 < x[i] < 7.4]
    assert inside and all(5.6 < x[i] < 6.6 for i in inside)  # through the door, x 5.6 to 6.6
    assert record.goals and 3.15 < record.goals[-1].x < 7.25  # and the New Position in the room


def test_a_walled_in_table_is_refused_before_the_base_moves(tmp_path):
    code, report, _ = launch(MISSIONS / "grasp_walled_in.yaml", tmp_path / "run")
    assert code == 3 and report["outcome"] == "impossible"
    assert "no path to any base pose that reaches the target" in report["reason"]
    record = BaseRecord.read(tmp_path / "run" / "grasp_walled_in.mcap")
    assert record.moved() < 0.01 and not record.goals
    # what it was refused on is in the log, for its plot: SA's map and the mission's target
    assert len(record.obstacles) == len(obstacles("grasp_walled_in")) and record.footprint
    assert record.target is not None and record.outcome == "MissionImpossible"


def test_the_papers_mission_on_a_mecanum_base(tmp_path):
    code, report, progress = launch(MISSIONS / "grasp_object_mecanum.yaml", tmp_path / "run")
    assert code == 0, progress[-3000:]
    record = BaseRecord.read(tmp_path / "run" / "grasp_object_mecanum.mcap")
    assert record.collisions(FOOTPRINT, obstacles("grasp_object_mecanum")) == 0
    assert report["arm_collisions"] == 0
    (plan,) = [p for p in record.paths if p.purpose == "New Position"]
    moves = list(zip(plan.poses, plan.poses[1:], strict=False))
    # holonomic: some leg of the path is travelled sideways or backwards, off the heading
    assert any(abs(np.sin(np.arctan2(b[1] - a[1], b[0] - a[0]) - a[2])) > 0.5 for a, b in moves)
