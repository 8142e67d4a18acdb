"""LARA's HRI loop on simulation time, fed by hand on the in-memory bus: staleness by stamps."""

from __future__ import annotations

import math
import time

import pytest

from agents.robot.hri_loop import STALE_GRACE, HRILoop
from agents.robot.streams import HRIState, SEAReading
from agents.runtime import Agent, ClockTick, LocalBus, LocalHub, SimClock
from agents.virtual.sea import VirtualSEADelta
from kinematics import DeltaKinematics
from kinematics.config import SEADeltaAMRConfig, load_yaml
from tests.conftest import ROOT
from tests.slowdown import patience

AMR = ROOT / "configs" / "sea_delta_amr.yaml"


@pytest.fixture(scope="module")
def amr() -> SEADeltaAMRConfig:
    return load_yaml(AMR, SEADeltaAMRConfig)


# -- the loop on simulation time (in-memory bus) -----------------------------------------------


@pytest.fixture
def sample_loop(amr):
    """LARA's HRI loop on a SimClock, fed by hand: (steps seen on lara/hri, sample, tick)."""
    hub, clock = LocalHub(), SimClock()
    bus = LocalBus(hub, "r", "lara", now=clock.now)
    clock.attach(bus)
    agent = Agent("lara", "r", clock=clock)
    agent.setup(bus)
    delta = DeltaKinematics.from_schema(amr.delta, amr.sea.stiffness)
    stop = math.radians(amr.sea.max_deflection)
    yoke, proximal = VirtualSEADelta(
        delta, neutral=math.radians(amr.delta.neutral), max_deflection=stop
    ).encoders()
    hri = amr.hri.model_copy(update={"tare_time": 0.002})  # tared on the first sample
    loop = HRILoop(agent, delta, hri, stop, math.radians(amr.delta.neutral))
    steps: list[HRIState] = []
    bus.subscribe(bus.key("lara", "hri"), HRIState, lambda _k, h: steps.append(h))
    sim = LocalBus(hub, "r", "sim", now=clock.now)

    def sample(ms: int) -> None:
        reading = SEAReading(stamp=ms * 1_000_000, yoke=yoke.tolist(), proximal=proximal.tolist())
        sim.publish(sim.key("sim", "sea"), reading)

    def tick(ms: int) -> None:
        sim.publish(sim.clock_key, ClockTick(time=ms * 1_000_000))

    loop.start()
    yield steps, sample, tick
    loop.stop()


def settle(steps: list, n: int, timeout: float = 2.0) -> None:
    deadline = time.monotonic() + timeout
    while len(steps) < n and time.monotonic() < deadline:
        time.sleep(0.005)


def test_a_clock_ahead_of_late_samples_is_not_staleness(sample_loop):
    steps, sample, tick = sample_loop
    sample(0)
    settle(steps, 1)
    tick(200)  # each subscription has its own thread: the clock's can run ahead
    time.sleep(0.1)
    for n, ms in enumerate(range(2, 202, 2), start=2):
        sample(ms)
        settle(steps, n)  # as they come from the robot: each one is stepped
    assert len(steps) == 101 and not any(s.stopped for s in steps)


def test_a_loop_far_behind_the_clock_skips_to_the_newest_sample(sample_loop):
    """A loaded machine: the clock at 0.9 s, 400 samples (0 to 0.8 s) queued at once; stepped
    in turn, the loop stayed behind LMRA's watchdog. It goes on to the newest, without a stop."""
    steps, sample, tick = sample_loop
    tick(900)
    time.sleep(0.05)
    for ms in range(0, 800, 2):
        sample(ms)
    deadline = time.monotonic() + patience(5.0)
    while (not steps or steps[-1].source_stamp != 798_000_000) and time.monotonic() < deadline:
        time.sleep(0.005)
    assert steps[-1].source_stamp == 798_000_000
    assert len(steps) < 400 and not any(s.stopped for s in steps)


def test_a_hole_in_the_samples_is_a_protective_stop(sample_loop):
    steps, sample, tick = sample_loop
    for ms in (0, 2, 4, 100):  # 96 ms without a sample: more than stale_after
        sample(ms)
    settle(steps, 4)
    assert [s.stopped for s in steps] == [False, False, False, True]
    assert "stale" in steps[-1].reason and steps[-1].source_stamp == 100_000_000


def test_samples_that_stop_while_the_clock_goes_on_are_stale_after_the_grace(sample_loop):
    steps, sample, tick = sample_loop
    sample(0)
    settle(steps, 1)
    tick(100)
    time.sleep(STALE_GRACE / 2)
    assert len(steps) == 1  # not yet: the samples may only be late
    settle(steps, 2, timeout=STALE_GRACE + 1.0)
    assert steps[1].stopped and "stale" in steps[1].reason and steps[1].stamp == 100_000_000
