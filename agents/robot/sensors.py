"""The robot's range sensors as the robot file describes them: where each ranger sits.

LMRA turns readings into obstacle points with these poses, and the virtual robot casts its
rays from them: both read the same layout, the robot file's ``sensors`` section (defaults:
RobuTER's 24 ultrasonic rangers around the footprint and a front laser scanner), so a physical
robot states its own and inherits nothing from the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from kinematics import Pose2D
from kinematics.config import ANGLE_SCALE, LENGTH_SCALE, SensorsConfig
from kinematics.geometry import Footprint


@dataclass(frozen=True)
class RangeSensorRing:
    """Rangers at fixed poses on the base, each a cone of ``rays`` rays over ``beam_width``.

    A ranger reads the nearest return in its cone (an ultrasonic echo); with ``rays = 1`` and no
    width it is one beam of a laser scanner.
    """

    mounts: tuple[Pose2D, ...]  # sensor poses in the base frame
    max_range: float  # [m]
    beam_width: float = 0.0  # [rad] full cone
    rays: int = 1
    min_range: float = 0.0  # [m] readings below are reported as min_range
    height: float = 0.3  # [m] above the floor: it sees only what stands at this height

    @classmethod
    def ultrasonic_ring(
        cls,
        count: int,
        footprint: Footprint,
        max_range: float = 3.0,
        beam_width: float = math.radians(25),
        rays: int = 5,
        min_range: float = 0.02,
        height: float = 0.25,
    ) -> RangeSensorRing:
        """``count`` rangers evenly spaced in bearing around a rectangular footprint.

        Each sits on the footprint's border and points outward (RobuTER: 24 around the base).
        """
        (x0, x1), (y0, y1) = footprint
        mounts = []
        for i in range(count):
            bearing = 2 * math.pi * i / count
            c, s = math.cos(bearing), math.sin(bearing)
            scale = min(
                x1 / c if c > 0 else x0 / c if c < 0 else math.inf,
                y1 / s if s > 0 else y0 / s if s < 0 else math.inf,
            )
            mounts.append(Pose2D(scale * c, scale * s, bearing))
        return cls(tuple(mounts), max_range, beam_width, rays, min_range, height)

    @classmethod
    def laser(
        cls,
        mount: Pose2D,
        fov: float = math.pi,
        step: float = math.radians(1),
        max_range: float = 8.0,
        height: float = 0.3,
    ) -> RangeSensorRing:
        """A scanner at ``mount``: beams from -fov/2 to +fov/2 every ``step`` (LMS200: 181)."""
        count = int(round(fov / step)) + 1
        beams = tuple(mount @ Pose2D(0.0, 0.0, -fov / 2 + i * step) for i in range(count))
        return cls(beams, max_range, height=height)

    @property
    def mount_array(self) -> np.ndarray:
        """The mounts as an (S, 3) array of x, y [m], heading [rad] in the base frame."""
        cached = self.__dict__.get("_mounts_xyt")
        if cached is None:
            cached = np.array([m.as_tuple() for m in self.mounts])
            object.__setattr__(self, "_mounts_xyt", cached)
        return cached


class RangeSensors(NamedTuple):
    """The base's ultrasonic ring and laser scanner."""

    ultrasonic: RangeSensorRing
    laser: RangeSensorRing

    @classmethod
    def from_config(cls, config: SensorsConfig, footprint: Footprint) -> RangeSensors:
        """The layout of a robot file's ``sensors`` on a base of this ``footprint`` [m]."""
        us, lz = config.ultrasonic, config.laser
        us_m, us_rad = LENGTH_SCALE[us.length_unit], ANGLE_SCALE[us.angle_unit]
        lz_m, lz_rad = LENGTH_SCALE[lz.length_unit], ANGLE_SCALE[lz.angle_unit]
        if lz.mount is None:
            mount = Pose2D(footprint[0][1], 0.0, 0.0)
        else:
            mount = Pose2D(lz.mount[0] * lz_m, lz.mount[1] * lz_m, lz.mount[2] * lz_rad)
        return cls(
            RangeSensorRing.ultrasonic_ring(
                us.count,
                footprint,
                us.max_range * us_m,
                us.beam_width * us_rad,
                us.rays,
                us.min_range * us_m,
                us.height * us_m,
            ),
            RangeSensorRing.laser(
                mount, lz.fov * lz_rad, lz.step * lz_rad, lz.max_range * lz_m, lz.height * lz_m
            ),
        )


__all__ = ["RangeSensorRing", "RangeSensors"]
