"""The robot's own state as an intermediate agent reads it: LMRA's odometry, LARA's joints."""

from __future__ import annotations

from agents.runtime import Agent

from .streams import JointState, OdometryReading


class RobotState:
    """LMRA's odometry and LARA's joint state, each taken when read (``Perception.latest``).

    Inputs the agent waits for at start-up; nothing runs on the agent's thread per message.
    """

    def __init__(self, agent: Agent) -> None:
        """Follow ``agent``'s robot (in its ``on_setup``)."""
        key = agent.bus.key
        self._odometry = agent.perception.latest(key("lmra", "odom"), OdometryReading)
        self._joints = agent.perception.latest(key("lara", "joints"), JointState)

    @property
    def odometry(self) -> OdometryReading | None:
        """LMRA's newest odometry (None before the first)."""
        return self._odometry.get()

    @property
    def joints(self) -> JointState | None:
        """LARA's newest joint state (None before the first)."""
        return self._joints.get()


__all__ = ["RobotState"]
