"""The grasp mission end to end: `mobman launch`, real processes, real Zenoh, the virtual robot."""

from __future__ import annotations

import json

import pytest

from agents.errors import MissionFileError
from agents.logs import iter_log
from agents.mission import load_mission, swarm_for
from agents.mission.run import MissionRun
from tests.conftest import MISSIONS, ROOT
from tests.procs import at_rest_after, fault_while_driving, kill_while_driving, launch
from tests.slowdown import patience

SILENT_RUNS = 3  # runs of a kill test while its death is seen by silence alone
# Fig. 6's arrows, in order; the approach line and the lift are MoveArms too (M5 and M6)
FIG6 = [
    "M1",
    "M2",
    "M3",
    "M4",
    "M4",
    "M5",
    "M5",
    "M6",
    "M6",
    "M5",
    "M6",
    "M7",
    "M8",
    "M5",
    "M6",
    "M9",
]


def labels(report: dict) -> list[str]:
    return [m["label"] for m in report["messages"] if m["label"]]


def test_the_papers_grasp_mission_is_accomplished(tmp_path):
    code, report, progress = launch(MISSIONS / "grasp_object.yaml", tmp_path / "run")
    assert code == 0, progress[-3000:]
    assert report["outcome"] == "accomplished"
    assert labels(report) == FIG6  # the arrows of Fig. 6, in order
    fig6 = [
        (m["label"], m["kind"], m["sender"], m["receiver"])
        for m in report["messages"]
        if m["label"]
    ]
    assert fig6[:5] == [  # in causal order (Lamport clocks), whatever the arrival order
        ("M1", "GraspObject", "sa", "hara"),
        ("M2", "MoveBase", "hara", "hmra"),
        ("M3", "MoveTo", "hmra", "lmra"),
        ("M4", "PositionReached", "lmra", "hmra"),
        ("M4", "PositionReached", "hmra", "hara"),
    ]
    assert {k for label, k, *_ in fig6 if label in ("M5", "M6")} == {
        "MoveArm",
        "OpenGripper",
        "ArmInPosition",
        "GripperOpened",
    }
    assert fig6[-7:] == [  # along the approach line, grasp, lift and retreat, answer
        ("M5", "MoveArm", "hara", "lara"),
        ("M6", "ArmInPosition", "lara", "hara"),
        ("M7", "CloseGripper", "hara", "lara"),
        ("M8", "GripperClosed", "lara", "hara"),
        ("M5", "MoveArm", "hara", "lara"),
        ("M6", "ArmInPosition", "lara", "hara"),
        ("M9", "ObjectGrasped", "hara", "sa"),
    ]
    assert report["collisions"] == 0 and report["arm_collisions"] == 0
    for sender in {m["sender"] for m in report["messages"]}:  # each on its own clock
        stamps = [m["stamp"] for m in report["messages"] if m["sender"] == sender]
        assert stamps == sorted(stamps), sender
    clocks = [m["clock"] for m in report["messages"]]
    assert clocks == sorted(clocks)
    assert report["base_travel_m"] > 5.0  # the base moved to the New Position
    pose = report["final_base_pose"]
    assert (pose["x"] + 5.17) ** 2 + (pose["y"] + 3.925) ** 2 < 1.3**2  # beside the table
    assert report["object_grasped"] and report["held"] == "cube"  # ground truth
    assert report["vision_correction_m"] < 0.05
    assert "M9" in progress and "accomplished" in progress


def test_a_grasp_in_reach_moves_no_base(tmp_path):
    log = tmp_path / "messages.mcap"
    code, report, progress = launch(
        MISSIONS / "grasp_near.yaml", tmp_path / "run", "--log", str(log)
    )
    assert code == 0, progress[-3000:]
    inbox = [json.loads(m.data) for m in iter_log(log) if m.inbox]
    logged = sorted((e["clock"], e["sender"], e["content"]["kind"]) for e in inbox)
    assert logged == sorted((m["clock"], m["sender"], m["kind"]) for m in report["messages"])
    assert labels(report) == ["M1", *FIG6[5:]]
    assert report["arm_collisions"] == 0
    assert report["base_travel_m"] < 1e-6
    assert report["object_grasped"]
    # from the base at the origin, IK finds the paper's Q = (-53, 9, 30, 30, 14, -10) deg again
    q = [v * 57.29578 for v in report["final_q"]]
    paper = [-53, 9, 30, 30, 14, -10]
    assert max(abs(a - b) for a, b in zip(q, paper, strict=True)) < 2.0, q


def test_an_unreachable_grasp_is_refused_before_any_motion(tmp_path):
    code, report, _ = launch(MISSIONS / "grasp_unreachable.yaml", tmp_path / "run")
    assert code == 3
    assert report["outcome"] == "impossible"
    assert report["reason"].startswith("Mission impossible")
    assert "vertical reach" in report["reason"]
    assert report["base_travel_m"] == 0.0 and report["arm_travel_rad"] == 0.0  # ground truth
    kinds = {m["kind"] for m in report["messages"]}
    assert kinds == {"GraspMission", "MissionImpossible"}
    assert not report["object_grasped"]


