"""Ray casting against planar obstacles: what the robot's range sensors read in the simulator.

All rays of a scan are cast at once: (R,) origins and unit directions against every circle
(a quadratic per ray) and every polygon edge (a 2x2 solve per ray and edge), vectorised.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from agents.robot.sensors import RangeSensorRing
from kinematics import Circle, Polygon, Pose2D


@dataclass(frozen=True)
class Scene2D:
    """Obstacles flattened for casting: circle centres and radii, polygon edges."""

    centres: np.ndarray  # (C, 2) [m]
    radii: np.ndarray  # (C,) [m]
    starts: np.ndarray  # (E, 2) edge start points [m]
    ends: np.ndarray  # (E, 2) edge end points [m]

    @classmethod
    def of(cls, obstacles: Sequence[Circle | Polygon]) -> Scene2D:
        """Flatten a list of obstacles."""
        circles = [o for o in obstacles if isinstance(o, Circle)]
        polygons = [o.array for o in obstacles if isinstance(o, Polygon)]
        starts = np.vstack(polygons) if polygons else np.zeros((0, 2))
        ends = (
            np.vstack([np.roll(p, -1, axis=0) for p in polygons]) if polygons else np.zeros((0, 2))
        )
        return cls(
            np.array([(c.x, c.y) for c in circles]).reshape(-1, 2),
            np.array([c.radius for c in circles], dtype=float),
            starts,
            ends,
        )

    def cast(self, origins: np.ndarray, directions: np.ndarray, max_range: float) -> np.ndarray:
        """Distance (R,) along each ray to the first obstacle, ``max_range`` [m] if none nearer.

        Args:
            origins: (R, 2) ray starts [m].
            directions: (R, 2) unit vectors.
            max_range: the reading when nothing is nearer [m].
        """
        best = np.full(len(origins), float(max_range))
        if len(self.radii):
            # |o + t d - c|^2 = r^2, t = -b -+ sqrt(b^2 - k), b = d.(o - c), k = |o - c|^2 - r^2
            rel = origins[:, None, :] - self.centres[None, :, :]  # (R, C, 2)
            b = np.einsum("rk,rck->rc", directions, rel)
            k = np.einsum("rck,rck->rc", rel, rel) - self.radii[None, :] ** 2
            disc = b * b - k
            with np.errstate(invalid="ignore"):
                root = np.sqrt(disc)
            near, far = -b - root, -b + root
            t = np.where(near >= 0, near, np.where(far >= 0, 0.0, np.inf))  # inside: distance 0
            t = np.where(disc >= 0, t, np.inf)
            best = np.minimum(best, t.min(axis=1))
        if len(self.starts):
            edge = self.ends - self.starts  # (E, 2)
            rel = self.starts[None, :, :] - origins[:, None, :]  # (R, E, 2)
            denom = (
                directions[:, None, 0] * edge[None, :, 1]
                - directions[:, None, 1] * edge[None, :, 0]
            )
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (rel[..., 0] * edge[None, :, 1] - rel[..., 1] * edge[None, :, 0]) / denom
                u = (
                    rel[..., 0] * directions[:, None, 1] - rel[..., 1] * directions[:, None, 0]
                ) / denom
            hit = (np.abs(denom) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
            best = np.minimum(best, np.where(hit, t, np.inf).min(axis=1))
        return np.minimum(best, max_range)

    def read(self, ring: RangeSensorRing, base: Pose2D) -> np.ndarray:
        """Ranges (S,) [m] of every sensor of ``ring`` with the base at ``base`` in the world."""
        offsets = (
            np.linspace(-ring.beam_width / 2, ring.beam_width / 2, ring.rays)
            if ring.rays > 1
            else np.zeros(1)
        )
        mounts = ring.mount_array  # (S, 3) x, y, theta in the base frame
        c, s = math.cos(base.theta), math.sin(base.theta)
        x = base.x + c * mounts[:, 0] - s * mounts[:, 1]
        y = base.y + s * mounts[:, 0] + c * mounts[:, 1]
        angles = (base.theta + mounts[:, 2])[:, None] + offsets[None, :]  # (S, rays)
        origins = np.repeat(np.stack([x, y], axis=1), len(offsets), axis=0)
        directions = np.stack([np.cos(angles).ravel(), np.sin(angles).ravel()], axis=1)
        ranges = self.cast(origins, directions, ring.max_range)
        return np.maximum(
            ranges.reshape(len(ring.mounts), len(offsets)).min(axis=1), ring.min_range
        )


__all__ = ["Scene2D"]
