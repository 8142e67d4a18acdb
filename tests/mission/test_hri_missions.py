"""The collaborative missions of Sutthi et al., Figs. 7-10, with real processes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.mission import MissionRun, load_mission, read_trace
from tests.conftest import ROOT
from tests.procs import at_rest_after, kill_while_driving
from tests.slowdown import patience

MISSIONS = ROOT / "missions"


# -- missions with real processes ----------------------------------------------------------------


def launch_hri(name: str | Path, tmp_path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """A shipped collaborative mission by name, or a file: its report and HRI trace."""
    mission = name if isinstance(name, Path) else MISSIONS / f"{name}.yaml"
    trace = tmp_path / f"{mission.stem}.csv"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "launch",
            str(mission),
            "--json",
            "--trace",
            str(trace),
            "--run-dir",
            str(tmp_path / "run"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(120),
    )
    assert done.returncode == 0, done.stderr[-2000:] + done.stdout[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["hri"]["hri_errors"] == 0  # no step of the loop raised
    assert report["collisions"] == 0
    return report, read_trace(trace)


def after(trace, t0):
    return trace["t"] >= t0


def test_p_mission_stops_with_the_spring_after_the_release(tmp_path):
    report, trace = launch_hri("hri_p", tmp_path)
    release = report["hri"]["releases"][0]
    vx = trace["vx"][after(trace, release)]
    dx = trace["dx"][after(trace, release)]
    swinging = dx[np.abs(dx) > 2e-4]
    assert (np.diff(np.sign(swinging)) != 0).sum() >= 1  # the spring's rebound of Fig. 7
    assert vx.min() >= -0.05 * trace["vx"].max()  # too fast (19 Hz) for the command to follow
    d = np.hypot(trace["dx"], trace["dy"])[after(trace, release)]
    t = trace["t"][after(trace, release)]
    last_moving = t[np.abs(vx) > 1e-6].max()
    last_deflected = t[d > 0.002].max()  # the deadband
    assert abs(last_moving - last_deflected) < 0.05  # it stops when the spring settles
    assert last_moving - release < 0.15
    assert report["base_travel_m"] > 0.25


@pytest.mark.long(17)
def test_pi_mission_keeps_moving_after_the_release(tmp_path):
    report, trace = launch_hri("hri_pi", tmp_path)
    release = report["hri"]["releases"][0]
    vx = trace["vx"][after(trace, release)]
    assert (vx > 0.02).all()  # Fig. 8: the integral carries the base on


@pytest.mark.long(19)
def test_switched_pi_mission_decays_to_rest_without_reversing(tmp_path):
    report, trace = launch_hri("hri_switched_pi", tmp_path)
    release = report["hri"]["releases"][0]
    speed = np.hypot(trace["vx"], trace["vy"]) * np.sign(trace["vx"])
    peak = speed.max()
    later = after(trace, release)
    settled = trace["t"][later & (np.abs(speed) < 0.01 * peak)]
    assert settled.size and settled.min() - release <= 2.5  # below 1 % of the peak in 2.5 s
    assert speed[later].min() >= -0.05 * peak  # never reverses by more than 5 %


@pytest.mark.long(15)
def test_rotate_z_mission_turns_clockwise_pressed_counter_clockwise_lifted(tmp_path):
    report, trace = launch_hri("hri_rotate_z", tmp_path)
    t, theta = trace["t"], trace["base_theta"]
    pressed_end, lift_end = 2.0, 5.5
    assert theta[t <= pressed_end].min() < np.radians(-5)  # pressed: clockwise
    turned_back = theta[(t > 3.5) & (t <= lift_end)]
    assert turned_back[-1] - turned_back[0] > np.radians(5)  # lifted: counter-clockwise


@pytest.mark.long(23)
def test_orientation_hold_mission_turns_to_minus_90_while_sliding(tmp_path):
    report, trace = launch_hri("hri_orientation_hold", tmp_path)
    assert abs(np.degrees(report["final_base_pose"]["theta"]) + 90) <= 2
    assert report["final_base_pose"]["y"] < -0.8  # it slid along -y
    png = tmp_path / "fig10.png"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "plot",
            "hri",
            str(tmp_path / "hri_orientation_hold.csv"),
            "-o",
            str(png),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=patience(120),
    )
    assert png.stat().st_size > 10_000


def test_killing_lara_mid_push_stops_the_base(tmp_path):
    run = MissionRun(load_mission(MISSIONS / "hri_pi.yaml"), tmp_path / "run")
    report, killed, _ = kill_while_driving(run, "lara", 0.15)
    assert report.outcome == "failed" and "lara" in report.reason
    stop_after = at_rest_after(run, killed)
    print(f"base at rest {stop_after:.3f} s after lara was killed")
    assert stop_after <= 0.5


def _pushing(
    tmp_path: Path, name: str, direction: list[float], obstacles: list[dict], rotation: str
) -> Path:
    """A person pushing 20 N for 8 s (switched PI) on a floor with these obstacles."""
    push = {"action": "push", "direction": direction, "force": 20, "duration": 8.0}
    return _collaborating(
        tmp_path, name, [push, {"action": "release", "duration": 1.0}], obstacles, rotation
    )


def _collaborating(
    tmp_path: Path, name: str, person: list[dict], obstacles: list[dict], rotation: str
) -> Path:
    """A collaborative mission file (switched PI, at speed 2) with this person and floor."""
    import yaml

    data = {
        "name": name,
        "description": "a person and the collaborative robot",
        "robot": str(ROOT / "configs" / "sea_delta_amr.yaml"),
        "world": {"obstacles": obstacles},
        "mission": {
            "type": "collaborate",
            "hri": {"translation": "switched_pi", "rotation": rotation},
            "person": person,
            "settle": 0.5,
        },
        "speed": 2,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_z_law_keeps_still_with_the_handles_weight_on(tmp_path):
    """0.6 kg on the springs reads 5.9 N up, 3.2 mm as the force input: above the deadband,
    it would turn the base 8 deg in 3 s. LARA tares it before the person starts."""
    nobody = [{"action": "release", "duration": 3.0}]
    report, trace = launch_hri(_collaborating(tmp_path, "weight", nobody, [], "z"), tmp_path)
    assert report["hri"]["hri_tared"] == 1
    # within the encoders' resolution: a count of a 14-bit encoder is about 0.35 N along z here
    assert abs(report["hri"]["hri_tare_mN"] - 0.6 * 9.81 * 1e3) < 500
    assert abs(np.degrees(report["final_base_pose"]["theta"])) < 0.1
    assert np.abs(trace["wz"]).max() == 0.0 and report["hri"]["stops"] == 0


WALL_AHEAD = {"type": "polygon", "vertices": [[1.5, -2], [1.7, -2], [1.7, 2], [1.5, 2]]}
WALL_LEFT = {"type": "polygon", "vertices": [[-2, 0.6], [6, 0.6], [6, 0.8], [-2, 0.8]]}
POST = {"type": "circle", "center": [1.2, 0.1], "radius": 0.15}


@pytest.mark.long(50)
def test_a_push_toward_a_wall_stops_the_base_before_it_and_one_along_a_wall_slides(tmp_path):
    """The monitor below the HRI loop: no contact, the base rests at its stop margin; a push
    toward a post while turning ends short of it."""
    for name, direction, wall, rotation, check in (
        ("wall_ahead", [1, 0, 0], WALL_AHEAD, "none", "x"),
        ("wall_left", [1, 1, 0], WALL_LEFT, "none", "y"),
        ("post_turning", [1, 0, -0.6], POST, "z", "post"),  # pressing down turns it
    ):
        (tmp_path / name).mkdir()
        report, _ = launch_hri(
            _pushing(tmp_path, name, direction, [wall], rotation), tmp_path / name
        )
        assert report["collisions"] == 0, name
        pose = report["final_base_pose"]
        if check == "x":  # the front edge (0.30 m ahead of the centre) short of the wall
            assert 1.5 - 0.15 < pose["x"] + 0.30 < 1.5, pose
        elif check == "y":  # the left edge (0.26 m) short of the side wall, and well along it
            assert 0.6 - 0.15 < pose["y"] + 0.26 < 0.6 and pose["x"] > 1.0, pose
        else:  # turned while it went, and stopped short of the post (0 contacts above)
            assert abs(pose["theta"]) > 0.1 and pose["x"] + 0.30 < 1.2 - 0.15, pose