def test_the_camera_finds_a_cube_away_from_the_guess(tmp_path):
    code, report, progress = launch(MISSIONS / "grasp_search.yaml", tmp_path / "run")
    assert code == 0, progress[-3000:]
    assert report["object_grasped"] and report["arm_collisions"] == 0
    # the guess is (1.75, 0.75), the cube at (1.79, 0.70): 6.4 cm
    assert abs(report["vision_correction_m"] - 0.064) < 0.01


BAD = """\
name: bad
robot: {robot}
world:
  objects:
    - {{name: cube, position: [1.0, 0.0, 0.02], size: [0.04, 0.04, 0.04]}}
mission:
  type: grasp
  object: {object}
  target:
    position: [1.0, 0.0, 0.02]
    euler: {{seq: ZXZ, deg: [-152, -128, -76]}}
speed: {speed}
"""


@pytest.mark.parametrize(
    ("fields", "where"),
    [
        ({"object": "ball"}, ":8: mission.object: no object 'ball'"),
        ({"speed": "-1"}, ":12: speed: Input should be greater than or equal to 0"),
        ({"robot": "nowhere.yaml"}, ":2: robot: no robot file"),
    ],
)
def test_a_bad_mission_file_exits_2_naming_line_and_field(tmp_path, fields, where):
    values = {
        "robot": str(ROOT / "configs" / "robuter_ulm.yaml"),
        "object": "cube",
        "speed": "5",
        **fields,
    }
    path = tmp_path / "bad.yaml"
    path.write_text(BAD.format(**values))
    run_dir = tmp_path / "run"
    code, report, error = launch(path, run_dir, timeout=patience(60))
    assert code == 2
    assert f"{path}{where}" in " ".join(error.split()), error
    assert not run_dir.exists()  # nothing started
    with pytest.raises(MissionFileError):
        load_mission(path)


def test_every_mission_file_makes_a_valid_swarm():
    for path in sorted(MISSIONS.glob("*.yaml")):
        mission = load_mission(path)
        names = {a.name for a in swarm_for(mission).agents}
        if mission.collaborative:
            assert names == {"sim", "lmra", "lara"}, path
        else:
            assert names == {"sim", "sa", "hmra", "hara", "vsa", "lmra", "lara"}, path


@pytest.mark.parametrize("victim", ["lmra", "hara", "sa", "hmra", "vsa", "lara", "sim"])
def test_killing_an_agent_mid_mission_stops_the_robot(tmp_path, victim):
    """kill -9 while the base drives: the mission ends within 1 s, the base rests within 0.5 s.

    HMRA commanded the move: LMRA stops on its own when it is lost, and SA stops the base
    directly whoever's failure reaches it first. The simulator owns the clock: its loss ends
    the mission on the wall clock (the robot's has stopped).

    The bounds are those of a death seen by its token (the killed process's socket closes).
    A machine too busy to finish a killed process's exit within the directory's patience makes
    it a death seen by silence instead (once beside another test and a busy loop: 0.85 s of
    silence, the base at rest after 0.86 s): such a run is repeated, with looser bounds of its
    own, and every run ending so fails the test.
    """
    mission = load_mission(MISSIONS / "grasp_object.yaml")
    for attempt in range(SILENT_RUNS):
        run = MissionRun(mission, tmp_path / f"run{attempt}", speed=1.0)
        report, killed_sim, killed_wall = kill_while_driving(run, victim, 0.2)
        assert report.outcome in ("failed", "aborted"), report.reason
        assert victim in report.reason
        assert not report.object_grasped
        ended = run.ended_at - killed_wall
        stop_after = 0.0 if victim == "sim" else at_rest_after(run, killed_sim)
        print(
            f"{victim}: mission ended {ended:.3f} s after the kill, "
            f"base at rest after {stop_after:.3f} s ({report.reason})"
        )
        if "silent for" not in report.reason:
            break
        assert ended <= patience(2.0) and stop_after <= patience(2.0)  # a hang's bounds
    else:
        pytest.fail(f"{victim}'s death was seen by silence in {SILENT_RUNS} runs, never its token")
    assert ended <= 1.0
    if victim == "sim":
        assert "the robot's clock stopped" in report.reason
    else:
        assert stop_after <= 0.5


def test_ctrl_c_while_driving_stops_the_base_before_the_launcher_exits(tmp_path):
    """Ctrl-C (what the launcher's signal handler sets): a protective stop, then the exit."""
    mission = load_mission(MISSIONS / "grasp_object.yaml")
    run = MissionRun(mission, tmp_path / "run", speed=1.0)
    report, at_sim, at_wall = fault_while_driving(run, run.stop_requested.set, 0.2)
    assert report.outcome == "aborted" and report.reason == "stopped by the user"
    assert report.exit_code == 4
    assert run.ended_at - at_wall <= 1.0
    assert at_rest_after(run, at_sim) <= 0.5
    assert run.stopped_at is not None  # the protective stop went out before the swarm stopped
