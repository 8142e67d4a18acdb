"""The simulator's loop on the in-memory bus: the world waits for a late wheel command."""

import threading
import time

import pytest

from agents.robot.streams import WheelCommand
from agents.runtime.bus import LocalBus, LocalHub
from agents.virtual.sim import COMMANDER_WAIT, SimAgent
from tests.conftest import ROBOT

PERIOD = 50_000_000  # [ns] the commander's (LMRA's 20 Hz)


@pytest.fixture
def drive():
    """A simulator running as fast as it can, and a commander that sent three commands."""
    running: list[tuple[SimAgent, threading.Event, threading.Thread]] = []

    def start(**settings: object) -> SimAgent:
        hub = LocalHub()
        sim = SimAgent("sim", "r", {"robot_config": str(ROBOT), "speed": 0, **settings})
        sim.setup(LocalBus(hub, "r", "sim"))
        assert sim.sim is not None
        commander = LocalBus(hub, "r", "lmra")
        rates = [float(r) for r in sim.sim.base.drive.inverse([0.2, 0.0, 0.0])]
        for k in range(3):  # stamps one period apart, on the commander's clock
            commander.publish(
                commander.key("lmra", "wheel_cmd"), WheelCommand(stamp=k * PERIOD, rates=rates)
            )
            sim.advance()
        stop = threading.Event()
        thread = threading.Thread(target=sim.run, args=(stop,), daemon=True)
        thread.start()
        running.append((sim, stop, thread))
        return sim

    yield start
    for sim, stop, thread in running:
        stop.set()
        thread.join(5)
        sim.shutdown()


def test_the_world_waits_for_a_late_command_then_the_watchdog_stops_the_base(drive):
    sim = drive()
    assert sim.sim is not None
    time.sleep(0.05)
    held = sim.sim.time
    assert held <= 2 * PERIOD + 2 * sim.step_ns  # two periods on the last command, no more
    time.sleep(0.1)
    assert sim.sim.time == held and sim.sim.base.driven  # still waiting, the base still driven
    time.sleep(COMMANDER_WAIT)
    assert sim.sim.time > held + sim.command_timeout  # it waited once, then went on...
    assert not sim.sim.base.driven  # ...and the motor driver's watchdog stopped the wheels
    counters = sim.status().counters
    assert counters.get("commander_waits_timed_out") == 1


def test_without_the_wait_the_world_goes_on(drive):
    sim = drive(wait_for_commander=False)
    assert sim.sim is not None
    time.sleep(0.1)
    assert sim.sim.time > 10 * PERIOD
    assert "commander_waits_timed_out" not in sim.status().counters
