"""The virtual wheeled base: lagging, acceleration-limited wheels, encoders, ground truth.

The ground-truth pose is kept apart from anything an agent can read (encoder counts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from agents.robot.drivers import BaseDriver
from kinematics import Pose2D, WheeledBase, integrate_twist


@dataclass
class WheelModel:
    """How the wheels follow their targets, and how the encoders read them."""

    time_constant: float = 0.05  # [s] first-order lag of each wheel's rate
    max_acceleration: float = 20.0  # [rad/s^2] per wheel
    brake_acceleration: float = 80.0  # [rad/s^2] per wheel commanded to stop (driver braking)
    max_rate: float = 30.0  # [rad/s] per wheel
    counts_per_rev: int = 4096
    noise: float = 0.0  # [counts] standard deviation added per step
    slip: float = 0.0  # fraction of wheel travel lost at the ground (0..1)
    seed: int = 0


@dataclass
class VirtualBase(BaseDriver):
    """A base of any wheel layout (``drive``) stepped at a fixed ``dt`` by the simulator."""

    drive: WheeledBase
    model: WheelModel = field(default_factory=WheelModel)
    pose: Pose2D = field(default_factory=Pose2D)  # ground truth, world frame
    blocked: bool = False  # against an obstacle this step: the wheels slip, the base stays

    def __post_init__(self) -> None:
        n = self.drive.n_wheels
        self.target = np.zeros(n)  # [rad/s]
        self.rates = np.zeros(n)  # [rad/s] actual
        self.angles = np.zeros(n)  # [rad] wheel angles (what the encoders see)
        self._rng = np.random.default_rng(self.model.seed)
        self._noise = np.zeros(n)

    # -- BaseDriver ------------------------------------------------------------------------

    def command_wheel_rates(self, rates: np.ndarray, source_stamp: int | None = None) -> None:
        """Targets (n,) [rad/s]; non-finite values stop the wheels, excess is clipped."""
        rates = np.asarray(rates, dtype=float)
        if rates.shape != self.target.shape or not np.isfinite(rates).all():
            self.target = np.zeros_like(self.target)
            return
        self.target = np.clip(rates, -self.model.max_rate, self.model.max_rate)

    def encoder_counts(self) -> np.ndarray:
        """Cumulative counts (n,), with the configured noise."""
        per_count = 2 * math.pi / self.model.counts_per_rev
        return np.floor((self.angles + self._noise * per_count) / per_count).astype(np.int64)

    def stop(self) -> None:
        """Targets zero."""
        self.target = np.zeros_like(self.target)

    # -- physics ---------------------------------------------------------------------------

    def step(self, dt: float) -> None:
        """Advance ``dt`` [s]: rates toward targets (lag, acceleration limit), then move.

        A wheel commanded to stop brakes at ``brake_acceleration`` (a motor driver's braking),
        so it comes to rest in finite time instead of along the lag's exponential tail.
        """
        m = self.model
        wanted = (
            (self.target - self.rates) * min(1.0, dt / m.time_constant)
            if m.time_constant > 0
            else (self.target - self.rates)
        )
        braking = self.target == 0.0  # a stopping wheel brakes at full deceleration, no lag tail
        wanted = np.where(braking, -self.rates, wanted)
        limit = np.where(braking, m.brake_acceleration, m.max_acceleration) * dt
        previous = self.rates
        self.rates = previous + np.clip(wanted, -limit, limit)
        turned = 0.5 * (previous + self.rates) * dt  # trapezoidal wheel angle increments [rad]
        self.angles = self.angles + turned
        if m.noise > 0:
            self._noise = self._rng.normal(0.0, m.noise, size=self._noise.shape)
        ground = turned * (1.0 - m.slip)
        dx, dy, dtheta = self.drive.body_displacement(ground).tolist()
        self.pose = self.pose @ integrate_twist(dx, dy, dtheta)

    @property
    def speed(self) -> float:
        """Ground-truth linear speed [m/s] of the base's origin (0 against an obstacle)."""
        if self.blocked:
            return 0.0
        twist = self.drive.forward(self.rates * (1.0 - self.model.slip))
        return math.hypot(twist.vx, twist.vy)
