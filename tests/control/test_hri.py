"""The HRI laws and controller (pure), then the collaborative missions with real processes."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.control.hri import (
    PI,
    HRIController,
    OrientationHold,
    P,
    SwitchedPI,
    ZRotation,
    at_mechanical_stop,
)
from agents.mission import load_mission
from agents.mission.run import MissionRun
from agents.robot.hri_loop import STALE_GRACE, HRILoop
from agents.robot.streams import HRIState, SEAReading
from agents.runtime import ClockTick
from agents.runtime.agent import Agent
from agents.runtime.bus import LocalBus, LocalHub
from agents.runtime.clock import SimClock
from agents.virtual.person import Person, Segment
from agents.virtual.sea import VirtualSEADelta
from kinematics import DeltaKinematics
from kinematics.config import HRIConfig, SEADeltaAMRConfig, load_yaml
from tests.conftest import ROOT
from tests.procs import at_rest_after, kill_while_driving

AMR = ROOT / "configs" / "sea_delta_amr.yaml"
MISSIONS = ROOT / "missions"


@pytest.fixture(scope="module")
def amr() -> SEADeltaAMRConfig:
    return load_yaml(AMR, SEADeltaAMRConfig)


# -- the laws ---------------------------------------------------------------------------------


def test_p_is_proportional():
    assert np.allclose(P(2.0).step(np.array([0.01, -0.02]), 0.002), [0.02, -0.04])


def test_pi_integrates_and_holds_its_speed_after_release():
    law = PI(kp=2.0, ki=1.0)
    for _ in range(500):
        law.step(np.array([0.02, 0.0]), 0.002)  # 1 s at 2 cm
    assert np.allclose(law.integral, [0.02, 0.0])
    assert np.allclose(law.step(np.zeros(2), 0.002), [0.02, 0.0])  # released: Ki * integral


def test_switched_pi_decays_without_reversing():
    law = SwitchedPI(kp=2.0, ki=1.0, ki_decay=2.0, e_tol=0.005)
    for _ in range(500):
        law.step(np.array([0.02, 0.0]), 0.002)
    speeds = [law.step(np.array([0.001, 0.0]), 0.002)[0] for _ in range(2000)]  # within e_tol
    assert all(v > 0 for v in speeds) and speeds == sorted(speeds, reverse=True)
    assert speeds[-1] < 0.01 * speeds[0] * 1.5  # exp(-2 * 4 s) of it


def test_pi_integral_keeps_its_world_direction_when_the_base_turns():
    law = PI(kp=0.0, ki=1.0)
    law.step(np.array([1.0, 0.0]), 1.0)
    law.turned(math.pi / 2)  # the base turned left: the old push now points to its right
    assert np.allclose(law.integral, [0.0, -1.0])


def test_z_rotation_press_turns_clockwise_lift_counter_clockwise():
    law = ZRotation(kp=10.0, deadband=0.002)
    assert law.step(np.array([0, 0, -0.01]), 0.0, 0.002) < 0  # pressed: clockwise
    assert law.step(np.array([0, 0, 0.01]), 0.0, 0.002) > 0  # lifted
    assert law.step(np.array([0, 0, 0.001]), 0.0, 0.002) == 0.0


def test_orientation_hold_turns_to_the_held_bearing():
    law, heading, dt = OrientationHold(hold_time=1.0, kp=2.0), 0.0, 0.002
    for _ in range(int(6 / dt)):
        push_world = np.array([0.0, -0.05])  # the person pushes along -y in the world
        c, s = math.cos(heading), math.sin(heading)
        d = np.array(
            [c * push_world[0] + s * push_world[1], -s * push_world[0] + c * push_world[1], 0]
        )
        heading += law.step(d, heading, dt) * dt
    assert abs(math.degrees(heading) + 90) < 0.5


# -- the controller over the virtual SEA -------------------------------------------------------


def play(
    amr: SEADeltaAMRConfig,
    config: HRIConfig,
    segments: list[Segment],
    tail: float = 2.0,
    reasons: list[str] | None = None,
):
    """The virtual SEA, the person and the controller, stepped together (no bus)."""
    delta = DeltaKinematics.from_schema(amr.delta, amr.sea.stiffness)
    stop = math.radians(amr.sea.max_deflection)
    sea = VirtualSEADelta(delta, neutral=math.radians(amr.delta.neutral), max_deflection=stop)
    person, controller = Person(segments), HRIController(config)
    dt, heading, out = 1.0 / config.rate, 0.0, []
    for i in range(int((person.duration + tail) / dt)):
        f = person.force(i * dt)
        c, s = math.cos(heading), math.sin(heading)
        sea.apply_force(np.array([c * f[0] + s * f[1], -s * f[0] + c * f[1], f[2]]))
        sea.step(dt)
        yoke, proximal = sea.encoders()
        force = delta.sea_force(yoke, proximal)
        at_stop = at_mechanical_stop(delta, yoke, proximal, stop)
        result = controller.step(
            delta.displacement(yoke, proximal), force, heading, dt, True, at_stop
        )
        heading += result.twist[2] * dt
        out.append((i * dt, result.twist.copy(), force, result.stopped))
        if reasons is not None:
            reasons.append(result.reason)
    return out


segment = st.builds(
    Segment,
    action=st.sampled_from(["push", "press", "lift", "hold", "release"]),
    duration=st.floats(0.05, 0.6),
    force=st.floats(1.0, 300.0),
    direction=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
        lambda v: np.linalg.norm(v) > 0.1
    ),
    ramp=st.just(0.0),
)


@settings(max_examples=25, deadline=None)
@given(
    segments=st.lists(segment, min_size=1, max_size=5),
    law=st.sampled_from(["p", "pi", "switched_pi"]),
)
def test_limits_hold_in_every_step(amr, segments, law):
    config = amr.hri.model_copy(update={"translation": law, "rotation": "z"})
    steps = play(amr, config, segments, tail=0.5)
    dt = 1.0 / config.rate
    previous = np.zeros(3)
    for _t, twist, force, stopped in steps:
        assert math.hypot(twist[0], twist[1]) <= config.max_speed + 1e-9
        assert abs(twist[2]) <= config.max_angular_speed + 1e-9
        if np.linalg.norm(force) > config.force_limit:
            assert stopped and not twist.any()  # the protective stop fires above the threshold
        if not stopped:
            assert math.hypot(*(twist[:2] - previous[:2])) <= config.max_acceleration * dt + 1e-9
        previous = twist


@pytest.mark.parametrize(
    ("direction", "force", "force_limit", "why"),
    [
        ((1, 0, 0), 250, 140.0, "mechanical stop"),  # the springs reach their end stops first
        ((0, 0, -1), 250, 140.0, "mechanical stop"),
        ((0, 1, 0), 40, 25.0, "above the limit"),  # a lower limit: the force check fires
    ],
)
def test_a_hard_push_stops_the_base_until_the_handle_is_let_go(
    amr, direction, force, force_limit, why
):
    config = amr.hri.model_copy(update={"force_limit": force_limit})
    push = [Segment(action="push", direction=direction, force=force, duration=1.0)]
    reasons: list[str] = []
    steps = play(amr, config, push + [Segment(action="release", duration=1.0)], 0.5, reasons)
    stopped = [s for _t, _v, _f, s in steps]
    assert any(stopped)
    first = stopped.index(True)
    assert all(stopped[first : int(1.0 * config.rate)])  # held while pushed
    assert why in reasons[first]
    assert not stopped[-1]  # free again once released


def test_bad_or_stale_readings_stop_at_once(amr):
    controller = HRIController(amr.hri)
    for _ in range(200):
        controller.step(np.array([0.05, 0, 0]), np.zeros(3), 0.0, 0.002)
    assert controller.step(np.array([np.nan, 0, 0]), np.zeros(3), 0.0, 0.002).twist.tolist() == [
        0,
        0,
        0,
    ]
    assert "non-finite" in controller.reason
    result = controller.step(np.zeros(3), np.zeros(3), 0.0, 0.002, fresh=False)
    assert result.stopped and "stale" in result.reason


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
    loop = HRILoop(agent, delta, amr.hri, stop)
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
    for ms in range(2, 202, 2):
        sample(ms)
    settle(steps, 101)
    assert len(steps) == 101 and not any(s.stopped for s in steps)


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


# -- missions with real processes ----------------------------------------------------------------


def launch_hri(name: str, tmp_path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    trace = tmp_path / f"{name}.csv"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "launch",
            str(MISSIONS / f"{name}.yaml"),
            "--json",
            "--trace",
            str(trace),
            "--run-dir",
            str(tmp_path / "run"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-2000:] + done.stdout[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["hri"]["hri_errors"] == 0  # no step of the loop raised
    with open(trace, newline="") as f:
        rows = list(csv.reader(f))
    columns = {k: np.array([float(r[i]) for r in rows[1:]]) for i, k in enumerate(rows[0])}
    return report, columns


def after(trace, t0):
    return trace["t"] >= t0


def test_p_mission_swings_after_the_release_and_stops_with_the_spring(tmp_path):
    report, trace = launch_hri("hri_p", tmp_path)
    release = report["hri"]["releases"][0]
    vx = trace["vx"][after(trace, release)]
    moving = vx[np.abs(vx) > 1e-4]
    assert (np.diff(np.sign(moving)) != 0).sum() >= 1  # the swing of Fig. 7
    d = np.hypot(trace["dx"], trace["dy"])[after(trace, release)]
    t = trace["t"][after(trace, release)]
    last_moving = t[np.abs(vx) > 1e-6].max()
    last_deflected = t[d > 0.002].max()  # the deadband
    assert abs(last_moving - last_deflected) < 0.05  # it stops when the spring settles
    assert report["base_travel_m"] > 0.3


def test_pi_mission_keeps_moving_after_the_release(tmp_path):
    report, trace = launch_hri("hri_pi", tmp_path)
    release = report["hri"]["releases"][0]
    vx = trace["vx"][after(trace, release)]
    assert (vx > 0.02).all()  # Fig. 8: the integral carries the base on


def test_switched_pi_mission_decays_to_rest_without_reversing(tmp_path):
    report, trace = launch_hri("hri_switched_pi", tmp_path)
    release = report["hri"]["releases"][0]
    speed = np.hypot(trace["vx"], trace["vy"]) * np.sign(trace["vx"])
    peak = speed.max()
    later = after(trace, release)
    settled = trace["t"][later & (np.abs(speed) < 0.01 * peak)]
    assert settled.size and settled.min() - release <= 2.5  # below 1 % of the peak in 2.5 s
    assert speed[later].min() >= -0.05 * peak  # never reverses by more than 5 %


def test_rotate_z_mission_turns_clockwise_pressed_counter_clockwise_lifted(tmp_path):
    report, trace = launch_hri("hri_rotate_z", tmp_path)
    t, theta = trace["t"], trace["base_theta"]
    pressed_end, lift_end = 2.0, 5.5
    assert theta[t <= pressed_end].min() < np.radians(-5)  # pressed: clockwise
    turned_back = theta[(t > 3.5) & (t <= lift_end)]
    assert turned_back[-1] - turned_back[0] > np.radians(5)  # lifted: counter-clockwise


def test_orientation_hold_mission_turns_to_minus_90_while_sliding(tmp_path):
    report, trace = launch_hri("hri_orientation_hold", tmp_path)
    assert abs(np.degrees(report["final_base_pose"]["theta"]) + 90) <= 2
    assert report["final_base_pose"]["y"] < -0.8  # it slid along -y
    png = tmp_path / "fig10.png"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "plot",
            "hri",
            str(tmp_path / "hri_orientation_hold.csv"),
            "-o",
            str(png),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=120,
    )
    assert png.stat().st_size > 10_000


def test_killing_lara_mid_push_stops_the_base(tmp_path):
    run = MissionRun(load_mission(MISSIONS / "hri_pi.yaml"), tmp_path / "run")
    report, killed, _ = kill_while_driving(run, "lara", 0.15)
    assert report.outcome == "failed" and "lara" in report.reason
    stop_after = at_rest_after(run, killed)
    print(f"base at rest {stop_after:.3f} s after lara was killed")
    assert stop_after <= 0.5
