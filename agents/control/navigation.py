"""Local planning for the base: a dynamic window over (v, w), scored on the sensed obstacles.

Pure: given the pose, the current velocity, the goal and obstacle points (from the laser and
the ultrasonic ring, in the base frame), it returns the next (v, w) command. Every candidate
arc is simulated over the horizon with the base's footprint (a circle of the footprint's
circumscribed radius plus a margin); arcs that would touch a point are discarded.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from kinematics import Pose2D
from kinematics.frames import wrap_angle

from .limits import MotionLimits


class NavigationStatus(enum.StrEnum):
    """Where a :class:`Navigator` is with its goal."""

    IDLE = "idle"  # no goal
    MOVING = "moving"  # on the way
    TURNING = "turning"  # at the goal's position, turning to its heading
    REACHED = "reached"  # at the goal within both tolerances
    FAILED = "failed"  # given up: ``reason`` says why

    @property
    def done(self) -> bool:
        """The goal is reached or given up."""
        return self in (NavigationStatus.REACHED, NavigationStatus.FAILED)


@dataclass(frozen=True)
class DynamicWindow:
    """The planner's settings."""

    limits: MotionLimits = MotionLimits()
    max_reverse: float = 0.1  # [m/s] the window may back up this fast
    radius: float = 0.6  # [m] footprint circle
    margin: float = 0.05  # [m] kept free around it
    horizon: float = 2.0  # [s] simulated ahead
    period: float = 0.1  # [s] between commands (the window's width in time)
    speed_samples: int = 9
    turn_samples: int = 21
    time_samples: int = 10  # points along each arc
    distance_weight: float = 1.0  # progress toward the goal over the horizon, in [-1, 1]
    heading_weight: float = 0.5  # facing the goal at the end of the arc, in [0, 1]
    clearance_weight: float = 0.3  # free space along the arc, capped at clearance_cap
    clearance_cap: float = 0.5  # [m] more room than this earns nothing more
    speed_weight: float = 0.1

    def plan(
        self,
        pose: Pose2D,
        velocity: tuple[float, float],
        goal: Pose2D,
        obstacles: np.ndarray,
        footprint: tuple[tuple[float, float], tuple[float, float]] | None = None,
    ) -> tuple[float, float, float]:
        """The best (v, w) and the clearance [m] along its arc; (0, 0, -1) if every arc collides.

        Args:
            pose: the base in the world (odometry).
            velocity: current (v, w).
            goal: where to go (its heading is ignored here).
            obstacles: (N, 2) points in the base frame [m].
            footprint: check the arcs with this rectangle [m] instead of the circle.
        """
        lim = self.limits
        v0, w0 = velocity
        dv, dw = lim.max_acceleration * self.period, lim.max_angular_acceleration * self.period
        speeds = np.linspace(
            max(-self.max_reverse, v0 - dv), min(lim.max_speed, v0 + dv), self.speed_samples
        )
        turns = np.linspace(
            max(-lim.max_turn, w0 - dw), min(lim.max_turn, w0 + dw), self.turn_samples
        )
        v, w = (grid.ravel() for grid in np.meshgrid(speeds, turns))
        steps = np.linspace(self.horizon / self.time_samples, self.horizon, self.time_samples)
        # arcs in the base frame, (K candidates, S steps)
        t = steps[None, :]
        theta = w[:, None] * t
        with np.errstate(divide="ignore", invalid="ignore"):
            straight = np.abs(w[:, None]) < 1e-6
            x = np.where(straight, v[:, None] * t, v[:, None] / w[:, None] * np.sin(theta))
            y = np.where(straight, 0.0, v[:, None] / w[:, None] * (1 - np.cos(theta)))
        reach = lim.max_speed * self.horizon + self.radius + self.clearance_cap
        obstacles = (
            obstacles[np.hypot(obstacles[:, 0], obstacles[:, 1]) <= reach]
            if len(obstacles)
            else obstacles
        )
        if len(obstacles) and footprint is not None:
            clearance = rectangle_clearance(footprint, x, y, theta, obstacles)
        elif len(obstacles):
            gaps = np.linalg.norm(
                np.stack([x, y], -1)[:, :, None, :] - obstacles[None, None, :, :], axis=-1
            )
            clearance = gaps.min(axis=(1, 2)) - self.radius
        else:
            clearance = np.full(len(v), 10.0)
        # also braking distance: the arc must stop before an obstacle
        safe = clearance > self.margin
        if not safe.any():
            return 0.0, 0.0, -1.0
        goal_in_base = pose.inverse() @ goal
        end_x, end_y, end_theta = x[:, -1], y[:, -1], theta[:, -1]
        to_goal = np.hypot(goal_in_base.x - end_x, goal_in_base.y - end_y)
        bearing = np.arctan2(goal_in_base.y - end_y, goal_in_base.x - end_x) - end_theta
        heading = (
            1.0 - np.abs((bearing + math.pi) % (2 * math.pi) - math.pi) / math.pi
        )  # 1: facing it
        progress = (math.hypot(goal_in_base.x, goal_in_base.y) - to_goal) / (
            lim.max_speed * self.horizon
        )
        score = (
            self.distance_weight * progress
            + self.heading_weight * heading
            + self.clearance_weight * np.minimum(clearance, self.clearance_cap) / self.clearance_cap
            + self.speed_weight * v / lim.max_speed
        )
        score[~safe] = -np.inf
        best = int(np.argmax(score))
        return float(v[best]), float(w[best]), float(clearance[best])


