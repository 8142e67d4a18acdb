"""The world's solids as coal collision shapes: prisms on circles and polygons, and boxes.

A circle's prism is a cylinder; a convex polygon's prism one convex hull; a concave polygon's
prism is cut into triangular prisms (earcut), each convex, so that every shape is one GJK/EPA
can measure exactly (coal's distance of two convex shapes is signed: negative is the depth of
penetration). No distance code of our own: coal measures, this module only builds the shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import mapbox_earcut
import numpy as np

from kinematics import Circle, Polygon, Prism


@dataclass(frozen=True)
class Solid:
    """One convex piece of the world: its coal shape and its pose in the world (4, 4)."""

    name: str  # the obstacle or object it belongs to
    shape: coal.ShapeBase
    worldMsolid: np.ndarray  # noqa: N815 (Pinocchio's aMb naming)
    centre: tuple[float, float]  # [m] of its footprint's bounding circle
    radius: float  # [m] of that circle


def _convex(points: np.ndarray) -> coal.ConvexBase:
    return coal.Convex.convexHull([np.asarray(p, dtype=float) for p in points], False, None)


def _is_convex(vertices: np.ndarray) -> bool:
    edges = np.roll(vertices, -1, axis=0) - vertices
    cross = (
        edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
        - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    )
    return bool((cross >= -1e-12).all() or (cross <= 1e-12).all())


def _prism_points(vertices: np.ndarray, bottom: float, top: float) -> np.ndarray:
    n = len(vertices)
    return np.vstack(
        [
            np.column_stack([vertices, np.full(n, bottom)]),
            np.column_stack([vertices, np.full(n, top)]),
        ]
    )


def prism_solids(prism: Prism) -> list[Solid]:
    """The convex pieces of a prism, in the world frame."""
    bottom, top, name = prism.bottom, prism.top, prism.name
    if isinstance(prism.shape, Circle):
        c = prism.shape
        pose = np.eye(4)
        pose[:3, 3] = (c.x, c.y, 0.5 * (bottom + top))
        return [Solid(name, coal.Cylinder(c.radius, top - bottom), pose, (c.x, c.y), c.radius)]
    assert isinstance(prism.shape, Polygon)
    vertices = prism.shape.array
    if _is_convex(vertices):
        pieces = [vertices]
    else:
        ring = np.ascontiguousarray(vertices, dtype=np.float64)
        triangles = mapbox_earcut.triangulate_float64(ring, np.array([len(ring)], dtype=np.uint32))
        pieces = [vertices[triangles[i : i + 3]] for i in range(0, len(triangles), 3)]
    out = []
    for piece in pieces:
        centre = piece.mean(axis=0)
        radius = float(np.linalg.norm(piece - centre, axis=1).max())
        shape = _convex(_prism_points(piece, bottom, top))
        out.append(Solid(name, shape, np.eye(4), (float(centre[0]), float(centre[1])), radius))
    return out


def box_solid(name: str, size: tuple[float, float, float], worldMbox: np.ndarray) -> Solid:  # noqa: N803
    """A box of ``size`` [m] (full lengths along its axes) at ``worldMbox`` (4, 4)."""
    centre = (float(worldMbox[0, 3]), float(worldMbox[1, 3]))
    return Solid(name, coal.Box(*size), worldMbox, centre, 0.5 * float(np.linalg.norm(size)))


def transform(pose: np.ndarray) -> coal.Transform3s:
    """A (4, 4) pose as coal's transform."""
    return coal.Transform3s(np.ascontiguousarray(pose[:3, :3]), np.ascontiguousarray(pose[:3, 3]))


def signed_distance(a: Solid, b: Solid) -> float:
    """Distance [m] between two solids; negative: the depth they overlap by."""
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    return float(
        coal.distance(
            a.shape, transform(a.worldMsolid), b.shape, transform(b.worldMsolid), request, result
        )
    )


__all__ = ["Solid", "box_solid", "prism_solids", "signed_distance", "transform"]
