"""Benchmark of the path follower near obstacles, on time and loaded; the last line is JSON.

    python bench/follower.py [--n N] [--seed S] [--quick]

Generates tight goals, as the grasp's base placements are (a few centimetres from something,
any heading), each 2-5 m from a random start, in families:

- ``shelf``: beside a shelf (0.6-1.0 x 0.35-0.5 m, any angle) with side panels at its ends;
- ``corner``: in a room's corner, near both walls;
- ``aisle``: in an aisle 0.2-0.35 m wider than the base, along it;
- ``doorway``: just past a door (0.9-1.1 m) in a wall;
- ``clutter``: among 8-12 small obstacles.

Clearances: 0.07-0.2 m from the footprint's edge to the nearest obstacle at the goal (the
planner's grown footprint needs 0.05). Bases alternate: the differential RobuTER, the mecanum
one. Each goal is planned once (HMRA's planner: :class:`LatticePlanner`, 5 cm cells, 5 cm
clearance; a goal without a plan is drawn again) and followed twice on the virtual robot, as
LMRA steps it (:func:`agents.virtual.following.follow`): on time (20 Hz) and loaded (5 Hz,
commands 0.1 s late). Reported per condition: reached (within the MoveTo's 2 cm and 2 deg,
no recovery needed: ``reached_clean``), contacts, the least clearance, robot time over the
plan's own (its length at full speed, its turns at full turn rate), the final error; per
family and base the rate reached.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from agents.control.limits import MotionLimits  # noqa: E402
from agents.control.navigation import NavigationStatus  # noqa: E402
from agents.control.planner import LatticePlanner  # noqa: E402
from agents.robot.world import WorldSpec  # noqa: E402
from agents.virtual.following import follow  # noqa: E402
from agents.virtual.robot import VirtualRobot  # noqa: E402
from kinematics import Pose2D  # noqa: E402
from kinematics.frames import wrap_angle  # noqa: E402
from kinematics.geometry import footprint_clearance, rectangle  # noqa: E402

FAMILIES = ("shelf", "corner", "aisle", "doorway", "clutter")
ROBOTS = {"differential": "robuter_ulm.yaml", "mecanum": "robuter_ulm_mecanum.yaml"}
FOOTPRINT = ((-0.50, 0.50), (-0.34, 0.34))  # both robot files' [m]
CONDITIONS = {"on_time": (0.05, 0.0), "loaded": (0.2, 0.1)}  # (period, latency) [s]
TOLERANCES = (0.02, math.radians(2.0))  # HMRA's MoveTo [m, rad]
CLEARANCE = (0.07, 0.2)  # [m] the goal's footprint to the nearest obstacle
LIMIT = 150.0  # [s] of robot time a run may take


@dataclass
class Scene:
    """A generated goal near obstacles, and the start 2-5 m from it."""

    name: str
    family: str
    robot: str  # a key of ROBOTS
    obstacles: list[dict[str, Any]]
    start: Pose2D
    goal: Pose2D


def _box(cx: float, cy: float, half_x: float, half_y: float, angle: float) -> dict[str, Any]:
    """A rectangle turned by ``angle`` [rad] about its centre, as a world obstacle."""
    c, s = math.cos(angle), math.sin(angle)
    corners = [(-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y)]
    return {
        "type": "polygon",
        "vertices": [
            [round(cx + c * x - s * y, 4), round(cy + s * x + c * y, 4)] for x, y in corners
        ],
    }


def _wall(a: tuple[float, float], b: tuple[float, float], thick: float = 0.1) -> dict[str, Any]:
    (ax, ay), (bx, by) = a, b
    return _box((ax + bx) / 2, (ay + by) / 2, math.hypot(bx - ax, by - ay) / 2, thick / 2,
                math.atan2(by - ay, bx - ax))  # fmt: skip


def _clearance(pose: Pose2D, shapes: list) -> float:
    """[m] from the footprint at ``pose`` to the nearest obstacle."""
    return footprint_clearance(pose.transform_point(rectangle(*FOOTPRINT)), shapes)


def _shapes(obstacles: list[dict[str, Any]]) -> list:
    return WorldSpec.model_validate({"obstacles": obstacles}).obstacle_list()


def _place_near(
    rng: np.random.Generator, shapes: list, around: Callable[[], Pose2D], tries: int = 400
) -> Pose2D | None:
    """A pose drawn by ``around`` whose footprint clears the obstacles by CLEARANCE."""
    low, high = CLEARANCE
    for _ in range(tries):
        pose = around()
        if low <= _clearance(pose, shapes) <= high:
            return pose
    return None


def _obstacles(family: str, rng: np.random.Generator) -> tuple[list, Callable[[], Pose2D]]:
    """A family's obstacles around the origin, and a sampler of goal poses near them."""
    u = rng.uniform

    def anywhere(r: float) -> Callable[[], Pose2D]:
        return lambda: Pose2D(u(-r, r), u(-r, r), u(-math.pi, math.pi))

    if family == "shelf":
        a, hx, hy = u(-math.pi, math.pi), u(0.3, 0.5), u(0.175, 0.25)
        c, s = math.cos(a), math.sin(a)
        panels = [_box(c * x, s * x, 0.01, hy, a) for x in (-hx - 0.01, hx + 0.01)]
        return [_box(0, 0, hx, hy, a), *panels], anywhere(1.2)
    if family == "corner":
        x0, y0 = u(0.6, 1.2), u(0.6, 1.2)
        walls = [_wall((-x0, -y0), (3, -y0)), _wall((-x0, -y0), (-x0, 3))]
        return walls, lambda: Pose2D(u(-x0, -x0 + 1.2), u(-y0, -y0 + 1.2), u(-math.pi, math.pi))
    if family == "aisle":
        half = 0.34 + u(0.1, 0.175)
        blocks = [_box(0, side * (half + 0.2), 1.5, 0.2, 0) for side in (-1, 1)]
        return blocks, lambda: Pose2D(
            u(-0.8, 0.8), u(-0.1, 0.1), u(-0.15, 0.15) + math.pi * (u() < 0.5)
        )
    if family == "doorway":
        half = u(0.45, 0.55)
        walls = [_wall((0, -4), (0, -half)), _wall((0, half), (0, 4))]
        return walls, lambda: Pose2D(u(0.55, 1.1), u(-0.5, 0.5), u(-math.pi, math.pi))
    boxes = [
        _box(u(-1.5, 1.5), u(-1.5, 1.5), u(0.1, 0.25), u(0.1, 0.25), u(0, math.pi))
        for _ in range(rng.integers(8, 13))
    ]
    return boxes, anywhere(1.5)


