"""The virtual series-elastic delta: yoke servos, springs, damped proximal links, encoders.

An external force on the end effector stands for the person; the handle's weight adds to it.

Per joint i:  I th_p'' = k (th_y - th_p) - c th_p' + tau_ext_i,  tau_ext = J(th_p)^T F_ext
(virtual work: the force on the platform seen at the proximal joints), F_ext the person's force
plus m g. The damping c is set by a damping ratio of each joint's mode, c = 2 zeta sqrt(k I).
The yoke is a position servo (speed-limited). The proximal link stops at the joint limits and at
the spring's mechanical stop (yoke +- max_deflection). Integrated semi-implicitly at the
simulator's step; it starts at rest under the handle's weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinematics import DeltaKinematics, Encoder, UnreachableError


@dataclass
class VirtualSEADelta:
    """The delta with its springs, stepped by the simulator."""

    delta: DeltaKinematics
    inertia: float = 0.004  # [kg m^2] proximal link about its joint (with its share of the forearm)
    damping_ratio: float = 0.22  # of each joint's mode (0.08 N m s/rad at 8 N m/rad)
    yoke_speed: float = 3.0  # [rad/s] yoke servo speed limit
    encoder_counts: int = 16384
    neutral: float = math.radians(30)
    yoke: np.ndarray | None = None  # (3,) start [rad]; default: the neutral pose
    max_deflection: float = math.inf  # [rad] mechanical stop of the spring, either way
    handle_mass: float = 0.0  # [kg] platform and handle
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)  # [m/s^2] in the delta's frame

    def __post_init__(self) -> None:
        self.yoke = (
            np.full(3, self.neutral) if self.yoke is None else np.asarray(self.yoke, dtype=float)
        )
        self.yoke_target = self.yoke.copy()
        self.damping = 2.0 * self.damping_ratio * math.sqrt(self.delta.stiffness * self.inertia)
        self.weight = self.handle_mass * np.asarray(self.gravity, dtype=float)  # [N]
        self.proximal = self.yoke.copy()
        for _ in range(50):  # at rest under the weight: k (yoke - p) + J(p)^T m g = 0
            self.proximal = self.yoke + self.delta.jacobian(self.proximal).T @ self.weight / (
                self.delta.stiffness
            )
        self.rate = np.zeros(3)
        self.force = np.zeros(3)  # external force on the platform [N], world-aligned
        self._encoder = Encoder(self.encoder_counts)
        self._lower, self._upper = self.delta.lower.tolist(), self.delta.upper.tolist()

    def apply_force(self, force: np.ndarray) -> None:
        """The force a person applies to the end effector (3,) [N] (non-finite: none)."""
        force = np.asarray(force, dtype=float)
        self.force = (
            force.copy() if force.shape == (3,) and np.isfinite(force).all() else np.zeros(3)
        )

    def command_yoke(self, theta: np.ndarray) -> bool:
        """Yoke targets (3,) [rad]; refused if non-finite or outside the joint limits."""
        theta = np.asarray(theta, dtype=float)
        if (
            theta.shape != (3,)
            or not np.isfinite(theta).all()
            or not self.delta.within_limits(theta)
        ):
            return False
        self.yoke_target = theta.copy()
        return True

    def step(self, dt: float) -> None:
        """Advance ``dt`` [s] (on plain floats: three joints cost less so than in NumPy)."""
        assert self.yoke is not None  # set at start
        speed = self.yoke_speed * dt
        yoke = [
            y + max(-speed, min(speed, t - y))
            for y, t in zip(self.yoke.tolist(), self.yoke_target.tolist(), strict=True)
        ]
        proximal, rate = self.proximal.tolist(), self.rate.tolist()
        external = [0.0, 0.0, 0.0]
        load = (self.force + self.weight).tolist()
        if any(load):
            try:
                jacobian = self.delta.jacobian_floats(proximal)  # tau = J^T F
                external = [sum(jacobian[k][i] * load[k] for k in range(3)) for i in range(3)]
            except UnreachableError:
                pass  # a pose the legs cannot take: no force gets through
        k, c, inertia, stop = self.delta.stiffness, self.damping, self.inertia, self.max_deflection
        for i in range(3):
            torque = k * (yoke[i] - proximal[i]) - c * rate[i] + external[i]
            rate[i] += torque / inertia * dt
            free = proximal[i] + rate[i] * dt
            low = max(self._lower[i], yoke[i] - stop)
            high = min(self._upper[i], yoke[i] + stop)
            proximal[i] = min(max(free, low), high)
            if proximal[i] != free:
                rate[i] = 0.0  # on a stop, at rest
        self.yoke, self.proximal, self.rate = np.array(yoke), np.array(proximal), np.array(rate)

    def encoders(self) -> tuple[np.ndarray, np.ndarray]:
        """Yoke and proximal readings (3,), (3,) [rad], quantised by the encoders."""
        assert self.yoke is not None  # set at start
        per_count = self._encoder.radians_per_count
        return (
            np.rint(self.yoke / per_count) * per_count,
            np.rint(self.proximal / per_count) * per_count,
        )
