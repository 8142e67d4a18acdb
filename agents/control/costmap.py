"""A costmap of the floor for base planning: obstacles on a grid, their distance, the cost near.

Obstacles (circles, polygons, sensed cells) are rasterised on a square grid of ``resolution``
[m] that covers them and the places of interest, with a border of blocked cells; the Euclidean
distance from every cell to the nearest obstacle cell comes from a distance transform
(OpenCV). A footprint checked against the grid is grown by ``clearance`` [m]; the cost of
passing near an obstacle falls quadratically from ``proximity_weight`` at contact to zero at
``inflation`` [m] from it, so that paths keep away where there is room and squeeze through
where there is not.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from agents.errors import InvalidValueError
from kinematics import Circle, Polygon, Pose2D
from kinematics.geometry import Footprint


@dataclass(frozen=True)
class CostmapSettings:
    """How the floor is gridded and what nearness costs."""

    resolution: float = 0.05  # [m] a cell's side
    clearance: float = 0.05  # [m] the footprint is grown by this against obstacles
    inflation: float = 0.5  # [m] from the footprint's edge, beyond which nearness is free
    proximity_weight: float = 1.0  # extra cost per metre travelled at contact distance
    border: float = 2.0  # [m] of free floor around the obstacles and places of interest

    def __post_init__(self) -> None:
        for name in ("resolution", "inflation", "border"):
            if not getattr(self, name) > 0:
                raise InvalidValueError(f"costmap {name} must be > 0, got {getattr(self, name)}")
        if self.clearance < 0 or self.proximity_weight < 0:
            raise InvalidValueError("costmap clearance and proximity_weight must be >= 0")


@dataclass
class Costmap:
    """The floor as a grid: ``blocked`` cells and each cell's ``distance`` [m] to an obstacle.

    Cell (row, col) covers x in [x0 + col r, x0 + (col + 1) r), y likewise with rows; the grid's
    outermost ring of cells is blocked, so that nothing plans off the map.
    """

    origin: tuple[float, float]  # [m] world (x, y) of cell (0, 0)'s corner
    resolution: float
    blocked: np.ndarray  # (rows, cols) bool
    distance: np.ndarray = field(init=False)  # (rows, cols) [m] to the nearest blocked cell

    def __post_init__(self) -> None:
        free = np.where(self.blocked, 0, 255).astype(np.uint8)
        self.distance = (
            cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE).astype(np.float64)
            * self.resolution
        )

    @classmethod
    def of(
        cls,
        obstacles: Sequence[Circle | Polygon],
        places: Iterable[tuple[float, float]],
        settings: CostmapSettings = CostmapSettings(),
        cells: Iterable[tuple[float, float, float]] = (),
    ) -> Costmap:
        """The grid around ``obstacles`` and ``places`` (start, goals) with a free border.

        ``cells`` are sensed obstacle squares (x, y centre, side) [m].
        """
        cells = list(cells)
        xs, ys = [], []
        for obstacle in obstacles:
            cx, cy, radius = obstacle.bounds
            xs += [cx - radius, cx + radius]
            ys += [cy - radius, cy + radius]
        for x, y, side in cells:
            xs += [x - side, x + side]
            ys += [y - side, y + side]
        for x, y in places:
            xs.append(x)
            ys.append(y)
        if not xs:
            xs, ys = [0.0], [0.0]
        r, border = settings.resolution, settings.border
        x0, y0 = min(xs) - border, min(ys) - border
        cols = int(math.ceil((max(xs) + border - x0) / r)) + 1
        rows = int(math.ceil((max(ys) + border - y0) / r)) + 1
        image = np.zeros((rows, cols), np.uint8)
        for obstacle in obstacles:
            if isinstance(obstacle, Circle):
                centre = ((obstacle.x - x0) / r - 0.5, (obstacle.y - y0) / r - 0.5)
                cv2.circle(
                    image,
                    (round(centre[0] * 16), round(centre[1] * 16)),
                    round(obstacle.radius / r * 16),
                    1,
                    thickness=-1,
                    lineType=cv2.LINE_8,
                    shift=4,
                )
            else:
                vertices = (obstacle.array - (x0, y0)) / r - 0.5
                cv2.fillPoly(image, [np.round(vertices * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        for x, y, side in cells:
            lo = ((x - side / 2 - x0) / r, (y - side / 2 - y0) / r)
            hi = ((x + side / 2 - x0) / r, (y + side / 2 - y0) / r)
            cv2.rectangle(
                image,
                (int(math.floor(lo[0])), int(math.floor(lo[1]))),
                (int(math.ceil(hi[0])) - 1, int(math.ceil(hi[1])) - 1),
                1,
                thickness=-1,
            )
        image[0, :] = image[-1, :] = image[:, 0] = image[:, -1] = 1
        return cls((x0, y0), r, image.astype(bool))

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        rows, cols = self.blocked.shape
        return int(rows), int(cols)

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the cell holding the world point (x, y) [m] (it may be off the map)."""
        return (
            int(math.floor((y - self.origin[1]) / self.resolution)),
            int(math.floor((x - self.origin[0]) / self.resolution)),
        )

    def inside(self, row: int, col: int) -> bool:
        """The cell is on the map."""
        rows, cols = self.shape
        return 0 <= row < rows and 0 <= col < cols

    def clearance_at(self, x: float, y: float) -> float:
        """Distance [m] from the point to the nearest obstacle cell (0 off the map)."""
        row, col = self.cell(x, y)
        return float(self.distance[row, col]) if self.inside(row, col) else 0.0


