"""A global planner for the base: a state lattice over (x, y, theta) with the true footprint.

States lie on a lattice of ``step`` [m] (twice the costmap's cells) with 16 headings, the
directions of the integer vectors (1, 0), (2, 1), (1, 1), (1, 2), ... so that a straight move
along a heading ends on a lattice point (Nav2's state lattice does the same). The motions:

- a differential base moves straight ahead along its heading (1 or 3 lattice vectors), backs
  up (at ``reverse_cost`` times the length) or turns in place to the next heading: it must turn
  to move sideways;
- a holonomic base translates along any of the 16 directions whatever its heading (a sideways
  or backward one costs ``lateral_cost`` more per metre at 90 degrees off) and turns in place.

Every motion is checked with the footprint rectangle grown by the costmap's clearance: the
cells it sweeps are precomputed per heading (a lookup per motion, no geometry in the search).
The cost is the length, plus ``turn_cost`` per radian turned, plus the costmap's nearness
cost along the way. A* expands from the start, guided by the cost-to-go to the goal on a 2D
grid of the same step for a base centre that fits (its distance to every obstacle at least the
footprint's inscribed radius), a lower bound but for the lattice's coarser directions; every
``shot_every`` expansions it tries the direct way (turn, straight, turn; or straight, turn for
a holonomic base) and stops as soon as that is free. The path is then shortened: each
waypoint is joined to the farthest later one that a direct, collision-free move reaches.

Deterministic: the same map, start and goal give the same path (ties broken by insertion order).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from agents.errors import InvalidValueError
from kinematics import Circle, Polygon, Pose2D
from kinematics.frames import wrap_angle
from kinematics.geometry import Footprint

from .costmap import Costmap, CostmapSettings, footprint_hits, footprint_points, pose_array

DIRECTIONS = (
    (1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
    (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1),
)  # fmt: skip
HEADINGS = np.array([math.atan2(dy, dx) for dx, dy in DIRECTIONS])  # (16,) [rad]
_Key = tuple[int, int, int]  # a lattice state: x step, y step, heading index


@dataclass(frozen=True)
class PlannerSettings:
    """The search's settings (costs in metres of travel)."""

    turn_cost: float = 0.3  # [m/rad] turning in place
    reverse_cost: float = 3.0  # x the length, backing up (differential)
    lateral_cost: float = 0.3  # extra per metre at 90 deg off the heading (holonomic)
    long_move: int = 3  # lattice vectors in a long straight move (0: none)
    heuristic_weight: float = 1.2  # > 1 trades optimality for speed
    shot_nearness: float = 0.1  # a direct shot may cost this much more than its length
    shot_every: int = 10  # expansions between two tries of the direct way
    max_expansions: int = 60_000
    goal_tolerance: float = 0.08  # [m] the lattice point near the goal, for the last move

    def __post_init__(self) -> None:
        if self.turn_cost < 0 or self.reverse_cost < 1 or self.lateral_cost < 0:
            raise InvalidValueError("turn_cost >= 0, reverse_cost >= 1, lateral_cost >= 0")
        if self.heuristic_weight < 1 or self.shot_every < 1 or self.max_expansions < 1:
            raise InvalidValueError("heuristic_weight >= 1, shot_every >= 1, max_expansions >= 1")


@dataclass(frozen=True)
class PlannedPath:
    """A plan: ``poses`` from the start to the goal, or the reason there is none.

    Between two poses the base turns in place to the bearing of the next one, then drives
    straight to it (a differential base; ``pose.theta`` is the heading it arrives with) or
    translates to it while turning to its heading (a holonomic base).
    """

    success: bool
    poses: tuple[Pose2D, ...]
    reason: str = ""
    length: float = 0.0  # [m] travelled
    cost: float = 0.0  # [m] the search's cost (length, turns, nearness)
    planning_time: float = 0.0  # [s] wall
    expansions: int = 0


