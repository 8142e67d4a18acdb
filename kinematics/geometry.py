"""Planar obstacles (circles, polygons), their prisms, and footprint collision tests [m]."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

# a base's rectangle in its own frame [m]: ((x_min, x_max), (y_min, y_max))
Footprint = tuple[tuple[float, float], tuple[float, float]]


def _points(name: str, value: object) -> np.ndarray:
    pts = np.asarray(value, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise InvalidInputError(name, f"expected (N >= 3, 2) vertices, got shape {pts.shape}")
    if not np.isfinite(pts).all():
        raise InvalidInputError(name, "has non-finite vertices")
    return pts


def _segment_distances(point: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Distance from ``point`` (2,) to each edge of the closed polygon ``vertices`` (N, 2)."""
    a, b = vertices, np.roll(vertices, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - point, axis=1)


def point_in_polygon(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Even-odd rule: which of ``points`` (M, 2) lie inside the polygon ``vertices`` (N, 2)."""
    x, y = points[:, 0:1], points[:, 1:2]  # (M, 1)
    x1, y1 = vertices[:, 0], vertices[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    return (crosses & (x < x_at)).sum(axis=1) % 2 == 1


def _edges_intersect(p: np.ndarray, q: np.ndarray) -> bool:
    """True if any edge of closed polygon ``p`` crosses or touches any edge of ``q``."""
    a, b = p[:, None, :], np.roll(p, -1, axis=0)[:, None, :]  # (N, 1, 2)
    c, d = q[None, :, :], np.roll(q, -1, axis=0)[None, :, :]  # (1, M, 2)

    def cross(o: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (
            v[..., 0] - o[..., 0]
        )

    d1, d2 = cross(c, d, a), cross(c, d, b)
    d3, d4 = cross(a, b, c), cross(a, b, d)
    return bool((((d1 > 0) != (d2 > 0)) & ((d3 > 0) != (d4 > 0))).any())


_SMALL = 16  # vertices up to which a test runs on plain floats


def _inside(x: float, y: float, vertices: list[list[float]] | list[tuple[float, float]]) -> bool:
    """Even-odd rule for one point, on plain floats (as :func:`point_in_polygon`)."""
    inside = False
    x1, y1 = vertices[-1]
    for x2, y2 in vertices:
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
        x1, y1 = x2, y2
    return inside


def _closest_squared(x: float, y: float, vertices: list[list[float]]) -> float:
    """Squared distance from (x, y) to the closed polygon's edges, on plain floats."""
    best = math.inf
    ax, ay = vertices[-1]
    for bx, by in vertices:
        ex, ey = bx - ax, by - ay
        length = ex * ex + ey * ey
        t = ((x - ax) * ex + (y - ay) * ey) / length if length > 0.0 else 0.0
        t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
        dx, dy = ax + t * ex - x, ay + t * ey - y
        best = min(best, dx * dx + dy * dy)
        ax, ay = bx, by
    return best


def _edges_cross(p: list[tuple[float, float]], q: list[list[float]]) -> bool:
    """:func:`_edges_intersect` on plain floats (the same strict test)."""
    for i, (ax, ay) in enumerate(p):
        bx, by = p[(i + 1) % len(p)]
        for j, (cx, cy) in enumerate(q):
            dx, dy = q[(j + 1) % len(q)]
            d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
            d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
            d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
            if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)):
                return True
    return False


@dataclass(frozen=True)
class Circle:
    """A round obstacle: centre (x, y) [m] and radius [m]."""

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        if not (np.isfinite([self.x, self.y, self.radius]).all() and self.radius > 0):
            raise InvalidInputError("circle", f"needs a finite centre and radius > 0, got {self}")

    @property
    def bounds(self) -> tuple[float, float, float]:
        """Bounding circle (x, y, radius) [m]."""
        return (self.x, self.y, self.radius)

    def distance_to(self, points: np.ndarray) -> np.ndarray:
        """Distance (N,) [m] from each of ``points`` (N, 2) to the circle (0 inside)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.maximum(np.hypot(pts[:, 0] - self.x, pts[:, 1] - self.y) - self.radius, 0.0)

    def inside_by(self, points: np.ndarray) -> np.ndarray:
        """How far (N,) [m] each of ``points`` (N, 2) lies inside the circle (negative: out)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        inside: np.ndarray = self.radius - np.hypot(pts[:, 0] - self.x, pts[:, 1] - self.y)
        return inside

    def intersects(self, polygon: np.ndarray) -> bool:
        """True if the circle overlaps the closed polygon (N, 2)."""
        if len(polygon) <= _SMALL:  # a footprint: plain floats beat NumPy's overhead
            vertices = polygon.tolist()
            if _inside(self.x, self.y, vertices):
                return True
            return _closest_squared(self.x, self.y, vertices) < self.radius * self.radius
        centre = np.array([self.x, self.y])
        if point_in_polygon(centre[None], polygon)[0]:
            return True
        return bool(_segment_distances(centre, polygon).min() < self.radius)


