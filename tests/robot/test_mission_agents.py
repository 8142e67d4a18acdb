"""SA, HMRA and HARA on the in-memory bus against scripted peers: decisions, paths, errors."""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

from agents.robot.hara import HARA
from agents.robot.hmra import HMRA
from agents.robot.protocol import (
    ArmInPosition,
    CloseGripper,
    GraspMission,
    GraspObject,
    GripperClosed,
    GripperOpened,
    LocateObject,
    MissionImpossible,
    MoveArm,
    MoveBase,
    ObjectGrasped,
    ObjectLocated,
    OpenGripper,
    Pose3D,
)
from agents.robot.sa import SA
from agents.robot.streams import JointState, OdometryReading
from agents.runtime import Content, Envelope, Failure, Performative
from agents.runtime.agent import Agent
from agents.runtime.bus import LocalBus, LocalHub
from kinematics import euler_to_matrix
from kinematics.frames import homogeneous
from tests.conftest import ROBOT
from tests.slowdown import patience

NEAR = (0.4001, -0.7157, 0.6653)  # where the paper's Q puts the tool from the origin
PAPER = euler_to_matrix("ZXZ", [-152, -128, -76], degrees=True)
START_Q = [0.0, math.radians(86.93), math.radians(-1.72), 0.0, math.radians(4.79), 0.0]


def target(position: tuple[float, float, float] = NEAR) -> Pose3D:
    return Pose3D.from_matrix(homogeneous(PAPER, position))


class FakeLara(Agent):
    """Answers the arm and the gripper at once; closes on ``held``."""

    held: str | None = "cube"
    accepts = {MoveArm: ("hara",), OpenGripper: ("hara",), CloseGripper: ("hara",)}

    def on_setup(self) -> None:
        self.log: list[str] = []
        self.moves: list[MoveArm] = []
        self.decision.on(MoveArm, self._move)
        self.decision.on(OpenGripper, self._open)
        self.decision.on(CloseGripper, self._close)

    def _move(self, _e: Envelope, move: MoveArm) -> Content:
        self.log.append("MoveArm")
        self.moves.append(move)
        return ArmInPosition(q=move.q, error=0.0)

    def _open(self, _e: Envelope, _open: OpenGripper) -> Content:
        self.log.append("OpenGripper")
        return GripperOpened(opening=0.08)

    def _close(self, _e: Envelope, _close: CloseGripper) -> Content:
        self.log.append("CloseGripper")
        return GripperClosed(opening=0.04 if self.held else 0.0, held=self.held)


class FakeVsa(Agent):
    """Sees the object ``offset`` [m] from where it is asked to look, or nothing (None)."""

    offset: tuple[float, float, float] | None = (0.0, 0.0, 0.0)
    accepts = {LocateObject: ("hara",)}

    def on_setup(self) -> None:
        self.asked: list[LocateObject] = []
        self.decision.on(LocateObject, self._locate)

    def _locate(self, _e: Envelope, query: LocateObject) -> Content:
        self.asked.append(query)
        if self.offset is None:
            return Failure(reason="no object in the image", error="not_found")
        x, y, z = (a + b for a, b in zip(query.prior, self.offset, strict=True))
        return ObjectLocated(
            object=query.object,
            position=(x, y, z),
            uncertainty=0.001,
            centroid=(160.0, 120.0),
            bbox=(140, 100, 40, 40),
            area=1600,
            image_stamp=0,
        )


@contextmanager
def running(*agents: Agent, hub: LocalHub, tester: str = "sa") -> Iterator[LocalBus]:
    """Set the agents up on ``hub``, run each on a thread; a tester's bus with odom and joints.

    ``tester``: whom the tester's bus plays (each agent accepts its requests from their senders).
    """
    stop = threading.Event()
    for agent in agents:
        agent.setup(LocalBus(hub, "r", agent.name, now=agent.clock.now))
    threads = [threading.Thread(target=a.run, args=(stop,), daemon=True) for a in agents]
    for thread in threads:
        thread.start()
    bus = LocalBus(hub, "r", tester)
    bus.publish(bus.key("lmra", "odom"), OdometryReading(stamp=0, x=0.0, y=0.0, theta=0.0))
    bus.publish(bus.key("lara", "joints"), JointState(stamp=0, q=START_Q, v=[0.0] * 6))
    try:
        yield bus
    finally:
        stop.set()
        for thread in threads:
            thread.join(2.0)
        for agent in agents:
            agent.shutdown()


def grasp(tester: LocalBus, **fields: Any) -> Envelope:
    goal = GraspObject(object="cube", target=target(), size=(0.04, 0.04, 0.04), **fields)
    return tester.ask("hara", goal, timeout=patience(30.0))


