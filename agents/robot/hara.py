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

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from pydantic import Field

from agents.errors import AgentError, NoReply
from agents.runtime import Agent, Content, Envelope
from kinematics import IKResult, MobileManipulator, Pose2D
from kinematics.config import MobileManipulatorConfig, load_yaml

from .protocol import (
    AbortMission,
    ArmInPosition,
    CancelMove,
    CloseGripper,
    GraspObject,
    GripperClosed,
    GripperOpened,
    LocateObject,
    MoveArm,
    MoveBase,
    ObjectGrasped,
    ObjectLocated,
    OpenGripper,
    Pose3D,
    PositionReached,
)
from .robot_state import RobotState
from .settings import RobotSettings

T = TypeVar("T")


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
    accepts = {GraspObject: ("sa",), AbortMission: ("sa",)}

    class Settings(RobotSettings):
        """HARA's settings."""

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

    def on_setup(self) -> None:
        """Load the robot; follow odometry and joints; handlers."""
        config = load_yaml(self.config.robot_config, MobileManipulatorConfig)
        self.manipulator = MobileManipulator.from_schema(config)
        self.robot_state = RobotState(self)
        self.decision.on(GraspObject, self._grasp)
        self.decision.on(AbortMission, self._abort)
        self.watch_peers(self._lost, while_serving=True)
        self.activity = "idle"

    # -- the mission -----------------------------------------------------------------------

    def _grasp(self, request: Envelope, goal: GraspObject) -> None:
        if self.grasp is not None:
            self.action.fail(request, "busy with another grasp", "busy")
            return
        o = self.robot_state.odometry
        if o is None or self.robot_state.joints is None:
            self.action.fail(request, "no odometry or joint state yet", "not_ready")
            return
        self.grasp = _Grasp(request, goal.target.matrix(), goal)
        self._plan(Pose2D(o.x, o.y, o.theta))

    def pregrasp(self, target: np.ndarray) -> np.ndarray:
        """The target backed off by ``approach`` along its approach (z) axis (4, 4)."""
        out = target.copy()
        out[:3, 3] -= self.config.approach * target[:3, 2]
        return out

    def _q(self) -> np.ndarray:
        joints = self.robot_state.joints
        assert joints is not None
        return np.array(joints.q)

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
            PositionReached,
            self.config.base_timeout,
            on_reply=self._guarded(g, lambda at: self._plan(Pose2D(at.x, at.y, at.theta))),
            on_failure=self._guarded(g, self._failed),
            conversation_id=g.request.conversation_id,
        )

    def _look(self, pose: Pose2D, q_pre: np.ndarray) -> None:
        """Camera to the pre-grasp pose, then ask the VSA where the object is."""
        g = self.grasp
        assert g is not None
        self.activity = "pre-grasp"
        look = g.request.conversation_id + ".look"  # not an arrow of Fig. 6: its own dialogue

        def at_pregrasp(_arm: ArmInPosition) -> None:
            self.activity = "locating"
            x, y, z = (float(v) for v in g.target[:3, 3])
            self.action.ask(
                "vsa",
                LocateObject(
                    object=g.goal.object,
                    prior=(x, y, z),
                    size=g.goal.size,
                    object_quaternion=g.goal.object_quaternion,
                ),
                ObjectLocated,
                self.config.vision_timeout,
                on_reply=self._guarded(g, lambda found: self._located(pose, found)),
                on_failure=self._guarded(g, lambda error: self._not_located(pose, error)),
                conversation_id=look,
            )

        self.action.ask(
            "lara",
            MoveArm(q=q_pre.tolist()),
            ArmInPosition,
            self.config.arm_timeout,
            on_reply=self._guarded(g, at_pregrasp),
            on_failure=self._guarded(g, self._failed),
            conversation_id=look,
        )

    def _not_located(self, pose: Pose2D, error: AgentError) -> None:
        """The camera did not find it: a search fails; otherwise grasp at the given target.

        A VSA that does not answer at all fails the grasp.
        """
        g = self.grasp
        assert g is not None
        if isinstance(error, NoReply):
            self._fail(str(error))
            return
        if g.goal.search:
            self._fail(f"the camera did not find {g.goal.object}: {error}")
            return
        self.supervision.count("vision_misses")
        g.located = True
        self._plan(pose)

    def _located(self, pose: Pose2D, found: ObjectLocated) -> None:
        g = self.grasp
        assert g is not None
        position = np.array(found.position)
        g.correction = float(np.linalg.norm(position - g.target[:3, 3]))
        if g.correction > self.config.max_correction:
            self._fail(
                f"vision puts {g.goal.object} {g.correction:.3f} m from the target "
                f"(more than max_correction {self.config.max_correction} m)"
            )
            return
        g.target[:3, 3] = position
        g.located = True
        self._plan(pose)

    def _close_in(self, pose: Pose2D, q: np.ndarray) -> None:
        """M5: the arm to the grasp and the gripper open; then M7 when both are done (M6)."""
        g = self.grasp
        assert g is not None
        g.q, g.waiting = q, {"ArmInPosition", "GripperOpened"}
        self.activity = "moving the arm"

        def done(reply: Content) -> None:
            g.waiting.discard(reply.kind)
            if not g.waiting:
                self._close(pose)

        for content, expect in (
            (MoveArm(q=q.tolist()), ArmInPosition),
            (OpenGripper(), GripperOpened),
        ):
            self.action.ask(
                "lara",
                content,
                expect,
                self.config.arm_timeout,
                on_reply=self._guarded(g, done),
                on_failure=self._guarded(g, self._failed),
                conversation_id=g.request.conversation_id,
            )

    def _close(self, pose: Pose2D) -> None:
        g = self.grasp
        assert g is not None
        self.activity = "closing the gripper"

        def closed(content: GripperClosed) -> None:
            if content.held is None or (g.goal.object and content.held != g.goal.object):
                self._fail(f"the gripper closed on {content.held or 'nothing'}")
                return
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
            GripperClosed,
            self.config.arm_timeout,
            on_reply=self._guarded(g, closed),
            on_failure=self._guarded(g, self._failed),
            conversation_id=g.request.conversation_id,
        )

    # -- failures and aborts ---------------------------------------------------------------

    def _guarded(self, g: _Grasp, callback: Callable[[T], None]) -> Callable[[T], None]:
        """``callback`` only while ``g`` is still the grasp being served (late replies drop)."""

        def run(arg: T) -> None:
            if self.grasp is g:
                callback(arg)
            else:
                self.supervision.count("late_replies")

        return run

    def _failed(self, error: AgentError) -> None:
        """A peer did not do what was asked (its answer, or its silence, says why)."""
        self._fail(str(error))

    def _fail(self, reason: str, error: str = "grasp_failed") -> None:
        g, self.grasp = self.grasp, None
        self.activity = "idle"
        if g is not None:
            self.supervision.count("failures")
            self.action.fail(g.request, reason, error)

    def _hold(self) -> None:
        """Bring the arm to rest where it is and stop the base."""
        if (joints := self.robot_state.joints) is not None:
            self.action.ask("lara", MoveArm(q=joints.q, tolerance=0.05), ArmInPosition, 5.0)
        self.bus.tell("hmra", CancelMove())

    def _abort(self, _request: Envelope, abort: AbortMission) -> None:
        if self.grasp is not None:
            self._hold()
            self._fail(f"aborted: {abort.reason}", "aborted")

    def _lost(self, name: str, reason: str) -> None:
        if self.grasp is not None and name in ("sa", "hmra", "lara", "lmra", "vsa"):
            self.supervision.count("peer_lost_stops")
            self._hold()
            self._fail(f"{name} lost ({reason})", "aborted")
