"""What the low-level agents read and command: one small interface per part of the robot.

LMRA and LARA talk to these, never to the simulator: the virtual robot implements them, and a
physical robot's driver implements the same methods (units SI, times in ns).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Literal, NamedTuple

import numpy as np

GripperAction = Literal["open", "close"]


class GripperReading(NamedTuple):
    """What the gripper reports."""

    opening: float  # [m] between the fingers
    moving: bool
    held: str | None  # the object between the fingers, if any
    opening_commanded: bool  # the last command it took was open (True) or close


class SEAAngles(NamedTuple):
    """One reading of the SEA delta's encoders."""

    yoke: np.ndarray  # (3,) [rad]
    proximal: np.ndarray  # (3,) [rad]
    stamp: int  # [ns]


class BaseDriver(ABC):
    """The wheeled base: wheel rate commands in, encoder counts out."""

    @abstractmethod
    def command_wheel_rates(self, rates: np.ndarray, source_stamp: int | None = None) -> None:
        """Set the wheel rate targets (n,) [rad/s] (the driver applies its own limits).

        ``source_stamp`` [ns]: the sensor sample behind the command, for latency accounting
        (a driver may ignore it).
        """

    @abstractmethod
    def encoder_counts(self) -> np.ndarray | None:
        """Cumulative wheel encoder counts (n,), int64 (None before the first reading)."""

    @abstractmethod
    def stop(self) -> None:
        """Bring the wheels to rest (targets zero)."""

    def encoder_stamp(self) -> int | None:
        """[ns] when the counts :meth:`encoder_counts` last returned were read (None: unknown)."""
        return None


class RangeDriver(ABC):
    """Range sensors: ultrasonic rangers and a laser scanner."""

    @abstractmethod
    def ultrasonic(self) -> np.ndarray:
        """Latest ranges (S,) [m] of the ultrasonic ring."""

    @abstractmethod
    def laser(self) -> np.ndarray:
        """Latest scan (B,) [m], beams from right to left."""

    def laser_stamp(self) -> int | None:
        """[ns] when the scan :meth:`laser` last returned was taken (None: unknown)."""
        return None


class ArmDriver(ABC):
    """The arm's joint position servos."""

    @abstractmethod
    def command_positions(self, q: np.ndarray) -> None:
        """Joint targets (n,) [rad] (checked by the caller against the limits)."""

    @abstractmethod
    def follow(self, times: np.ndarray, path: np.ndarray) -> None:
        """Follow joint angles ``path`` (N, n) [rad] at ``times`` (N,) [s] from now.

        Checked by the caller: within the limits and the speeds, the times increasing, the
        first point where the arm is. A trajectory that reaches the arm after its stamp starts
        on arrival: skipping ahead to "where it should be by now" would take the joints there
        each at its own speed, off the path that was checked.
        """

    @abstractmethod
    def positions(self) -> np.ndarray | None:
        """Latest joint angles (n,) [rad], None before the first reading."""

    @abstractmethod
    def velocities(self) -> np.ndarray | None:
        """Joint velocities (n,) [rad/s] of the latest reading, None before the first."""

    @abstractmethod
    def stamp(self) -> int | None:
        """[ns] on the robot's clock of the latest reading, None before the first."""


class GripperDriver(ABC):
    """The two-finger gripper."""

    @abstractmethod
    def command(self, action: GripperAction) -> None:
        """``open`` or ``close``."""

    @abstractmethod
    def state(self) -> GripperReading | None:
        """The latest reading, None before the first."""


class SEADriver(ABC):
    """The SEA delta's encoders (yoke and proximal) and yoke servos."""

    @abstractmethod
    def angles(self) -> SEAAngles | None:
        """The latest reading, None before the first."""

    @abstractmethod
    def command_yoke(self, theta: np.ndarray) -> None:
        """Yoke targets (3,) [rad]."""


__all__ = [
    "ArmDriver",
    "BaseDriver",
    "GripperAction",
    "GripperDriver",
    "GripperReading",
    "RangeDriver",
    "SEAAngles",
    "SEADriver",
]
