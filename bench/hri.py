"""Benchmark of the HRI loop and of the collaborative robot under pushes; one JSON last line.

    python bench/hri.py [--quick] [--keep DIR]

1. The loop: the collaborative swarm (the simulator, LMRA, LARA; one process each) on wall
   time, as on a physical robot: LARA's HRI loop at 500 Hz and at 1 kHz (the simulator's step
   and SEA stream at the same rate), the scripted person of missions/hri_switched_pi.yaml
   pushing. Figures: the loop's lateness p50/p99 [us] (goal: p99 <= 200 us at 500 Hz), its
   overruns, and the latency from an SEA encoder sample to the wheel command it caused, as the
   virtual robot sees it, p50/p99 [us] of wall time.
2. The sweep: launched missions (``mobman launch``, real processes, the robot file's switched
   PI) in which a person pushes 10, 20, 40, 60, 80, 100, 120 and 150 N (each ramped over 0.3
   s, held 1.2 s, then let go for 0.8 s) along one bearing: 16 bearings on open floor with the
   force input and again with the paper's displacement input, 8 bearings toward a wall 0.8 m
   ahead. Figures: peak speed (truth), stops and their reasons (and the push at each), the time
   from the first measured force above 140 N to the base at rest (the simulator's speed below
   1 cm/s), contacts, and the angle between the push and the base's motion over
   the last second of each hold (pushes of 20-120 N on open floor), and the stalls: such a
   hold in which the base came to rest all the same (then left out of the angles). Goals: 0
   contacts, speed <= 0.25 m/s, no stop below 120 N, at rest within 0.1 s of 140 N, within 2
   deg.
   ``--quick``: 20 and 150 N along one bearing on each floor.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import patience, report  # noqa: E402

from agents.logs import iter_log  # noqa: E402
from agents.mission import load_mission, read_trace, swarm_for  # noqa: E402
from agents.robot.protocol import StartPerson  # noqa: E402
from agents.runtime import StatusRequest  # noqa: E402
from agents.runtime.swarm import Swarm, SwarmSpec  # noqa: E402
from kinematics.config import load_robot  # noqa: E402


def spec_at(rate: float) -> SwarmSpec:
    """The collaborative swarm on wall time with the loop, physics and SEA stream at ``rate``."""
    spec = swarm_for(load_mission(ROOT / "missions" / "hri_switched_pi.yaml"), speed=1.0)
    agents = []
    for agent in spec.agents:
        settings = dict(agent.settings)
        if agent.name == "sim":
            settings.update(dt=1.0 / rate, rates={"sea": rate, "truth": 50.0})
        elif agent.name == "lmra":
            settings.update(control_rate=rate)
        elif agent.name == "lara":
            settings.update(hri={**settings.get("hri", {}), "rate": rate})
        agents.append({"name": agent.name, "kind": agent.kind, "settings": settings})
    return SwarmSpec.model_validate(
        {"robot": spec.robot, "clock": "wall", "profile": spec.profile, "agents": agents}
    )


def measure(rate: float, seconds: float, directory: Path) -> dict[str, int]:
    """Run the swarm for ``seconds`` with the person pushing; LARA's and the sim's counters."""
    spec = spec_at(rate)
    path = directory / f"hri_{int(rate)}.json"
    path.write_text(spec.model_dump_json(), encoding="utf-8")
    swarm = Swarm(spec, path)
    try:
        if swarm.start(20).alive_after is None:
            raise RuntimeError("the swarm did not come up")
        assert swarm.bus is not None
        time.sleep(0.5)
        swarm.bus.ask("sim", StartPerson(), 10.0)
        time.sleep(seconds)
        lara = swarm.bus.ask("lara", StatusRequest(), 5.0).content.counters  # type: ignore[attr-defined]
        sim = swarm.bus.ask("sim", StatusRequest(), 5.0).content.counters  # type: ignore[attr-defined]
    finally:
        swarm.stop()
    return {
        "late_p50_us": lara["hri_late_p50_us"],
        "late_p99_us": lara["hri_late_p99_us"],
        "steps": lara["hri_steps"],
        "overruns": lara["hri_overruns"],
        "latency_p50_us": sim["hri_latency_wall_p50_us"],
        "latency_p99_us": sim["hri_latency_wall_p99_us"],
        "latency_samples": sim["hri_latency_samples"],
    }


# -- the sweep ----------------------------------------------------------------------------------

FORCES = (10.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 150.0)  # [N]
RAMP, HOLD, LET_GO = 0.3, 1.2, 0.8  # [s] of each push
WALL_GAP = 0.8  # [m] from the footprint to the wall, along the push
ROBOT = ROOT / "configs" / "sea_delta_amr.yaml"
REST_SPEED = 0.01  # [m/s]


def sweep_mission(path: Path, bearing: float, forces: tuple[float, ...], floor: str, form: str):
    """A collaborative mission file: the pushes along ``bearing`` [rad] on ``floor``."""
    c, s = math.cos(bearing), math.sin(bearing)
    person = []
    for force in forces:
        person.append(
            {"action": "push", "direction": [c, s, 0.0], "force": force}
            | {"duration": RAMP + HOLD, "ramp": RAMP}
        )
        person.append({"action": "release", "duration": LET_GO})
    obstacles = []
    if floor == "wall":  # a wall across the push, WALL_GAP ahead of the footprint's edge
        (_, front), (_, side) = load_robot(ROBOT).base.footprint_m()  # a centred rectangle
        near = front * abs(c) + side * abs(s) + WALL_GAP
        ends = [(near, -2.0), (near + 0.2, -2.0), (near + 0.2, 2.0), (near, 2.0)]
        vertices = [[x * c - y * s, x * s + y * c] for x, y in ends]
        obstacles.append({"type": "polygon", "vertices": vertices})
    data = {
        "name": path.stem,
        "description": f"pushes of {forces[0]:.0f}-{forces[-1]:.0f} N along {bearing:.2f} rad",
        "robot": str(ROBOT),
        "world": {"obstacles": obstacles},
        "mission": {
            "type": "collaborate",
            "hri": {"input": form, "rotation": "none"},
            "person": person,
            "settle": 0.5,
        },
        "speed": 1,  # real time: what LMRA and the wheels do in the 0.1 s after a stop
    }
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def read_log(log: Path) -> tuple[list[tuple[float, str]], np.ndarray]:
    """LARA's protective stops in the log, (stamp [s], reason), and the ground truth (n, 4):
    stamp [s], x, y [m], speed [m/s] (the simulator's own: 0 against an obstacle)."""
    stops, truth, stopped = [], [], False
    for message in iter_log(log):
        if message.key.endswith("/lara/hri"):
            step = json.loads(message.data)
            if step["stopped"] and not stopped and not step["reason"].startswith("taring"):
                stops.append((step["stamp"] * 1e-9, step["reason"]))
            stopped = step["stopped"]
        elif message.key.endswith("/sim/truth"):
            pose = json.loads(message.data)
            truth.append((pose["stamp"] * 1e-9, pose["x"], pose["y"], pose["speed"]))
    return stops, np.array(truth).reshape(-1, 4)


def sweep_one(directory: Path, bearing: float, forces: tuple[float, ...], floor: str, form: str):
    """One mission of the sweep: its figures."""
    name = f"{floor}_{form}_{round(math.degrees(bearing)):03d}"
    mission = sweep_mission(directory / f"{name}.yaml", bearing, forces, floor, form)
    run_dir, trace_path = directory / name, directory / f"{name}.csv"
    done = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "launch", str(mission), "--json"]
        + ["--trace", str(trace_path), "--run-dir", str(run_dir)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(300),
    )
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    trace = read_trace(trace_path)
    t, begin = trace["t"], summary_start(summary)
    stops, truth = read_log(run_dir / f"{name}.mcap")
    tx, px, py, speed = truth[:, 0] - begin, truth[:, 1], truth[:, 2], truth[:, 3]
    angles, rests, stalls = [], [], 0
    human = np.hypot(trace["human_fx"], trace["human_fy"])
    measured = np.linalg.norm(np.column_stack([trace["fx"], trace["fy"], trace["fz"]]), axis=1)
    for index, force in enumerate(forces):
        start = index * (RAMP + HOLD + LET_GO)
        end = start + RAMP + HOLD
        if floor == "open" and 20 <= force < 140:  # pushes that move the base
            window = (tx >= end - 1.0) & (tx <= end)
            if window.sum() >= 2:
                moved = np.array([px[window][-1] - px[window][0], py[window][-1] - py[window][0]])
                stalled = bool((speed[window] < REST_SPEED).any())  # at rest while pushed
                stalls += stalled
                if np.hypot(*moved) > 0.02 and not stalled:
                    error = math.atan2(moved[1], moved[0]) - bearing
                    angles.append(abs(math.degrees((error + math.pi) % (2 * math.pi) - math.pi)))
        over = np.flatnonzero((t >= start) & (t <= end) & (measured > 140.0))
        if over.size:
            t140 = t[over[0]]
            after = np.flatnonzero((tx > t140) & (speed < REST_SPEED))
            rests.append(float(tx[after[0]] - t140) if after.size else math.inf)
    pushes = [(reason, float(np.interp(stamp - begin, t, human))) for stamp, reason in stops]
    return {
        "name": name,
        "outcome": summary["outcome"],
        "collisions": summary["collisions"],
        "peak_speed": float(speed.max(initial=0.0)),
        "peak_command": float(np.hypot(trace["vx"], trace["vy"]).max(initial=0.0)),
        "angles": angles,
        "rests": rests,
        "stalls": stalls,
        "summary": {k: v for k, v in summary["hri"].items() if k.startswith("hri_")},
        "stops": [(reason.split(":")[0], round(push)) for reason, push in pushes],
    }


