"""Drivers that reach a robot's parts through the bus.

Commands go on the agent's own streams, readings come from the robot process's streams (the
virtual robot's ``mm/<robot>/sim/*`` by default). A physical robot either publishes the same
streams or gives in-process drivers of the same interfaces (:mod:`agents.robot.drivers`).
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np
from pydantic import BaseModel

from agents.runtime import Agent, Latest

from .drivers import (
    ArmDriver,
    BaseDriver,
    GripperAction,
    GripperDriver,
    GripperReading,
    RangeDriver,
    SEAAngles,
    SEADriver,
)
from .streams import (
    EncoderReading,
    GripperCommand,
    GripperState,
    JointCommand,
    JointState,
    RangeScan,
    SEAReading,
    WheelCommand,
    YokeCommand,
)

M = TypeVar("M", bound=BaseModel)


class _BusPart:
    """A part read from ``source``'s streams and commanded on ``agent``'s."""

    def __init__(self, agent: Agent, source: str) -> None:
        self.agent, self.source = agent, source

    def _latest(self, stream: str, model: type[M]) -> Latest[M]:
        return self.agent.bus.latest(self.agent.bus.key(self.source, stream), model)


class BusBaseDriver(_BusPart, BaseDriver):
    """Wheel commands on ``<agent>/wheel_cmd``, encoders from ``<source>/encoders``."""

    def __init__(self, agent: Agent, source: str = "sim") -> None:
        super().__init__(agent, source)
        self._encoders = self._latest("encoders", EncoderReading)
        self._reading: EncoderReading | None = None
        self._counts: np.ndarray | None = None

    def command_wheel_rates(self, rates: np.ndarray, source_stamp: int | None = None) -> None:
        """Publish the targets, stamped on the agent's clock.

        A command to stand still that repeats the last goes out once a second: a stopped
        wheel stays stopped when commands cease (the motor driver's watchdog), and every
        other command is sent each time.
        """
        command = WheelCommand(
            stamp=self.agent.clock.now(), rates=list(map(float, rates)), source_stamp=source_stamp
        )
        if any(command.rates) or source_stamp is not None:
            self.agent.action.publish("wheel_cmd", command)
        else:
            self.agent.action.publish_changed("wheel_cmd", command)

    def encoder_counts(self) -> np.ndarray | None:
        """The newest counts (None before the first reading); the same array until a new one."""
        reading = self._encoders.get()
        if reading is not None and reading is not self._reading:
            self._reading, self._counts = reading, np.array(reading.counts, dtype=np.int64)
        return self._counts

    def stop(self) -> None:
        """Command zero rates."""
        self.command_wheel_rates(np.zeros(len(self._counts) if self._counts is not None else 0))

    def encoder_stamp(self) -> int | None:
        """[ns] the stamp of the reading :meth:`encoder_counts` last returned."""
        return None if self._reading is None else self._reading.stamp


class BusRangeDriver(_BusPart, RangeDriver):
    """Ranges from ``<source>/ultrasonic`` and ``<source>/laser``."""

    def __init__(self, agent: Agent, source: str = "sim") -> None:
        super().__init__(agent, source)
        self._streams = {
            "ultrasonic": self._latest("ultrasonic", RangeScan),
            "laser": self._latest("laser", RangeScan),
        }
        self._last: dict[str, np.ndarray] = {}
        self._scans: dict[str, RangeScan] = {}
        self._none = np.zeros(0)

    def _read(self, name: str) -> np.ndarray:
        """The newest ranges; the same array until a new scan comes."""
        scan = self._streams[name].get()
        if scan is not None and scan is not self._scans.get(name):
            self._scans[name], self._last[name] = scan, np.array(scan.ranges)
        return self._last.get(name, self._none)

    def ultrasonic(self) -> np.ndarray:
        """Latest ring ranges [m] (empty before the first)."""
        return self._read("ultrasonic")

    def laser(self) -> np.ndarray:
        """Latest scan [m] (empty before the first)."""
        return self._read("laser")

    def laser_stamp(self) -> int | None:
        """[ns] the stamp of the scan :meth:`laser` last returned."""
        scan = self._scans.get("laser")
        return None if scan is None else scan.stamp


class BusArmDriver(_BusPart, ArmDriver):
    """Joint targets on ``<agent>/joint_cmd``, states from ``<source>/joints``."""

    def __init__(self, agent: Agent, source: str = "sim") -> None:
        super().__init__(agent, source)
        self._joints = self._latest("joints", JointState)
        self._state: JointState | None = None

    def command_positions(self, q: np.ndarray) -> None:
        """Publish the targets."""
        self.agent.action.publish(
            "joint_cmd", JointCommand(stamp=self.agent.clock.now(), q=list(map(float, q)))
        )

    def follow(self, times: np.ndarray, path: np.ndarray) -> None:
        """Publish the trajectory, from the agent's now."""
        self.agent.action.publish(
            "joint_cmd",
            JointCommand(
                stamp=self.agent.clock.now(),
                q=[float(v) for v in path[-1]],
                times=[float(t) for t in times],
                path=[[float(v) for v in row] for row in path],
            ),
        )

    def positions(self) -> np.ndarray | None:
        """The newest joint angles."""
        state = self._joints.get()
        if state is not None:
            self._state = state
        return None if self._state is None else np.array(self._state.q)

    def velocities(self) -> np.ndarray | None:
        """The joint velocities of the reading :meth:`positions` last returned."""
        return None if self._state is None else np.array(self._state.v)

    def stamp(self) -> int | None:
        """The stamp of the reading :meth:`positions` last returned."""
        return None if self._state is None else self._state.stamp


class BusGripperDriver(_BusPart, GripperDriver):
    """Commands on ``<agent>/gripper_cmd``, state from ``<source>/gripper``."""

    def __init__(self, agent: Agent, source: str = "sim") -> None:
        super().__init__(agent, source)
        self._state_stream = self._latest("gripper", GripperState)
        self._state: GripperReading | None = None

    def command(self, action: GripperAction) -> None:
        """Publish ``open`` or ``close``."""
        self.agent.action.publish(
            "gripper_cmd", GripperCommand(stamp=self.agent.clock.now(), action=action)
        )

    def state(self) -> GripperReading | None:
        """The newest reading."""
        reading = self._state_stream.get()
        if reading is not None:
            self._state = GripperReading(
                reading.opening, reading.moving, reading.held, reading.opening_commanded
            )
        return self._state


class BusSEADriver(_BusPart, SEADriver):
    """Encoders from ``<source>/sea``, yoke targets on ``<agent>/yoke_cmd``."""

    def __init__(self, agent: Agent, source: str = "sim") -> None:
        super().__init__(agent, source)
        self._sea = self._latest("sea", SEAReading)
        self._angles: SEAAngles | None = None

    def angles(self) -> SEAAngles | None:
        """The newest reading."""
        reading = self._sea.get()
        if reading is not None:
            self._angles = SEAAngles(
                np.array(reading.yoke), np.array(reading.proximal), reading.stamp
            )
        return self._angles

    def command_yoke(self, theta: np.ndarray) -> None:
        """Publish the targets."""
        self.agent.action.publish(
            "yoke_cmd", YokeCommand(stamp=self.agent.clock.now(), theta=list(map(float, theta)))
        )


__all__ = ["BusArmDriver", "BusBaseDriver", "BusGripperDriver", "BusRangeDriver", "BusSEADriver"]
