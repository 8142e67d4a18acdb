"""Benchmark of the grasp mission end to end; the last line is one JSON object.

    python bench/mission.py [--quick] [--view] [--against CHECKOUT]

Launch to all-alive [s] (the virtual robot and the six agents, seven processes; goal <= 3 s),
the paper's grasp mission (missions/grasp_object.yaml) at ``--speed 5``: wall and robot time
[s] (goal <= 60 s wall), the speed reached over the speed asked (goal >= 0.9), messages into
inboxes and every message on the robot's keys per wall second. Quick mode:
missions/grasp_near.yaml once without and once with the view.

CPU (what each process reports, from /proc): of every process over the mission, in cores per
robot second, and their sum (``cpu_per_robot_s_total``); of an idle swarm (``launch --idle``,
``--idle-seconds``, 20 s; 3 s quick) in cores, each and in all (goals: each agent <= 0.02, all
<= 0.1). ``--against CHECKOUT`` measures another checkout's ``mobman`` (its ``.venv``) the same
way in the same run, from outside the processes: ``--cpu-runs`` missions each at
``--cpu-speed`` (2, as the figures before this bench were taken) and an idle swarm each,
alternating, each checkout with its own paper mission and ``grasp_near`` (an older one may
not read the newer schema), and reports the ratios before / after.

``--view``: every other run with the live Foxglove view (``launch --view``) and a WebSocket
client subscribed to every channel it advertises, as Foxglove would be; the runs alternate so
that both are measured under the same load. Reports the mission's wall time with and without
the view and their ratio (goal: the view costs <= 10 %), what the client received and what
the view dropped.
"""

from __future__ import annotations

import argparse
import json
import re
import select
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _procs import run_marked  # noqa: E402
from _report import patience, report  # noqa: E402

from agents.mission import load_mission  # noqa: E402
from agents.mission.run import MissionRun  # noqa: E402
from agents.runtime import Swarm  # noqa: E402
from agents.tools.view import ViewProcess, view_of_swarm  # noqa: E402


class Viewer:
    """A Foxglove-like client in a process of its own (bench/_viewer.py), subscribed to all."""

    def __init__(self, url: str) -> None:
        """Start it and wait until it watches (as a user opens Foxglove before a mission)."""
        script = str(ROOT / "bench" / "_viewer.py")
        self.process = subprocess.Popen([sys.executable, script, url], stdout=subprocess.PIPE)
        self.received = self.bytes = 0
        out = self.process.stdout
        assert out is not None
        ready, _, _ = select.select([out], [], [], patience(30.0))  # bounds a hang
        line = out.readline() if ready else b""
        if line.strip() != b"subscribed":
            raise RuntimeError(f"the viewer did not subscribe: {line!r}")

    def stop(self) -> None:
        """SIGTERM; read what it counted."""
        self.process.terminate()
        out, _ = self.process.communicate(timeout=10)
        counts = json.loads(out.decode().strip().splitlines()[-1]) if out.strip() else {}
        self.received, self.bytes = counts.get("messages", 0), counts.get("bytes", 0)


def with_view(run: MissionRun, views: list[tuple[ViewProcess, Viewer]]) -> None:
    """Start the live view and a client on it once the swarm is up (as launch --view does)."""

    def start(swarm: Swarm) -> None:
        process = view_of_swarm(swarm, run.run_dir / "scene.json", 0)
        url = process.start()
        viewer = Viewer(url)
        views.append((process, viewer))
        swarm.before_close.insert(0, lambda: (viewer.stop(), process.stop()))

    run.on_swarm.append(start)


def per_robot_second(cpu: dict[str, float], robot_s: float) -> dict[str, float]:
    """CPU seconds per process over robot seconds: cores per robot second."""
    return {name: round(seconds / robot_s, 4) for name, seconds in sorted(cpu.items())}


def median_of(rows: list[dict[str, float]]) -> dict[str, float]:
    """Each key's median over the rows that have it."""
    keys = sorted({key for row in rows for key in row})
    return {key: round(statistics.median(r[key] for r in rows if key in r), 4) for key in keys}