def summary_start(summary: dict) -> float:
    """The person's start on the robot's clock [s] (the trace's t = 0)."""
    started = [m for m in summary["messages"] if m["kind"] == "PersonStarted"]
    return started[0]["stamp"] * 1e-9 if started else 0.0


def sweep(quick: bool, directory: Path) -> dict[str, object]:
    """All the sweep's missions; their figures against the goals."""
    forces = (20.0, 150.0) if quick else FORCES
    plan = (
        [("open", "force", 16), ("open", "displacement", 16), ("wall", "force", 8)]
        if not quick
        else [("open", "force", 1), ("wall", "force", 1)]
    )
    runs = []
    for floor, form, count in plan:
        for k in range(count):
            bearing = 2 * math.pi * k / count + (math.radians(22.5) if quick else 0.0)
            run = sweep_one(directory, bearing, forces, floor, form)
            print(
                f"{run['name']}: {run['outcome']}, peak {run['peak_speed']:.3f} m/s, "
                f"contacts {run['collisions']}, stops {run['stops']}, rest {run['rests']}, "
                f"angle max {max(run['angles'], default=0.0):.2f} deg, stalls {run['stalls']}, "
                f"{run['summary']}",
                flush=True,
            )
            runs.append((form, run))
    force_runs = [run for form, run in runs if form == "force"]
    paper = [run for form, run in runs if form == "displacement"]
    stops = [stop for run in force_runs for stop in run["stops"]]
    rests = [r for run in force_runs for r in run["rests"]]
    return {
        "sweep_missions": len(runs),
        "sweep_accomplished": sum(run["outcome"] == "accomplished" for _f, run in runs),
        "sweep_contacts": sum(run["collisions"] for _f, run in runs),
        "sweep_peak_speed": max(run["peak_speed"] for _f, run in runs),
        "sweep_peak_command": max(run["peak_command"] for _f, run in runs),
        "sweep_stalls": sum(run["stalls"] for run in force_runs),
        "sweep_stops": len(stops),
        "sweep_stop_reasons": sorted({reason for reason, _push in stops}),
        "sweep_stops_below_120n": sum(push < 120 for _reason, push in stops),
        "sweep_rest_after_140n_s_max": max(rests, default=None),
        "sweep_pushes_above_140n": len(rests),
        "sweep_angle_deg_max": max((a for run in force_runs for a in run["angles"]), default=None),
        "sweep_angle_deg_max_displacement_input": max(
            (a for run in paper for a in run["angles"]), default=None
        ),
    }


def main() -> None:
    """Measure the loop at 500 Hz and 1 kHz, then the sweep; print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--keep", type=Path, help="keep the sweep's missions and runs here")
    args = parser.parse_args()
    seconds = 2.0 if args.quick else 8.0
    figures: dict[str, object] = {"quick": args.quick, "seconds": seconds}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (500.0, 1000.0):
            for key, value in measure(rate, seconds, Path(tmp)).items():
                figures[f"hri_{int(rate)}hz_{key}"] = value
        directory = args.keep or Path(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        figures.update(sweep(args.quick, directory))
    figures["goals"] = {
        "hri_500hz_late_p99_us": "<= 200",
        "sweep_contacts": "0",
        "sweep_peak_speed": "<= 0.25",
        "sweep_stops_below_120n": "0",
        "sweep_rest_after_140n_s_max": "<= 0.1",
        "sweep_angle_deg_max": "<= 2",
    }
    report(figures)


if __name__ == "__main__":
    main()
