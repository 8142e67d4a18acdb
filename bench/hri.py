"""Benchmark of the HRI loop; the last line is one JSON object.

    python bench/hri.py [--quick]

The collaborative swarm (the simulator, LMRA, LARA; one process each) on wall time, as on a
physical robot: LARA's HRI loop at 500 Hz and at 1 kHz (the simulator's step and SEA stream at
the same rate), the scripted person of missions/hri_switched_pi.yaml pushing. Figures: the
loop's lateness p50/p99 [us] (goal: p99 <= 200 us at 500 Hz), its overruns, and the latency
from an SEA encoder sample to the wheel command it caused, as the virtual robot sees it, p50/p99
[us] of wall time.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.mission import load_mission, swarm_for  # noqa: E402
from agents.robot.protocol import StartPerson  # noqa: E402
from agents.runtime import StatusRequest  # noqa: E402
from agents.runtime.swarm import Swarm, SwarmSpec  # noqa: E402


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


def main() -> None:
    """Measure at 500 Hz and 1 kHz; print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seconds = 2.0 if args.quick else 8.0
    figures: dict[str, object] = {"quick": args.quick, "seconds": seconds}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (500.0, 1000.0):
            for key, value in measure(rate, seconds, Path(tmp)).items():
                figures[f"hri_{int(rate)}hz_{key}"] = value
    figures["goals"] = {"hri_500hz_late_p99_us": "<= 200"}
    report(figures)


if __name__ == "__main__":
    main()