def leg_start(poses: Sequence[Pose2D], near: float = 1e-3) -> Pose2D | None:
    """Where a path's last leg starts: the last pose before its goal that is not at the goal.

    A planned path may end with a turn in place, a last pose at the goal's position (within
    ``near`` [m]) turned a little: the leg the base came in on starts before it. None: the
    path never leaves the goal's position.
    """
    if not poses:
        return None
    goal = poses[-1]
    return next((p for p in reversed(poses[:-1]) if p.distance(goal) > near), None)


def way_back(at: Pose2D, came_from: Pose2D, holonomic: bool, length: float = 0.5) -> Pose2D | None:
    """Where a base at ``at`` gets back to by retracing ``length`` [m] of the leg it came in on.

    The leg ran straight from ``came_from`` to ``at`` (a differential base drove it facing its
    bearing, then turned in place; a holonomic base turned as it translated). Retracing it is
    a turn back to the leg's heading and a straight back-up (differential), or the translation
    and turn undone (holonomic): the way in was clear, so this way out is too. None: no leg.
    """
    dx, dy = at.x - came_from.x, at.y - came_from.y
    leg = math.hypot(dx, dy)
    if leg < 1e-6:
        return None
    back = min(length, leg) / leg
    x, y = at.x - back * dx, at.y - back * dy
    if holonomic:
        return Pose2D(x, y, wrap_angle(at.theta + back * wrap_angle(came_from.theta - at.theta)))
    bearing = math.atan2(dy, dx)
    forward = math.cos(wrap_angle(bearing - at.theta)) >= 0  # it drove in facing ahead (planner)
    return Pose2D(x, y, bearing if forward else wrap_angle(bearing + math.pi))


@dataclass(frozen=True)
class _Motion:
    """A lattice motion from a heading: its move, turn, cost and the cells it sweeps."""

    di: int  # lattice steps in x
    dj: int  # lattice steps in y
    dk: int  # heading index change
    length: float  # [m]
    cost: float  # [m] before nearness
    rows: np.ndarray  # swept cells relative to the start cell (collision grid)
    cols: np.ndarray


@dataclass
class PlanningMap:
    """The costmap of one plan (or of several from the same map), with what the search needs."""

    costmap: Costmap
    fit: np.ndarray  # (lattice rows, cols) a base centre can be here
    nearness: np.ndarray  # (lattice rows, cols) extra cost per metre
    padded: np.ndarray  # blocked cells, padded with blocked cells by ``pad``
    pad: int


