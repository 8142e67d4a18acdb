"""HARA, the High Manipulator Robot Agent: workspace test, IK, vision correction, gripper.

On :class:`GraspObject` (M1) it tests whether the target is in the arm's current workspace
(IK from the base's odometry pose, target and pre-grasp); if not it asks HMRA to move the base
(:class:`MoveBase`, M2) and waits for :class:`PositionReached` (M4). It then brings the camera
to the pre-grasp pose (the target backed off along its approach axis), asks the VSA to locate
the object and corrects the target, solves IK and sends :class:`MoveArm` + :class:`OpenGripper`
(M5), waits for :class:`ArmInPosition` + :class:`GripperOpened` (M6), sends
:class:`CloseGripper` (M7), and on :class:`GripperClosed` (M8) holding the object answers
:class:`ObjectGrasped` (M9). Anything that fails ends the request with ``failure`` and the
reason; :class:`AbortMission` or a lost peer stops the arm and the base.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from agents.runtime.agent import Agent
from agents.runtime.envelope import Content, Envelope, Failure, Performative
from kinematics import IKResult, MobileManipulator, Pose2D
from kinematics.config import MobileManipulatorConfig, load_yaml

from .protocol import (
    AbortMission,
    GraspObject,
    LocateObject,
    MoveBase,
    ObjectGrasped,
    ObjectLocated,
    Pose3D,
)
from .streams import (
    ArmInPosition,
    CancelMove,
    CloseGripper,
    GripperClosed,
    JointState,
    MoveArm,
    OdometryReading,
    OpenGripper,
    PositionReached,
)


@dataclass
class _Grasp:
    """One GraspObject being served."""

    request: Envelope
    target: np.ndarray  # worldMee (4, 4) wanted at the grasp
    goal: GraspObject
    base_moves: int = 0
    located: bool = False
    correction: float = 0.0  # [m]
    waiting: set[str] = field(default_factory=set)  # replies of M6 still due
    q: np.ndarray | None = None  # the grasp's joints


class HARA(Agent):
    """The high manipulator agent.

    Settings: ``robot_config``; ``approach`` [m] (0.10) pre-grasp back-off; ``vision`` (True):
    locate the object with the VSA before grasping; ``max_correction`` [m] (0.15) the most
    vision may move the target; ``base_moves`` (2) MoveBase requests per grasp; timeouts [s]
    on the robot's clock.
    """

    kind = "hara"

    class Settings(Agent.Settings):
        """HARA's settings."""

        robot_config: Path
        approach: float = Field(default=0.10, ge=0, description="[m] pre-grasp back-off")
        vision: bool = True
        max_correction: float = Field(default=0.15, gt=0, description="[m]")
        base_moves: int = Field(default=2, ge=0)
        base_timeout: float = Field(default=300.0, gt=0, description="[s]")
        arm_timeout: float = Field(default=60.0, gt=0, description="[s]")
        vision_timeout: float = Field(default=10.0, gt=0, description="[s]")

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.grasp: _Grasp | None = None
        self.odometry: OdometryReading | None = None
        self.joints: JointState | None = None

    def on_setup(self) -> None:
        """Load the robot; follow odometry and joints; handlers."""
        config = load_yaml(self.config.robot_config, MobileManipulatorConfig)
        self.manipulator = MobileManipulator.from_schema(config)
        self.perception.follow(self.bus.key("lmra", "odom"), OdometryReading, self._odom)
        self.perception.follow(self.bus.key("lara", "joints"), JointState, self._joints)
        self.decision.on(GraspObject, self._grasp)
        self.decision.on(AbortMission, self._abort)
        self.watch_peers(self._lost)
        self.activity = "idle"

    def _odom(self, _key: str, reading: OdometryReading) -> None:
        self.odometry = reading

    def _joints(self, _key: str, reading: JointState) -> None:
        self.joints = reading

    # -- the mission -----------------------------------------------------------------------

    def _grasp(self, request: Envelope) -> Content | None:
        goal: GraspObject = request.content  # type: ignore[assignment]
        if self.grasp is not None:
            self._reply_failure(request, "busy with another grasp", "busy")
            return None
        if self.odometry is None or self.joints is None:
            self._reply_failure(request, "no odometry or joint state yet", "not_ready")
            return None
        self.grasp = _Grasp(request, goal.target.matrix(), goal)
        o = self.odometry
        self._plan(Pose2D(o.x, o.y, o.theta))
        return None

    def pregrasp(self, target: np.ndarray) -> np.ndarray:
        """The target backed off by ``approach`` along its approach (z) axis (4, 4)."""
        out = target.copy()
        out[:3, 3] -= self.config.approach * target[:3, 2]
        return out

    def _q(self) -> np.ndarray:
        assert self.joints is not None
        return np.array(self.joints.q)

    def _plan(self, pose: Pose2D) -> None:
        """Workspace test from ``pose`` (on the worker thread), then :meth:`_planned`."""
        g = self.grasp
        assert g is not None
        self.activity = "workspace test"
        look = self.config.vision and not g.located
        target, q = g.target.copy(), self._q()

        def test() -> tuple[IKResult, IKResult | None]:
            reach = self.manipulator.reachable(target, pose, q)
            if not (reach.success and look):
                return reach, None
            return reach, self.manipulator.reachable(self.pregrasp(target), pose, reach.q)

        self.background(
            test,
            self._guarded(g, lambda results: self._planned(pose, *results)),
            self._guarded(g, lambda exc: self._fail(f"workspace test failed: {exc!r}")),
        )

    def _planned(self, pose: Pose2D, reach: IKResult, pre: IKResult | None) -> None:
        """Look and grasp from here, or ask HMRA for a new base pose."""
        g = self.grasp
        assert g is not None
        look = self.config.vision and not g.located
        if reach.success and not look:
            self._close_in(pose, reach.q)
            return
        if reach.success and pre is not None and pre.success:
            self._look(pose, pre.q)
            return
        if g.base_moves >= self.config.base_moves:
            self._fail(f"the target is out of the arm's workspace after {g.base_moves} base moves")
            return
        g.base_moves += 1
        self.activity = "moving the base"
        self.action.ask(
            "hmra",
            MoveBase(
                target=Pose3D.from_matrix(g.target),
                approach=self.config.approach if self.config.vision else 0.0,
            ),
            self.config.base_timeout,
            on_reply=self._guarded(g, self._base_moved),
            on_failure=self._guarded(g, lambda exc: self._fail(f"hmra did not answer: {exc}")),
            conversation_id=g.request.conversation_id,
        )

    def _base_moved(self, reply: Envelope) -> None:
        content = reply.content
        if not isinstance(content, PositionReached):
            self._fail(f"hmra: {getattr(content, 'reason', content.kind)}")
            return
        self._plan(Pose2D(content.x, content.y, content.theta))

    def _look(self, pose: Pose2D, q_pre: np.ndarray) -> None:
        """Camera to the pre-grasp pose, then ask the VSA where the object is."""
        g = self.grasp
        assert g is not None
        self.activity = "pre-grasp"
        look = g.request.conversation_id + ".look"  # not an arrow of Fig. 6: its own dialogue

        def at_pregrasp(reply: Envelope) -> None:
            if not isinstance(reply.content, ArmInPosition):
                self._fail(f"lara: {getattr(reply.content, 'reason', reply.content.kind)}")
                return
            self.activity = "locating"
            self.action.ask(
                "vsa",
                LocateObject(
                    object=g.goal.object,
                    prior=tuple(float(v) for v in g.target[:3, 3]),  # type: ignore[arg-type]
                    size=g.goal.size,
                    object_quaternion=g.goal.object_quaternion,
                ),
                self.config.vision_timeout,
                on_reply=self._guarded(g, lambda r: self._located(pose, r)),
                on_failure=self._guarded(g, lambda exc: self._fail(f"vsa did not answer: {exc}")),
                conversation_id=look,
            )

        self.action.ask(
            "lara",
            MoveArm(q=q_pre.tolist()),
            self.config.arm_timeout,
            on_reply=self._guarded(g, at_pregrasp),
            on_failure=self._guarded(g, lambda exc: self._fail(f"lara did not answer: {exc}")),
            conversation_id=look,
        )

    def _located(self, pose: Pose2D, reply: Envelope) -> None:
        g = self.grasp
        assert g is not None
        content = reply.content
        if not isinstance(content, ObjectLocated):
            reason = getattr(content, "reason", content.kind)
            if g.goal.search:
                self._fail(f"the camera did not find {g.goal.object}: {reason}")
                return
            self.supervision.count("vision_misses")  # grasp at the given target
            g.located = True
            self._plan(pose)
            return
        found = np.array(content.position)
        g.correction = float(np.linalg.norm(found - g.target[:3, 3]))
        if g.correction > self.config.max_correction:
            self._fail(
                f"vision puts {g.goal.object} {g.correction:.3f} m from the target "
                f"(more than max_correction {self.config.max_correction} m)"
            )
            return
        g.target[:3, 3] = found
        g.located = True
        self._plan(pose)

    def _close_in(self, pose: Pose2D, q: np.ndarray) -> None:
        """M5: the arm to the grasp and the gripper open; then M7 when both are done (M6)."""
        g = self.grasp
        assert g is not None
        g.q, g.waiting = q, {"ArmInPosition", "GripperOpened"}
        self.activity = "moving the arm"

        def done(reply: Envelope) -> None:
            kind = reply.content.kind
            if kind not in g.waiting:
                self._fail(f"lara: {getattr(reply.content, 'reason', kind)}")
                return
            g.waiting.discard(kind)
            if not g.waiting:
                self._close(pose)

        for content in (MoveArm(q=q.tolist()), OpenGripper()):
            self.action.ask(
                "lara",
                content,
                self.config.arm_timeout,
                on_reply=self._guarded(g, done),
                on_failure=self._guarded(g, lambda exc: self._fail(f"lara did not answer: {exc}")),
                conversation_id=g.request.conversation_id,
            )

    def _close(self, pose: Pose2D) -> None:
        g = self.grasp
        assert g is not None
        self.activity = "closing the gripper"

        def closed(reply: Envelope) -> None:
            content = reply.content
            if not isinstance(content, GripperClosed):
                self._fail(f"lara: {getattr(content, 'reason', content.kind)}")
            elif content.held is None or (g.goal.object and content.held != g.goal.object):
                self._fail(f"the gripper closed on {content.held or 'nothing'}")
            else:
                assert g.q is not None
                self.grasp = None
                self.activity = "idle"
                self.action.reply(
                    g.request,
                    ObjectGrasped(
                        object=content.held,
                        base=(pose.x, pose.y, pose.theta),
                        q=g.q.tolist(),
                        correction=g.correction,
                    ),
                )

        self.action.ask(
            "lara",
            CloseGripper(),
            self.config.arm_timeout,
            on_reply=self._guarded(g, closed),
            on_failure=self._guarded(g, lambda exc: self._fail(f"lara did not answer: {exc}")),
            conversation_id=g.request.conversation_id,
        )

    # -- failures and aborts ---------------------------------------------------------------

    def _guarded(self, g: _Grasp, callback: Any) -> Any:
        """``callback`` only while ``g`` is still the grasp being served (late replies drop)."""

        def run(arg: Any) -> None:
            if self.grasp is g:
                callback(arg)
            else:
                self.supervision.count("late_replies")

        return run

    def _reply_failure(self, request: Envelope, reason: str, error: str) -> None:
        self.action.reply(request, Failure(reason=reason, error=error), Performative.FAILURE)

    def _fail(self, reason: str, error: str = "grasp_failed") -> None:
        g, self.grasp = self.grasp, None
        self.activity = "idle"
        if g is not None:
            self.supervision.count("failures")
            self._reply_failure(g.request, reason, error)

    def _hold(self) -> None:
        """Bring the arm to rest where it is and stop the base."""
        if self.joints is not None:
            self.action.ask("lara", MoveArm(q=self.joints.q, tolerance=0.05), 5.0)
        self.bus.tell("hmra", CancelMove())

    def _abort(self, request: Envelope) -> Content | None:
        if self.grasp is not None:
            self._hold()
            self._fail(f"aborted: {request.content.reason}", "aborted")  # type: ignore[attr-defined]
        return None

    def _lost(self, name: str, reason: str) -> None:
        if self.grasp is not None and name in ("sa", "hmra", "lara", "lmra", "vsa"):
            self.supervision.count("peer_lost_stops")
            self._hold()
            self._fail(f"{name} lost ({reason})", "aborted")