def idle_swarm(seconds: float, folder: Path) -> dict[str, float]:
    """Cores each process of an idle swarm (grasp_near, ``launch --idle``) uses, after 2 s."""
    run = MissionRun(load_mission(ROOT / "missions" / "grasp_near.yaml"), folder, idle=True)
    used: dict[str, dict[str, float]] = {}

    def measure(swarm: Swarm) -> None:
        def later() -> None:
            time.sleep(2.0)  # the agents' start-up done
            used["begin"], begun = swarm.cpu_seconds(), time.monotonic()
            time.sleep(seconds)
            used["end"], used["wall"] = swarm.cpu_seconds(), {"s": time.monotonic() - begun}
            run.stop_requested.set()

        threading.Thread(target=later, daemon=True).start()

    run.on_swarm.append(measure)
    run.run()
    wall = used["wall"]["s"]
    return {
        name: round((used["end"][name] - used["begin"][name]) / wall, 4)
        for name in sorted(used["end"])
        if name in used["begin"]
    }


def external(checkout: Path, speed: float, idle_seconds: float, folder: Path) -> dict[str, Any]:
    """One checkout's mission and idle swarm, measured from /proc around its output's lines."""
    mobman = str(checkout / ".venv" / "bin" / "mobman")
    # each checkout's own paper mission: an older one may not read the newer file's schema
    mission = str(checkout / "missions" / "grasp_object.yaml")
    sampler, lines = run_marked(
        [mobman, "launch", mission, "--speed", str(speed)],
        {
            "mission": lambda line: "GraspMission" in line,
            "outcome": lambda line: "s robot time" in line,
        },
        cwd=str(folder),
    )
    outcome = next((line for line in lines if "s robot time" in line), "")
    found = re.search(r"\(([\d.]+) s robot time", outcome)
    robot_s = float(found.group(1)) if found else float("nan")
    cpu = sampler.between("mission", "outcome") if "outcome" in sampler.marks else {}
    idle, _ = run_marked(
        [mobman, "launch", str(checkout / "missions" / "grasp_near.yaml"), "--idle"],
        {"idle": lambda line: "idle: missions from" in line},
        cwd=str(folder),
        stop_after=idle_seconds + 2.0,
        settle=2.0,
    )
    idle.marks.setdefault("stopped", idle.marks["end"])
    idle_cpu: dict[str, float] = {}
    if "settled" in idle.marks:  # from 2 s after the swarm is up until the stop
        used = idle.between("settled", "stopped")
        idle_cpu = {name: round(seconds / idle_seconds, 4) for name, seconds in used.items()}
    return {
        "outcome": outcome.split(":")[0].strip(),
        "robot_s": robot_s,
        "cpu": per_robot_second(cpu, robot_s),
        "idle": idle_cpu,
    }


