"""Benchmark of the grasp mission on generated floors; the last line is one JSON object.

    python bench/layouts.py [--n N] [--seed S] [--quick] [--keep DIR]

Generates grasp missions in families, as a new user would write them: a 0.4 m table (top
0.645 m) with the cube 2.5-7 m away in some direction, the paper's grasp orientation turned
about the world z, a random start heading, the ULM arm on the differential RobuTER (or, one
layout in four, on the mecanum base):

- ``open``: open floor with 1-6 round or square obstacles, at least 0.9 m free between any two;
- ``room``: the table in a room whose only doorway (0.9-1.2 m) is in a side wall, off the
  straight line;
- ``u_trap``: a U-shaped trap open toward the start, the table behind it;
- ``corridor``: a long wall across the way with a corridor (1.2-1.6 m wide) through it;
- ``clutter``: 10-16 small obstacles;
- impossible ones: ``walled_in`` (walls all round the table), ``too_high`` (the cube 2-2.6 m
  up, on a pillar), ``inside_obstacle`` (the cube on the middle of a 2.2-3 m block's top).

Each runs through ``mobman launch FILE --json`` (seven processes, real Zenoh). Reported per
family: accomplished (or, impossible ones, refused with exit 3 before the base moved),
collisions (the simulator's contacts, from the report: the base cannot enter an obstacle, so
contact is counted where it happens) and the least ground-truth clearance (from the log),
wall and robot time (median, p95), the planned path over the straight line and over the
shortest way (a disc of the footprint's half width on a 5 cm grid: a lower bound), planning
time (p50, p95). Apart: the planner alone on 20 x 20 m floors at 5 cm cells.
Layouts go round the families in order: N = 100 gives 12 or 13 of each. Quick: one of each.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _launch import launch  # noqa: E402
from _report import report  # noqa: E402

from agents.control.costmap import Costmap, CostmapSettings  # noqa: E402
from agents.control.planner import LatticePlanner  # noqa: E402
from agents.mission.record import BaseRecord  # noqa: E402
from agents.robot.world import WorldSpec  # noqa: E402
from kinematics import Circle, Polygon, Pose2D  # noqa: E402

FEASIBLE = ("open", "room", "u_trap", "corridor", "clutter")
IMPOSSIBLE = ("walled_in", "too_high", "inside_obstacle")
FAMILIES = FEASIBLE + IMPOSSIBLE
ROBOTS = {"differential": "robuter_ulm.yaml", "mecanum": "robuter_ulm_mecanum.yaml"}
FOOTPRINT = ((-0.50, 0.50), (-0.34, 0.34))  # both robot files' [m]
TABLE_HALF = 0.2  # [m] the table is 0.4 m square
CUBE_Z = 0.6653  # [m] the cube's centre on the table (the paper's)
CUBE_HALF = 0.02  # [m] half the cube's edge
FREE_AROUND_TABLE = 1.8  # [m] no obstacle nearer the table's centre (room for any placement)
GAP = 0.9  # [m] free between any two obstacles
PAPER_GRASP = (-152.0, -128.0, -76.0)  # [deg] ZXZ, the paper's target orientation
ARM_START = {  # the paper's initial arm pose in R_M
    "pose": {
        "position": [51.63, -10.85, 66.5],
        "length_unit": "cm",
        "euler": {"seq": "ZXZ", "deg": [-90, -90, -90]},
    }
}


# -- the floors -------------------------------------------------------------------------------


@dataclass
class Layout:
    """One generated grasp mission."""

    name: str
    family: str
    robot: str  # a key of ROBOTS
    obstacles: list[dict[str, Any]]  # world obstacles, as in a mission file, the table's too
    table: tuple[float, float]  # [m] centre
    cube_z: float
    grasp_turn: float  # [deg] about the world z
    heading: float  # [deg] the base's start heading

    def mission(self) -> dict[str, Any]:
        """The mission file's content."""
        x, y = self.table
        yaw, pitch, roll = PAPER_GRASP
        return {
            "name": self.name,
            "description": f"bench/layouts.py: {self.family} on the {self.robot} base",
            "robot": str(ROOT / "configs" / ROBOTS[self.robot]),
            "world": {
                "obstacles": self.obstacles,
                "objects": [
                    {"name": "cube", "position": [x, y, self.cube_z], "size": [0.04] * 3},
                ],
            },
            "start": {
                "base": {"x": 0, "y": 0, "theta": self.heading, "angle_unit": "deg"},
                "arm": ARM_START,
            },
            "mission": {
                "type": "grasp",
                "object": "cube",
                "target": {
                    "position": [x, y, self.cube_z],
                    "euler": {"seq": "ZXZ", "deg": [yaw + self.grasp_turn, pitch, roll]},
                },
            },
            "speed": 5,
            "timeout": 600,
        }

    def shapes(self) -> list[Circle | Polygon]:
        return WorldSpec.model_validate({"obstacles": self.obstacles}).obstacle_list()


