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
    noise: float = 0.0  # [counts] standard deviation added to each reading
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
        # plain floats: a step on two to four wheels costs a tenth of the same in NumPy
        self._target = [0.0] * n  # [rad/s]
        self._rates = [0.0] * n  # [rad/s] actual
        self._angles = [0.0] * n  # [rad] wheel angles (what the encoders see)
        self._forward = self.drive.forward_matrix().tolist()  # (3, n) twist per wheel rate
        self._rng = np.random.default_rng(self.model.seed)
        self.version = 0  # counts the steps that changed anything (readings of a still base)

    @property
    def target(self) -> np.ndarray:
        """Commanded wheel rates (n,) [rad/s]."""
        return np.array(self._target)

    @property
    def rates(self) -> np.ndarray:
        """Actual wheel rates (n,) [rad/s]."""
        return np.array(self._rates)

    @property
    def angles(self) -> np.ndarray:
        """Wheel angles (n,) [rad] (what the encoders see)."""
        return np.array(self._angles)

    @property
    def driven(self) -> bool:
        """Commanded to turn a wheel."""
        return any(self._target)

    @property
    def at_rest(self) -> bool:
        """Commanded to stop and stopped: a step changes nothing."""
        return not any(self._target) and not any(self._rates)

    # -- BaseDriver ------------------------------------------------------------------------

    def command_wheel_rates(self, rates: np.ndarray, source_stamp: int | None = None) -> None:
        """Targets (n,) [rad/s]; non-finite values stop the wheels, excess is clipped."""
        rates = np.asarray(rates, dtype=float)
        if rates.shape != (len(self._target),) or not np.isfinite(rates).all():
            self.stop()
            return
        self._target = np.clip(rates, -self.model.max_rate, self.model.max_rate).tolist()

    def encoder_counts(self) -> np.ndarray:
        """Cumulative counts (n,), with the configured noise (drawn anew at each reading)."""
        per_count = 2 * math.pi / self.model.counts_per_rev
        if self.model.noise <= 0:
            return np.array([math.floor(a / per_count) for a in self._angles], dtype=np.int64)
        angles = np.array(self._angles)
        angles += self._rng.normal(0.0, self.model.noise, size=angles.shape) * per_count
        return np.floor(angles / per_count).astype(np.int64)

    def stop(self) -> None:
        """Targets zero."""
        self._target = [0.0] * len(self._target)

    # -- physics ---------------------------------------------------------------------------

    def step(self, dt: float) -> None:
        """Advance ``dt`` [s]: rates toward targets (lag, acceleration limit), then move.

        A wheel commanded to stop brakes at ``brake_acceleration`` (a motor driver's braking),
        so it comes to rest in finite time instead of along the lag's exponential tail.
        """
        if self.at_rest:
            return
        self.version += 1
        m = self.model
        lag = min(1.0, dt / m.time_constant) if m.time_constant > 0 else 1.0
        accelerate, brake = m.max_acceleration * dt, m.brake_acceleration * dt
        rates, turned = [], []
        for target, rate in zip(self._target, self._rates, strict=True):
            if target == 0.0:  # a stopping wheel brakes at full deceleration, no lag tail
                change = max(-brake, min(brake, -rate))
            else:
                change = max(-accelerate, min(accelerate, (target - rate) * lag))
            rates.append(rate + change)
            turned.append((rate + 0.5 * change) * dt)  # trapezoidal angle increment [rad]
        self._rates = rates
        self._angles = [angle + step for angle, step in zip(self._angles, turned, strict=True)]
        ground = 1.0 - m.slip
        dx, dy, dtheta = (
            ground * sum(f * t for f, t in zip(row, turned, strict=True)) for row in self._forward
        )
        self.pose = integrate_twist(dx, dy, dtheta, self.pose)

    @property
    def speed(self) -> float:
        """Ground-truth linear speed [m/s] of the base's origin (0 against an obstacle)."""
        if self.blocked:
            return 0.0
        ground = 1.0 - self.model.slip
        vx, vy = (
            ground * sum(f * r for f, r in zip(row, self._rates, strict=True))
            for row in self._forward[:2]
        )
        return math.hypot(vx, vy)
