"""Benchmark of the arm kinematics and base placement; the last line printed is one JSON object.

    python bench/kinematics.py [--quick]

Arm: median microseconds per call of fk, jacobian, ik (cold: no q0; warm: q0 near the
solution), place_base (targets on a 1-8 m grid, obstacles scattered), and two ratios
measured in the same run: fk against a bare pinocchio forwardKinematics +
updateFramePlacement (goal <= 4x) and a plain-numpy MDH product against fk (goal >= 10x).

Delta and base: microseconds per call of the delta's fk, ik, jacobian, sea_force and of an
odometry update; fk_batch and ik_batch throughput at N = 1e5 [poses/s]; the Newton FK on
the closed-loop Pinocchio model against the analytic FK, as a ratio.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _report import report  # noqa: E402

from kinematics import (  # noqa: E402
    Circle,
    DeltaKinematics,
    MecanumDrive,
    MobileManipulator,
    Odometry,
    Polygon,
    Pose2D,
)
from kinematics.frames import homogeneous, rot_z  # noqa: E402
from kinematics.mdh import MDHParameters, mdh_transform  # noqa: E402

CONFIG = ROOT / "configs" / "robuter_ulm.yaml"
AMR = ROOT / "configs" / "sea_delta_amr.yaml"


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


def delta_bench(rng: np.random.Generator, quick: bool, repeat: int) -> dict[str, float]:
    """Figures of the delta, the SEA force and odometry."""
    delta = DeltaKinematics.from_config(AMR)
    n, batch_n, loop_n = (200, 10_000, 20) if quick else (5000, 100_000, 200)
    theta = rng.uniform(delta.lower, delta.upper, size=(n, 3))
    points = delta.fk_batch(theta)
    proximal = theta + rng.normal(0, 0.02, size=theta.shape)
    thetas, ps = [(t,) for t in theta], [(p,) for p in points]
    fk_us = per_call_us(delta.fk, thetas, repeat)
    closed_loop = delta.closed_loop
    loop_us = per_call_us(closed_loop.fk, thetas[:loop_n], 1)
    big_theta = rng.uniform(delta.lower, delta.upper, size=(batch_n, 3))
    start = time.perf_counter()
    big_points = delta.fk_batch(big_theta)
    fk_rate = batch_n / (time.perf_counter() - start)
    start = time.perf_counter()
    delta.ik_batch(big_points)
    ik_rate = batch_n / (time.perf_counter() - start)
    odometry = Odometry(MecanumDrive(0.0635, 0.22, 0.20))
    increments = [(row,) for row in rng.normal(0, 0.01, size=(n, 4))]
    return {
        "delta_fk_us": round(fk_us, 3),
        "delta_ik_us": round(per_call_us(delta.ik, ps, repeat), 3),
        "delta_jacobian_us": round(per_call_us(delta.jacobian, thetas, repeat), 3),
        "sea_force_us": round(
            per_call_us(delta.sea_force, list(zip(theta, proximal, strict=True)), repeat), 3
        ),
        "odometry_update_us": round(per_call_us(odometry.update, increments, repeat), 3),
        "delta_fk_batch_per_s": round(fk_rate),
        "delta_ik_batch_per_s": round(ik_rate),
        "delta_batch_n": batch_n,
        "closed_loop_fk_us": round(loop_us, 1),
        "closed_loop_over_analytic_fk": round(loop_us / fk_us, 1),
    }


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
    # interleaved rounds, so that both sides of each ratio see the same machine
    fk_rounds, bare_rounds, numpy_rounds = [], [], []
    for _ in range(repeat):
        fk_rounds.append(per_call_us(arm.fk, qs, 1))
        bare_rounds.append(per_call_us(bare, qs, 1))
        numpy_rounds.append(per_call_us(lambda q: numpy_mdh_fk(rows, q), qs[: max(50, n // 10)], 1))
    fk_us, bare_us, numpy_us = map(statistics.median, (fk_rounds, bare_rounds, numpy_rounds))
    fk_over_bare = statistics.median(f / b for f, b in zip(fk_rounds, bare_rounds, strict=True))
    numpy_over_fk = statistics.median(m / f for m, f in zip(numpy_rounds, fk_rounds, strict=True))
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

    delta_figures = delta_bench(rng, options.quick, repeat)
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
        "fk_over_bare_pinocchio": round(fk_over_bare, 2),
        "numpy_mdh_over_fk": round(numpy_over_fk, 1),
        **delta_figures,
        "goals": {
            "fk_over_bare_pinocchio_max": 4.0,
            "numpy_mdh_over_fk_min": 10.0,
            "ik_cold_median_us_max": 1000.0,
            "place_base_median_ms_max": 50.0,
        },
        "quick": options.quick,
    }
    report(figures)


if __name__ == "__main__":
    main()