def test_hara_looks_then_grasps_in_the_order_of_fig6():
    hub = LocalHub()
    lara, vsa = FakeLara("lara", "r"), FakeVsa("vsa", "r")
    hara = HARA("hara", "r", {"robot_config": str(ROBOT)})
    with running(hara, lara, vsa, hub=hub) as tester:
        reply = grasp(tester)
    assert isinstance(reply.content, ObjectGrasped), reply.content
    assert reply.content.object == "cube" and reply.content.correction == 0.0
    # pre-grasp (the look), then M5 (arm + gripper, either order), the approach line, M7, lift
    assert lara.log[0] == "MoveArm" and sorted(lara.log[1:3]) == ["MoveArm", "OpenGripper"]
    assert lara.log[3:] == ["MoveArm", "CloseGripper", "MoveArm"]
    assert all(move.trajectory for move in lara.moves)  # every MoveArm a timed trajectory
    assert len(vsa.asked) == 1 and vsa.asked[0].prior == pytest.approx(NEAR)


def test_hara_grasps_where_the_camera_saw_it():
    hub = LocalHub()
    lara, vsa = FakeLara("lara", "r"), FakeVsa("vsa", "r")
    vsa.offset = (0.02, -0.01, 0.0)
    hara = HARA("hara", "r", {"robot_config": str(ROBOT)})
    with running(hara, lara, vsa, hub=hub) as tester:
        reply = grasp(tester)
    assert isinstance(reply.content, ObjectGrasped)
    assert reply.content.correction == pytest.approx(math.hypot(0.02, 0.01))


def test_hara_fails_when_the_gripper_closes_on_nothing():
    hub = LocalHub()
    lara, vsa = FakeLara("lara", "r"), FakeVsa("vsa", "r")
    lara.held = None
    hara = HARA("hara", "r", {"robot_config": str(ROBOT)})
    with running(hara, lara, vsa, hub=hub) as tester:
        reply = grasp(tester)
    assert reply.performative == Performative.FAILURE
    assert "closed on nothing" in reply.content.reason  # type: ignore[attr-defined]


def test_hara_search_fails_if_the_camera_sees_nothing_but_a_known_target_goes_on():
    hub = LocalHub()
    lara, vsa = FakeLara("lara", "r"), FakeVsa("vsa", "r")
    vsa.offset = None
    hara = HARA("hara", "r", {"robot_config": str(ROBOT)})
    with running(hara, lara, vsa, hub=hub) as tester:
        searched = grasp(tester, search=True)
        known = grasp(tester)
    assert searched.performative == Performative.FAILURE
    assert "did not find cube" in searched.content.reason  # type: ignore[attr-defined]
    assert isinstance(known.content, ObjectGrasped)  # the given target, without vision
    assert hara.supervision.counts["vision_misses"] == 1


def test_hara_refuses_a_correction_beyond_its_limit():
    hub = LocalHub()
    lara, vsa = FakeLara("lara", "r"), FakeVsa("vsa", "r")
    vsa.offset = (0.3, 0.0, 0.0)
    hara = HARA("hara", "r", {"robot_config": str(ROBOT)})
    with running(hara, lara, vsa, hub=hub) as tester:
        reply = grasp(tester)
    assert reply.performative == Performative.FAILURE
    assert "max_correction" in reply.content.reason  # type: ignore[attr-defined]


def test_hmra_has_no_new_position_for_a_target_out_of_reach():
    hub = LocalHub()
    hmra = HMRA("hmra", "r", {"robot_config": str(ROBOT)})
    with running(hmra, hub=hub, tester="hara") as tester:
        reply = tester.ask("hmra", MoveBase(target=target((2.0, 1.0, 2.5))), timeout=patience(30.0))
    assert reply.performative == Performative.FAILURE
    assert "no New Position" in reply.content.reason  # type: ignore[attr-defined]
    assert "vertical reach" in reply.content.reason  # type: ignore[attr-defined]


def test_sa_refuses_without_its_agents_and_for_an_unreachable_target():
    hub = LocalHub()
    sa = SA("sa", "r", {"robot_config": str(ROBOT), "watch": []})
    lonely = SA("lonely", "r", {"robot_config": str(ROBOT)})
    mission = GraspMission(object="cube", target=target((2.0, 1.0, 2.5)), size=(0.04,) * 3)
    with running(sa, lonely, hub=hub, tester="repl") as tester:
        alone = tester.ask("lonely", mission, timeout=patience(30.0))
        high = tester.ask("sa", mission, timeout=patience(30.0))
    assert alone.performative == Performative.REFUSE
    assert isinstance(alone.content, MissionImpossible)
    assert "agents not alive: hara, hmra, lara, lmra, vsa" in alone.content.reason
    assert high.performative == Performative.REFUSE and isinstance(high.content, MissionImpossible)
    assert (
        high.content.reason.startswith("Mission impossible")
        and "vertical reach" in high.content.reason
    )