@dataclass(frozen=True)
class Polygon:
    """A polygonal obstacle: vertices (N, 2) [m] in order (either winding)."""

    vertices: tuple[tuple[float, float], ...]

    def __init__(self, vertices: object) -> None:
        pts = _points("polygon", vertices)
        object.__setattr__(self, "vertices", tuple(map(tuple, pts.tolist())))
        object.__setattr__(self, "_array", pts)

    @property
    def bounds(self) -> tuple[float, float, float]:
        """Bounding circle (x, y, radius) [m] about the vertices' mean."""
        centre = self.array.mean(axis=0)
        return (
            float(centre[0]),
            float(centre[1]),
            float(np.linalg.norm(self.array - centre, axis=1).max()),
        )

    @property
    def array(self) -> np.ndarray:
        """Vertices as an (N, 2) array."""
        return self._array  # type: ignore[attr-defined]

    def distance_to(self, points: np.ndarray) -> np.ndarray:
        """Distance (N,) [m] from each of ``points`` (N, 2) to the polygon (0 inside)."""
        return np.maximum(-self.inside_by(points), 0.0)

    def inside_by(self, points: np.ndarray) -> np.ndarray:
        """How far (N,) [m] each of ``points`` (N, 2) lies inside the polygon (negative: out)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        a, b = self.array, np.roll(self.array, -1, axis=0)
        ab = b - a  # (E, 2) edges
        rel = pts[:, None, :] - a[None, :, :]  # (N, E, 2)
        t = np.clip(np.einsum("nek,ek->ne", rel, ab) / np.einsum("ek,ek->e", ab, ab), 0.0, 1.0)
        gap = np.linalg.norm(rel - t[..., None] * ab[None, :, :], axis=2).min(axis=1)
        inside: np.ndarray = np.where(point_in_polygon(pts, self.array), gap, -gap)
        return inside

    def intersects(self, polygon: np.ndarray) -> bool:
        """True if this polygon overlaps the closed polygon (N, 2)."""
        if len(polygon) * len(self.vertices) <= _SMALL * _SMALL:
            vertices, theirs = list(self.vertices), polygon.tolist()
            (x, y), (u, v) = theirs[0], vertices[0]
            inside = _inside(x, y, vertices) or _inside(u, v, theirs)
            return inside or _edges_cross(vertices, theirs)
        mine = self.array
        if point_in_polygon(polygon[:1], mine)[0] or point_in_polygon(mine[:1], polygon)[0]:
            return True
        return _edges_intersect(mine, polygon)


Obstacle = Circle | Polygon


@dataclass(frozen=True)
class Prism:
    """A solid: a planar ``shape`` standing from ``bottom`` to ``top`` [m] above the floor."""

    shape: Obstacle
    bottom: float
    top: float
    name: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.bottom) and math.isfinite(self.top)):
            raise InvalidInputError("prism", f"needs finite heights, got {self}")
        if not 0.0 <= self.bottom < self.top:
            raise InvalidInputError("prism", f"needs 0 <= bottom < top, got {self}")

    def spans(self, height: float) -> bool:
        """True if the solid stands at ``height`` [m] above the floor."""
        return self.bottom <= height <= self.top

    def under(self, x: float, y: float) -> bool:
        """True if the point (x, y) lies on the solid's footprint."""
        return bool(self.shape.distance_to(np.array([[x, y]]))[0] <= 0.0)


def near_obstacles(
    centres: np.ndarray, radius: float, obstacles: tuple[Obstacle, ...]
) -> np.ndarray:
    """(C, O) mask of the obstacles whose bounding circle is within ``radius`` [m] of a centre.

    Only those pairs of ``centres`` (C, 2) and obstacles are worth an exact test.
    """
    if not obstacles:
        return np.zeros((len(centres), 0), dtype=bool)
    bounds = np.array([obstacle.bounds for obstacle in obstacles])  # (O, 3)
    gap = np.linalg.norm(centres[:, None, :] - bounds[None, :, :2], axis=2) - bounds[None, :, 2]
    return gap < radius


