"""A New Position the base can reach: base placements ranked by the cost of their path.

``MobileManipulator.place_base`` gives the base poses (collision-free, the target and its
pre-grasp reachable by IK) nearest the base; here each is weighed by the path the base would
drive to it on the map (its lower bound first, from one 2D cost field out of the start, so
that only the promising ones are planned in full), and the cheapest path wins. None with a
path means the mission cannot be done from here, whatever the arm could reach: the reason
names the placement that came closest and why its way is shut.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from kinematics import Circle, MobileManipulator, Polygon, Pose2D

from .costmap import pose_array
from .planner import LatticePlanner, PlannedPath, PlanningMap


@dataclass(frozen=True)
class PlacementPlan:
    """Outcome of :func:`plan_placement`."""

    success: bool
    base_pose: Pose2D | None
    q: np.ndarray | None  # (n,) [rad] the grasp's joints from there
    path: PlannedPath | None
    reason: str
    placements: int = 0  # base poses from which the arm reaches
    planned: int = 0  # of those, how many were planned to in full
    world: PlanningMap | None = None  # the map the paths were planned on


def plan_placement(
    manipulator: MobileManipulator,
    planner: LatticePlanner,
    target: np.ndarray,
    obstacles: Sequence[Circle | Polygon],
    start: Pose2D,
    *,
    cells: Iterable[tuple[float, float, float]] = (),
    clearance: float = 0.05,
    approach: float = 0.0,
    pose_tolerance: tuple[float, float] = (0.0, 0.0),
    solutions: int = 6,
    max_paths: int = 4,
    accept: Callable[[Pose2D, np.ndarray], bool] | None = None,
    way_in: float = 1.0,
) -> PlacementPlan:
    """The base placement for ``target`` (4, 4) with the cheapest path from ``start``.

    ``obstacles`` are the known map, ``cells`` sensed obstacle squares (x, y, side) [m]; the
    arm's side (IK, the pre-grasp ``approach``, reach from anywhere within ``pose_tolerance``
    (dxy [m], dtheta [rad]) of the pose, and ``accept``: a collision-free grasp from there)
    is :meth:`MobileManipulator.place_base`'s. At most ``max_paths`` placements are planned
    in full, in order of their lower bound.

    The base's clearance of a placement is judged exactly (``place_base``). The planner's
    grid is a few centimetres more cautious: the placements it sees clear are preferred (the
    grid checks their final turns too); if it sees none clear, it is cleared under them (as
    under the start), so that a pose exact geometry clears is never refused for the grid's
    caution. A path into a cleared placement is then judged by exact geometry too, its last
    ``way_in`` [m] and its final turn: the footprint keeps :data:`WAY_IN_CLEARANCE` from
    everything (the cleared cells let the grid pass a last leg or turn that sweeps the
    footprint into the table beside the placement, where LMRA's monitor stops). A way in that
    fails it is planned again to a staging pose, with a straight last leg (:func:`_staged_way_in`).
    """
    cells = list(cells)
    sensed = [Circle(x, y, side * math.sqrt(0.5)) for x, y, side in cells]
    placement = manipulator.place_base(
        target,
        [*obstacles, *sensed],
        start,
        clearance=clearance,
        approach=approach,
        solutions=solutions,
        pose_tolerance=pose_tolerance,
        accept=accept,
    )
    if not placement.success or not placement.options:
        return PlacementPlan(False, None, None, None, placement.reason)
    world = planner.prepare(obstacles, [start, *(pose for pose, _ in placement.options)], cells)
    if planner.collides(world, pose_array([start]))[0]:
        world = planner.cleared(world, start)  # closer to something than the clearance: off
    # the planner's grid is a few centimetres more cautious than place_base's exact geometry:
    # placements it sees clear come first (their final turns are checked on the grid); only
    # if it sees none clear is the grid cleared under them, so that exact geometry decides
    options = list(placement.options)
    hits = planner.collides(world, pose_array([pose for pose, _ in options]))
    cleared = bool(hits.all())
    if cleared:
        for pose, _ in options:
            world = planner.cleared(world, pose)
    else:
        options = [option for option, hit in zip(options, hits, strict=True) if not hit]
    exact = [*obstacles, *sensed]
    field = planner.cost_to_go(world, start)
    bounds = [_field_at(planner, world, field, pose) for pose, _ in options]
    order = sorted(range(len(options)), key=lambda i: (bounds[i], i))
    best: tuple[PlannedPath, int] | None = None
    closest: tuple[PlannedPath, int] | None = None
    planned = 0
    for i in order:
        if planned >= max_paths or not math.isfinite(bounds[i]):
            break
        if best is not None and bounds[i] >= best[0].cost:
            break  # no cheaper path can come
        path = planner.plan(world, start, options[i][0])
        planned += 1
        if path.success and cleared:
            tight = _tight_way_in(manipulator, planner, path, exact, way_in)
            if tight is not None:
                staged = _staged_way_in(manipulator, planner, world, start, path, exact, way_in)
                path = staged or replace(path, success=False, reason=tight)
        if path.success and (best is None or path.cost < best[0].cost):
            best = (path, i)
        elif not path.success and closest is None:
            closest = (path, i)
    if best is not None:
        path, i = best
        pose, q = options[i]
        return PlacementPlan(True, pose, q, path, "ok", len(options), planned, world)
    i = order[0]
    pose = options[i][0]
    why = closest[0].reason if closest is not None else "it is walled off from the start"
    reason = (
        f"no path to any base pose that reaches the target ({len(options)} found); the closest, "
        f"({pose.x:.2f}, {pose.y:.2f}, {math.degrees(pose.theta):.0f} deg): {why}"
    )
    return PlacementPlan(False, None, None, None, reason, len(options), planned, world)


WAY_IN_CLEARANCE = 0.03  # [m] LMRA's monitor stops nearer than this
STAGING = (0.5, 0.8)  # [m] a straight last leg's lengths, tried in turn (_staged_way_in)


def _staged_way_in(
    manipulator: MobileManipulator,
    planner: LatticePlanner,
    world: PlanningMap,
    start: Pose2D,
    tight: PlannedPath,
    obstacles: Sequence[Circle | Polygon],
    length: float,
) -> PlannedPath | None:
    """A way into ``tight``'s goal on a straight last leg, where the lattice's passed too near.

    The lattice comes into a goal the grid was cleared under from any side; beside a shelf
    or between a table and a bin, the side it chose may sweep the footprint within
    :data:`WAY_IN_CLEARANCE`. A base parks the way a driver does: it stops at a staging pose
    :data:`STAGING` behind the goal (or ahead of it, to back in), then drives straight along
    its heading into it. That leg is judged by exact geometry, the path to the staging pose
    by the grid, and the whole last ``length`` [m] by :func:`_tight_way_in`. None: no
    staging pose gives a way in.
    """
    goal = tight.poses[-1]
    for distance in STAGING:
        for sign in (1.0, -1.0):  # drive in forward, then back in
            staging = goal @ Pose2D(-sign * distance, 0.0, 0.0)
            leg = [Pose2D(*p) for p in planner.move_poses(staging, goal)]
            if len(manipulator.clear_poses(leg, obstacles, WAY_IN_CLEARANCE)) < len(leg):
                continue
            there = planner.plan(world, start, staging)
            if not there.success:
                continue
            path = replace(
                there,
                poses=(*there.poses, goal),
                length=there.length + distance,
                cost=there.cost + distance,
            )
            if _tight_way_in(manipulator, planner, path, obstacles, length) is None:
                return path
    return None


def _tight_way_in(
    manipulator: MobileManipulator,
    planner: LatticePlanner,
    path: PlannedPath,
    obstacles: Sequence[Circle | Polygon],
    length: float,
) -> str | None:
    """Why the last ``length`` [m] of ``path`` (and its final turn) pass too near, or None."""
    poses = path.poses
    goal = poses[-1]
    moves: list[np.ndarray] = []
    for a, b in zip(poses[-2::-1], poses[:0:-1], strict=True):  # from the goal back
        moves.append(planner.move_poses(a, b))
        if a.distance(goal) > length:
            break
    start = poses[0]
    near = [  # where it starts is not judged: it may stand nearer (and retraces its way out)
        Pose2D(float(x), float(y), float(t))
        for x, y, t in np.vstack(moves)
        if math.hypot(x - start.x, y - start.y) > 0.3
    ]
    clear = {id(p) for p in manipulator.clear_poses(near, obstacles, WAY_IN_CLEARANCE)}
    first = next((p for p in near if id(p) not in clear), None)
    if first is None:
        return None
    return (
        f"the way into ({goal.x:.2f}, {goal.y:.2f}) passes within {WAY_IN_CLEARANCE} m of an "
        f"obstacle at ({first.x:.2f}, {first.y:.2f}, {math.degrees(first.theta):.0f} deg)"
    )


def planning_map(
    manipulator: MobileManipulator,
    planner: LatticePlanner,
    obstacles: Sequence[Circle | Polygon],
    start: Pose2D,
    goal: Pose2D,
    cells: Iterable[tuple[float, float, float]] = (),
    clearance: float = 0.05,
) -> PlanningMap:
    """The planner's map from ``start`` to ``goal``, cleared under either where it must be.

    The grid is a few centimetres more cautious than exact geometry: a base that stands
    nearer something than the clearance (it has just grasped or placed beside a table) is
    cleared under where it stands, so that it may move off; a goal that exact geometry clears
    of the obstacles and the sensed cells by ``clearance`` [m] (a New Position, judged so) is
    cleared under too. Otherwise the grid decides, as everywhere between them.
    """
    cells = list(cells)
    world = planner.prepare(obstacles, [start, goal], cells)
    start_hit, goal_hit = planner.collides(world, pose_array([start, goal]))
    if start_hit:
        world = planner.cleared(world, start)
    sensed = [Circle(x, y, side * math.sqrt(0.5)) for x, y, side in cells]
    if goal_hit and manipulator.clear_poses([goal], [*obstacles, *sensed], clearance):
        world = planner.cleared(world, goal)
    return world


def _field_at(
    planner: LatticePlanner, world: PlanningMap, field: np.ndarray, pose: Pose2D
) -> float:
    """The 2D cost field's value at the lattice point nearest ``pose`` (inf off the map)."""
    i, j, _ = planner.lattice_state(world, pose)
    rows, cols = field.shape
    return float(field[j, i]) if 0 <= j < rows and 0 <= i < cols else math.inf


__all__ = ["PlacementPlan", "plan_placement", "planning_map"]
