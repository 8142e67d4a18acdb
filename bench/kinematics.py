"""Benchmark of the arm kinematics and base placement; the last line printed is one JSON object.

    python bench/kinematics.py [--quick]

Figures: median microseconds per call of fk, jacobian, ik (cold: no q0; warm: q0 near the
solution), place_base (targets on a 1-8 m grid, obstacles scattered), and two ratios
measured in the same run: fk against a bare pinocchio forwardKinematics +
updateFramePlacement (goal <= 4x) and a plain-numpy MDH product against fk (goal >= 10x).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kinematics import Circle, MobileManipulator, Polygon, Pose2D  # noqa: E402
from kinematics.frames import homogeneous, rot_z  # noqa: E402
from kinematics.mdh import MDHParameters, mdh_transform  # noqa: E402

CONFIG = ROOT / "configs" / "robuter_ulm.yaml"


def numpy_mdh_fk(rows: list[MDHParameters], q: np.ndarray) -> np.ndarray:
    """Plain-numpy product of the MDH matrices (eq. 2): the baseline a hand-written FK would be."""
    out, i = np.eye(4), 0
    for row in rows:
        theta = row.theta  # constant, or the joint's offset
        if row.joint is not None:
            theta, i = theta + q[i], i + 1
        out = out @ mdh_transform(row.alpha, row.a, theta, row.d)
    return out


def per_call_us(fn, args_list, repeat: int) -> float:
    """Median over ``repeat`` rounds of the mean time of one call over ``args_list`` [us]."""
    rounds = []
    for _ in range(repeat):
        start = time.perf_counter()
        for args in args_list:
            fn(*args)
        rounds.append((time.perf_counter() - start) / len(args_list) * 1e6)
    return statistics.median(rounds)


def median_us(fn, args_list) -> tuple[float, list]:
    """Median time of single calls [us], and their results."""
    times, results = [], []
    for args in args_list:
        start = time.perf_counter()
        results.append(fn(*args))
        times.append((time.perf_counter() - start) * 1e6)
    return statistics.median(times), results


def placement_scene(robot: MobileManipulator, rng: np.random.Generator, per_ring: int):
    targets = []
    for distance in range(1, 9):
        for angle in np.linspace(0, 2 * math.pi, per_ring, endpoint=False) + 0.3 * distance:
            q = rng.uniform(robot.arm.lower, robot.arm.upper)
            z = robot.ee_pose(Pose2D(), q)[2, 3]
            orientation = rot_z(rng.uniform(-math.pi, math.pi)) @ robot.arm.fk(q)[:3, :3]
            targets.append(
                homogeneous(
                    orientation, (distance * math.cos(angle), distance * math.sin(angle), z)
                )
            )
    obstacles: list = []
    while len(obstacles) < 60:
        x, y = rng.uniform(-9.5, 9.5, 2)
        if min(math.hypot(x - t[0, 3], y - t[1, 3]) for t in targets) < 1.0:
            continue
        size = rng.uniform(0.2, 0.5)
        obstacles.append(
            Circle(x, y, size)
            if len(obstacles) % 2
            else Polygon([(x - size, y - size), (x + size, y), (x, y + size)])
        )
    return targets, obstacles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few samples (for the tests)")
    options = parser.parse_args()
    n, repeat, ik_n, per_ring = (200, 3, 50, 2) if options.quick else (5000, 7, 1000, 6)
    rng = np.random.default_rng(0)
    robot = MobileManipulator.from_config(CONFIG)
    arm = robot.arm
    Q = rng.uniform(arm.lower, arm.upper, size=(n, arm.nq))
    qs = [(q,) for q in Q]
    model, data, ee = arm.model, arm.data, arm.model.getFrameId("ee")

    def bare(q: np.ndarray) -> None:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, ee)

    rows = list(arm.rows)
    fk_us = per_call_us(arm.fk, qs, repeat)
    bare_us = per_call_us(bare, qs, repeat)
    numpy_us = per_call_us(lambda q: numpy_mdh_fk(rows, q), qs[: max(50, n // 10)], repeat)
    jac_us = per_call_us(arm.jacobian, qs, repeat)

    targets = arm.fk_batch(Q[:ik_n])
    cold_us, cold = median_us(arm.ik, [(t,) for t in targets])
    warm_seeds = np.clip(Q[:ik_n] + rng.normal(0, 0.05, size=(ik_n, arm.nq)), arm.lower, arm.upper)
    warm_us, warm = median_us(arm.ik, list(zip(targets, warm_seeds, strict=True)))

    robot.workspace  # noqa: B018 (built once, outside the timing)
    scene_targets, obstacles = placement_scene(robot, rng, per_ring)
    place_us, placements = median_us(
        lambda t: robot.place_base(t, obstacles, Pose2D()), [(t,) for t in scene_targets]
    )

    figures = {
        "fk_us": round(fk_us, 3),
        "bare_pinocchio_fk_us": round(bare_us, 3),
        "numpy_mdh_fk_us": round(numpy_us, 3),
        "jacobian_us": round(jac_us, 3),
        "ik_cold_median_us": round(cold_us, 1),
        "ik_warm_median_us": round(warm_us, 1),
        "ik_cold_success_rate": sum(r.success for r in cold) / len(cold),
        "ik_warm_success_rate": sum(r.success for r in warm) / len(warm),
        "place_base_median_ms": round(place_us / 1000, 2),
        "place_base_success_rate": sum(p.success for p in placements) / len(placements),
        "fk_over_bare_pinocchio": round(fk_us / bare_us, 2),
        "numpy_mdh_over_fk": round(numpy_us / fk_us, 1),
        "goals": {
            "fk_over_bare_pinocchio_max": 4.0,
            "numpy_mdh_over_fk_min": 10.0,
            "ik_cold_median_us_max": 1000.0,
            "place_base_median_ms_max": 50.0,
        },
        "quick": options.quick,
    }
    for key, value in figures.items():
        if key != "goals":
            print(f"{key:28s} {value}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
