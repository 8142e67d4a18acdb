"""Benchmark of the grasp mission end to end; the last line is one JSON object.

    python bench/mission.py [--quick]

Launch to all-alive [s] (the virtual robot and the six agents, seven processes; goal <= 3 s),
the paper's grasp mission (missions/grasp_object.yaml) at ``--speed 5``: wall and robot time
[s] (goal <= 60 s wall), messages into inboxes and every message on the robot's keys per wall
second. Quick mode: one run of missions/grasp_near.yaml.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.mission import load_mission  # noqa: E402
from agents.mission.run import MissionRun  # noqa: E402


def main() -> None:
    """Run the missions, print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    name, runs = ("grasp_near", 1) if args.quick else ("grasp_object", 3)
    mission = load_mission(ROOT / "missions" / f"{name}.yaml")
    alive, ready, wall, sim, inbox_rate, bus_rate, outcomes = [], [], [], [], [], [], []
    reasons: list[str] = []  # of the runs that did not accomplish the mission
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            result = MissionRun(mission, Path(tmp) / str(i), speed=5.0).run()
            outcomes.append(str(result.outcome))
            if result.outcome != "accomplished":
                reasons.append(result.reason)
            alive.append(result.alive_after_s or float("nan"))
            ready.append(result.ready_after_s or float("nan"))
            wall.append(result.duration_s["wall"])
            sim.append(result.duration_s["sim"])
            inbox_rate.append(len(result.messages) / result.duration_s["wall"])
            bus_rate.append(result.bus_messages / result.duration_s["wall"])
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
            "goals": {"alive_after_s": "<= 3", "mission_wall_s": "<= 60 at speed 5"},
        }
    )


if __name__ == "__main__":
    main()