def _box(cx: float, cy: float, half_x: float, half_y: float, angle: float) -> dict[str, Any]:
    """A rectangle turned by ``angle`` [rad] about its centre, as a mission obstacle."""
    c, s = math.cos(angle), math.sin(angle)
    corners = [(-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y)]
    vertices = [[_m(cx + c * x - s * y), _m(cy + s * x + c * y)] for x, y in corners]
    return {"type": "polygon", "vertices": vertices}


def _wall(a: np.ndarray, b: np.ndarray, thickness: float = 0.15) -> dict[str, Any]:
    """A straight wall from ``a`` to ``b`` [m]."""
    centre, d = (a + b) / 2, b - a
    return _box(*centre, np.hypot(*d) / 2, thickness / 2, math.atan2(d[1], d[0]))


def _m(value: float) -> float:
    """A length for a mission file: a plain float, to 0.1 mm."""
    return round(float(value), 4)


def _circle(x: float, y: float, radius: float) -> dict[str, Any]:
    return {"type": "circle", "center": [_m(x), _m(y)], "radius": _m(radius)}


class Floors:
    """Generates :class:`Layout` s of each family from one random generator."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def layout(self, family: str, index: int) -> Layout:
        """The ``index``-th layout (of its family)."""
        rng = self.rng
        robot = "mecanum" if index % 4 == 3 else "differential"
        while True:
            made = getattr(self, f"_{family}")()
            if made is not None:
                break
        table, obstacles, cube_z = made
        table_box = _box(*table, TABLE_HALF, TABLE_HALF, rng.uniform(0, math.pi / 2))
        top = _m(cube_z - CUBE_HALF)  # the cube rests on the table (or on the block, or a pillar)
        if family != "inside_obstacle":
            obstacles = [*obstacles, {**table_box, "height": top, "name": "table"}]
        else:
            obstacles = [{**block, "height": top, "name": "block"} for block in obstacles]
        return Layout(
            f"{family}_{index:03d}",
            family,
            robot,
            obstacles,
            (_m(table[0]), _m(table[1])),
            cube_z,
            round(float(rng.uniform(-180, 180)), 2),
            round(float(rng.uniform(-180, 180)), 2),
        )

    # the frame of a layout: the table at distance d along u; v to its left
    def _frame(self, near: float = 2.5, far: float = 7.0) -> tuple[float, np.ndarray, np.ndarray]:
        d = float(self.rng.uniform(near, far))
        phi = float(self.rng.uniform(-math.pi, math.pi))
        u = np.array([math.cos(phi), math.sin(phi)])
        return d, u, np.array([-u[1], u[0]])

    def _scatter(
        self,
        count: int,
        d: float,
        u: np.ndarray,
        v: np.ndarray,
        sizes: tuple[float, float],
        lateral: float,
    ) -> list[dict[str, Any]] | None:
        """``count`` round or square obstacles between the start and the table, spaced."""
        rng = self.rng
        table = d * u
        placed: list[dict[str, Any]] = []
        shapes: list[Circle | Polygon] = []
        for _ in range(400 * count):
            if len(placed) == count:
                return placed
            centre = float(rng.uniform(0.6, d)) * u + float(rng.uniform(-lateral, lateral)) * v
            size = float(rng.uniform(*sizes))
            if rng.random() < 0.5:
                spec = _circle(*centre, size)
            else:
                spec = _box(*centre, size, float(rng.uniform(0.5, 1.0)) * size, rng.uniform(0, 3))
            shape = WorldSpec.model_validate({"obstacles": [spec]}).obstacle_list()[0]
            start_gap = float(_distance(shape, np.zeros((1, 2)))[0])
            table_gap = float(_distance(shape, table[None, :])[0])
            if start_gap < 0.34 + 0.5 or table_gap < FREE_AROUND_TABLE:
                continue  # the start stays free to turn, the table free all round
            if any(_shape_gap(shape, other) < GAP for other in shapes):
                continue
            placed.append(spec)
            shapes.append(shape)
        return None

    def _open(self) -> tuple[np.ndarray, list[dict[str, Any]], float] | None:
        d, u, v = self._frame()
        count = int(self.rng.integers(1, 7))
        obstacles = self._scatter(count, d, u, v, (0.2, 0.5), 2.0)
        return None if obstacles is None else (d * u, obstacles, CUBE_Z)

    def _clutter(self) -> tuple[np.ndarray, list[dict[str, Any]], float] | None:
        d, u, v = self._frame(5.0, 7.0)
        count = int(self.rng.integers(10, 17))
        obstacles = self._scatter(count, d, u, v, (0.15, 0.3), 3.0)
        return None if obstacles is None else (d * u, obstacles, CUBE_Z)

    def _room(self) -> tuple[np.ndarray, list[dict[str, Any]], float]:
        rng = self.rng
        half = float(rng.uniform(2.0, 2.4))  # the room's half side, walls included
        d, u, v = self._frame(half * math.sqrt(2) + 1.3, 7.5)
        table = d * u
        angle = float(rng.uniform(-math.pi, math.pi))
        corners = [
            table + half * _turn(np.array(c), angle) for c in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]
        walls = list(zip(corners, corners[1:] + corners[:1], strict=True))
        # the wall facing the start (its midpoint nearest) has no door: a side wall does
        near = int(np.argmin([np.hypot(*((a + b) / 2)) for a, b in walls]))
        door_wall = (near + (1 if rng.random() < 0.5 else 3)) % 4
        width = float(rng.uniform(0.9, 1.2))
        obstacles = []
        for n, (a, b) in enumerate(walls):
            if n != door_wall:
                obstacles.append(_wall(a, b))
                continue
            length = float(np.hypot(*(b - a)))
            along = (b - a) / length
            middle = float(rng.uniform(0.3, 0.7)) * length
            obstacles.append(_wall(a, a + along * (middle - width / 2)))
            obstacles.append(_wall(a + along * (middle + width / 2), b))
        return table, obstacles, CUBE_Z

    def _u_trap(self) -> tuple[np.ndarray, list[dict[str, Any]], float]:
        rng = self.rng
        width, depth = float(rng.uniform(2.2, 3.0)), float(rng.uniform(1.5, 2.2))
        bottom = float(rng.uniform(depth + 1.2, depth + 2.0))  # the start is out of the U
        d, u, v = self._frame()
        d = bottom + float(rng.uniform(1.9, 2.5))
        left, right = bottom * u + width / 2 * v, bottom * u - width / 2 * v
        obstacles = [
            _wall(left, right),
            _wall(left, left - depth * u),
            _wall(right, right - depth * u),
        ]
        return d * u, obstacles, CUBE_Z

    def _corridor(self) -> tuple[np.ndarray, list[dict[str, Any]], float]:
        rng = self.rng
        width, length = float(rng.uniform(1.2, 1.6)), float(rng.uniform(2.0, 3.0))
        entry = float(rng.uniform(1.0, 1.5))
        offset = float(rng.uniform(-1.2, 1.2))
        d, u, v = self._frame()
        d = entry + length + float(rng.uniform(2.0, 2.6))
        reach = 5.0  # [m] how far the wall runs either side of the corridor
        obstacles = []
        for side in (1, -1):
            inner = offset + side * width / 2
            outer = offset + side * (width / 2 + reach)
            centre = (entry + length / 2) * u + (inner + outer) / 2 * v
            obstacles.append(_box(*centre, length / 2, reach / 2, math.atan2(u[1], u[0])))
        table = d * u + float(rng.uniform(-1.0, 1.0)) * v
        return table, obstacles, CUBE_Z

    def _walled_in(self) -> tuple[np.ndarray, list[dict[str, Any]], float]:
        rng = self.rng
        d, u, v = self._frame(3.5, 7.0)
        table, half = d * u, float(rng.uniform(0.8, 1.4))
        angle = float(rng.uniform(-math.pi, math.pi))
        corners = [
            table + half * _turn(np.array(c), angle) for c in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]
        walls = [_wall(a, b) for a, b in zip(corners, corners[1:] + corners[:1], strict=True)]
        return table, walls, CUBE_Z

    def _too_high(self) -> tuple[np.ndarray, list[dict[str, Any]], float]:
        d, u, v = self._frame()
        return d * u, [], round(float(self.rng.uniform(2.0, 2.6)), 3)

    def _inside_obstacle(self) -> tuple[np.ndarray, list[dict[str, Any]], float]:
        d, u, v = self._frame(3.5, 7.0)
        half = float(self.rng.uniform(1.1, 1.5))
        block = _box(*(d * u), half, half, float(self.rng.uniform(0, math.pi / 2)))
        return d * u, [block], CUBE_Z


def _turn(p: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])


def _distance(shape: Circle | Polygon, points: np.ndarray) -> np.ndarray:
    return shape.distance_to(points)


def _outline(shape: Circle | Polygon) -> np.ndarray:
    if isinstance(shape, Circle):
        t = np.linspace(0, 2 * math.pi, 48, endpoint=False)
        return np.column_stack(
            [shape.x + shape.radius * np.cos(t), shape.y + shape.radius * np.sin(t)]
        )
    a = shape.array
    b = np.roll(a, -1, axis=0)
    t = np.linspace(0, 1, 12, endpoint=False)[:, None, None]
    return (a + t * (b - a)).reshape(-1, 2)


def _shape_gap(a: Circle | Polygon, b: Circle | Polygon) -> float:
    """[m] between two obstacles (their outlines sampled every few cm)."""
    return float(min(a.distance_to(_outline(b)).min(), b.distance_to(_outline(a)).min()))


# -- the shortest way ------------------------------------------------------------------------


def shortest_way(
    obstacles: list[Circle | Polygon], start: Pose2D, goal: Pose2D, radius: float = 0.34
) -> float:
    """[m] the shortest way of a disc of ``radius`` (the footprint's half width), or inf.

    A lower bound of any footprint's: 16-connected Dijkstra on a 5 cm grid, then pulled
    straight where the line of sight is free.
    """
    costmap = Costmap.of(obstacles, [(start.x, start.y), (goal.x, goal.y)], CostmapSettings())
    free = costmap.distance >= radius
    rows, cols = free.shape
    s, g = costmap.cell(start.x, start.y), costmap.cell(goal.x, goal.y)
    free[s], free[g] = True, True
    index = np.arange(rows * cols).reshape(rows, cols)
    steps = [(0, 1), (1, 0), (1, 1), (1, -1), (1, 2), (2, 1), (2, -1), (1, -2)]
    sources, targets, lengths = [], [], []
    for dr, dc in steps:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = index[r0:r1, c0:c1].ravel()
        b = index[r0 + dr : r1 + dr, c0 + dc : c1 + dc].ravel()
        ok = free.ravel()[a] & free.ravel()[b]
        if abs(dr) == 2 or abs(dc) == 2:  # a knight's move passes two cells: both free
            mid = index[r0 + dr // 2 : r1 + dr // 2, c0 + int(dc / 2) : c1 + int(dc / 2)].ravel()
            ok &= free.ravel()[mid]
        sources.append(a[ok])
        targets.append(b[ok])
        lengths.append(np.full(int(ok.sum()), costmap.resolution * math.hypot(dr, dc)))
    graph = csr_matrix(
        (np.concatenate(lengths), (np.concatenate(sources), np.concatenate(targets))),
        shape=(rows * cols, rows * cols),
    )
    distance, previous = dijkstra(graph, directed=False, indices=index[s], return_predecessors=True)
    if not math.isfinite(distance[index[g]]):
        return math.inf
    chain = [int(index[g])]
    while chain[-1] != index[s]:
        chain.append(int(previous[chain[-1]]))
    cells = np.array([divmod(n, cols) for n in reversed(chain)], dtype=float)
    return _pulled_length(free, cells)


def _pulled_length(free: np.ndarray, cells: np.ndarray) -> float:
    """[m/cell] the chain of ``cells`` (K, 2) pulled taut where the straight line stays free."""

    def clear(a: np.ndarray, b: np.ndarray) -> bool:
        n = int(np.ceil(2 * np.hypot(*(b - a)))) + 1
        t = np.linspace(0.0, 1.0, n)[:, None]
        rc = np.rint(a + t * (b - a)).astype(int)
        return bool(free[rc[:, 0], rc[:, 1]].all())

    length, i = 0.0, 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1 and not clear(cells[i], cells[j]):
            j -= 1
        length += float(np.hypot(*(cells[j] - cells[i])))
        i = j
    return length * CostmapSettings().resolution


# -- runs -------------------------------------------------------------------------------------


@dataclass
class Run:
    """One layout's run and what its log says."""

    layout: Layout
    code: int
    outcome: str
    reason: str
    wall: float
    sim: float
    collisions: int = 0
    least_clearance: float = math.inf
    moved: float = 0.0
    planning: list[float] = field(default_factory=list)  # [s] every plan's
    planned: float = math.nan  # [m] the first New Position's path
    straight: float = math.nan  # [m] from the start to that New Position
    shortest: float = math.nan  # [m] the shortest way there (a lower bound)

    @property
    def impossible(self) -> bool:
        return self.layout.family in IMPOSSIBLE

    @property
    def good(self) -> bool:
        """Accomplished, or (an impossible one) refused with exit 3 before the base moved."""
        if self.impossible:
            return self.code == 3 and self.moved < 0.01
        return self.outcome == "accomplished" and self.collisions == 0


def run_layout(layout: Layout, directory: Path) -> Run:
    """``mobman launch`` the layout's mission; measure its log."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{layout.name}.yaml"
    path.write_text(yaml.safe_dump(layout.mission(), sort_keys=False))
    launched = launch(path, directory / layout.name, 400)
    summary = launched.summary
    run = Run(
        layout,
        launched.code,
        launched.outcome,
        launched.reason,
        launched.wall,
        float(summary.get("duration_s", {}).get("sim", math.nan)),
    )
    run.collisions = int(summary.get("collisions", 0))  # the simulator's contacts
    log = directory / layout.name / f"{layout.name}.mcap"
    if not log.exists():
        return run
    record = BaseRecord.read(log)
    shapes = layout.shapes()
    clearances = record.clearances(FOOTPRINT, shapes)
    run.collisions += int((clearances < 0.0).sum())  # (none: the base stops at contact)
    run.least_clearance = float(clearances.min()) if len(clearances) else math.inf
    run.moved = record.moved()
    run.planning = [p.planning_time for p in record.paths]
    first = next((p for p in record.paths if p.success), None)
    if first is not None:
        start, goal = Pose2D(*first.poses[0]), Pose2D(*first.poses[-1])
        run.planned, run.straight = first.length, start.distance(goal)
        run.shortest = shortest_way(shapes, start, goal)
    return run


# -- the planner alone on a 20 m floor ----------------------------------------------------------


def planning_on_20m_floors(count: int, rng: np.random.Generator) -> list[float]:
    """[s] planning times from corner to corner of 20 x 20 m floors with 40 obstacles."""
    planners = [LatticePlanner(FOOTPRINT, holonomic) for holonomic in (False, True)]
    times: list[float] = []
    for n in range(count):
        obstacles: list[Circle | Polygon] = []
        while len(obstacles) < 40:
            x, y = rng.uniform(-9, 9, 2)
            if math.hypot(x + 9, y + 9) > 2 and math.hypot(x - 9, y - 9) > 2:
                size = rng.uniform(0.2, 0.6)
                obstacles.append(
                    Circle(x, y, size)
                    if rng.random() < 0.5
                    else Polygon(
                        [
                            (x - size, y - size),
                            (x + size, y - size),
                            (x + size, y + size),
                            (x - size, y + size),
                        ]
                    )
                )
        start = Pose2D(-9.5, -9.5, rng.uniform(-math.pi, math.pi))
        goal = Pose2D(9.5, 9.5, rng.uniform(-math.pi, math.pi))
        planner = planners[n % 2]
        world = planner.prepare(obstacles, [Pose2D(-10, -10), Pose2D(10, 10), start, goal])
        path = planner.plan(world, start, goal)
        times.append(path.planning_time)
    return times


# -- the report -------------------------------------------------------------------------------


def _stat(values: list[float], q: float) -> float | None:
    """The ``q``-th percentile of the finite ``values`` (None if there are none)."""
    values = [v for v in values if math.isfinite(v)]
    return round(float(np.percentile(values, q)), 3) if values else None


def family_figures(runs: list[Run]) -> dict[str, Any]:
    """The figures of one family's runs."""
    over_straight = [r.planned / r.straight for r in runs if r.straight > 0]
    over_shortest = [r.planned / r.shortest for r in runs if r.shortest > 0]
    planning = [t for r in runs for t in r.planning]
    figures: dict[str, Any] = {
        "layouts": len(runs),
        "good_rate": round(sum(r.good for r in runs) / len(runs), 3),
        "collisions": sum(r.collisions for r in runs),
        "wall_s_median": _stat([r.wall for r in runs], 50),
        "wall_s_p95": _stat([r.wall for r in runs], 95),
        "robot_s_median": _stat([r.sim for r in runs], 50),
        "robot_s_p95": _stat([r.sim for r in runs], 95),
        "planning_ms_p50": _stat([t * 1e3 for t in planning], 50),
        "planning_ms_p95": _stat([t * 1e3 for t in planning], 95),
    }
    if runs[0].impossible:
        figures["refused_exit_3"] = sum(r.code == 3 for r in runs)
        figures["base_moved"] = sum(r.moved >= 0.01 for r in runs)
    else:
        figures["path_over_straight_median"] = _stat(over_straight, 50)
        figures["path_over_straight_p95"] = _stat(over_straight, 95)
        figures["path_over_shortest_median"] = _stat(over_shortest, 50)
        figures["path_over_shortest_p95"] = _stat(over_shortest, 95)
        figures["least_clearance_m"] = _stat([r.least_clearance for r in runs], 0)
    return figures


def main() -> None:
    """Generate, run, measure; print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=100, help="layouts (round the families)")
    parser.add_argument("--seed", type=int, default=14)
    parser.add_argument("--quick", action="store_true", help="one layout of each family")
    parser.add_argument("--keep", type=Path, help="keep the missions and their runs here")
    args = parser.parse_args()
    count = len(FAMILIES) if args.quick else args.n
    rng = np.random.default_rng(args.seed)
    floors = Floors(rng)
    layouts = [floors.layout(FAMILIES[i % len(FAMILIES)], i // len(FAMILIES)) for i in range(count)]
    runs: list[Run] = []
    with tempfile.TemporaryDirectory() as tmp:
        directory = args.keep or Path(tmp)
        for n, layout in enumerate(layouts):
            run = run_layout(layout, directory)
            runs.append(run)
            mark = "ok " if run.good else "BAD"
            print(
                f"[{n + 1}/{count}] {mark} {layout.name} ({layout.robot}): {run.outcome} "
                f"exit {run.code}, {run.wall:.1f} s wall, collisions {run.collisions}; "
                f"{run.reason[:120]}",
                flush=True,
            )
    floor_times = planning_on_20m_floors(4 if args.quick else 40, rng)
    feasible = [r for r in runs if not r.impossible]
    impossible = [r for r in runs if r.impossible]
    planning = [t for r in runs for t in r.planning]
    open_floor = [
        r.planned / r.shortest for r in runs if r.layout.family == "open" and r.shortest > 0
    ]
    figures: dict[str, Any] = {
        "quick": args.quick,
        "seed": args.seed,
        "layouts": count,
        "feasible_accomplished_rate": round(sum(r.good for r in feasible) / len(feasible), 3),
        "impossible_refused_rate": round(sum(r.good for r in impossible) / len(impossible), 3),
        "collisions": sum(r.collisions for r in runs),
        "planning_ms_p50": _stat([t * 1e3 for t in planning], 50),
        "planning_ms_p95": _stat([t * 1e3 for t in planning], 95),
        "planning_20m_ms_p50": _stat([t * 1e3 for t in floor_times], 50),
        "planning_20m_ms_p95": _stat([t * 1e3 for t in floor_times], 95),
        "open_path_over_shortest_median": _stat(open_floor, 50),
        "open_path_over_shortest_p95": _stat(open_floor, 95),
        "wall_s_median": _stat([r.wall for r in runs], 50),
        "families": {
            family: family_figures([r for r in runs if r.layout.family == family])
            for family in FAMILIES
            if any(r.layout.family == family for r in runs)
        },
        "failures": [
            {
                "layout": r.layout.name,
                "robot": r.layout.robot,
                "exit": r.code,
                "reason": r.reason[:300],
            }
            for r in runs
            if not r.good
        ],
        "goals": {
            "feasible_accomplished_rate": ">= 0.99 at N >= 100",
            "collisions": "0",
            "impossible_refused_rate": "1.0 (exit 3, the base not moved)",
            "planning_20m_ms_p95": "<= 200 (20 x 20 m, 5 cm cells)",
            "open_path_over_shortest_p95": "<= 1.2",
        },
    }
    report(figures)


if __name__ == "__main__":
    main()
