"""The HRI laws and controller (pure): P, PI, switched PI, rotations, limits and stops."""

from __future__ import annotations

import math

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
    Tare,
    ZRotation,
    at_mechanical_stop,
)
from agents.virtual.person import Person, Segment
from agents.virtual.sea import VirtualSEADelta
from kinematics import DeltaKinematics
from kinematics.config import HRIConfig, SEADeltaAMRConfig, load_yaml
from tests.conftest import ROOT

AMR = ROOT / "configs" / "sea_delta_amr.yaml"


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


def test_switched_pi_drives_a_light_diagonal_push_along_it():
    """Switched per axis, the smaller component (within e_tol) would decay: 22.5 deg off."""
    law = SwitchedPI(kp=10.0, ki=5.0, ki_decay=2.0, e_tol=0.003)
    push = 0.0054 * np.array([math.cos(math.radians(22.5)), math.sin(math.radians(22.5))])
    for _ in range(500):
        v = law.step(push, 0.002)
    assert abs(math.degrees(math.atan2(v[1], v[0])) - 22.5) < 1e-6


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
    stop, neutral = math.radians(amr.sea.max_deflection), math.radians(amr.delta.neutral)
    sea = VirtualSEADelta(delta, neutral=neutral, max_deflection=stop)
    stiffness = delta.handle_stiffness(np.full(3, neutral))[0, 0]
    person, controller = Person(segments), HRIController(config, stiffness)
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
        ((1, 0, 0), 250, 140.0, "force limit"),  # measured: the springs reach 177 N and more
        ((0, 0, -1), 250, 140.0, "force limit"),
        ((1, 0, 0), 300, 400.0, "saturation"),  # a limit beyond the springs: the end stops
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
    controller = HRIController(amr.hri.model_copy(update={"input": "displacement"}))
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


# -- what the laws read: the force along the push, or the paper's displacement ------------------


def command_angles(amr, form: str, force: float) -> list[float]:
    """The commanded twist's bearing less the push's [deg], for 16 pushes (P law, no caps)."""
    config = amr.hri.model_copy(
        update={"input": form, "translation": "p", "max_speed": 10.0, "max_acceleration": 100.0}
    )
    errors = []
    for bearing in np.radians(np.arange(0.0, 360.0, 22.5)):
        direction = (math.cos(bearing), math.sin(bearing), 0.0)
        push = [Segment(action="push", direction=direction, force=force, duration=0.6, ramp=0.2)]
        twist = play(amr, config, push, tail=0.0)[-1][1]
        errors.append(math.degrees(wrap(math.atan2(twist[1], twist[0]) - bearing)))
    return errors


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize("force", [20.0, 120.0])
def test_the_force_input_commands_along_the_push_in_16_directions(amr, force):
    assert max(abs(e) for e in command_angles(amr, "force", force)) <= 1.0


def test_the_papers_displacement_input_strays_from_a_hard_push(amr):
    """The delta is symmetric about three planes only: its displacement is off the push."""
    assert max(abs(e) for e in command_angles(amr, "displacement", 120.0)) > 3.0


def test_the_force_input_needs_the_handles_stiffness(amr):
    with pytest.raises(ValueError, match="stiffness"):
        HRIController(amr.hri)


# -- the tare -----------------------------------------------------------------------------------


def test_the_tare_takes_still_readings_and_refuses_a_push():
    weight, sag = np.array([0.0, 0.0, 5.9]), np.array([0.0, 0.0, -3e-3])
    tare = Tare(samples=10, limit=20.0)
    for i in range(9):  # settling: the first readings move, the run starts over
        assert tare.add(sag, weight * (1 + 0.5 * (i < 3) * (-1) ** i)).startswith("taring")
    assert not tare.done
    while tare.add(sag, weight):
        pass
    assert tare.done and np.allclose(tare.force, weight) and "5.9 N" in tare.describe()
    d, f = tare.apply(np.array([0.01, 0, -3e-3]), weight + [0, 0, 1])
    assert np.allclose(d, [0.01, 0, 0]) and np.allclose(f, [0, 0, 1])
    held = Tare(samples=5, limit=20.0)
    for _ in range(20):
        reason = held.add(np.zeros(3), np.array([30.0, 0, 0]))  # a hand on it at start
    assert not held.done and held.refused == 4 and "let go" in reason
    assert "non-finite" in held.add(np.full(3, np.nan), np.zeros(3))
