"""Every bench script runs, briefly, and ends with one JSON object of its figures."""

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.slowdown import patience

KEYS = {
    "kinematics.py": (
        "fk_us",
        "jacobian_us",
        "ik_cold_median_us",
        "ik_warm_median_us",
        "place_base_median_ms",
        "fk_over_bare_pinocchio",
        "numpy_mdh_over_fk",
        "delta_fk_us",
        "delta_ik_us",
        "delta_jacobian_us",
        "sea_force_us",
        "odometry_update_us",
        "delta_fk_batch_per_s",
        "delta_ik_batch_per_s",
        "closed_loop_over_analytic_fk",
    ),
    "bus.py": ("ask_p50_us", "raw_get_p50_us", "ask_ratio", "pubsub_ratio", "throughput_ratio"),
    "sim.py": ("realtime_factor", "lmra_late_p99_us", "lara_late_p99_us"),
    "hri.py": (
        "hri_500hz_late_p99_us",
        "hri_1000hz_late_p99_us",
        "hri_500hz_steps",
        "hri_500hz_latency_p50_us",
        "hri_1000hz_latency_p50_us",
        "sweep_missions",
        "sweep_pushes_above_140n",
        "sweep_rest_after_140n_s_max",
    ),
    "log.py": ("record_per_s", "replay_per_s", "in_log", "replay_received"),
    "mission.py": (
        "alive_after_s",
        "mission_wall_s",
        "mission_sim_s",
        "bus_messages_per_s",
        "speed_ratio",
        "cpu_per_robot_s_total",
        "idle_cores_total",
    ),
    "layouts.py": ("layouts", "planning_20m_ms_p50", "planning_20m_ms_p95", "wall_s_median"),
    "grasps.py": ("missions", "arm_planning_ms_p50", "check_us_p50", "wall_s_median"),
    "chaos.py": ("trials", "ended_as_expected", "log_readable"),
    "tasks.py": ("rooms", "steps_accomplished", "step_robot_s_median", "wall_s_total"),
    "follower.py": (
        "goal_poses",
        "on_time_reached_clean",
        "loaded_reached_clean",
        "loaded_time_over_plan_median",
    ),
}
TIMEOUTS = {
    "layouts.py": 900,
    "chaos.py": 1200,
    "grasps.py": 900,
    "tasks.py": 900,
}  # [s] missions, real processes
LONG = {
    "layouts.py": 130,
    "chaos.py": 160,
    "hri.py": 35,
    "mission.py": 16,
    "grasps.py": 60,
    "follower.py": 60,
    "tasks.py": 60,
}


def test_every_bench_script_is_covered():
    assert {p.name for p in (ROOT / "bench").glob("[!_]*.py")} == set(KEYS)


@pytest.mark.parametrize(
    "script",
    [
        pytest.param(
            s,
            marks=[pytest.mark.long(LONG[s]), pytest.mark.timeout(patience(TIMEOUTS.get(s, 300)))],
        )
        if s in LONG
        else s
        for s in sorted(KEYS)
    ],
)
def test_bench_runs_quick(script):
    done = subprocess.run(
        [sys.executable, str(ROOT / "bench" / script), "--quick"],
        capture_output=True,
        text=True,
        timeout=patience(TIMEOUTS.get(script, 300)),
        check=True,
        cwd=ROOT,
    )
    figures = json.loads(done.stdout.strip().splitlines()[-1])
    if script == "tasks.py":  # both steps of the feasible room; else what held its last drive
        assert figures["steps_rate"] == 1.0, (figures["failures"], done.stdout[-8000:])
        assert all(why.startswith("step ") for why in figures["failures"].values()), figures
    for key in KEYS[script]:
        assert figures[key] >= 0 if "late" in key else figures[key] > 0, key
    assert figures["quick"] is True
    if script == "kinematics.py":
        assert figures["ik_cold_success_rate"] >= 0.9
    if script == "bus.py":
        assert figures["lost"] == 0
    if script == "log.py":
        assert figures["lost"] == 0 and figures["replay_received"] == figures["messages"]
    if script == "hri.py":  # 20 and 150 N on open floor and toward a wall: a stop at 140 N only
        assert figures["sweep_accomplished"] == figures["sweep_missions"] == 2
        assert figures["sweep_contacts"] == 0 and figures["sweep_stops_below_120n"] == 0
        assert figures["sweep_stop_reasons"] == ["force limit"]
    if script == "mission.py":  # once without the live view, once with it and a viewer
        assert figures["outcomes"] == ["accomplished"] * 2
        assert figures["viewer_messages"][0] > 50 and figures["view_rejected"] == [0]
    if script == "layouts.py":  # one layout of each family, the impossible ones refused
        assert set(figures["families"]) == {
            "open",
            "room",
            "u_trap",
            "corridor",
            "clutter",
            "walled_in",
            "too_high",
            "inside_obstacle",
        }
        assert figures["collisions"] == 0 and figures["impossible_refused_rate"] == 1.0
    if script == "grasps.py":  # a table, a shelf (one chosen, one given), a board too low
        assert figures["feasible_accomplished_rate"] == 1.0, figures["failures"]
        assert figures["impossible_refused_rate"] == 1.0, figures["failures"]
        assert figures["arm_contacts"] == figures["arm_contacts_own_check"] == 0
        assert figures["base_contacts"] == figures["base_contacts_own_check"] == 0
        assert figures["approach_deviation_mm_max"] <= 2.0
    if script == "tasks.py":  # a cube to another surface; one under a board too low, refused
        # every place the agents call done stands where it was asked, by the truth; the feasible
        # room's own rate is bench/tasks.py's figure (docs/tasks.md), not asserted here: beside
        # the suite's other swarms LMRA was seen to give up one drive, "no progress"
        assert figures["places_off"] == [], figures["places_off"]
        assert figures["impossible_refused"] == figures["impossible_step_named"] == 1
        assert figures["base_contacts"] == figures["arm_contacts"] == figures["drops"] == 0
    if script == "follower.py":  # five goals near obstacles, each on time and loaded
        for condition in ("on_time", "loaded"):
            assert figures[f"{condition}_reached_clean"] == 1.0, figures[f"{condition}_failures"]
            assert figures[f"{condition}_contacts"] == 0
    if script == "chaos.py":  # every mission ended as it should; nothing forged got through
        assert figures["ended_as_expected"] == 1.0 and figures["outcome_missing"] == 0, (
            figures["notes"],  # first: a long message is cut at its end
            done.stdout.split("\nquick")[0][-3000:],  # each trial: its fault, exit, outcome
            figures["per_fault"],
        )
        assert figures["forged_executed"] == 0 and figures["orphans"] == 0


@pytest.mark.parametrize("seed", [25, 26, 31])
def test_every_room_the_task_bench_generates_is_a_valid_mission_file(seed, tmp_path, monkeypatch):
    """The bench judges the robot on its rooms: a room the validator refuses (two exact places
    on one spot, seed 26's room_018 once) is the generator's failure, not the robot's."""
    import numpy as np
    import yaml

    from agents.mission import load_mission

    monkeypatch.syspath_prepend(str(ROOT / "bench"))
    import tasks

    rooms = tasks.Rooms(np.random.default_rng(seed))
    for i in range(20):
        room = rooms.room(i, i % 5 == 4)
        path = tmp_path / f"{room.name}.yaml"
        path.write_text(yaml.safe_dump(room.mission(), sort_keys=False))
        load_mission(path)  # raises, naming the file, line and field
