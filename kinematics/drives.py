"""Wheeled bases: wheel rates [rad/s] to and from the body twist (vx, vy, wz) [m/s, rad/s].

One small class per wheel layout behind :class:`WheeledBase`, which holds the linear map
twist = F wheel_rates (``forward``) and its inverse (``inverse``). Wheel rates are positive
when they drive the base forward (+x); body axes: x forward, y left, z up.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from .config import DifferentialBaseConfig, MecanumBaseConfig, OmniBaseConfig
from .errors import InvalidInputError
from .frames import check_vector


class Twist(NamedTuple):
    """Body twist of the base in its own frame: vx, vy [m/s], wz [rad/s]."""

    vx: float
    vy: float
    wz: float


class WheeledBase(ABC):
    """A base that maps wheel rates (n,) to a body twist and back.

    Subclasses give the two linear maps in closed form: :meth:`inverse_matrix` (n, 3), the
    wheel rates of a twist, and :meth:`forward_matrix` (3, n), its left inverse (the least-
    squares twist of wheel rates that do not quite agree).
    """

    holonomic: bool = True

    def __init__(self) -> None:
        self._inverse = self.inverse_matrix()  # (n, 3): wheel_rates = M twist
        self._forward = self.forward_matrix()  # (3, n): twist = M^+ wheel_rates
        self.n_wheels = self._inverse.shape[0]

    @abstractmethod
    def inverse_matrix(self) -> np.ndarray:
        """(n, 3) wheel rates [rad/s] per unit body twist (vx, vy, wz)."""

    @abstractmethod
    def forward_matrix(self) -> np.ndarray:
        """(3, n) body twist per unit wheel rate: the pseudo-inverse of inverse_matrix."""

    def forward(self, wheel_rates: object) -> Twist:
        """Body twist of the given wheel rates (n,) [rad/s] (least squares if they disagree)."""
        return Twist(
            *(self._forward @ check_vector("wheel_rates", wheel_rates, self.n_wheels)).tolist()
        )

    def inverse(self, twist: object) -> np.ndarray:
        """Wheel rates (n,) [rad/s] that realise a body twist (vx, vy, wz)."""
        return self._inverse @ self._check_twist(twist)

    def body_displacement(self, wheel_increments: object) -> np.ndarray:
        """(dx, dy, dtheta) of a step whose wheel angles advanced by the increments (n,) [rad].

        The wheels turn at constant rates over the step, so this is the body twist times the
        step (the map is linear).
        """
        return self._forward @ check_vector("wheel_increments", wheel_increments, self.n_wheels)

    def _check_twist(self, twist: object) -> np.ndarray:
        return check_vector("twist", twist, 3)


class DifferentialDrive(WheeledBase):
    """Two driving wheels on one axle (RobuTER): wheels (left, right).

    v = r (w_R + w_L) / 2, w = r (w_R - w_L) / (2 L) (eqs. 11-12, 18, 21 of Hentout et al.,
    with both wheel rates positive forward).
    """

    holonomic = False

    def __init__(self, wheel_radius: float, half_track: float) -> None:
        """Args: wheel_radius r [m]; half_track L, half the distance between the wheels [m]."""
        self.wheel_radius = _positive("wheel_radius", wheel_radius)
        self.half_track = _positive("half_track", half_track)
        super().__init__()

    def inverse_matrix(self) -> np.ndarray:
        """Rows: left, right."""
        r, half = self.wheel_radius, self.half_track
        return np.array([[1.0, 0.0, -half], [1.0, 0.0, half]]) / r

    def forward_matrix(self) -> np.ndarray:
        """Columns: left, right."""
        r, half = self.wheel_radius, self.half_track
        return np.array([[r / 2, r / 2], [0.0, 0.0], [-r / (2 * half), r / (2 * half)]])

    def _check_twist(self, twist: object) -> np.ndarray:
        twist = check_vector("twist", twist, 3)
        if abs(twist[1]) > 1e-12:
            raise InvalidInputError(
                "twist",
                f"a differential drive cannot move sideways: vy = {twist[1]:.6g} m/s must be 0",
            )
        return twist


class MecanumDrive(WheeledBase):
    """Four mecanum wheels, rollers at 45 deg, X layout, at (+-half_length, +-half_width).

    Wheel order: front-left, front-right, rear-left, rear-right.

    w_FL = (vx - vy - (a + b) wz) / r,  w_FR = (vx + vy + (a + b) wz) / r,
    w_RL = (vx + vy - (a + b) wz) / r,  w_RR = (vx - vy + (a + b) wz) / r,  a, b the halves.
    """

    def __init__(self, wheel_radius: float, half_length: float, half_width: float) -> None:
        """Args: wheel_radius [m]; half_length, half_width: centre to the wheels [m]."""
        self.wheel_radius = _positive("wheel_radius", wheel_radius)
        self.half_length = _positive("half_length", half_length)
        self.half_width = _positive("half_width", half_width)
        super().__init__()

    def forward_matrix(self) -> np.ndarray:
        """Columns: front-left, front-right, rear-left, rear-right."""
        k = self.half_length + self.half_width
        r4 = self.wheel_radius / 4
        return r4 * np.array(
            [[1.0, 1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, -1.0], [-1 / k, 1 / k, -1 / k, 1 / k]]
        )

    def inverse_matrix(self) -> np.ndarray:
        """Rows: front-left, front-right, rear-left, rear-right."""
        k = self.half_length + self.half_width
        return (
            np.array([[1.0, -1.0, -k], [1.0, 1.0, k], [1.0, 1.0, -k], [1.0, -1.0, k]])
            / self.wheel_radius
        )


class OmniDrive(WheeledBase):
    """n omni wheels at angles 2 pi k / n on a circle of radius R, driving tangentially.

    w_k = (-sin a_k vx + cos a_k vy + R wz) / r,  a_k = 2 pi k / n (wheel 0 on +x).
    """

    def __init__(self, wheel_radius: float, base_radius: float, n: int = 3) -> None:
        """Args: wheel_radius [m]; base_radius R, centre to the wheels [m]; n >= 3 wheels."""
        self.wheel_radius = _positive("wheel_radius", wheel_radius)
        self.base_radius = _positive("base_radius", base_radius)
        if int(n) != n or n < 3:
            raise InvalidInputError("n", f"an omni base needs at least 3 wheels, got {n}")
        self.n = int(n)
        super().__init__()

    def forward_matrix(self) -> np.ndarray:
        """Column k: wheel k; exact for evenly spaced wheels (sum sin^2 = sum cos^2 = n/2)."""
        a = 2.0 * math.pi * np.arange(self.n) / self.n
        scale = self.wheel_radius / self.n
        return scale * np.vstack(
            [-2.0 * np.sin(a), 2.0 * np.cos(a), np.full(self.n, 1.0 / self.base_radius)]
        )

    def inverse_matrix(self) -> np.ndarray:
        """Row k: wheel k at angle 2 pi k / n."""
        a = 2.0 * math.pi * np.arange(self.n) / self.n
        return (
            np.column_stack([-np.sin(a), np.cos(a), np.full(self.n, self.base_radius)])
            / self.wheel_radius
        )


def drive_from_config(
    base: DifferentialBaseConfig | MecanumBaseConfig | OmniBaseConfig,
) -> WheeledBase:
    """The drive of a validated base section of a robot config."""
    if isinstance(base, DifferentialBaseConfig):
        return DifferentialDrive(base.si(base.wheel_radius), base.si(base.half_track))
    if isinstance(base, MecanumBaseConfig):
        return MecanumDrive(
            base.si(base.wheel_radius), base.si(base.half_length), base.si(base.half_width)
        )
    return OmniDrive(base.si(base.wheel_radius), base.si(base.base_radius), base.n_wheels)


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InvalidInputError(name, f"must be a finite length > 0 [m], got {value!r}")
    return float(value)