def rectangle(x: tuple[float, float], y: tuple[float, float], margin: float = 0.0) -> np.ndarray:
    """Corners (4, 2), counter-clockwise, of [x0, x1] x [y0, y1] grown by ``margin`` [m]."""
    x0, x1, y0, y1 = x[0] - margin, x[1] + margin, y[0] - margin, y[1] + margin
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def footprint_clearance(
    polygon: np.ndarray, obstacles: list[Obstacle] | tuple[Obstacle, ...]
) -> float:
    """Smallest distance [m] between a closed polygon (N, 2) and any obstacle.

    0 if one touches or overlaps it, ``inf`` with no obstacles.
    """
    best = math.inf
    for obstacle in obstacles:
        if obstacle.intersects(polygon):
            return 0.0
        if isinstance(obstacle, Circle):
            centre = np.array([obstacle.x, obstacle.y])
            best = min(best, float(_segment_distances(centre, polygon).min()) - obstacle.radius)
        else:
            mine = obstacle.array
            gaps = [float(_segment_distances(p, polygon).min()) for p in mine]
            gaps += [float(_segment_distances(p, mine).min()) for p in polygon]
            best = min(best, *gaps)
    return best


class NearIndex:
    """Which obstacles may touch a disc of radius ``reach`` [m], by a precomputed grid.

    The broad phase of a footprint test (a footprint lies inside the disc of its farthest
    corner): each node of a square grid of ``cell`` [m] over the obstacles keeps the obstacles
    within ``reach`` plus half a cell's diagonal of it, exactly (each obstacle's own distance),
    so a point's nearest node names every obstacle within ``reach`` of the point, and most
    points name none. The grid covers the obstacles grown by ``reach`` and a cell: a point off
    it is near none.
    """

    MAX_NODES = 250_000  # a larger floor gets larger cells

    def __init__(self, obstacles: tuple[Obstacle, ...], reach: float, cell: float = 0.1) -> None:
        """Index ``obstacles`` for discs of radius ``reach`` [m] on a grid of ``cell`` [m]."""
        self.obstacles, self.reach = obstacles, reach
        self._candidates: dict[tuple[int, int], tuple[int, ...]] = {}
        self._origin = (0.0, 0.0)
        self._shape = (0, 0)
        if not obstacles:
            self.cell = cell
            return
        bounds = np.array([obstacle.bounds for obstacle in obstacles])  # (O, 3)
        grow = reach + cell
        lo = (bounds[:, :2] - bounds[:, 2:]).min(axis=0) - grow
        hi = (bounds[:, :2] + bounds[:, 2:]).max(axis=0) + grow
        cell = max(cell, math.sqrt(float(np.prod(hi - lo)) / self.MAX_NODES))
        self.cell = cell
        cols, rows = (np.ceil((hi - lo) / cell).astype(int) + 1).tolist()
        self._origin, self._shape = (float(lo[0]), float(lo[1])), (rows, cols)
        xs, ys = np.meshgrid(lo[0] + cell * np.arange(cols), lo[1] + cell * np.arange(rows))
        nodes = np.column_stack([xs.ravel(), ys.ravel()])  # (rows * cols, 2), row-major
        limit = reach + cell * math.sqrt(0.5)
        near: dict[int, list[int]] = {}
        for index, obstacle in enumerate(obstacles):
            x, y, radius = obstacle.bounds
            box = (np.abs(nodes[:, 0] - x) <= radius + limit) & (
                np.abs(nodes[:, 1] - y) <= radius + limit
            )
            ids = np.flatnonzero(box)
            close = ids[obstacle.distance_to(nodes[ids]) <= limit]
            for node in close.tolist():
                near.setdefault(node, []).append(index)
        self._candidates = {divmod(node, cols): tuple(ids) for node, ids in near.items()}

    def near(self, x: float, y: float) -> tuple[int, ...]:
        """Indices of the obstacles that may come within ``reach`` of (x, y) [m]."""
        rows, cols = self._shape
        col = round((x - self._origin[0]) / self.cell)
        row = round((y - self._origin[1]) / self.cell)
        if 0 <= row < rows and 0 <= col < cols:
            return self._candidates.get((row, col), ())
        return ()
