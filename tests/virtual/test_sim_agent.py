"""The simulator's loop on the in-memory bus: the world waits for a late wheel command; a
still world's readings, the camera's included, are quiet until something changes or asks."""

import threading
import time

import pytest

from agents.robot.streams import CameraImage, CameraTrigger, GripperState, WheelCommand
from agents.runtime import modules
from agents.runtime.bus import LocalBus, LocalHub
from agents.virtual.sim import COMMANDER_WAIT, STREAM_RATES, SimAgent
from tests.conftest import ROBOT
from tests.slowdown import patience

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
    world = sim.sim
    assert world is not None
    deadline = time.monotonic() + patience(5.0)  # a loaded machine steps there later
    held = -1
    while world.time != held and time.monotonic() < deadline:  # until the world holds
        held = world.time
        time.sleep(0.02)
    assert 2 * PERIOD <= held <= 2 * PERIOD + 2 * sim.step_ns  # two periods on the last command
    seen_holding = time.monotonic()
    time.sleep(0.05)
    assert world.time == held and world.base.driven  # still waiting, the base still driven
    while world.base.driven and time.monotonic() < deadline:  # the wait: COMMANDER_WAIT, once
        time.sleep(0.02)
    assert time.monotonic() - seen_holding > COMMANDER_WAIT / 2  # seen a poll or two late
    assert world.time > held  # it waited once, then went on...
    assert not world.base.driven  # ...and the motor driver's watchdog stopped the wheels,
    # counted from the command's arrival in simulation time (a loaded machine sees it sooner
    # after the hold than a free one: the world goes on more slowly between two looks)
    assert world.time >= sim._wheels_at + sim.command_timeout
    assert sim.status().counters.get("commander_waits_timed_out") == 1


def test_without_the_wait_the_world_goes_on(drive):
    sim = drive(wait_for_commander=False)
    world = sim.sim
    assert world is not None
    deadline = time.monotonic() + patience(5.0)  # a loaded machine steps there later
    while world.time <= 10 * PERIOD and time.monotonic() < deadline:
        time.sleep(0.02)
    assert world.time > 10 * PERIOD  # past the two periods a waiting world would hold at
    counters = sim.status().counters
    assert "commander_waits" not in counters and "commander_waits_timed_out" not in counters


def still_sim(monkeypatch: pytest.MonkeyPatch) -> tuple[SimAgent, LocalBus]:
    """A simulator at 1x in a still world stepped by hand, past the join window, and VSA."""
    monkeypatch.setattr(modules, "JOIN_WINDOW", 0.0)  # nobody is joining
    hub = LocalHub()
    sim = SimAgent("sim", "r", {"robot_config": str(ROBOT), "speed": 1})
    sim.setup(LocalBus(hub, "r", "sim"))
    return sim, LocalBus(hub, "r", "vsa")


def test_a_still_camera_is_quiet_and_a_trigger_brings_a_frame_at_once(monkeypatch):
    sim, vsa = still_sim(monkeypatch)
    frames: list[int] = []
    vsa.subscribe(vsa.key("sim", "camera"), CameraImage, lambda _k, f: frames.append(f.stamp))
    began = time.monotonic()
    for _ in range(1000):  # 2 s of a still world: its frame once, unless a wall second passed
        sim.advance()
    assert sim.sim is not None and sim.sim.still
    walls = int((time.monotonic() - began) // sim.keepalive)  # 0 unless the machine is slow
    assert 1 <= len(frames) <= 1 + walls, frames
    asked = sim.sim.time + 5_000_000  # VSA's clock may be ahead of the world's
    vsa.publish(vsa.key("vsa", "camera_trigger"), CameraTrigger(stamp=asked))
    seen, steps = len(frames), 0
    while len(frames) == seen and steps < 100:
        sim.advance()
        steps += 1
    assert frames[-1] > asked and steps <= 4  # the first step after the stamp asked
    for _ in range(100):  # and then quiet again
        sim.advance()
    assert len(frames) == seen + 1


def test_a_reading_that_changed_is_not_kept_for_the_keepalive(monkeypatch):
    sim, vsa = still_sim(monkeypatch)
    assert sim.sim is not None and sim.sim.gripper is not None
    states: list[GripperState] = []
    vsa.subscribe(vsa.key("sim", "gripper"), GripperState, lambda _k, g: states.append(g))
    for _ in range(50):
        sim.advance()
    sim.sim.open_gripper()
    while not sim.sim.still:  # the fingers travel
        sim.advance()
    stopped = sim.sim.time
    # a still world waits up to the next thing to say: the fingers' last reading comes first
    steps = sim._still_steps()
    for _ in range(steps):
        sim.advance()
    assert not states[-1].moving and states[-1].opening > 0
    assert states[-1].stamp - stopped <= 1e9 / STREAM_RATES["gripper"] + sim.step_ns


@pytest.mark.parametrize("guarded", [True, False])
def test_the_arm_holds_where_it_is_when_its_commander_dies(guarded):
    """LARA's token goes mid-move: the arm stops there (a driver's guarding), unless turned off."""
    from agents.robot.streams import JointCommand

    hub = LocalHub()
    settings = {"robot_config": str(ROBOT), "speed": 0, "stop_on_commander_loss": guarded}
    sim = SimAgent("sim", "r", settings)
    sim.setup(LocalBus(hub, "r", "sim"))
    world = sim.sim
    assert world is not None and world.arm is not None
    lara = LocalBus(hub, "r", "lara")
    lara.declare_token()
    target = (world.arm.lower + world.arm.upper) / 2 + 0.4 * (world.arm.upper - world.arm.lower)
    lara.publish(lara.key("lara", "joint_cmd"), JointCommand(stamp=0, q=list(target)))
    for _ in range(50):  # 0.1 s of the move
        sim.advance()
    assert world.arm.moving
    lara.close()  # its token goes, as when its process dies
    sim.step()  # the loss is handled on the agent's thread
    at_loss = world.arm.positions()
    for _ in range(500):  # 1 s more
        sim.advance()
    moved = float(abs(world.arm.positions() - at_loss).max())
    if guarded:
        assert moved < 1e-9 and not world.arm.moving
        assert sim.status().counters["commanders_lost"] == 1
    else:
        assert moved > 0.05  # the servo went on toward the dead commander's target
    sim.shutdown()
