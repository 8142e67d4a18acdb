"""SA's judge of a task's steps (StepPlanner), on the shipped missions' worlds, without a bus."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.control.placing import REST
from agents.errors import TaskError
from agents.mission import load_mission
from agents.mission.swarm import swarm_for
from agents.robot.protocol import GraspObject, PlaceObject, PlaceStep
from agents.robot.sa import SA
from agents.robot.tasks import StepPlanner, TaskState
from kinematics import Pose2D
from tests.conftest import ROOT


def judge(name: str | Path) -> tuple[StepPlanner, list, TaskState, np.ndarray]:
    """A mission's steps (a shipped one's, by name), SA's judge of them and their first state."""
    mission = load_mission(name if isinstance(name, Path) else ROOT / "missions" / f"{name}.yaml")
    settings = SA.Settings.model_validate(swarm_for(mission).agent("sa").settings)
    manipulator, planner = settings.load()
    arm = settings.arm_planner(manipulator, extra_margin=settings.grasp_slack)
    steps = settings.step_planner(manipulator, planner, arm)
    assert mission.task is not None
    state = TaskState(Pose2D(*mission.file.start.base.pose()), settings.world())
    return steps, list(mission.task.steps), state, manipulator.arm.seeds[0]


def test_a_pick_and_its_place_are_planned_and_the_place_stands_on_the_top_asked_for():
    steps, task, state, q = judge("pick_place")
    pick, place = steps.plan_steps(task, state, q)
    assert isinstance(pick.request, GraspObject) and isinstance(place.request, PlaceObject)
    assert pick.after.holding is not None and pick.after.holding.name == "cube"
    after = place.after
    assert after.holding is None and set(after.moved) == {"cube"}
    worldMobject = after.moved["cube"]  # noqa: N806
    size = after.world.objects[after.world.index_of("cube")].size
    bottom = worldMobject[2, 3] - size[2] / 2
    tops = after.world.tops("table_b")
    assert any(t.under(*worldMobject[:2, 3]) and abs(bottom - t.top - REST) < 1e-9 for t in tops)
    assert np.allclose(worldMobject[:3, 2], (0.0, 0.0, 1.0))  # upright
    assert state.moved == {}  # the state it started from is unchanged


def test_a_place_under_a_board_too_low_for_the_cube_is_refused_naming_the_step():
    steps, task, state, q = judge("place_under_low_board")
    with pytest.raises(TaskError, match=r"^step 2 \(place") as caught:
        steps.plan_steps(task, state, q)
    assert "board" in str(caught.value)


def test_a_place_with_an_empty_hand_is_refused():
    steps, task, state, q = judge("pick_place")
    place = next(s for s in task if isinstance(s, PlaceStep))
    with pytest.raises(TaskError, match=r"step 1 \(place on table_b\): the hand holds nothing"):
        steps.plan_steps([place], state, q)


def test_an_exact_place_under_a_board_lower_than_the_way_down_is_refused_for_the_board(tmp_path):
    """Whatever the grasp, the cube cannot come down its last 10 cm there: refused naming the
    board, after one grasp (not after every grasp with every base pose)."""
    mission = yaml.safe_load((ROOT / "missions" / "pick_place.yaml").read_text())
    table_b = next(o for o in mission["world"]["obstacles"] if o.get("name") == "table_b")
    board = {"type": "polygon", "vertices": table_b["vertices"], "z": [0.50, 0.52]}
    mission["world"]["obstacles"].append({**board, "name": "board"})
    mission["robot"] = str(ROOT / "configs" / "robuter_ulm.yaml")
    mission["mission"]["place"] = {"position": [-2.75, -4.25, 0.4701]}
    path = tmp_path / "under_board.yaml"
    path.write_text(yaml.safe_dump(mission))
    steps, task, state, q = judge(path)
    with pytest.raises(TaskError, match=r"^step 2 \(place at .*passes through board$"):
        steps.plan_steps(task, state, q)
