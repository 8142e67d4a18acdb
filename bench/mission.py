"""Benchmark of the grasp mission end to end; the last line is one JSON object.

    python bench/mission.py [--quick] [--view]

Launch to all-alive [s] (the virtual robot and the six agents, seven processes; goal <= 3 s),
the paper's grasp mission (missions/grasp_object.yaml) at ``--speed 5``: wall and robot time
[s] (goal <= 60 s wall), messages into inboxes and every message on the robot's keys per wall
second. Quick mode: missions/grasp_near.yaml once without and once with the view.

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
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.mission import load_mission  # noqa: E402
from agents.mission.run import MissionRun  # noqa: E402
from agents.runtime import Swarm  # noqa: E402
from agents.tools.view import ViewProcess, view_of_swarm  # noqa: E402


class Viewer:
    """A Foxglove-like client in a process of its own (bench/_viewer.py), subscribed to all."""

    def __init__(self, url: str) -> None:
        script = str(ROOT / "bench" / "_viewer.py")
        self.process = subprocess.Popen([sys.executable, script, url], stdout=subprocess.PIPE)
        self.received = self.bytes = 0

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


def main() -> None:
    """Run the missions, print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--view", action="store_true")
    parser.add_argument("--runs", type=int, help="instead of 3 (6 with --view)")
    args = parser.parse_args()
    args.view = args.view or args.quick  # the quick mode measures the view too (in the tests)
    name, runs = ("grasp_near", 1) if args.quick else ("grasp_object", 3)
    if args.view:
        runs = 2 if args.quick else 6
    runs = args.runs or runs
    views: list[tuple[ViewProcess, Viewer]] = []
    viewed: list[float] = []
    mission = load_mission(ROOT / "missions" / f"{name}.yaml")
    alive, ready, wall, sim, inbox_rate, bus_rate, outcomes = [], [], [], [], [], [], []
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
            sim.append(result.duration_s["sim"])
            inbox_rate.append(len(result.messages) / result.duration_s["wall"])
            bus_rate.append(result.bus_messages / result.duration_s["wall"])
    wall = [w for w in wall if w == w]
    figures = {}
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
            **figures,
            "goals": {
                "alive_after_s": "<= 3",
                "mission_wall_s": "<= 60 at speed 5",
                "view_cost_ratio": "<= 0.10",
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
