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
import asyncio
import json
import re
import statistics
import sys
import tempfile
import threading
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
    """A Foxglove-like client: subscribes to every channel of a live view, counts messages."""

    def __init__(self, url: str) -> None:
        self.url, self.received, self.bytes = url, 0, 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self.thread.start()

    async def _run(self) -> None:
        import websockets

        protocol = websockets.Subprotocol("foxglove.sdk.v1")
        async with websockets.connect(self.url, subprotocols=[protocol], max_size=None) as ws:
            subscribed: set[int] = set()
            while not self.stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.2)
                except TimeoutError:
                    continue
                except websockets.ConnectionClosed:
                    return  # the view stopped first
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message["op"] == "advertise":
                        fresh = [c["id"] for c in message["channels"] if c["id"] not in subscribed]
                        subscribed |= set(fresh)
                        subscriptions = [{"id": c, "channelId": c} for c in fresh]
                        await ws.send(
                            json.dumps({"op": "subscribe", "subscriptions": subscriptions})
                        )
                else:
                    self.received += 1
                    self.bytes += len(frame)


def with_view(run: MissionRun, views: list[tuple[ViewProcess, Viewer]]) -> None:
    """Start the live view and a client on it once the swarm is up (as launch --view does)."""

    def start(swarm: Swarm) -> None:
        process = view_of_swarm(swarm, run.run_dir / "scene.json", 0)
        url = process.start()
        viewer = Viewer(url)
        views.append((process, viewer))
        swarm.before_close.insert(0, lambda: (viewer.stop.set(), process.stop()))

    run.on_swarm.append(start)


def main() -> None:
    """Run the missions, print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--view", action="store_true")
    args = parser.parse_args()
    args.view = args.view or args.quick  # the quick mode measures the view too (in the tests)
    name, runs = ("grasp_near", 1) if args.quick else ("grasp_object", 3)
    if args.view:
        runs = 2 if args.quick else 6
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


def _view_counts(process: ViewProcess) -> dict[str, int]:
    """What the view said it did, from its last line: received, dropped, rejected."""
    said = " ".join(process.lines[-3:])
    return {k: int(v) for v, k in re.findall(r"(\d+) (received|dropped|rejected)", said)}


if __name__ == "__main__":
    main()
