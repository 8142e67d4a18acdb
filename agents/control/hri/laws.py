"""The collaborative controllers of Sutthi et al.: displacement of the delta to base velocity.

Pure, one small class per law. A translation law maps the end effector's displacement in x and
y (the paper's position change, [m], in the base frame) to (vx, vy) [m/s]; a rotation law maps
the displacement (and the base's heading) to wz [rad/s]. Each is stepped once per control period
``dt`` [s] and holds its own state (integrators, timers); ``reset`` clears it.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from kinematics.frames import wrap_angle


class TranslationLaw(ABC):
    """(dx, dy) [m] -> (vx, vy) [m/s]."""

    @abstractmethod
    def step(self, displacement: np.ndarray, dt: float) -> np.ndarray:
        """The velocity (2,) for this period."""

    def reset(self) -> None:  # noqa: B027 - stateless laws need nothing
        """Forget the state (after a protective stop)."""

    def saturated(self, velocity: np.ndarray, achieved: np.ndarray) -> None:  # noqa: B027
        """The limits let through only ``achieved`` of ``velocity``: stop integrating past it."""

    def turned(self, angle: float) -> None:  # noqa: B027
        """The base turned by ``angle`` [rad]: keep the state's direction in the world."""


@dataclass
class P(TranslationLaw):
    """Eq. (7): v = Kp d. The base moves only while pushed; the spring's rebound swings it."""

    kp: float = 2.0  # [1/s]

    def step(self, displacement: np.ndarray, dt: float) -> np.ndarray:
        """v = Kp d."""
        velocity: np.ndarray = self.kp * np.asarray(displacement, dtype=float)
        return velocity


@dataclass
class PI(TranslationLaw):
    """Eq. (8): v = Kp d + Ki integral(d). Released, the base keeps its speed.

    Anti-windup by clamping: while the limits cut the command, the integral does not grow.
    """

    kp: float = 2.0  # [1/s]
    ki: float = 1.0  # [1/s^2]
    integral: np.ndarray = field(default_factory=lambda: np.zeros(2))  # [m s]
    _held: bool = False

    def step(self, displacement: np.ndarray, dt: float) -> np.ndarray:
        """Integrate d (unless held by the limits), then v = Kp d + Ki integral."""
        d = np.asarray(displacement, dtype=float)
        if not self._held:
            self.integral = self.integral + d * dt
        self._held = False
        velocity: np.ndarray = self.kp * d + self.ki * self.integral
        return velocity

    def turned(self, angle: float) -> None:
        """Rotate the integral by -angle: the speed it holds keeps its world direction.

        Integrated in the base frame, a base that turns while it slides (orientation hold)
        would carry its old velocity sideways.
        """
        c, s = math.cos(angle), math.sin(angle)
        x, y = self.integral
        self.integral = np.array([c * x + s * y, -s * x + c * y])

    def saturated(self, velocity: np.ndarray, achieved: np.ndarray) -> None:
        """Hold the integral in the next step if the command was cut."""
        self._held = bool(np.linalg.norm(achieved) < np.linalg.norm(velocity) - 1e-9)

    def reset(self) -> None:
        """Zero the integral."""
        self.integral = np.zeros(2)
        self._held = False


