"""The path follower on the virtual robot in one process, stepped as LMRA steps it.

For tests and benchmarks of following alone (no bus, no processes): every ``period`` the
follower sees both rangers' points and the odometry's pose; its command goes through the
collision monitor and the limiter (over the time since the last step, as LMRA's) and reaches
the wheels ``latency`` later; the world steps every ``dt``. A loaded machine is a longer period
and a latency (0.2 s and 0.1 s: LMRA's loop 4 times rarer, its commands late).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from agents.control.collision import CollisionMonitor
from agents.control.limits import MotionLimits, TwistLimiter
from agents.control.navigation import PathFollower, points_from_ranges
from kinematics import Odometry, Pose2D

from .robot import VirtualRobot


@dataclass
class FollowRun:
    """What following a path did."""

    follower: PathFollower  # its status and reason, recoveries
    least: float  # [m] the footprint's least ground-truth clearance on the way
    time: float  # [s] of robot time until done (or the limit)
    track: list[Pose2D] = field(default_factory=list)  # the true poses, every world step


def follow(
    robot: VirtualRobot,
    path: Sequence[Pose2D],
    period: float = 0.05,
    latency: float = 0.0,
    limit: float = 120.0,
    dt: float = 0.005,
    limits: MotionLimits | None = None,
    stop_margin: float = 0.03,
    tolerances: tuple[float | None, float | None] = (None, None),
    keep_track: bool = False,
) -> FollowRun:
    """Follow ``path`` (from the robot's pose) on ``robot`` until done or ``limit`` [s].

    ``tolerances``: the goal's position [m] and heading [rad] ones (None: the follower's).
    """
    limits = limits or MotionLimits()
    drive = robot.base.drive
    odometry = Odometry(drive, robot.base.pose, counts_per_rev=robot.base.model.counts_per_rev)
    follower = PathFollower(limits, robot.footprint, drive.holonomic)
    follower.start(list(path), 0.0, *tolerances)
    monitor = CollisionMonitor(robot.footprint, drive.holonomic, stop_margin=stop_margin)
    limiter = TwistLimiter(limits)
    every, late = max(1, round(period / dt)), round(latency / dt)
    sent: list[tuple[int, np.ndarray]] = []  # (the step it reaches the wheels, wheel rates)
    last_counts, least = robot.base.encoder_counts(), math.inf
    run = FollowRun(follower, least, 0.0)
    for k in range(int(limit / dt)):
        if k % every == 0:
            points = np.vstack(
                [
                    points_from_ranges(read(), list(ring.mounts), ring.max_range)
                    for read, ring in (
                        (robot.read_laser, robot.laser),
                        (robot.read_ultrasonic, robot.ultrasonic),
                    )
                ]
            )
            wanted = follower.step(odometry.pose, points, k * dt)
            checked = monitor.limit(wanted, points)
            if checked.limited and not checked.twist.any():  # held still: brake at once
                limiter.reset()
            sent.append((k + late, drive.inverse(limiter(checked.twist, every * dt))))
        while sent and sent[0][0] <= k:
            robot.base.command_wheel_rates(sent.pop(0)[1])
        robot.step(dt)
        counts = robot.base.encoder_counts()
        odometry.update_counts(counts - last_counts)
        last_counts = counts
        least = min(least, robot.clearance())
        if keep_track:
            run.track.append(robot.base.pose)
        if follower.status.done:
            break
    run.least, run.time = least, (k + 1) * dt
    return run


__all__ = ["FollowRun", "follow"]