def compare(checkout: Path, runs: int, speed: float, idle_seconds: float) -> dict[str, Any]:
    """This checkout (after) and ``checkout`` (before), alternating, measured the same way."""
    rows: dict[str, list[dict[str, Any]]] = {"before": [], "after": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(runs):
            for side, tree in (("after", ROOT), ("before", checkout)):
                rows[side].append(external(tree, speed, idle_seconds, Path(tmp)))
    figures: dict[str, Any] = {}
    for side, results in rows.items():
        cpu = median_of([r["cpu"] for r in results])
        idle = median_of([r["idle"] for r in results])
        figures[side] = {
            "outcomes": [r["outcome"] for r in results],
            "robot_s": [r["robot_s"] for r in results],
            "cpu_per_robot_s": cpu,
            "cpu_per_robot_s_total": round(sum(cpu.values()), 3),
            "idle_cores": idle,
            "idle_cores_total": round(sum(idle.values()), 3),
        }
    before, after = figures["before"], figures["after"]
    figures["cpu_ratio_before_over_after"] = round(
        before["cpu_per_robot_s_total"] / after["cpu_per_robot_s_total"], 2
    )
    figures["idle_ratio_before_over_after"] = round(
        before["idle_cores_total"] / after["idle_cores_total"], 2
    )
    figures["speed"] = speed
    return figures


def main() -> None:
    """Run the missions, print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--view", action="store_true")
    parser.add_argument("--runs", type=int, help="instead of 3 (6 with --view)")
    parser.add_argument("--idle-seconds", type=float, help="of the idle swarm (20; quick 3)")
    parser.add_argument("--against", type=Path, help="another checkout, measured the same way")
    parser.add_argument("--cpu-runs", type=int, default=3, help="of each checkout (--against)")
    parser.add_argument("--cpu-speed", type=float, default=2.0, help="of those runs")
    args = parser.parse_args()
    idle_seconds = args.idle_seconds or (3.0 if args.quick else 20.0)
    if args.against is not None:
        compared = compare(args.against.resolve(), args.cpu_runs, args.cpu_speed, idle_seconds)
        report({**compared, "goals": {"cpu_ratio_before_over_after": ">= 4"}})
        return
    args.view = args.view or args.quick  # the quick mode measures the view too (in the tests)
    name, runs = ("grasp_near", 1) if args.quick else ("grasp_object", 3)
    if args.view:
        runs = 2 if args.quick else 6
    runs = args.runs or runs
    views: list[tuple[ViewProcess, Viewer]] = []
    viewed: list[float] = []
    mission = load_mission(ROOT / "missions" / f"{name}.yaml")
    alive, ready, wall, sim, inbox_rate, bus_rate, outcomes = [], [], [], [], [], [], []
    cpu: list[dict[str, float]] = []  # cores per robot second of each process, runs without view
    speeds: list[float] = []  # the speed reached over the speed asked, runs without the view
    reasons: list[str] = []  # of the runs that did not accomplish the mission
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            run = MissionRun(mission, Path(tmp) / str(i), speed=5.0)
            if args.view and i % 2 == 1:
                with_view(run, views)
            result = run.run()
            if args.view and i % 2 == 1:
                viewed.append(result.duration_s["wall"])
                wall.append(float("nan"))  # not a run without the view
            outcomes.append(str(result.outcome))
            if result.outcome != "accomplished":
                reasons.append(result.reason)
            alive.append(result.alive_after_s or float("nan"))
            ready.append(result.ready_after_s or float("nan"))
            if not (args.view and i % 2 == 1):
                wall.append(result.duration_s["wall"])
                cpu.append(per_robot_second(result.cpu_s, result.duration_s["sim"]))
                speeds.append(result.duration_s["sim"] / result.duration_s["wall"] / 5.0)
            sim.append(result.duration_s["sim"])
            inbox_rate.append(len(result.messages) / result.duration_s["wall"])
            bus_rate.append(result.bus_messages / result.duration_s["wall"])
        idle = idle_swarm(idle_seconds, Path(tmp) / "idle")
    wall = [w for w in wall if w == w]
    figures: dict[str, Any] = {}
    cpu_median = median_of(cpu)
    agents = {k: v for k, v in idle.items() if k != "launcher"}
    if args.view:
        counts = [_view_counts(process) for process, _ in views]
        plain, seen = statistics.median(wall), statistics.median(viewed)
        figures = {
            "mission_wall_view_s": round(seen, 2),
            "view_cost_ratio": round(seen / plain - 1.0, 3),
            "viewer_messages": [viewer.received for _, viewer in views],
            "viewer_mb": [round(viewer.bytes / 1e6, 1) for _, viewer in views],
            "view_dropped": [c.get("dropped", -1) for c in counts],
            "view_rejected": [c.get("rejected", -1) for c in counts],
            "view_cpu_s": [c.get("CPU", -1) for c in counts],
        }
    report(
        {
            "quick": args.quick,
            "mission": name,
            "runs": runs,
            "outcomes": outcomes,
            "reasons": reasons,
            "alive_after_s": round(statistics.median(alive), 3),
            "alive_after_max_s": round(max(alive), 3),
            "ready_after_s": round(statistics.median(ready), 3),
            "mission_wall_s": round(statistics.median(wall), 2),
            "mission_sim_s": round(statistics.median(sim), 2),
            "inbox_messages_per_s": round(statistics.median(inbox_rate), 2),
            "bus_messages_per_s": round(statistics.median(bus_rate), 1),
            "speed": 5.0,
            "speed_ratio": round(statistics.median(speeds), 3),
            "cpu_per_robot_s": cpu_median,
            "cpu_per_robot_s_total": round(sum(cpu_median.values()), 3),
            "idle_cores": idle,
            "idle_cores_total": round(sum(idle.values()), 3),
            "idle_agent_cores_max": round(max(agents.values(), default=0.0), 4),
            **figures,
            "goals": {
                "alive_after_s": "<= 3",
                "mission_wall_s": "<= 60 at speed 5",
                "speed_ratio": ">= 0.9",
                "view_cost_ratio": "<= 0.10",
                "idle_cores_total": "<= 0.1",
                "idle_agent_cores_max": "<= 0.02",
            },
        }
    )


def _view_counts(process: ViewProcess) -> dict[str, float]:
    """What the view said it did, from its last line: received, dropped, rejected, CPU [s]."""
    said = " ".join(process.lines[-3:])
    pattern = r"([\d.]+) s? ?(received|dropped|rejected|CPU)"
    return {k: float(v) for v, k in re.findall(pattern, said)}


if __name__ == "__main__":
    main()
