"""LMRA, the Low Mobile Robot Agent: wheels, odometry, obstacle avoidance, command watchdog.

It reads the base through its encoders and range sensors (streams of the robot's driver, the
virtual robot by default: ``mm/<robot>/sim/*``) and commands wheel rates on
``mm/<robot>/lmra/wheel_cmd``. Requests: :class:`MoveTo` (answered :class:`PositionReached`
or ``failure`` with a reason), :class:`CancelMove`. Streams in: :class:`VelocityCommand` on
``mm/<robot>/*/cmd_vel`` (velocity mode). Streams out: :class:`OdometryReading` on
``mm/<robot>/lmra/odom``, :class:`ObstaclePoints` (what the range sensors see) on
``mm/<robot>/lmra/obstacles``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from agents.control.limits import TwistLimiter
from agents.control.navigation import DynamicWindow, Navigator, WindowLimits, points_from_ranges
from agents.runtime.agent import Agent
from agents.runtime.envelope import Content, Envelope, Failure, Performative
from agents.virtual.raycast import sensor_rings
from kinematics import Odometry, Pose2D, drive_from_config
from kinematics.config import load_robot

from .bus_drivers import BusBaseDriver, BusRangeDriver
from .protocol import ObstaclePoints
from .streams import (
    CancelMove,
    MoveTo,
    OdometryReading,
    PositionReached,
    VelocityCommand,
)


class LMRA(Agent):
    """The low mobile agent.

    Settings: ``robot_config`` (path); ``watchdog`` [s] (0.2); ``control_rate`` [Hz] (20);
    ``odom_rate`` [Hz] (50); ``max_speed`` [m/s] (0.5); ``max_turn`` [rad/s] (1.0);
    ``max_acceleration`` [m/s^2] (0.5); ``driver`` (the stream prefix of the base, ``sim``).
    """

    kind = "lmra"

    class Settings(Agent.Settings):
        """LMRA's settings."""

        robot_config: Path
        watchdog: float = Field(
            default=0.2, gt=0, description="[s] without a fresh velocity command"
        )
        control_rate: float = Field(default=20.0, gt=0, description="[Hz]")
        odom_rate: float = Field(default=50.0, gt=0, description="[Hz]")
        max_speed: float = Field(default=0.5, gt=0, description="[m/s]")
        max_turn: float = Field(default=1.0, gt=0, description="[rad/s]")
        max_acceleration: float = Field(default=0.5, gt=0, description="[m/s^2]")
        max_angular_acceleration: float = Field(default=2.0, gt=0, description="[rad/s^2]")
        driver: str = Field(default="sim", description="the robot process whose streams it reads")
        obstacle_rate: float = Field(default=5.0, gt=0, description="[Hz] obstacle points out")
        start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m, m, rad] odometry's first pose

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        c = self.config
        self.watchdog = int(c.watchdog * 1e9)
        self.control_period = 1.0 / c.control_rate
        self.odom_period = 1.0 / c.odom_rate
        self.limiter = TwistLimiter(
            c.max_speed, c.max_turn, c.max_acceleration, c.max_angular_acceleration
        )
        self.driver = c.driver
        self.goal_request: Envelope | None = None
        self.twist = np.zeros(3)

    def on_setup(self) -> None:
        """Load the base's geometry; subscribe; register handlers and loops."""
        c = self.config
        base = load_robot(self.config.robot_config).base
        self.drive = drive_from_config(base)
        self.odometry = Odometry(self.drive, Pose2D(*c.start), counts_per_rev=base.encoder_counts)
        fp = base.footprint_m()
        radius = max(math.hypot(x, y) for x in fp[0] for y in fp[1])
        self.ultrasonic_ring, self.laser_ring = sensor_rings(fp)
        limits = WindowLimits(
            self.limiter.max_speed,
            0.1,
            self.limiter.max_turn,
            self.limiter.max_acceleration,
            self.limiter.max_angular_acceleration,
        )
        self.navigator = Navigator(
            DynamicWindow(limits, radius=radius + 0.02, period=self.control_period), footprint=fp
        )
        bus = self.bus
        self.base = BusBaseDriver(self, self.driver)
        self.ranges = BusRangeDriver(self, self.driver)
        self._cmd_vel = bus.latest(bus.key("*", "cmd_vel"), VelocityCommand)
        self._counts: np.ndarray | None = None
        self.decision.on(MoveTo, self._move_to)
        self.decision.on(CancelMove, self._cancel)
        self.every(self.odom_period, self._odometry)
        self.every(1.0 / c.obstacle_rate, self._publish_obstacles)
        self.every(self.control_period, self._control)

    # -- perception ------------------------------------------------------------------------

    def _odometry(self) -> None:
        counts = self.base.encoder_counts()
        if counts is not None:
            if self._counts is not None:
                self.odometry.update_counts(counts - self._counts)
            self._counts = counts
        pose = self.odometry.pose
        vx, vy, wz = self.twist.tolist()
        self.action.publish(
            "odom",
            OdometryReading(
                stamp=self.clock.now(), x=pose.x, y=pose.y, theta=pose.theta, vx=vx, vy=vy, wz=wz
            ),
        )

    def _obstacles(self) -> np.ndarray:
        parts = []
        for ranges, ring in (
            (self.ranges.laser(), self.laser_ring),
            (self.ranges.ultrasonic(), self.ultrasonic_ring),
        ):
            if len(ranges) == len(ring.mounts):
                parts.append(points_from_ranges(ranges, list(ring.mounts), ring.max_range))
        return np.vstack(parts) if parts else np.zeros((0, 2))

    def _publish_obstacles(self) -> None:
        """What the range sensors see, for HMRA's world model."""
        pose = self.odometry.pose
        points = self._obstacles()
        self.action.publish(
            "obstacles",
            ObstaclePoints(
                stamp=self.clock.now(),
                pose=(pose.x, pose.y, pose.theta),
                points=[(float(x), float(y)) for x, y in points],
            ),
        )

    # -- decision --------------------------------------------------------------------------

    def _move_to(self, request: Envelope) -> Content | None:
        goal: MoveTo = request.content  # type: ignore[assignment]
        if self.goal_request is not None:
            self.action.reply(
                self.goal_request,
                Failure(reason="replaced by a new MoveTo", error="cancelled"),
                Performative.FAILURE,
            )
        self.navigator.position_tolerance = goal.position_tolerance
        self.navigator.heading_tolerance = goal.heading_tolerance
        self.navigator.start(Pose2D(goal.x, goal.y, goal.theta), self.clock.now() * 1e-9)
        self.goal_request = request
        return None  # answered when the base arrives or gives up

    def _cancel(self, request: Envelope) -> Content | None:
        if self.goal_request is not None:
            self.action.reply(
                self.goal_request,
                Failure(reason="cancelled", error="cancelled"),
                Performative.FAILURE,
            )
            self.goal_request = None
        self.navigator.cancel()
        if self.twist.any():  # a protective stop: full braking, not the comfortable ramp
            self.supervision.count("cancel_stops")
            self.limiter.reset()
            self.twist = np.zeros(3)
            self.base.command_wheel_rates(self.drive.inverse(self.twist))
        return CancelMove()

    # -- action ----------------------------------------------------------------------------

    def _control(self) -> None:
        now = self.clock.now()
        velocity = self._cmd_vel.get()
        wanted = np.zeros(3)
        source = None
        if self.goal_request is not None:
            v, w = self.navigator.step(
                self.odometry.pose, (self.twist[0], self.twist[2]), self._obstacles(), now * 1e-9
            )
            wanted = np.array([v, 0.0, w])
            if self.navigator.status in ("reached", "failed"):
                self._finish()
                wanted = np.zeros(3)
        elif velocity is not None and now - velocity.stamp <= self.watchdog:
            wanted = np.array(
                [velocity.vx, velocity.vy if self.drive.holonomic else 0.0, velocity.wz]
            )
            source = velocity.source_stamp
        elif self.twist.any():  # the watchdog: no fresh command, a protective stop (full braking)
            self.supervision.count("watchdog_stops")
            self.limiter.reset()
        self.twist = self.limiter(wanted, self.control_period)
        self.base.command_wheel_rates(self.drive.inverse(self.twist), source)

    def _finish(self) -> None:
        request, self.goal_request = self.goal_request, None
        assert request is not None
        if self.navigator.status == "reached":
            pose, goal = self.odometry.pose, self.navigator.goal
            assert goal is not None
            self.action.reply(
                request,
                PositionReached(
                    x=pose.x,
                    y=pose.y,
                    theta=pose.theta,
                    position_error=pose.distance(goal),
                    heading_error=abs(math.remainder(goal.theta - pose.theta, math.tau)),
                ),
            )
        else:
            self.action.reply(
                request,
                Failure(reason=self.navigator.reason, error="blocked"),
                Performative.FAILURE,
            )
