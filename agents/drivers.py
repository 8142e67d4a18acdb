"""What the low-level agents read and command: one small interface per part of the robot.

LMRA and LARA talk to these, never to the simulator: the virtual robot implements them, and a
physical robot's driver implements the same methods (units SI, times in ns).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class BaseDriver(ABC):
    """The wheeled base: wheel rate commands in, encoder counts out."""

    @abstractmethod
    def command_wheel_rates(self, rates: np.ndarray) -> None:
        """Set the wheel rate targets (n,) [rad/s] (the driver applies its own limits)."""

    @abstractmethod
    def encoder_counts(self) -> np.ndarray:
        """Cumulative wheel encoder counts (n,), int64."""

    @abstractmethod
    def stop(self) -> None:
        """Bring the wheels to rest (targets zero)."""


class RangeDriver(ABC):
    """Range sensors: ultrasonic rangers and a laser scanner."""

    @abstractmethod
    def ultrasonic(self) -> np.ndarray:
        """Latest ranges (S,) [m] of the ultrasonic ring."""

    @abstractmethod
    def laser(self) -> np.ndarray:
        """Latest scan (B,) [m], beams from right to left."""