def rectangle_clearance(
    footprint: tuple[tuple[float, float], tuple[float, float]],
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    obstacles: np.ndarray,
) -> np.ndarray:
    """Smallest distance (K,) from a rectangle moved along K arcs (K, S poses) to N points."""
    (x0, x1), (y0, y1) = footprint
    dx = obstacles[None, None, :, 0] - x[:, :, None]  # (K, S, N)
    dy = obstacles[None, None, :, 1] - y[:, :, None]
    c, s = np.cos(theta)[:, :, None], np.sin(theta)[:, :, None]
    px, py = c * dx + s * dy, -s * dx + c * dy  # the points in each arc pose's frame
    ex = np.maximum(np.maximum(x0 - px, px - x1), 0.0)
    ey = np.maximum(np.maximum(y0 - py, py - y1), 0.0)
    return np.asarray(np.hypot(ex, ey).min(axis=(1, 2)), dtype=float)


def points_from_ranges(ranges: np.ndarray, mounts: list[Pose2D], max_range: float) -> np.ndarray:
    """Obstacle points (M, 2) in the base frame from sensor ranges.

    Readings at the maximum range mean nothing seen and are dropped.
    """
    points = [
        (m.x + r * math.cos(m.theta), m.y + r * math.sin(m.theta))
        for r, m in zip(ranges, mounts, strict=True)
        if r < max_range - 1e-6
    ]
    return np.array(points).reshape(-1, 2)


@dataclass
class GoalProgress:
    """Watches the distance to a goal: stuck after ``patience`` [s] without ``min_gain`` [m]."""

    patience: float = 8.0
    min_gain: float = 0.05
    _best: float = math.inf
    _since: float = 0.0

    def stuck(self, distance: float, now: float) -> bool:
        """Feed the current distance [m] at time ``now`` [s]; True once progress has stalled."""
        if distance < self._best - self.min_gain or self._best == math.inf:
            self._best, self._since = distance, now
            return False
        return now - self._since > self.patience


def free_distance(points: np.ndarray, bearings: np.ndarray, half_width: float) -> np.ndarray:
    """How far (B,) [m] a corridor of ``half_width`` runs along each bearing before a point.

    From the base origin, among ``points`` (M, 2) in the base frame; ``inf`` if none.
    """
    if not len(points):
        return np.full(len(bearings), np.inf)
    c, s = np.cos(bearings)[:, None], np.sin(bearings)[:, None]
    along = c * points[None, :, 0] + s * points[None, :, 1]  # (B, M)
    across = np.abs(-s * points[None, :, 0] + c * points[None, :, 1])
    inside = (across < half_width) & (along > -half_width)
    reach = along - np.sqrt(np.maximum(half_width**2 - across**2, 0.0))
    return np.asarray(np.where(inside, np.maximum(reach, 0.0), np.inf).min(axis=1), dtype=float)


def heading_error(pose: Pose2D, goal: Pose2D) -> float:
    """Signed goal heading minus pose heading [rad], wrapped."""
    return wrap_angle(goal.theta - pose.theta)