def generate(n: int, seed: int, first: int = 0) -> list[Scene]:
    """``n`` scenes round the families, bases alternating; each has a goal near something.

    ``first``: the number of the first scene (its family, base and name follow from it).
    """
    rng = np.random.default_rng(seed)
    scenes: list[Scene] = []
    while len(scenes) < n:
        index = first + len(scenes)
        family = FAMILIES[index % len(FAMILIES)]
        robot = tuple(ROBOTS)[(index // len(FAMILIES)) % len(ROBOTS)]
        obstacles, around = _obstacles(family, rng)
        shapes = _shapes(obstacles)
        goal = _place_near(rng, shapes, around)
        if goal is None:
            continue
        for _ in range(400):
            r, b = rng.uniform(2.0, 5.0), rng.uniform(-math.pi, math.pi)
            if family == "doorway":  # from the door's other side
                b = math.pi + rng.uniform(-1.0, 1.0)
            start = Pose2D(goal.x + r * math.cos(b), goal.y + r * math.sin(b), rng.uniform(-3, 3))
            if _clearance(start, shapes) >= 0.3:
                scenes.append(Scene(f"{family}_{index:03d}", family, robot, obstacles, start, goal))
                break
    return scenes


def plan(scene: Scene) -> tuple[list[Pose2D] | None, float, float]:
    """HMRA's plan: (poses or None, the plan's own time [s] at full speed and turn, [s] wall)."""
    robot = VirtualRobot.from_config(ROOT / "configs" / ROBOTS[scene.robot])
    planner = LatticePlanner(robot.footprint, robot.base.drive.holonomic)
    world = planner.prepare(_shapes(scene.obstacles), [scene.start, scene.goal])
    planned = planner.plan(world, scene.start, scene.goal)
    if not planned.success:
        return None, 0.0, planned.planning_time
    limits = MotionLimits()
    poses = list(planned.poses)
    turns = sum(abs(wrap_angle(b.theta - a.theta)) for a, b in zip(poses, poses[1:], strict=False))
    own = planned.length / limits.max_speed + turns / limits.max_turn
    return poses, own, planned.planning_time


def run(scene: Scene, path: list[Pose2D], period: float, latency: float) -> dict[str, Any]:
    """Follow ``path`` in the scene's world; what came of it."""
    world = WorldSpec.model_validate({"obstacles": scene.obstacles})
    robot = VirtualRobot.from_config(
        ROOT / "configs" / ROBOTS[scene.robot], world, start=scene.start
    )
    began = time.perf_counter()
    done = follow(robot, path, period, latency, LIMIT, tolerances=TOLERANCES)
    pose, f = robot.base.pose, done.follower
    error = pose.distance(scene.goal)
    turn = abs(wrap_angle(pose.theta - scene.goal.theta))
    reached = f.status is NavigationStatus.REACHED and error <= 0.03 and turn <= math.radians(3)
    return {
        "reached": reached,
        "clean": reached and f.recovered == 0,
        "contacts": robot.contacts,
        "least": done.least,
        "time": done.time,
        "error": error,
        "wall": time.perf_counter() - began,
        "recovered": f.recovered,
        "why": (f"{f.recovered} recoveries" if f.recovered else "")
        if reached
        else (f.reason or f"{f.status.value}: {error:.3f} m, {math.degrees(turn):.1f} deg off"),
    }


def _by_family(rows: list[tuple[Scene, dict[str, Any], float]]) -> dict[str, str]:
    """'clean/runs' per family and base, e.g. {'shelf/differential': '4/4'}."""
    counts: dict[str, list[int]] = {}
    for scene, outcome, _ in rows:
        count = counts.setdefault(f"{scene.family}/{scene.robot}", [0, 0])
        count[0] += outcome["clean"]
        count[1] += 1
    return {key: f"{clean}/{runs}" for key, (clean, runs) in sorted(counts.items())}


def _p(values: list[float], q: float) -> float:
    return round(float(np.percentile(values, q)), 4) if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=40, help="goals (round the families)")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="one goal of each family")
    args = parser.parse_args()
    n = len(FAMILIES) if args.quick else args.n
    results: dict[str, list[tuple[Scene, dict[str, Any], float]]] = {c: [] for c in CONDITIONS}
    planned = unplanned = 0
    planning: list[float] = []
    seed = args.seed
    while planned < n:
        for scene in generate(n - planned, seed, planned + unplanned):
            path, own, wall = plan(scene)
            planning.append(wall)
            if path is None:
                unplanned += 1
                continue
            planned += 1
            for condition, (period, latency) in CONDITIONS.items():
                outcome = run(scene, path, period, latency)
                results[condition].append((scene, outcome, own))
                print(f"{scene.name:12s} {scene.robot:12s} {condition:8s} "
                      f"{'ok  ' if outcome['clean'] else 'FAIL'} {outcome['time']:6.1f} s "
                      f"least {outcome['least']:.3f} m  {outcome['why']}", flush=True)  # fmt: skip
        seed += 1000  # goals without a plan: draw again
    figures: dict[str, Any] = {
        "quick": args.quick,
        "goal_poses": n,
        "drawn_without_a_plan": unplanned,
    }
    for condition, rows in results.items():
        outcomes = [o for _, o, _ in rows]
        figures[f"{condition}_reached_clean"] = round(np.mean([o["clean"] for o in outcomes]), 4)
        figures[f"{condition}_reached"] = round(np.mean([o["reached"] for o in outcomes]), 4)
        figures[f"{condition}_contacts"] = int(sum(o["contacts"] for o in outcomes))
        figures[f"{condition}_least_clearance_m_min"] = _p([o["least"] for o in outcomes], 0)
        figures[f"{condition}_time_over_plan_median"] = _p(
            [o["time"] / own for _, o, own in rows], 50
        )
        figures[f"{condition}_time_over_plan_p95"] = _p([o["time"] / own for _, o, own in rows], 95)
        figures[f"{condition}_final_error_m_p95"] = _p(
            [o["error"] for o in outcomes if o["reached"]], 95
        )
        figures[f"{condition}_wall_s_per_run_median"] = _p([o["wall"] for o in outcomes], 50)
        figures[f"{condition}_by_family"] = _by_family(rows)
        figures[f"{condition}_failures"] = [
            {"goal": s.name, "robot": s.robot, "why": o["why"]}
            for s, o, _ in rows
            if not o["clean"]
        ]
    figures["planning_ms_p95"] = round(1e3 * _p(planning, 95), 1)
    figures["goals"] = {
        "reached_clean": ">= 0.99 on time and loaded",
        "contacts": "0",
    }
    report(figures)


if __name__ == "__main__":
    main()