def footprint_points(footprint: Footprint, grown: float, spacing: float) -> np.ndarray:
    """Points (N, 2) [m] covering the footprint rectangle grown by ``grown``, ``spacing`` apart.

    Boundary and interior alike, in the base frame: an obstacle cell anywhere under the
    footprint falls on one of them.
    """
    (x0, x1), (y0, y1) = footprint
    x0, x1, y0, y1 = x0 - grown, x1 + grown, y0 - grown, y1 + grown
    nx = max(2, int(math.ceil((x1 - x0) / spacing)) + 1)
    ny = max(2, int(math.ceil((y1 - y0) / spacing)) + 1)
    gx, gy = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny))
    return np.column_stack([gx.ravel(), gy.ravel()])


def footprint_hits(costmap: Costmap, points: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """(P,) which of ``poses`` (P, 3: x, y, theta) put a footprint point on a blocked cell.

    ``points`` (N, 2) come from :func:`footprint_points`; off the map counts as blocked. Only
    the points that may hit are looked at: a blocked cell is at least the centre's clearance
    (less a cell and a half, for the cells' extent) from the centre.
    """
    hits = np.zeros(len(poses), dtype=bool)
    if not len(poses):
        return hits
    r = costmap.resolution
    n_rows, n_cols = costmap.shape
    rows0 = np.floor((poses[:, 1] - costmap.origin[1]) / r).astype(np.int64)
    cols0 = np.floor((poses[:, 0] - costmap.origin[0]) / r).astype(np.int64)
    on_map = (rows0 >= 0) & (rows0 < n_rows) & (cols0 >= 0) & (cols0 < n_cols)
    clear = np.where(
        on_map, costmap.distance[np.clip(rows0, 0, n_rows - 1), np.clip(cols0, 0, n_cols - 1)], 0.0
    )
    radii = np.hypot(points[:, 0], points[:, 1])
    pose_index, point_index = np.nonzero(radii[None, :] >= clear[:, None] - 1.5 * r)
    if not len(pose_index):
        return hits
    theta = poses[pose_index, 2]
    c, s = np.cos(theta), np.sin(theta)
    px, py = points[point_index, 0], points[point_index, 1]
    wx = poses[pose_index, 0] + c * px - s * py
    wy = poses[pose_index, 1] + s * px + c * py
    cols = np.floor((wx - costmap.origin[0]) / r).astype(np.int64)
    rows = np.floor((wy - costmap.origin[1]) / r).astype(np.int64)
    off = (rows < 0) | (rows >= n_rows) | (cols < 0) | (cols >= n_cols)
    hit = off | costmap.blocked[np.clip(rows, 0, n_rows - 1), np.clip(cols, 0, n_cols - 1)]
    hits[pose_index[hit]] = True
    return hits


def pose_array(poses: Sequence[Pose2D]) -> np.ndarray:
    """(P, 3) x, y, theta of poses."""
    return np.array([p.as_tuple() for p in poses], dtype=float).reshape(-1, 3)


__all__ = [
    "Costmap",
    "CostmapSettings",
    "footprint_hits",
    "footprint_points",
    "pose_array",
]