class LatticePlanner:
    """Plans base paths on a costmap for one footprint and drive (see the module's docstring)."""

    def __init__(
        self,
        footprint: Footprint,
        holonomic: bool,
        costmap: CostmapSettings | None = None,
        settings: PlannerSettings | None = None,
    ) -> None:
        """Precompute the motions and their swept cells (a few tenths of a second, once).

        Without ``settings``, a holonomic base's search weighs its heuristic 1.5: the 2D
        cost-to-go leaves out the extra ``lateral_cost`` of moving off the heading (up to 0.3
        per metre), and at 1.2 the search spread over headings, 7600 expansions (p95) and
        0.36 s on 20 x 20 m floors against 220 and 0.13 s, for paths 5 % dearer.
        """
        costmap = costmap or CostmapSettings()
        settings = settings or PlannerSettings(heuristic_weight=1.5 if holonomic else 1.2)
        self.footprint, self.holonomic = footprint, holonomic
        self.costmap_settings, self.settings = costmap, settings
        self.resolution = costmap.resolution
        self.step = 2 * costmap.resolution  # [m] lattice spacing
        (x0, x1), (y0, y1) = footprint
        grown = costmap.clearance
        self.inscribed = min(-x0, x1, -y0, y1) + grown
        self.circumscribed = max(math.hypot(x, y) for x in (x0, x1) for y in (y0, y1)) + grown
        self.points = footprint_points(footprint, grown, 0.7 * costmap.resolution)
        self.motions = [self._motions_from(k) for k in range(len(HEADINGS))]
        self.pad = 2 + max(
            int(max(np.abs(m.rows).max(), np.abs(m.cols).max()))
            for motions in self.motions
            for m in motions
        )

    # -- precomputation ------------------------------------------------------------------------

    def _cells(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cells (rows, cols) swept by the grown footprint at ``poses`` (P, 3) about (0, 0).

        The lattice point is the centre of cell (0, 0); each footprint is filled, edges
        included, on a local grid, so that a cell it touches at all counts.
        """
        r = self.resolution
        corners = np.array(
            [
                [self.footprint[0][0], self.footprint[1][0]],
                [self.footprint[0][1], self.footprint[1][0]],
                [self.footprint[0][1], self.footprint[1][1]],
                [self.footprint[0][0], self.footprint[1][1]],
            ]
        )
        g = self.costmap_settings.clearance
        corners = corners + np.array([[-g, -g], [g, -g], [g, g], [-g, g]])
        half = int(math.ceil((self.circumscribed + np.abs(poses[:, :2]).max()) / r)) + 2
        image = np.zeros((2 * half + 1, 2 * half + 1), np.uint8)
        for x, y, theta in poses:
            c, s = math.cos(theta), math.sin(theta)
            world = corners @ np.array([[c, s], [-s, c]]) + (x, y)
            pixels = np.round((world / r + half) * 16).astype(np.int32)  # cell centres at integers
            cv2.fillPoly(image, [pixels], 1, cv2.LINE_8, 4)
            cv2.polylines(image, [pixels], True, 1, 1, cv2.LINE_8, 4)
        rows, cols = np.nonzero(image)
        return (rows - half).astype(np.int64), (cols - half).astype(np.int64)

    def _motions_from(self, k: int) -> list[_Motion]:
        s, r = self.step, self.resolution
        theta = float(HEADINGS[k])
        out = []

        def translation(dx: int, dy: int, cost_per_m: float) -> None:
            length = math.hypot(dx, dy) * s
            samples = max(2, int(math.ceil(length / (0.5 * r))) + 1)
            t = np.linspace(0.0, 1.0, samples)[:, None]
            poses = np.column_stack([t * dx * s, t * dy * s, np.full(samples, theta)])
            rows, cols = self._cells(poses)
            out.append(_Motion(dx, dy, 0, length, length * cost_per_m, rows, cols))

        if self.holonomic:
            for dx, dy in DIRECTIONS:
                off = abs(math.sin(wrap_angle(math.atan2(dy, dx) - theta)))
                backward = math.cos(wrap_angle(math.atan2(dy, dx) - theta)) < 0
                penalty = 1.0 + self.settings.lateral_cost * (1.0 if backward else off)
                translation(dx, dy, penalty)
        else:
            dx, dy = DIRECTIONS[k]
            translation(dx, dy, 1.0)
            if self.settings.long_move > 1:
                n = self.settings.long_move
                translation(n * dx, n * dy, 1.0)
            translation(-dx, -dy, self.settings.reverse_cost)
        for dk in (-1, 1):
            target = float(HEADINGS[(k + dk) % len(HEADINGS)])
            turn = wrap_angle(target - theta)
            samples = max(2, int(math.ceil(abs(turn) / math.radians(2.0))) + 1)
            angles = theta + np.linspace(0.0, turn, samples)
            poses = np.column_stack([np.zeros(samples), np.zeros(samples), angles])
            rows, cols = self._cells(poses)
            out.append(_Motion(0, 0, dk, 0.0, self.settings.turn_cost * abs(turn), rows, cols))
        return out

    # -- the map -------------------------------------------------------------------------------

    def prepare(
        self,
        obstacles: Sequence[Circle | Polygon],
        places: Iterable[Pose2D],
        cells: Iterable[tuple[float, float, float]] = (),
    ) -> PlanningMap:
        """The costmap around ``obstacles`` and ``places`` (start, goals), sensed ``cells``."""
        costmap = Costmap.of(obstacles, [(p.x, p.y) for p in places], self.costmap_settings, cells)
        return self._planning_map(costmap)

    def _planning_map(self, costmap: Costmap) -> PlanningMap:
        """The search's grids of ``costmap``."""
        lattice_distance = costmap.distance[::2, ::2]
        fit = lattice_distance >= self.inscribed
        gap = np.maximum(lattice_distance - self.inscribed, 0.0)
        cs = self.costmap_settings
        nearness = cs.proximity_weight * np.maximum(0.0, 1.0 - gap / cs.inflation) ** 2
        padded = np.pad(costmap.blocked, self.pad, constant_values=True)
        return PlanningMap(costmap, fit, nearness, padded, self.pad)

    def cleared(self, world: PlanningMap, pose: Pose2D) -> PlanningMap:
        """``world`` without the obstacle cells under the grown footprint at ``pose``.

        For a base standing closer to something than the clearance: it may move off from
        there (turning by up to 30 degrees where it stands), and the rest of the map keeps the
        clearance. The follower's live check of every command keeps it off what is really
        there.
        """
        c = world.costmap
        x, y, theta = pose.as_tuple()
        angles = theta + np.radians(np.arange(-30.0, 31.0, 5.0))[:, None]  # room to turn a little
        px, py = self.points[None, :, 0], self.points[None, :, 1]
        wx = x + np.cos(angles) * px - np.sin(angles) * py
        wy = y + np.sin(angles) * px + np.cos(angles) * py
        cols = np.floor((wx.ravel() - c.origin[0]) / c.resolution).astype(int)
        rows = np.floor((wy.ravel() - c.origin[1]) / c.resolution).astype(int)
        n_rows, n_cols = c.shape
        keep = (rows > 0) & (rows < n_rows - 1) & (cols > 0) & (cols < n_cols - 1)
        blocked = c.blocked.copy()
        blocked[rows[keep], cols[keep]] = False
        cleared = self._planning_map(Costmap(c.origin, c.resolution, blocked))
        i, j, _ = self.lattice_state(cleared, pose)
        rows_l, cols_l = cleared.fit.shape
        reach = int(math.ceil(self.inscribed / self.step))
        for jj in range(max(0, j - reach), min(rows_l, j + reach + 1)):
            for ii in range(max(0, i - reach), min(cols_l, i + reach + 1)):
                centre = self._pose(cleared, ii, jj, 0)
                if math.hypot(centre.x - pose.x, centre.y - pose.y) <= self.inscribed:
                    cleared.fit[jj, ii] = True  # where the base stands, a centre fits
        return cleared

    def lattice_state(self, world: PlanningMap, pose: Pose2D) -> tuple[int, int, int]:
        """The lattice state nearest ``pose``: (i, j, heading index)."""
        c = world.costmap
        i = int(round((pose.x - c.origin[0]) / self.step - 0.25))
        j = int(round((pose.y - c.origin[1]) / self.step - 0.25))
        k = self._heading_index(pose.theta)
        return i, j, k

    def _pose(self, world: PlanningMap, i: int, j: int, k: int) -> Pose2D:
        """The world pose of lattice state (i, j, k): the centre of collision cell (2j, 2i)."""
        c = world.costmap
        return Pose2D(
            c.origin[0] + (2 * i + 0.5) * self.resolution,
            c.origin[1] + (2 * j + 0.5) * self.resolution,
            float(HEADINGS[k]),
        )

    def cost_to_go(self, world: PlanningMap, goal: Pose2D) -> np.ndarray:
        """(lattice rows, cols) cost [m] from each lattice point to the goal's (inf: no way).

        8-connected over the points where a base centre fits, each step's length weighted by
        the nearness cost of where it goes.
        """
        rows, cols = world.fit.shape
        index = np.arange(rows * cols).reshape(rows, cols)
        fit = world.fit.ravel()
        weight = 1.0 + world.nearness.ravel()
        sources, targets, costs = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            a = index[max(0, -dr) : rows - max(0, dr), max(0, -dc) : cols - max(0, dc)].ravel()
            b = index[
                max(0, dr) : rows + min(0, dr) or None, max(0, dc) : cols + min(0, dc) or None
            ]
            b = b.ravel()
            ok = fit[a] & fit[b]
            length = self.step * math.hypot(dr, dc)
            sources.append(a[ok])
            targets.append(b[ok])
            costs.append(length * 0.5 * (weight[a[ok]] + weight[b[ok]]))
        graph = csr_matrix(
            (np.concatenate(costs), (np.concatenate(sources), np.concatenate(targets))),
            shape=(rows * cols, rows * cols),
        )
        c = world.costmap
        fi = (goal.x - c.origin[0]) / self.step - 0.25
        fj = (goal.y - c.origin[1]) / self.step - 0.25
        near = [  # the lattice points about the goal where a base centre fits
            index[j, i]
            for i in range(math.floor(fi) - 1, math.floor(fi) + 3)
            for j in range(math.floor(fj) - 1, math.floor(fj) + 3)
            if 0 <= j < rows and 0 <= i < cols and fit[index[j, i]]
        ]
        if not near:
            return np.full((rows, cols), np.inf)
        distances = dijkstra(graph, directed=False, indices=near, min_only=True)
        return np.asarray(distances, dtype=float).reshape(rows, cols)

    # -- collision checks of arbitrary moves ---------------------------------------------------

    def collides(self, world: PlanningMap, poses: np.ndarray) -> np.ndarray:
        """(P,) which of ``poses`` (P, 3) put the grown footprint on an obstacle."""
        return footprint_hits(world.costmap, self.points, poses)

    def move_poses(self, a: Pose2D, b: Pose2D, join: bool = False) -> np.ndarray:
        """Poses (P, 3) every half cell (and 2 degrees) along the move from ``a`` to ``b``.

        Differential: turn at ``a`` to the bearing of ``b`` (or to its reverse, if ``b`` lies
        behind ``b.theta``: backing up), drive straight, turn at ``b`` to ``b.theta``.
        Holonomic: translate while turning from ``a.theta`` to ``b.theta``. ``join``: the few
        centimetres from the exact start to a lattice point, checked as a shift of the
        footprint and a turn (a follower takes them up in its first metres of pursuit).
        """
        r = 0.5 * self.resolution
        dx, dy = b.x - a.x, b.y - a.y
        distance = math.hypot(dx, dy)
        if join and not self.holonomic:
            t = np.linspace(0.0, 1.0, max(2, int(math.ceil(distance / r)) + 1))
            shift = np.column_stack([a.x + t * dx, a.y + t * dy, np.full(len(t), a.theta)])
            return np.vstack([shift, _spin(b.x, b.y, a.theta, b.theta)])
        if self.holonomic:
            turn = wrap_angle(b.theta - a.theta)
            n = max(2, int(math.ceil(max(distance / r, abs(turn) / math.radians(2.0)))) + 1)
            t = np.linspace(0.0, 1.0, n)
            return np.column_stack([a.x + t * dx, a.y + t * dy, a.theta + t * turn])
        heading = _travel_heading(a, b)
        parts = [_spin(a.x, a.y, a.theta, heading)]
        if distance > 1e-9:
            t = np.linspace(0.0, 1.0, max(2, int(math.ceil(distance / r)) + 1))
            parts.append(np.column_stack([a.x + t * dx, a.y + t * dy, np.full(len(t), heading)]))
        parts.append(_spin(b.x, b.y, heading, b.theta))
        return np.vstack(parts)

    def free_move(
        self, world: PlanningMap, a: Pose2D, b: Pose2D, join: bool = False, chunk: int = 48
    ) -> bool:
        """The move from ``a`` to ``b`` (see :meth:`move_poses`) touches no obstacle.

        Checked ``chunk`` poses at a time from ``a``: a blocked move stops at its first hit.
        """
        poses = self.move_poses(a, b, join)
        return not any(
            self.collides(world, poses[i : i + chunk]).any() for i in range(0, len(poses), chunk)
        )

    def move_cost(self, world: PlanningMap, a: Pose2D, b: Pose2D) -> float:
        """The search's cost of a direct move [m]: length weighted by nearness along, turns."""
        if self.holonomic:
            turns = abs(wrap_angle(b.theta - a.theta))
        else:
            heading = _travel_heading(a, b)
            turns = abs(wrap_angle(heading - a.theta)) + abs(wrap_angle(b.theta - heading))
        return self._weighted_length(world, a, b) + self.settings.turn_cost * turns

    def _weighted_length(self, world: PlanningMap, a: Pose2D, b: Pose2D) -> float:
        """The length of the straight move [m] times (1 + the mean nearness along it)."""
        length = a.distance(b)
        n = max(2, int(math.ceil(length / self.step)) + 1)
        t = np.linspace(0.0, 1.0, n)
        c = world.costmap
        rows, cols = world.nearness.shape
        j = np.clip(((a.y + t * (b.y - a.y) - c.origin[1]) / self.step).astype(int), 0, rows - 1)
        i = np.clip(((a.x + t * (b.x - a.x) - c.origin[0]) / self.step).astype(int), 0, cols - 1)
        return length * (1.0 + float(world.nearness[j, i].mean()))

    def _clear_shot(self, world: PlanningMap, a: Pose2D, b: Pose2D) -> bool:
        """The direct way from ``a`` to ``b`` is free and keeps away from obstacles.

        Nearness may add at most ``shot_nearness`` of its length: a shot that grazes something
        is left to the search, which weighs the ways round.
        """
        budget = a.distance(b) * (1.0 + self.settings.shot_nearness)
        return self._weighted_length(world, a, b) <= budget + 1e-9 and self.free_move(world, a, b)

    def path_cost(self, world: PlanningMap, poses: Sequence[Pose2D]) -> float:
        """:meth:`move_cost` summed along waypoints [m]."""
        return sum(self.move_cost(world, a, b) for a, b in itertools.pairwise(poses))

    # -- the search ----------------------------------------------------------------------------

    def plan(
        self,
        world: PlanningMap,
        start: Pose2D,
        goal: Pose2D,
        heuristic: np.ndarray | None = None,
    ) -> PlannedPath:
        """A path from ``start`` to ``goal`` on ``world`` (see the module's docstring).

        ``heuristic``: :meth:`cost_to_go` of this goal, when it is already known.
        """
        began = time.perf_counter()

        def failed(reason: str, expansions: int = 0) -> PlannedPath:
            elapsed = time.perf_counter() - began
            return PlannedPath(False, (), reason, planning_time=elapsed, expansions=expansions)

        start_hit, goal_hit = self.collides(world, pose_array([start, goal]))
        if start_hit:  # the base stands there, closer to something than the clearance (it
            world = self.cleared(world, start)  # stopped short of it): let it move off
        if goal_hit:
            return failed(f"the goal {_fmt(goal)} is in collision with the footprint")
        if self._clear_shot(world, start, goal):
            return self._done(world, [start, goal], began, 0, self.move_cost(world, start, goal))
        h = self.cost_to_go(world, goal) if heuristic is None else heuristic
        rows, cols = world.fit.shape
        weight = self.settings.heuristic_weight
        order = itertools.count()
        best: dict[_Key, float] = {}
        parent: dict[_Key, _Key | None] = {}  # None: joined to the exact start
        heap: list[tuple[float, int, _Key]] = []
        for key in self._near(world, start):  # the exact start joins its lattice neighbours
            i, j, k = key
            pose = self._pose(world, i, j, k)
            if not math.isfinite(h[j, i]) or not self.free_move(world, start, pose, join=True):
                continue
            cost = self.move_cost(world, start, pose)
            if cost < best.get(key, math.inf):
                best[key], parent[key] = cost, None
                heapq.heappush(heap, (cost + weight * float(h[j, i]), next(order), key))
        if not heap:
            return failed(
                f"no way from {_fmt(start)} to {_fmt(goal)}: a base of this footprint cannot "
                f"get there on the map (it is walled off, or every way is narrower than "
                f"{2 * self.inscribed:.2f} m)"
            )
        closed: set[_Key] = set()
        expansions = 0
        padded, pad = world.padded, world.pad
        near_goal = 2.5 * self.step
        while heap:
            _, _, key = heapq.heappop(heap)
            if key in closed:
                continue
            closed.add(key)
            i, j, k = key
            g = best[key]
            pose = self._pose(world, i, j, k)
            if (pose.distance(goal) <= near_goal and self.free_move(world, pose, goal)) or (
                expansions % self.settings.shot_every == 0 and self._clear_shot(world, pose, goal)
            ):
                chain = self._chain(world, parent, key)
                cost = g + self.move_cost(world, pose, goal)
                return self._done(world, [start, *chain, goal], began, expansions, cost)
            expansions += 1
            if expansions > self.settings.max_expansions:
                return failed(
                    f"no path found within {self.settings.max_expansions} expansions", expansions
                )
            r0, c0 = 2 * j + pad, 2 * i + pad
            for motion in self.motions[k]:
                ni, nj = i + motion.di, j + motion.dj
                if not (0 <= nj < rows and 0 <= ni < cols) or not math.isfinite(h[nj, ni]):
                    continue
                successor = (ni, nj, (k + motion.dk) % len(HEADINGS))
                if successor in closed:
                    continue
                cost = g + motion.cost + motion.length * float(world.nearness[nj, ni])
                if cost >= best.get(successor, math.inf):
                    continue
                if padded[motion.rows + r0, motion.cols + c0].any():
                    continue
                best[successor], parent[successor] = cost, key
                heapq.heappush(heap, (cost + weight * float(h[nj, ni]), next(order), successor))
        return failed(
            f"no path from {_fmt(start)} to {_fmt(goal)} for this footprint: every way is "
            f"blocked ({expansions} states searched)",
            expansions,
        )

    def _near(self, world: PlanningMap, pose: Pose2D) -> list[_Key]:
        """The lattice states around ``pose``: 4 points, its nearest heading and the two next."""
        c = world.costmap
        fi = (pose.x - c.origin[0]) / self.step - 0.25
        fj = (pose.y - c.origin[1]) / self.step - 0.25
        k = self._heading_index(pose.theta)
        n = len(HEADINGS)
        return [
            (i, j, (k + dk) % n)
            for i in (math.floor(fi), math.floor(fi) + 1)
            for j in (math.floor(fj), math.floor(fj) + 1)
            for dk in (0, -1, 1)
            if 0 <= j < world.fit.shape[0] and 0 <= i < world.fit.shape[1]
        ]

    @staticmethod
    def _heading_index(theta: float) -> int:
        """The lattice heading nearest ``theta``."""
        return int(np.argmin(np.abs(np.angle(np.exp(1j * (HEADINGS - theta))))))

    def _chain(
        self, world: PlanningMap, parent: dict[_Key, _Key | None], key: _Key
    ) -> list[Pose2D]:
        """The lattice poses from the one joined to the start to ``key``."""
        keys: list[_Key] = []
        node: _Key | None = key
        while node is not None:
            keys.append(node)
            node = parent[node]
        return [self._pose(world, *k) for k in reversed(keys)]

    def _done(
        self, world: PlanningMap, poses: list[Pose2D], began: float, expansions: int, cost: float
    ) -> PlannedPath:
        path = self.shorten(world, poses)
        length = sum(a.distance(b) for a, b in itertools.pairwise(path))
        turns = sum(abs(wrap_angle(b.theta - a.theta)) for a, b in itertools.pairwise(path))
        return PlannedPath(
            True,
            tuple(path),
            "ok",
            length,
            max(cost, length + self.settings.turn_cost * turns),
            time.perf_counter() - began,
            expansions,
        )

    def shorten(self, world: PlanningMap, poses: Sequence[Pose2D]) -> list[Pose2D]:
        """Join each waypoint to the farthest later one a direct free move reaches.

        Only where that is no dearer than the way it replaces (nearness counted): a shortcut
        does not graze an obstacle the search kept away from. A shortened waypoint faces the
        way it is reached, so the turn at it changes; if one of those turns is not free, the
        path stays as searched.
        """
        poses = _merge(list(poses))
        out = [poses[0]]
        i = 0
        while i < len(poses) - 1:
            j = len(poses) - 1
            while j > i + 1:
                a, b = out[-1], poses[j]
                candidate = b if self.holonomic else Pose2D(b.x, b.y, _bearing(a, b, b.theta))
                way = [a, *poses[i + 1 : j + 1]]
                if self.move_cost(world, a, candidate) <= self.path_cost(
                    world, way
                ) + 1e-9 and self.free_move(world, a, candidate):
                    break
                j -= 1
            b = poses[j]
            if j > i + 1 and not self.holonomic:
                b = Pose2D(b.x, b.y, _bearing(out[-1], b, b.theta))
            out.append(b)
            i = j
        if out[-1] != poses[-1]:
            out.append(poses[-1])  # the goal's own heading
        out = _merge(out)
        first = poses[1] if len(poses) > 1 else None  # the start's join, checked as one
        for a, b in itertools.pairwise(out):
            if not (a is out[0] and b == first) and not self.free_move(world, a, b):
                return poses
        return out


def _travel_heading(a: Pose2D, b: Pose2D) -> float:
    """The heading a differential base drives from ``a`` to ``b`` with: forward or backing up."""
    dx, dy = b.x - a.x, b.y - a.y
    if math.hypot(dx, dy) < 1e-9:
        return a.theta
    heading = math.atan2(dy, dx)
    if math.cos(wrap_angle(heading - b.theta)) < 0 and math.cos(wrap_angle(heading - a.theta)) < 0:
        return wrap_angle(heading + math.pi)  # b is behind: back up to it
    return heading


def _spin(x: float, y: float, theta: float, to: float) -> np.ndarray:
    """Poses (n, 3) turning in place at (x, y) from ``theta`` to ``to``, every 2 degrees."""
    turn = wrap_angle(to - theta)
    n = max(2, int(math.ceil(abs(turn) / math.radians(2.0))) + 1)
    return np.column_stack([np.full(n, x), np.full(n, y), theta + np.linspace(0.0, turn, n)])


def _bearing(a: Pose2D, b: Pose2D, fallback: float) -> float:
    """The heading of a straight move from ``a`` to ``b`` (``fallback`` if they coincide)."""
    dx, dy = b.x - a.x, b.y - a.y
    return fallback if math.hypot(dx, dy) < 1e-9 else math.atan2(dy, dx)


def _merge(poses: list[Pose2D]) -> list[Pose2D]:
    """Drop the waypoints that repeat the one before, or lie on a straight run through them."""
    out: list[Pose2D] = []
    for pose in poses:
        if out and out[-1].distance(pose) < 1e-9 and _same(out[-1].theta, pose.theta):
            continue
        if len(out) >= 2 and _straight_on(out[-2], out[-1], pose):
            out[-1] = pose
            continue
        out.append(pose)
    return out


def _same(a: float, b: float) -> bool:
    return abs(wrap_angle(a - b)) < 1e-9


def _straight_on(a: Pose2D, b: Pose2D, c: Pose2D) -> bool:
    """``b`` lies on the straight move from ``a`` to ``c`` at one heading: it adds nothing."""
    if not (_same(a.theta, b.theta) and _same(b.theta, c.theta)):
        return False
    abx, aby, bcx, bcy = b.x - a.x, b.y - a.y, c.x - b.x, c.y - b.y
    cross = abx * bcy - aby * bcx
    return abs(cross) < 1e-9 and abx * bcx + aby * bcy > 0


def _fmt(pose: Pose2D) -> str:
    return f"({pose.x:.2f}, {pose.y:.2f}, {math.degrees(pose.theta):.0f} deg)"


__all__ = [
    "DIRECTIONS",
    "HEADINGS",
    "LatticePlanner",
    "PlannedPath",
    "PlannerSettings",
    "PlanningMap",
    "leg_start",
    "way_back",
]
