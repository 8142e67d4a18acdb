"""The collaborative missions of Sutthi et al., Figs. 7-10, with real processes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from agents.mission import MissionRun, load_mission, read_trace
from tests.conftest import ROOT
from tests.procs import at_rest_after, kill_while_driving

MISSIONS = ROOT / "missions"


# -- missions with real processes ----------------------------------------------------------------


def launch_hri(name: str, tmp_path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    trace = tmp_path / f"{name}.csv"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "launch",
            str(MISSIONS / f"{name}.yaml"),
            "--json",
            "--trace",
            str(trace),
            "--run-dir",
            str(tmp_path / "run"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-2000:] + done.stdout[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["hri"]["hri_errors"] == 0  # no step of the loop raised
    return report, read_trace(trace)


def after(trace, t0):
    return trace["t"] >= t0


def test_p_mission_swings_after_the_release_and_stops_with_the_spring(tmp_path):
    report, trace = launch_hri("hri_p", tmp_path)
    release = report["hri"]["releases"][0]
    vx = trace["vx"][after(trace, release)]
    moving = vx[np.abs(vx) > 1e-4]
    assert (np.diff(np.sign(moving)) != 0).sum() >= 1  # the swing of Fig. 7
    d = np.hypot(trace["dx"], trace["dy"])[after(trace, release)]
    t = trace["t"][after(trace, release)]
    last_moving = t[np.abs(vx) > 1e-6].max()
    last_deflected = t[d > 0.002].max()  # the deadband
    assert abs(last_moving - last_deflected) < 0.05  # it stops when the spring settles
    assert report["base_travel_m"] > 0.3


def test_pi_mission_keeps_moving_after_the_release(tmp_path):
    report, trace = launch_hri("hri_pi", tmp_path)
    release = report["hri"]["releases"][0]
    vx = trace["vx"][after(trace, release)]
    assert (vx > 0.02).all()  # Fig. 8: the integral carries the base on


def test_switched_pi_mission_decays_to_rest_without_reversing(tmp_path):
    report, trace = launch_hri("hri_switched_pi", tmp_path)
    release = report["hri"]["releases"][0]
    speed = np.hypot(trace["vx"], trace["vy"]) * np.sign(trace["vx"])
    peak = speed.max()
    later = after(trace, release)
    settled = trace["t"][later & (np.abs(speed) < 0.01 * peak)]
    assert settled.size and settled.min() - release <= 2.5  # below 1 % of the peak in 2.5 s
    assert speed[later].min() >= -0.05 * peak  # never reverses by more than 5 %


def test_rotate_z_mission_turns_clockwise_pressed_counter_clockwise_lifted(tmp_path):
    report, trace = launch_hri("hri_rotate_z", tmp_path)
    t, theta = trace["t"], trace["base_theta"]
    pressed_end, lift_end = 2.0, 5.5
    assert theta[t <= pressed_end].min() < np.radians(-5)  # pressed: clockwise
    turned_back = theta[(t > 3.5) & (t <= lift_end)]
    assert turned_back[-1] - turned_back[0] > np.radians(5)  # lifted: counter-clockwise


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
        timeout=120,
    )
    assert png.stat().st_size > 10_000


def test_killing_lara_mid_push_stops_the_base(tmp_path):
    run = MissionRun(load_mission(MISSIONS / "hri_pi.yaml"), tmp_path / "run")
    report, killed, _ = kill_while_driving(run, "lara", 0.15)
    assert report.outcome == "failed" and "lara" in report.reason
    stop_after = at_rest_after(run, killed)
    print(f"base at rest {stop_after:.3f} s after lara was killed")
    assert stop_after <= 0.5
