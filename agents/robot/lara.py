"""LARA, the Low Manipulator Robot Agent: joints within limits, the gripper, the SEA encoders.

Requests: :class:`MoveArm` (answered :class:`ArmInPosition`, or ``failure`` naming the joint
out of limits), :class:`OpenGripper`, :class:`CloseGripper` (answered when the fingers stop).
Streams out on ``mm/<robot>/lara/``: ``joints`` (:class:`JointState`), and on the SEA-delta
AMR ``sea`` (:class:`SEAReading`: both encoders, the displacement and the spring force from
:class:`~kinematics.DeltaKinematics`). The HRI loop of the collaborative mode lives here too
(:class:`~agents.robot.hri_loop.HRILoop`, on its own thread at the configured rate).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from pydantic import Field

from agents.control.arm_planner import ArmTrajectory
from agents.errors import InvalidValueError
from agents.runtime import OPERATORS, Agent, Envelope, Status
from kinematics import DeltaKinematics, JointLimitError, MDHArm, UnreachableError
from kinematics.config import ANGLE_SCALE, HRIConfig, SEADeltaAMRConfig, load_robot

from .bus_drivers import BusArmDriver, BusGripperDriver, BusSEADriver
from .drivers import GripperAction
from .hri_loop import HRILoop
from .protocol import (
    ArmInPosition,
    CloseGripper,
    GripperClosed,
    GripperOpened,
    MoveArm,
    OpenGripper,
    ProtectiveStop,
)
from .settings import RobotSettings
from .streams import JointState, SEAReading, vector3

IDLE_PERIOD = 0.2  # [s] of the joint watch while no move or grip is asked and the arm rests


@dataclass
class _ArmMove:
    """A MoveArm being served."""

    request: Envelope
    target: np.ndarray  # (n,) [rad]
    tolerance: float  # [rad] per joint
    trajectory: ArmTrajectory | None = None
    start: int = 0  # [ns] on the agent's clock, of the trajectory
    tracking: float = 0.0  # [rad] the largest joint error along it so far


class _GripperMove(NamedTuple):
    """An OpenGripper or CloseGripper being served."""

    request: Envelope
    action: GripperAction
    since: int  # [ns] on the agent's clock


class LARA(Agent):
    """The low manipulator agent.

    Settings: ``robot_config`` (path); ``driver`` (the robot's stream prefix, ``sim``);
    ``rate`` [Hz] (50) of the joint watch and stream; ``sea_rate`` [Hz] (100); ``hri``
    (overrides of the robot file's ``hri`` section); ``collaborate`` (True: run the HRI loop).
    """

    kind = "lara"
    accepts = {
        MoveArm: ("hara", OPERATORS),
        OpenGripper: ("hara", OPERATORS),
        CloseGripper: ("hara", OPERATORS),
        ProtectiveStop: ("sa", OPERATORS),
    }

    class Settings(RobotSettings):
        """LARA's settings."""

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
        self._arm_request: _ArmMove | None = None
        self._gripper_request: _GripperMove | None = None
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
                    config.delta.neutral * ANGLE_SCALE[config.delta.angle_unit],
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
            self._watcher = self.every(self.period, self._watch)
        self.decision.on(ProtectiveStop, self._protective_stop)

    # -- arm ----------------------------------------------------------------------------------

    def _move_arm(self, request: Envelope, move: MoveArm) -> None:
        assert self.arm is not None
        if len(move.q) != self.arm.nq:
            self._refuse(request, f"MoveArm needs {self.arm.nq} joint angles, got {len(move.q)}")
            return
        try:
            q = self.arm.check_limits(np.array(move.q))
        except JointLimitError as exc:
            self._refuse(request, str(exc))
            return
        trajectory = None
        if move.trajectory:
            try:
                trajectory = self._trajectory(move, q)
            except (JointLimitError, InvalidValueError) as exc:
                self._refuse(request, str(exc))
                return
        if self._arm_request is not None:
            self.action.fail(self._arm_request.request, "replaced by a new MoveArm", "cancelled")
        self._arm_request = _ArmMove(request, q, move.tolerance, trajectory, self.clock.now())
        if trajectory is None:
            self.joints.command_positions(q)
        else:
            self.joints.follow(trajectory.t, trajectory.q)
            self.supervision.count("trajectories")
        self.set_period(self._watcher, self.period)

    START_TOLERANCE = 0.05  # [rad] a trajectory starts this near the arm's joints, or is refused
    SPEED_TOLERANCE = 1.05  # of the joint speed limits, between two waypoints

    def _trajectory(self, move: MoveArm, q: np.ndarray) -> ArmTrajectory:
        """The MoveArm's waypoints, checked: limits, speeds, times, its start and its end."""
        assert self.arm is not None
        points = move.trajectory
        if any(len(p.q) != self.arm.nq for p in points):
            raise InvalidValueError(f"every waypoint needs {self.arm.nq} joint angles")
        times = np.array([p.t for p in points])
        path = np.array([p.q for p in points])
        for row in path:
            self.arm.check_limits(row)
        if times[0] != 0.0 or (np.diff(times) <= 0).any():
            raise InvalidValueError("waypoint times must start at 0 and increase")
        if np.abs(path[-1] - q).max() > 1e-9:
            raise InvalidValueError("the trajectory must end at q")
        speeds = np.abs(np.diff(path, axis=0)) / np.diff(times)[:, None]
        over = speeds / self.arm.max_velocity
        if len(over) and over.max() > self.SPEED_TOLERANCE:
            k, joint = np.unravel_index(int(over.argmax()), over.shape)
            raise InvalidValueError(
                f"joint {self.arm.joint_names[joint]} would move at {speeds[k, joint]:.3f} rad/s "
                f"after {times[k]:.2f} s (limit {self.arm.max_velocity[joint]:.3f})"
            )
        now = self.joints.positions()
        if now is not None and np.abs(path[0] - now).max() > self.START_TOLERANCE:
            raise InvalidValueError(
                f"the trajectory starts {np.abs(path[0] - now).max():.3f} rad from the arm "
                f"(at most {self.START_TOLERANCE})"
            )
        return ArmTrajectory(times, path)

    def _protective_stop(self, request: Envelope, stop: ProtectiveStop) -> ProtectiveStop:
        """Hold the arm where it is now; the arm's and the gripper's requests fail."""
        reason = f"protective stop: {stop.reason or 'requested by ' + request.sender}"
        if self.arm is not None:
            q = self.joints.positions()
            if q is not None and self._arm_request is not None:
                self.joints.command_positions(q)
                self.supervision.count("protective_holds")
        for move in (self._arm_request, self._gripper_request):
            if move is not None:
                self.action.fail(move.request, reason, "stopped")
        self._arm_request = self._gripper_request = None
        return stop

    def _open(self, request: Envelope, _command: OpenGripper) -> None:
        self._grip(request, "open")

    def _close(self, request: Envelope, _command: CloseGripper) -> None:
        self._grip(request, "close")

    def _grip(self, request: Envelope, action: GripperAction) -> None:
        self.gripper.command(action)
        self._gripper_request = _GripperMove(request, action, self.clock.now())
        self.set_period(self._watcher, self.period)

    def _watch(self) -> None:
        """Publish the joints; answer a move or a grip once done; slow down while idle."""
        q = self.joints.positions()
        state = self.gripper.state()
        now = self.clock.now()
        v = None
        if q is not None:
            v = self.joints.velocities()
            assert v is not None  # read together with q
            joints = JointState(stamp=now, q=q.tolist(), v=v.tolist())
            self.action.publish_changed("joints", joints)  # a still arm: once a second
            if (move := self._arm_request) is not None:
                error = float(np.abs(q - move.target).max())
                done = True
                if move.trajectory is not None:
                    stamp = self.joints.stamp()
                    along = ((stamp if stamp is not None else now) - move.start) * 1e-9
                    if along >= 0:
                        lag = float(np.abs(q - move.trajectory.at(along)).max())
                        move.tracking = max(move.tracking, lag)
                    done = (now - move.start) * 1e-9 >= move.trajectory.duration
                if done and error <= move.tolerance:
                    self._arm_request = None
                    self.action.reply(
                        move.request,
                        ArmInPosition(q=q.tolist(), error=error, tracking_error=move.tracking),
                    )
        if state is not None and (grip := self._gripper_request) is not None:
            opening = grip.action == "open"
            if not state.moving and state.opening_commanded == opening:  # it took our command
                if opening and state.opening > 0:
                    self._gripper_request = None
                    self.action.reply(grip.request, GripperOpened(opening=state.opening))
                elif not opening:
                    self._gripper_request = None
                    self.action.reply(
                        grip.request, GripperClosed(opening=state.opening, held=state.held)
                    )
        moving = (v is not None and v.any()) if q is not None else False
        busy = moving or self._arm_request is not None or self._gripper_request is not None
        idle = self.lengthened_to_wall(IDLE_PERIOD)
        self.set_period(self._watcher, self.period if busy else max(self.period, idle))

    def _refuse(self, request: Envelope, reason: str) -> None:
        self.supervision.count("refused_targets")
        self.action.fail(request, reason, "refused")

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
            "hri_samples_skipped": self.hri.samples_skipped,
            "hri_stops": self.hri.controller.stops,
            "hri_realtime": int(loop.realtime),
            "hri_tared": int(self.hri.tare.done),  # the handle's rest reading is subtracted
            "hri_tare_mN": round(float(np.linalg.norm(self.hri.tare.force)) * 1e3)
            if self.hri.tare.force is not None
            else 0,
            "hri_tares_refused": self.hri.tare.refused,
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
                displacement=vector3(displacement),
                force=vector3(force),
            ),
        )
