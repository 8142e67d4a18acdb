"""Benchmark of the virtual robot and the low-level agents; the last line is one JSON object.

    python bench/sim.py [--quick]

Real-time factor: simulated seconds per wall second of the simulator stepping as fast as it
can with every sensor and stream on (laser, ultrasonic ring, encoders, joints, gripper, SEA,
camera frames, ground truth, the clock), publishing on a real Zenoh session to a subscriber of
every key, the base driving and the arm moving, for the RobuTER/ULM and the SEA-delta AMR
(goal >= 10x, so that ``--speed 5`` missions are honest). Lateness of
LMRA's and LARA's periodic loops (p50, p99 [us]) with the simulator at real time and LMRA
driving a MoveTo, every agent its own process.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.robot.protocol import MoveTo  # noqa: E402
from agents.robot.streams import JointCommand, WheelCommand  # noqa: E402
from agents.runtime import StatusRequest  # noqa: E402
from agents.runtime.bus import ZenohBus, open_router  # noqa: E402
from agents.runtime.swarm import Swarm, free_port, load_swarm  # noqa: E402
from agents.virtual.sim import SimAgent  # noqa: E402

WORLD = {
    "obstacles": [
        {"type": "circle", "center": [2.0 + i, (-1) ** i * 0.8], "radius": 0.3} for i in range(8)
    ]
    + [{"type": "polygon", "vertices": [[3.0, 2.0], [4.0, 2.0], [4.0, 2.5], [3.0, 2.5]]}],
    "objects": [{"name": "cube", "position": [0.9, 0.0, 0.7], "size": [0.05, 0.05, 0.05]}],
}


def realtime_factor(config: Path, seconds: float) -> float:
    """Simulated / wall seconds of the simulator alone, all streams on, on Zenoh.

    The base drives an arc and the arm moves (a still robot costs next to nothing), and a
    subscriber takes every key, as the recorder does, so the camera renders its frames.
    """
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = open_router([endpoint])
    sim = SimAgent("sim", "bench", {"robot_config": str(config), "speed": 0, "world": WORLD})
    sim.setup(ZenohBus("bench", "sim", session=session))
    assert sim.sim is not None
    taken = [0]
    recorder = ZenohBus("bench", "recorder", session=session)
    recorder.subscribe_raw("mm/bench/**", lambda _key, _data: taken.__setitem__(0, taken[0] + 1))
    lmra, lara = (
        ZenohBus("bench", "lmra", session=session),
        ZenohBus("bench", "lara", session=session),
    )
    rates = [float(r) for r in sim.sim.base.drive.inverse([0.3, 0.0, 0.2])]
    if sim.sim.arm is not None:
        arm = sim.sim.arm
        target = (arm.lower + 0.8 * (arm.upper - arm.lower)).tolist()
        lara.publish(lara.key("lara", "joint_cmd"), JointCommand(stamp=0, q=target))
    steps = int(seconds / sim.dt)
    start = time.perf_counter()
    for k in range(steps):
        if k % 25 == 0:  # LMRA's 20 Hz
            command = WheelCommand(stamp=sim.sim.time, rates=rates)
            lmra.publish(lmra.key("lmra", "wheel_cmd"), command)
        sim.advance()
    wall = time.perf_counter() - start
    sim.shutdown()
    session.close()
    return steps * sim.dt / wall


def loop_lateness(seconds: float) -> dict[str, int]:
    """LMRA's and LARA's loop lateness with the simulator at real time (processes)."""
    robot = ROOT / "configs" / "robuter_ulm.yaml"
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "swarm.yaml"
        path.write_text(
            yaml.safe_dump(
                {
                    "robot": "bench",
                    "clock": "sim",
                    "agents": [
                        {
                            "name": "sim",
                            "kind": "sim",
                            "settings": {"robot_config": str(robot), "speed": 1, "world": WORLD},
                        },
                        {"name": "lmra", "kind": "lmra", "settings": {"robot_config": str(robot)}},
                        {"name": "lara", "kind": "lara", "settings": {"robot_config": str(robot)}},
                    ],
                }
            )
        )
        swarm = Swarm(load_swarm(path), path)
        try:
            assert swarm.start(20).alive_after is not None, "the swarm did not come up"
            assert swarm.bus is not None
            swarm.bus.ask_async("lmra", MoveTo(x=6.0, y=0.0, theta=0.0), timeout=seconds + 60)
            time.sleep(seconds)
            figures = {}
            for name in ("lmra", "lara"):
                counters = swarm.bus.ask(name, StatusRequest(), timeout=5.0).content.counters  # type: ignore[attr-defined]
                figures[f"{name}_late_p50_us"] = counters["late_p50_us"]
                figures[f"{name}_late_p99_us"] = counters["late_p99_us"]
            return figures
        finally:
            swarm.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    options = parser.parse_args()
    sim_seconds, run_seconds = (2.0, 3.0) if options.quick else (20.0, 15.0)
    rtf_ulm = realtime_factor(ROOT / "configs" / "robuter_ulm.yaml", sim_seconds)
    rtf_amr = realtime_factor(ROOT / "configs" / "sea_delta_amr.yaml", sim_seconds)
    figures = {
        "realtime_factor": round(min(rtf_ulm, rtf_amr), 1),
        "realtime_factor_robuter_ulm": round(rtf_ulm, 1),
        "realtime_factor_sea_delta_amr": round(rtf_amr, 1),
        **loop_lateness(run_seconds),
        "goals": {"realtime_factor_min": 10.0},
        "quick": options.quick,
    }
    report(figures)


if __name__ == "__main__":
    main()
