"""LARA, the Low Manipulator Robot Agent: joints within limits, the gripper, the SEA encoders.

Requests: :class:`MoveArm` (answered :class:`ArmInPosition`, or ``failure`` naming the joint
out of limits), :class:`OpenGripper`, :class:`CloseGripper` (answered when the fingers stop).
Streams out on ``mm/<robot>/lara/``: ``joints`` (:class:`JointState`), and on the SEA-delta
AMR ``sea`` (:class:`SEAReading`: both encoders, the displacement and the spring force from
:class:`~kinematics.DeltaKinematics`). The HRI loop of the collaborative mode lives here too
(:class:`~agents.hri_loop.HRILoop`, on its own thread at the configured rate).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from agents.runtime.agent import Agent
from agents.runtime.envelope import Content, Envelope, Failure, Performative, Status
from kinematics import DeltaKinematics, JointLimitError, MDHArm, UnreachableError
from kinematics.config import ANGLE_SCALE, HRIConfig, SEADeltaAMRConfig, load_robot

from .bus_drivers import BusArmDriver, BusGripperDriver, BusSEADriver
from .hri_loop import HRILoop
from .streams import (
    ArmInPosition,
    CloseGripper,
    GripperClosed,
    GripperOpened,
    JointState,
    MoveArm,
    OpenGripper,
    SEAReading,
)


class LARA(Agent):
    """The low manipulator agent.

    Settings: ``robot_config`` (path); ``driver`` (the robot's stream prefix, ``sim``);
    ``rate`` [Hz] (50) of the joint watch and stream; ``sea_rate`` [Hz] (100); ``hri``
    (overrides of the robot file's ``hri`` section); ``collaborate`` (True: run the HRI loop).
    """

    kind = "lara"

    class Settings(Agent.Settings):
        """LARA's settings."""

        robot_config: Path
        driver: str = Field(default="sim", description="the robot process whose streams it reads")
        rate: float = Field(default=50.0, gt=0, description="[Hz] joint watch and stream")
        sea_rate: float = Field(default=100.0, gt=0, description="[Hz] SEA readings")
        hri: dict[str, Any] = Field(
            default_factory=dict, description="over the robot file's hri section (a mission's)"
        )
        collaborate: bool = Field(default=True, description="run the HRI loop (SEA robots)")

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.period = 1.0 / self.config.rate
        self.sea_period = 1.0 / self.config.sea_rate
        self.driver = self.config.driver
        self._arm_request: tuple[Envelope, np.ndarray, float] | None = None
        self._gripper_request: tuple[Envelope, str, int] | None = (
            None  # (request, action, since [ns])
        )
        self.hri: HRILoop | None = None

    def on_setup(self) -> None:
        """Load the robot; drivers; handlers; loops."""
        config = load_robot(self.config.robot_config)
        self.arm: MDHArm | None = None
        self.delta: DeltaKinematics | None = None
        if isinstance(config, SEADeltaAMRConfig):
            self.delta = DeltaKinematics.from_schema(config.delta, config.sea.stiffness)
            self.sea = BusSEADriver(self, self.driver)
            self.every(self.sea_period, self._publish_sea)
            if self.config.collaborate:
                hri = HRIConfig.model_validate({**config.hri.model_dump(), **self.config.hri})
                self.hri = HRILoop(
                    self,
                    self.delta,
                    hri,
                    config.sea.max_deflection * ANGLE_SCALE[config.sea.angle_unit],
                    self.driver,
                )
                self.hri.start()
        else:
            self.arm = MDHArm.from_schema(config)
            self.joints = BusArmDriver(self, self.driver)
            self.gripper = BusGripperDriver(self, self.driver)
            self.decision.on(MoveArm, self._move_arm)
            self.decision.on(OpenGripper, self._open)
            self.decision.on(CloseGripper, self._close)
            self.every(self.period, self._watch)

    # -- arm ----------------------------------------------------------------------------------

    def _move_arm(self, request: Envelope) -> Content | None:
        move: MoveArm = request.content  # type: ignore[assignment]
        assert self.arm is not None
        if len(move.q) != self.arm.nq:
            self._refuse(request, f"MoveArm needs {self.arm.nq} joint angles, got {len(move.q)}")
            return None
        try:
            q = self.arm.check_limits(np.array(move.q))
        except JointLimitError as exc:
            self._refuse(request, str(exc))
            return None
        if self._arm_request is not None:
            self.action.reply(
                self._arm_request[0],
                Failure(reason="replaced by a new MoveArm", error="cancelled"),
                Performative.FAILURE,
            )
        self.joints.command_positions(q)
        self._arm_request = (request, q, move.tolerance)
        return None

    def _open(self, request: Envelope) -> Content | None:
        self.gripper.command("open")
        self._gripper_request = (request, "open", self.clock.now())
        return None

    def _close(self, request: Envelope) -> Content | None:
        self.gripper.command("close")
        self._gripper_request = (request, "close", self.clock.now())
        return None

    def _watch(self) -> None:
        q = self.joints.positions()
        state = self.gripper.state()
        now = self.clock.now()
        if q is not None:
            v = self.joints.velocities()
            assert v is not None  # read together with q
            self.action.publish("joints", JointState(stamp=now, q=q.tolist(), v=v.tolist()))
            if self._arm_request is not None:
                request, target, tolerance = self._arm_request
                error = float(np.abs(q - target).max())
                if error <= tolerance:
                    self._arm_request = None
                    self.action.reply(request, ArmInPosition(q=q.tolist(), error=error))
        if state is not None and self._gripper_request is not None:
            opening, moving, held, opening_commanded = state
            request, action, _since = self._gripper_request
            if not moving and opening_commanded == (action == "open"):  # it took our command
                if action == "open" and opening > 0:
                    self._gripper_request = None
                    self.action.reply(request, GripperOpened(opening=opening))
                elif action == "close":
                    self._gripper_request = None
                    self.action.reply(request, GripperClosed(opening=opening, held=held))

    def _refuse(self, request: Envelope, reason: str) -> None:
        self.supervision.count("refused_targets")
        self.action.reply(request, Failure(reason=reason, error="refused"), Performative.FAILURE)

    def on_shutdown(self) -> None:
        """Stop the HRI loop."""
        if self.hri is not None:
            self.hri.stop()

    def status(self) -> Status:
        """The counters, with the HRI loop's lateness and stops."""
        status = super().status()
        if self.hri is None:
            return status
        loop = self.hri.loop
        extra = {
            "hri_late_p50_us": loop.percentile(50),
            "hri_late_p99_us": loop.percentile(99),
            "hri_steps": self.hri.steps,
            "hri_overruns": loop.overruns,
            "hri_errors": loop.errors,
            "hri_heading_waits_out": self.hri.heading_waits_out,
            "hri_stops": self.hri.controller.stops,
            "hri_realtime": int(loop.realtime),
        }
        return status.model_copy(update={"counters": {**status.counters, **extra}})

    # -- SEA ----------------------------------------------------------------------------------

    def _publish_sea(self) -> None:
        if self.hri is not None:  # the HRI loop has the kinematics of its newest sample
            if self.hri.last is not None:
                self.action.publish("sea", self.hri.last)
            return
        reading = self.sea.angles()
        if reading is None or self.delta is None:
            return
        yoke, proximal, stamp = reading
        try:
            displacement = self.delta.displacement(yoke, proximal)
            force = self.delta.sea_force(yoke, proximal)
        except UnreachableError:
            self.supervision.count("sea_unreachable")
            return
        self.action.publish(
            "sea",
            SEAReading(
                stamp=stamp,
                yoke=yoke.tolist(),
                proximal=proximal.tolist(),
                displacement=(
                    float(displacement[0]),
                    float(displacement[1]),
                    float(displacement[2]),
                ),
                force=(float(force[0]), float(force[1]), float(force[2])),
            ),
        )
