"""Motion limits of a base, and the limiter that holds a body twist to them.

The limits are stated once here (:class:`MotionLimits`); LMRA's settings, the path follower
and the collaborative mode's controller take theirs from it. Nothing past them reaches the
wheels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kinematics.config import HRIConfig


@dataclass(frozen=True)
class MotionLimits:
    """How fast a base may go and change speed."""

    max_speed: float = 0.5  # [m/s] of (vx, vy)
    max_turn: float = 1.0  # [rad/s]
    max_acceleration: float = 0.5  # [m/s^2]
    max_angular_acceleration: float = 2.0  # [rad/s^2]

    @classmethod
    def of_hri(cls, config: HRIConfig) -> MotionLimits:
        """The collaborative mode's: its speeds and acceleration; turning up in half a second."""
        return cls(
            config.max_speed,
            config.max_angular_speed,
            config.max_acceleration,
            2.0 * config.max_angular_speed,
        )


@dataclass
class TwistLimiter:
    """Clamps a twist (vx, vy, wz) to speed limits, and its change per step to acceleration limits.

    Non-finite input becomes a stop.
    """

    limits: MotionLimits = MotionLimits()
    last: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __call__(self, twist: np.ndarray, dt: float) -> np.ndarray:
        """The limited twist for a step of ``dt`` [s]."""
        lim = self.limits
        wanted = np.asarray(twist, dtype=float)
        if wanted.shape != (3,) or not np.isfinite(wanted).all():
            wanted = np.zeros(3)
        speed = math.hypot(wanted[0], wanted[1])
        if speed > lim.max_speed:
            wanted[:2] *= lim.max_speed / speed
        wanted[2] = float(np.clip(wanted[2], -lim.max_turn, lim.max_turn))
        change = wanted - self.last
        linear = math.hypot(change[0], change[1])
        if linear > lim.max_acceleration * dt:
            change[:2] *= lim.max_acceleration * dt / linear
        turn = lim.max_angular_acceleration * dt
        change[2] = float(np.clip(change[2], -turn, turn))
        self.last = self.last + change
        limited: np.ndarray = self.last.copy()
        return limited

    def reset(self) -> None:
        """Forget the last output (after a protective stop)."""
        self.last = np.zeros(3)


__all__ = ["MotionLimits", "TwistLimiter"]
