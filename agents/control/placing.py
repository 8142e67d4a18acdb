"""Where an object can be put down: upright poses on a top, stable and clear of everything.

A place is the pose ``worldMobject`` (4, 4) of an object's centre once it stands on a top
(an obstacle's upper face). :func:`place_candidates` lists the places on a top for a box of
``size`` held upright at ``rotation``: turned about the vertical only (the hand keeps the
grasp's tilt, so the face the object stood on stays down), its footprint ``edge`` inside the
top (so its centre of mass is at least half its width plus ``edge`` inside it: stable), and
``clearance`` from every other solid. :func:`resting_height` is where a released object comes
to rest. Which place the arm reaches is the grasp test's (:class:`~.grasping.GraspTest` with
the approach from above).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from kinematics import Prism
from kinematics.frames import homogeneous, rot_z

from .solids import Solid, box_solid, signed_distance

DOWN = (0.0, 0.0, -1.0)  # a place's approach: straight down onto the top
YAWS = (0.0, 90.0, -90.0, 180.0, 45.0, -45.0, 135.0, -135.0)  # [deg] turns tried, in order
INSET = 0.10  # [m] inside a top's edge: where places are tried first
REST = 1e-4  # [m] a place's bottom stands this far above its top (no numerical contact)


@dataclass(frozen=True)
class PlaceCandidate:
    """The object's pose on the top, worldMobject (4, 4), and what it is, for logs."""

    name: str
    worldMobject: np.ndarray  # noqa: N815


def half_height(rotation: np.ndarray, size: Sequence[float]) -> float:
    """[m] from a box's centre down to its lowest point, at ``rotation`` (3, 3)."""
    return 0.5 * float(np.abs(np.asarray(rotation)[2]) @ np.asarray(size, dtype=float))


def footprint_corners(worldMobject: np.ndarray, size: Sequence[float]) -> np.ndarray:  # noqa: N803
    """(8, 2) the box's corners seen from above [m]."""
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    local = 0.5 * signs * np.asarray(size, dtype=float)
    corners: np.ndarray = (local @ worldMobject[:3, :3].T + worldMobject[:3, 3])[:, :2]
    return corners


def stands_on(top: Prism, worldMobject: np.ndarray, size: Sequence[float], edge: float) -> bool:  # noqa: N803
    """The box's footprint lies at least ``edge`` [m] inside the top's."""
    return bool((top.shape.inside_by(footprint_corners(worldMobject, size)) >= edge).all())


def blocked_by(
    box: Solid, solids: Sequence[Solid], support: str, clearance: float
) -> tuple[str, float] | None:
    """The first solid nearer the box than ``clearance`` [m] (its support's: entered), or None."""
    cx, cy = box.centre
    for solid in solids:
        gap = math.hypot(solid.centre[0] - cx, solid.centre[1] - cy) - solid.radius - box.radius
        if gap > clearance:
            continue  # bounding circles apart: no exact test
        distance = signed_distance(box, solid)
        limit = -REST if solid.name == support else clearance
        if distance < limit:
            return solid.name, distance
    return None


def way_down_blocked(
    worldMobject: np.ndarray,  # noqa: N803
    size: Sequence[float],
    solids: Sequence[Solid],
    support: str,
    drop: float,
    step: float = 0.005,
) -> str | None:
    """The solid a box coming straight down its last ``drop`` [m] onto ``worldMobject`` meets.

    The box of ``size`` [m] at every ``step`` [m] of its way down (its ``support`` may be
    touched, nothing entered): whatever the hand that holds it, a place under a board lower
    than the box's way down is out. None: the way down is clear.
    """
    box = (float(size[0]), float(size[1]), float(size[2]))
    for dz in np.arange(step, drop + 0.5 * step, step):
        lifted = worldMobject.copy()
        lifted[2, 3] += dz
        hit = blocked_by(box_solid("held", box, lifted), solids, support, 0.0)
        if hit is not None:
            return hit[0]
    return None


