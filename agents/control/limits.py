"""Velocity and acceleration limits on body twists: nothing past them reaches the wheels."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class TwistLimiter:
    """Clamps a twist (vx, vy, wz) to speed limits, and its change per step to acceleration limits.

    Non-finite input becomes a stop.
    """

    max_speed: float = 0.5  # [m/s] of (vx, vy)
    max_turn: float = 1.0  # [rad/s]
    max_acceleration: float = 0.5  # [m/s^2]
    max_angular_acceleration: float = 2.0  # [rad/s^2]
    last: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __call__(self, twist: np.ndarray, dt: float) -> np.ndarray:
        """The limited twist for a step of ``dt`` [s]."""
        wanted = np.asarray(twist, dtype=float)
        if wanted.shape != (3,) or not np.isfinite(wanted).all():
            wanted = np.zeros(3)
        speed = math.hypot(wanted[0], wanted[1])
        if speed > self.max_speed:
            wanted[:2] *= self.max_speed / speed
        wanted[2] = float(np.clip(wanted[2], -self.max_turn, self.max_turn))
        change = wanted - self.last
        linear = math.hypot(change[0], change[1])
        if linear > self.max_acceleration * dt:
            change[:2] *= self.max_acceleration * dt / linear
        change[2] = float(
            np.clip(
                change[2], -self.max_angular_acceleration * dt, self.max_angular_acceleration * dt
            )
        )
        self.last = self.last + change
        return self.last.copy()

    def reset(self) -> None:
        """Forget the last output (after a protective stop)."""
        self.last = np.zeros(3)
