"""LARA's HRI loop: SEA encoders -> displacement and force -> control law -> LMRA's velocity mode.

Runs on its own thread (:class:`~agents.clock.RateLoop`) at the configured rate, on the agent's
clock, so that it keeps its rate whatever the agent's thread is doing. Each step reads the
newest SEA sample and LMRA's odometry (latest-value subscriptions), runs
:class:`~agents.hri.HRIController`, publishes the twist on ``lara/cmd_vel`` (LMRA's watchdog
stops the base if these stop) and the step on ``lara/hri``.
"""

from __future__ import annotations

import sys

import numpy as np

from kinematics import DeltaKinematics, UnreachableError
from kinematics.config import HRIConfig

from .agent import Agent
from .clock import RateLoop
from .hri import HRIController, at_mechanical_stop
from .robot_messages import HRIState, OdometryReading, SEAReading, VelocityCommand


class HRILoop:
    """The collaborative mode's control loop of one agent."""

    def __init__(
        self,
        agent: Agent,
        delta: DeltaKinematics,
        config: HRIConfig,
        max_deflection: float,
        driver: str = "sim",
    ) -> None:
        """Configure; :meth:`start` subscribes and starts the thread.

        ``max_deflection`` [rad]: the springs' mechanical stop; ``driver``: the robot process
        whose ``sea`` stream it reads.
        """
        self.agent, self.delta, self.config, self.driver = agent, delta, config, driver
        self.max_deflection = max_deflection
        self.controller = HRIController(config)
        self.period = 1.0 / config.rate
        self.loop = RateLoop(
            agent.clock, self.period, self.step, f"{agent.name}-hri", config.priority
        )
        self.steps = 0
        self._last_stamp: int | None = None
        self._new_at = 0  # [ns] agent clock when the newest sample arrived

    def start(self) -> None:
        """Subscribe to the SEA samples and odometry, start the loop."""
        bus = self.agent.bus
        self._sea = bus.latest(bus.key(self.driver, "sea"), SEAReading)
        self._odom = bus.latest(bus.key("lmra", "odom"), OdometryReading)
        self._new_at = self.agent.clock.now()
        # the interpreter hands the GIL over every 5 ms by default: a busy agent thread would
        # hold the loop that long; a tenth of the period keeps it on time
        sys.setswitchinterval(min(sys.getswitchinterval(), self.period / 10))
        self.loop.start()

    def stop(self) -> None:
        """Stop the loop's thread."""
        self.loop.stop()

    def step(self) -> None:
        """One period."""
        agent = self.agent
        now = agent.clock.now()
        reading = self._sea.get()
        if reading is None:
            return  # nothing to act on yet: LMRA's watchdog keeps the base still
        yoke, proximal, stamp = np.array(reading.yoke), np.array(reading.proximal), reading.stamp
        if stamp != self._last_stamp:
            self._last_stamp, self._new_at = stamp, now
        fresh = now - self._new_at <= int(self.config.stale_after * 1e9)
        try:
            displacement = self.delta.displacement(yoke, proximal)
            force = self.delta.sea_force(yoke, proximal)
        except (UnreachableError, np.linalg.LinAlgError, ValueError):
            displacement = force = np.full(3, np.nan)  # the controller stops on it
        odom = self._odom.get()
        heading = 0.0 if odom is None else float(odom.theta)
        result = self.controller.step(
            displacement,
            force,
            heading,
            self.period,
            fresh,
            at_mechanical_stop(self.delta, yoke, proximal, self.max_deflection),
        )
        vx, vy, wz = (float(v) for v in result.twist)
        agent.action.publish(
            "cmd_vel", VelocityCommand(stamp=now, vx=vx, vy=vy, wz=wz, source_stamp=stamp)
        )
        finite = np.isfinite(displacement).all() and np.isfinite(force).all()
        agent.action.publish(
            "hri",
            HRIState(
                stamp=now,
                source_stamp=stamp,
                displacement=tuple(float(v) for v in (displacement if finite else np.zeros(3))),  # type: ignore[arg-type]
                force=tuple(float(v) for v in (force if finite else np.zeros(3))),  # type: ignore[arg-type]
                twist=(vx, vy, wz),
                stopped=result.stopped,
                reason=result.reason,
            ),
        )
        self.steps += 1