def place_candidates(
    top: Prism,
    size: Sequence[float],
    rotation: np.ndarray,
    solids: Sequence[Solid],
    *,
    edge: float = 0.01,
    clearance: float = 0.02,
    step: float = 0.04,
    yaws: Sequence[float] = YAWS,
    limit: int = 400,
    inset: float = INSET,
    toward: Sequence[float] | None = None,
    refusals: Counter[str] | None = None,
) -> Iterator[PlaceCandidate]:
    """Places on ``top`` for a box of ``size`` [m] held at ``rotation`` (3, 3), in order to try.

    Positions on a grid of ``step`` [m] (coarser on a large top, at most ``limit`` positions)
    over the top; at each, the box turned about the vertical by each of ``yaws`` [deg]; made
    as they are asked for. Kept: the footprint ``edge`` [m] inside the top, the box
    ``clearance`` [m] from every solid but its support (which it may touch, not enter).

    The order: positions about ``inset`` [m] inside the top's edge first (a hand's width in:
    the arm reaches them from beside the top; the centre of a deep table it may not), nearest
    ``toward`` (x, y) [m] (the robot) among those; then positions and turns taken together,
    the n-th position at its first turn before the first position at its n-th (a base that
    reaches neither the first position nor its turns then tries others). ``refusals`` counts
    the solids that ruled places out, by name.
    """
    x, y, r = top.shape.bounds
    step = max(step, 2.0 * r / math.sqrt(limit))
    ticks = np.arange(-math.floor(r / step), math.floor(r / step) + 1) * step
    grid = np.array([(x + dx, y + dy) for dx in ticks for dy in ticks])
    depth = top.shape.inside_by(grid)
    grid, depth = grid[depth > 0], depth[depth > 0]
    near = np.zeros(len(grid)) if toward is None else np.hypot(*(grid - toward[:2]).T)
    order = np.lexsort((near, np.round(np.abs(depth - inset) / step)))
    grid = grid[order]
    for total in range(len(grid) + len(yaws) - 1):
        for k in range(max(0, total - len(grid) + 1), min(total, len(yaws) - 1) + 1):
            px, py = grid[total - k]
            yaw = yaws[k]
            turned = rot_z(math.radians(yaw)) @ np.asarray(rotation)
            z = top.top + half_height(turned, size) + REST
            pose = homogeneous(turned, (float(px), float(py), z))
            if not stands_on(top, pose, size, edge):
                continue
            box = box_solid("placed", tuple(size), pose)  # type: ignore[arg-type]
            blocked = blocked_by(box, solids, top.name, clearance)
            if blocked is not None:
                if refusals is not None:
                    refusals[blocked[0]] += 1
                continue
            name = f"{top.name} at ({px:.2f}, {py:.2f}), turned {yaw:g} deg"
            yield PlaceCandidate(name, pose)


def resting_height(
    x: float,
    y: float,
    below: float,
    prisms: Sequence[Prism],
    boxes: Sequence[tuple[str, np.ndarray, Sequence[float]]] = (),
) -> tuple[float, str | None]:
    """Where something whose centre is over (x, y) [m] and whose bottom is at ``below`` rests.

    The highest top under (x, y) that is not above ``below`` (a prism's, or a box's of
    ``boxes``: (name, worldMbox, size)); the floor (0 m, None) if none. A box counts as a top
    if (x, y) lies on its footprint.
    """
    best, name = 0.0, None
    for prism in prisms:
        if best < prism.top <= below + REST and prism.under(x, y):
            best, name = prism.top, prism.name
    for box_name, pose, size in boxes:
        top = float(pose[2, 3]) + half_height(pose[:3, :3], size)
        if not best < top <= below + REST:
            continue
        local = pose[:3, :3].T @ (np.array([x, y, pose[2, 3]]) - pose[:3, 3])
        if (np.abs(local[:2]) <= 0.5 * np.asarray(size[:2])).all():
            best, name = top, box_name
    return best, name


__all__ = [
    "DOWN",
    "PlaceCandidate",
    "REST",
    "YAWS",
    "blocked_by",
    "footprint_corners",
    "half_height",
    "place_candidates",
    "resting_height",
    "stands_on",
    "way_down_blocked",
]
