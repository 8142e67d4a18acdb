"""HMRA's world model: the known map plus what the range sensors have seen, on a grid."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kinematics import Circle, Polygon, Pose2D


@dataclass
class ObstacleMap:
    """Known obstacles and an evidence grid of sensed ones.

    Each reading adds a hit to the cell [``cell`` m] its point falls in; a cell with at least
    ``min_hits`` hits is an obstacle (one reading of noise is not). Cells are served as
    circles circumscribing them, for base placement.
    """

    known: Sequence[Circle | Polygon] = ()
    cell: float = 0.1  # [m]
    min_hits: int = 2
    hits: dict[tuple[int, int], int] = field(default_factory=dict)

    def add_points(self, pose: Pose2D, points: np.ndarray) -> None:
        """Points (N, 2) in the base frame, read at base ``pose`` in the world."""
        if len(points) == 0:
            return
        world = pose.transform_point(np.asarray(points, dtype=float).reshape(-1, 2))
        for i, j in np.floor(world / self.cell).astype(int).tolist():
            self.hits[(i, j)] = self.hits.get((i, j), 0) + 1

    def sensed(
        self, near: tuple[float, float] | None = None, radius: float = math.inf
    ) -> list[Circle]:
        """Sensed obstacle cells (within ``radius`` [m] of ``near``) as circles."""
        out = []
        r = self.cell * math.sqrt(0.5)
        for (i, j), n in self.hits.items():
            if n < self.min_hits:
                continue
            x, y = (i + 0.5) * self.cell, (j + 0.5) * self.cell
            if near is None or math.hypot(x - near[0], y - near[1]) <= radius:
                out.append(Circle(x, y, r))
        return out

    def obstacles(
        self, near: tuple[float, float] | None = None, radius: float = math.inf
    ) -> list[Circle | Polygon]:
        """The known obstacles and the sensed cells near ``near``."""
        return [*self.known, *self.sensed(near, radius)]


__all__ = ["ObstacleMap"]
