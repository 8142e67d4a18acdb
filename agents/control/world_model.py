"""The world model of the base: the known map plus what the range sensors have seen, on a grid.

A sensed cell within ``explained`` of a known obstacle is that obstacle seen: it is not served
again (as a square around a point on the obstacle's edge it would only narrow the ways past it,
a doorway by up to twice a cell), so the evidence adds what the known map does not explain.
"""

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
    ``min_hits`` hits is an obstacle (one reading of noise is not), unless it lies within
    ``explained`` [m] of a known obstacle. Cells are served as squares (the planner) or as the
    circles circumscribing them (base placement).
    """

    known: Sequence[Circle | Polygon] = ()
    cell: float = 0.1  # [m]
    min_hits: int = 2
    explained: float = 0.15  # [m]
    hits: dict[tuple[int, int], int] = field(default_factory=dict)

    def _unexplained(self) -> list[tuple[float, float]]:
        """Centres [m] of the cells hit often enough and not explained by the known map."""
        centres = np.array(
            [((i + 0.5) * self.cell, (j + 0.5) * self.cell)
             for (i, j), n in sorted(self.hits.items()) if n >= self.min_hits]
        ).reshape(-1, 2)  # fmt: skip
        if len(centres) and self.known:
            gap = np.min([obstacle.distance_to(centres) for obstacle in self.known], axis=0)
            centres = centres[gap > self.explained]
        return [(float(x), float(y)) for x, y in centres]

    def add_points(self, pose: Pose2D, points: np.ndarray, hits: int = 1) -> None:
        """Points (N, 2) in the base frame, read at base ``pose`` in the world.

        ``hits``: the evidence each gives (``min_hits``: an obstacle at once, for what has just
        blocked the base).
        """
        if len(points) == 0:
            return
        world = pose.transform_point(np.asarray(points, dtype=float).reshape(-1, 2))
        for i, j in np.floor(world / self.cell).astype(int).tolist():
            self.hits[(i, j)] = self.hits.get((i, j), 0) + hits

    def sensed(
        self, near: tuple[float, float] | None = None, radius: float = math.inf
    ) -> list[Circle]:
        """Unexplained sensed cells within ``radius`` [m] of ``near``, as circumscribing circles."""
        r = self.cell * math.sqrt(0.5)
        return [
            Circle(x, y, r)
            for x, y in self._unexplained()
            if near is None or math.hypot(x - near[0], y - near[1]) <= radius
        ]

    def cells(self) -> list[tuple[float, float, float]]:
        """Every sensed obstacle cell the known map does not explain: (x, y centre, side) [m]."""
        return [(x, y, self.cell) for x, y in self._unexplained()]

    def obstacles(
        self, near: tuple[float, float] | None = None, radius: float = math.inf
    ) -> list[Circle | Polygon]:
        """The known obstacles and the sensed cells near ``near``."""
        return [*self.known, *self.sensed(near, radius)]


__all__ = ["ObstacleMap"]