@dataclass
class SwitchedPI(PI):
    """Eq. (9), read as a leaky integrator, switched on the planar magnitude |d|.

    Above ``e_tol`` the PI of eq. (8); within it the P term is off and the integral decays on
    its own at ``ki_decay``::

        |d| >  e_tol:  dI/dt = d,              v = Kp d + Ki I
        |d| <= e_tol:  dI/dt = -Ki2 I,         v = Ki I      (I -> 0, v -> 0, no reversal)

    The printed ``v = -Ki2 integral(x)`` would reverse the base on release; the paper's Fig. 9
    ("PI controller + decay") shows a speed decaying to zero, which the leak gives. The paper
    switches each axis on its own: a light diagonal push whose smaller component is within
    ``e_tol`` then drives along the other axis only (22.5 deg off a 10 N push at 22.5 deg).
    """

    ki_decay: float = 2.0  # [1/s] Ki2
    e_tol: float = 0.005  # [m]

    def step(self, displacement: np.ndarray, dt: float) -> np.ndarray:
        """The switched law, axis by axis."""
        d = np.asarray(displacement, dtype=float)
        active = np.full(d.shape, float(np.linalg.norm(d)) > self.e_tol)
        if not self._held:
            self.integral = np.where(
                active, self.integral + d * dt, self.integral * math.exp(-self.ki_decay * dt)
            )
        else:
            self.integral = np.where(
                active, self.integral, self.integral * math.exp(-self.ki_decay * dt)
            )
        self._held = False
        velocity: np.ndarray = np.where(active, self.kp * d, 0.0) + self.ki * self.integral
        return velocity


class RotationLaw(ABC):
    """Displacement (3,) [m] and heading [rad] -> wz [rad/s]."""

    @abstractmethod
    def step(self, displacement: np.ndarray, heading: float, dt: float) -> float:
        """The turn rate for this period."""

    def reset(self) -> None:  # noqa: B027
        """Forget the state."""


@dataclass
class NoRotation(RotationLaw):
    """The base keeps its heading."""

    def step(self, displacement: np.ndarray, heading: float, dt: float) -> float:
        """Zero."""
        return 0.0


@dataclass
class ZRotation(RotationLaw):
    """Eq. (10): wz = Kp z.

    Pressing the handle down (z < 0) turns clockwise, lifting it counter-clockwise (z up, wz
    about z up).
    """

    kp: float = 10.0  # [rad/s per m]
    deadband: float = 0.002  # [m]

    def step(self, displacement: np.ndarray, heading: float, dt: float) -> float:
        """wz = Kp z outside the deadband."""
        z = float(displacement[2])
        return 0.0 if abs(z) <= self.deadband else self.kp * z


@dataclass
class OrientationHold(RotationLaw):
    """Eq. (11): a displacement held constant for ``hold_time`` turns the base to its bearing.

    "Constant": its direction stays within ``direction_tolerance`` [rad] and it stays above
    ``min_displacement`` [m]. The bearing phi = atan2(dy, dx) is in the base frame; once held,
    the target heading is the world heading of that push, heading + phi, reached by a P law
    on the heading error (``kp`` [1/s]) while the translation law keeps the base sliding.
    A new held direction sets a new target; a release keeps the last one until reached.
    """

    hold_time: float = 1.0  # [s]
    kp: float = 2.0  # [1/s]
    direction_tolerance: float = math.radians(10)
    min_displacement: float = 0.005  # [m] (about 9 N on the project's handle)
    target: float | None = None  # [rad] world heading to reach
    _direction: float | None = None  # [rad] world bearing of the push being held
    _held_for: float = 0.0  # [s]

    def step(self, displacement: np.ndarray, heading: float, dt: float) -> float:
        """Track the hold; turn toward the target heading."""
        dx, dy = float(displacement[0]), float(displacement[1])
        if math.hypot(dx, dy) >= self.min_displacement:
            bearing = wrap_angle(heading + math.atan2(dy, dx))
            if (
                self._direction is not None
                and abs(wrap_angle(bearing - self._direction)) <= self.direction_tolerance
            ):
                self._held_for += dt
            else:
                self._direction, self._held_for = bearing, 0.0
            if self._held_for >= self.hold_time:
                self.target = self._direction
        else:
            self._direction, self._held_for = None, 0.0
        if self.target is None:
            return 0.0
        error = wrap_angle(self.target - heading)
        if abs(error) < 1e-3:
            return 0.0
        return self.kp * error

    def reset(self) -> None:
        """Forget the hold and the target."""
        self.target, self._direction, self._held_for = None, None, 0.0