@dataclass
class Navigator:
    """Drives a base to a goal pose and reports ``reached`` or ``failed`` with a reason.

    The dynamic window far away (arcs checked with the footprint's circle; within ``near``
    of the goal with its rectangle, so that it can end beside an obstacle, a New Position next
    to a table), a direct approach close in, a turn in place at the end.
    """

    window: DynamicWindow = DynamicWindow()
    position_tolerance: float = 0.02  # [m]
    heading_tolerance: float = math.radians(2)  # [rad]
    approach: float = 0.4  # [m] below this distance, drive straight at the goal
    gain: float = 1.5  # [1/s] of the approach and the final turn
    progress_patience: float = 8.0  # [s]
    footprint: tuple[tuple[float, float], tuple[float, float]] | None = None  # [m] rectangle
    near: float = 1.2  # [m] closer to the goal than this, arcs are checked with the rectangle
    lookahead: float = 1.5  # [m] how far along a free corridor a detour aims
    goal: Pose2D | None = None
    status: NavigationStatus = NavigationStatus.IDLE
    reason: str = ""
    _progress: GoalProgress | None = None

    def start(self, goal: Pose2D, now: float) -> None:
        """Head for ``goal``; ``now`` [s] starts the progress watch."""
        self.goal, self.status, self.reason = goal, NavigationStatus.MOVING, ""
        self._progress = GoalProgress(self.progress_patience)
        self._progress.stuck(math.inf, now)

    def cancel(self) -> None:
        """Stop heading anywhere."""
        self.goal, self.status = None, NavigationStatus.IDLE

    def step(
        self, pose: Pose2D, velocity: tuple[float, float], obstacles: np.ndarray, now: float
    ) -> tuple[float, float]:
        """The (v, w) command for this period; updates ``status``."""
        if self.goal is None or self.status.done or self.status is NavigationStatus.IDLE:
            return 0.0, 0.0
        goal_in_base = pose.inverse() @ self.goal
        distance = math.hypot(goal_in_base.x, goal_in_base.y)
        assert self._progress is not None
        if distance > self.position_tolerance and self._progress.stuck(distance, now):
            return self._fail(
                f"no progress toward the goal for {self.progress_patience:.0f} s "
                f"({distance:.2f} m away): blocked"
            )
        lim = self.window.limits
        if distance <= self.position_tolerance or (
            self.status is NavigationStatus.TURNING and distance < 2 * self.position_tolerance
        ):
            self.status = NavigationStatus.TURNING
            error = heading_error(pose, self.goal)
            if abs(error) <= self.heading_tolerance:
                self.status = NavigationStatus.REACHED
                return 0.0, 0.0
            return 0.0, float(np.clip(self.gain * error, -lim.max_turn, lim.max_turn))
        bearing = math.atan2(goal_in_base.y, goal_in_base.x)
        if distance < self.approach:
            if self._blocked(obstacles, distance):
                return 0.0, 0.0
            if abs(bearing) > math.radians(30):
                return 0.0, float(np.clip(self.gain * bearing, -lim.max_turn, lim.max_turn))
            speed = min(lim.max_speed, self.gain * distance)
            return speed * math.cos(bearing), float(
                np.clip(self.gain * 2 * bearing, -lim.max_turn, lim.max_turn)
            )
        target = self._subgoal(pose, goal_in_base, distance, obstacles)
        close = self.footprint if distance < self.near else None  # tight spots near the goal
        v, w, clearance = self.window.plan(pose, velocity, target, obstacles, close)
        if clearance < 0:
            return 0.0, float(
                np.clip(self.gain * bearing, -lim.max_turn, lim.max_turn)
            )  # look around
        return v, w

    def _subgoal(
        self, pose: Pose2D, goal_in_base: Pose2D, distance: float, obstacles: np.ndarray
    ) -> Pose2D:
        """The goal if the corridor to it is free, else a point along the nearest free corridor.

        The point is ``lookahead`` away along the free corridor whose bearing is nearest the
        goal's: the dynamic window alone stalls in front of an obstacle between it and the goal.
        """
        assert self.goal is not None
        bearing = math.atan2(goal_in_base.y, goal_in_base.x)
        needed = min(distance, self.lookahead)
        bearings = bearing + np.radians(np.arange(-180, 180, 5))
        free = free_distance(obstacles, bearings, self.window.radius + self.window.margin)
        open_ = free >= needed
        if not open_.any() or open_[36]:  # index 36: the goal's own bearing
            return self.goal
        choice = bearings[int(np.argmin(np.where(open_, np.abs(bearings - bearing), np.inf)))]
        reach = min(needed, float(free[int(np.argmin(np.abs(bearings - choice)))]))
        return pose @ Pose2D(reach * math.cos(choice), reach * math.sin(choice), 0.0)

    def _blocked(self, obstacles: np.ndarray, distance: float) -> bool:
        """An obstacle in the way of the footprint on the last, straight stretch.

        With the footprint rectangle the base may end beside an obstacle (a New Position next
        to a table); without it the window's circle, which keeps it a radius away.
        """
        if not len(obstacles):
            return False
        window = self.window
        if self.footprint is None:
            ahead = obstacles[(obstacles[:, 0] > 0) & (obstacles[:, 0] < distance + window.radius)]
            return bool(
                len(ahead)
                and (np.abs(ahead[:, 1]) < window.radius).any()
                and np.hypot(ahead[:, 0], ahead[:, 1]).min() < window.radius + window.margin
            )
        front, half = self.footprint[0][1], max(-self.footprint[1][0], self.footprint[1][1])
        reach = distance + front + window.margin
        ahead = (obstacles[:, 0] > 0) & (obstacles[:, 0] < reach)
        return bool((ahead & (np.abs(obstacles[:, 1]) < half + window.margin)).any())

    def _fail(self, reason: str) -> tuple[float, float]:
        self.status, self.reason = NavigationStatus.FAILED, reason
        return 0.0, 0.0


__all__ = [
    "DynamicWindow",
    "GoalProgress",
    "NavigationStatus",
    "Navigator",
    "free_distance",
    "heading_error",
    "points_from_ranges",
    "rectangle_clearance",
]
