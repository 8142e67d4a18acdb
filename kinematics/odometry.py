"""Odometry: wheel encoder increments integrated into the base pose, exactly.

Over one step the wheels are taken to turn at constant rates, so the base follows a constant
body twist (dx, dy, dtheta) and its motion is the SE(2) exponential

    Delta = ( dx sinc(dth) - dy cosc(dth),  dx cosc(dth) + dy sinc(dth),  dth ),
    sinc(t) = sin t / t,  cosc(t) = (1 - cos t) / t,

composed onto the pose. For a differential drive this is the arc of Hentout et al.'s three
cases (clockwise, anticlockwise, straight; eqs. 3-21) in one formula, with no division by
the difference of the wheel advances (series expansions near dth = 0).
"""

from __future__ import annotations

import math

import numpy as np

from .drives import WheeledBase
from .errors import InvalidInputError
from .frames import Pose2D, check_vector


def _sinc_cosc(t: float) -> tuple[float, float]:
    if abs(t) < 1e-4:
        t2 = t * t
        return 1.0 - t2 / 6.0 + t2 * t2 / 120.0, t / 2.0 - t * t2 / 24.0
    return math.sin(t) / t, (1.0 - math.cos(t)) / t


def integrate_twist(dx: float, dy: float, dtheta: float, start: Pose2D | None = None) -> Pose2D:
    """exp in SE(2) of a constant body twist whose integral over the step is (dx, dy, dtheta).

    The pose reached from ``start`` (default: the origin) [m, m, rad]: ``start @ exp(...)``.
    """
    s, c = _sinc_cosc(dtheta)
    ex, ey = dx * s - dy * c, dx * c + dy * s
    if start is None:
        return Pose2D(ex, ey, dtheta)
    cos, sin = math.cos(start.theta), math.sin(start.theta)
    return Pose2D(
        start.x + cos * ex - sin * ey, start.y + sin * ex + cos * ey, start.theta + dtheta
    )


class Encoder:
    """An incremental or absolute rotary encoder: counts to angles [rad]."""

    def __init__(self, counts_per_rev: int) -> None:
        """Args: counts_per_rev, the resolution (> 0)."""
        if int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0:
            raise InvalidInputError(
                "counts_per_rev", f"must be a positive integer, got {counts_per_rev!r}"
            )
        self.counts_per_rev = int(counts_per_rev)
        self.radians_per_count = 2.0 * math.pi / self.counts_per_rev

    def angle(self, counts: object) -> np.ndarray:
        """Angles [rad] of counts (any shape)."""
        array = np.asarray(counts, dtype=float)
        if not np.isfinite(array).all():
            raise InvalidInputError("counts", f"must be finite, got {counts!r}")
        return array * self.radians_per_count

    def counts(self, angle: object) -> np.ndarray:
        """Counts (int64, any shape) of angles [rad], rounded to the nearest count."""
        return np.rint(np.asarray(angle, dtype=float) / self.radians_per_count).astype(np.int64)


class Odometry:
    """Dead reckoning of a wheeled base from its wheel angle increments.

    Example:
        >>> from kinematics import DifferentialDrive, Odometry
        >>> odom = Odometry(DifferentialDrive(0.12, 0.29))
        >>> round(odom.update([0.1, 0.1]).x, 9)  # both wheels 0.1 rad forward: 12 mm
        0.012
    """

    def __init__(
        self, drive: WheeledBase, pose: Pose2D | None = None, counts_per_rev: int | None = None
    ) -> None:
        """Start dead reckoning.

        Args:
            drive: the wheel layout.
            pose: the start (default the origin).
            counts_per_rev: encoder resolution for :meth:`update_counts`.
        """
        self.drive = drive
        self._pose = pose if pose is not None else Pose2D()
        self.encoder = None if counts_per_rev is None else Encoder(counts_per_rev)

    @property
    def pose(self) -> Pose2D:
        """Current estimate of worldMbase in SE(2)."""
        return self._pose

    def reset(self, pose: Pose2D | None = None) -> None:
        """Restart from ``pose`` (default the origin)."""
        self._pose = pose if pose is not None else Pose2D()

    def update(self, wheel_angle_increments: object) -> Pose2D:
        """Advance by one step of wheel angle increments (n,) [rad]; returns the new pose."""
        dx, dy, dtheta = self.drive.body_displacement(
            check_vector("wheel_angle_increments", wheel_angle_increments, self.drive.n_wheels)
        ).tolist()
        self._pose = integrate_twist(dx, dy, dtheta, self._pose)
        return self._pose

    def update_counts(self, count_increments: object) -> Pose2D:
        """Advance by one step of encoder count increments (n,), via the configured resolution."""
        if self.encoder is None:
            raise InvalidInputError(
                "counts_per_rev", "this odometry was built without an encoder resolution"
            )
        return self.update(self.encoder.angle(count_increments))
