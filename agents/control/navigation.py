"""Following a planned path with the base: regulated pure pursuit, live checks, recovery.

Pure: given the pose (odometry), the points the range sensors see (base frame) and the time, a
:class:`PathFollower` returns the next body twist and where it stands with its path.

- **Tracking, differential**: leg by leg, as the planner swept the path (turn in place,
  straight, turn in place). Along a leg the base pursues the point ``lookahead`` ahead of its
  foot on the leg's line (on past the leg's end: the heading holds the leg's as it nears it,
  and a side error closes), following the arc through it (curvature 2 y / L^2), or turning
  in place toward it when it lies more than ``turn_in_place`` off; it slows to a stop at the
  leg's end (within ``corner_tolerance`` along it) and turns there, in place, to the next
  leg's heading. A first leg shorter than ``join`` is the planner's join of the start to its
  lattice: the base pursues the next leg's line from where it stands.
- **Tracking, holonomic**: the carrot is the path point ``lookahead`` ahead of the nearest
  one, never past the next corner; the base translates toward it and turns to the path's
  heading where it is (led by at most half of ``heading_lag``). Within ``approach`` of the
  goal, on the last leg, it drives straight at it, turning likewise. Translation and rotation
  keep step, as the planner swept them together: the speed is no more than the path's turn
  per metre lets the turn rate follow, and it falls to nothing as the heading falls behind
  the path's by ``heading_lag`` (a 180-degree turn over the last 0.2 m is turned on the way,
  not at the goal and not the other way round).
- **The goal**: the base turns there to its heading and meets it within
  ``position_tolerance`` and ``heading_tolerance``.
- **Speed**: the limits' top speed, regulated down by the curvature and by nearness: from
  ``slow_clearance`` to ``stop_clearance`` between the footprint rectangle and the nearest
  point, to a quarter.
- **Every command is checked**: the footprint rectangle moved along the commanded twist for
  ``horizon`` seconds must stay ``stop_clearance`` clear of every sensed point; if not, the
  command is cut to a half, a quarter, then to a stop (blocked).
- **Recovery, then an honest failure** (as Nav2's behaviour tree): blocked for
  ``blocked_patience`` or without ``min_gain`` of progress along the path for
  ``progress_patience``, it turns in place by ``spin`` where that is safe, backs up ``backup``
  where that is safe, and tries again; after ``recoveries`` rounds it fails, saying where it
  stood, what blocked it and what it tried.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from agents.errors import InvalidValueError
from kinematics import Pose2D
from kinematics.frames import wrap_angle
from kinematics.geometry import Footprint

from .limits import MotionLimits

_Reach = tuple[float, float]  # what a command aims at: a distance [m] and a turn [rad]


class _Foot(NamedTuple):
    """Where the base stands along its track, between the samples (holonomic)."""

    along: float  # [m] along the track
    heading: float  # [rad] the path's heading there, unwrapped
    per_metre: float  # [rad/m] how fast that turns, signed


class NavigationStatus(enum.StrEnum):
    """Where a :class:`PathFollower` is with its path."""

    IDLE = "idle"  # no path
    MOVING = "moving"  # along the path
    TURNING = "turning"  # at the goal's position, turning to its heading
    RECOVERING = "recovering"  # blocked or stuck: turning in place, backing up
    REACHED = "reached"  # at the goal within both tolerances
    FAILED = "failed"  # given up: ``reason`` says why

    @property
    def done(self) -> bool:
        """The goal is reached or given up."""
        return self in (NavigationStatus.REACHED, NavigationStatus.FAILED)


@dataclass(frozen=True)
class FollowerSettings:
    """How a path is followed [m, rad, s]."""

    lookahead: float = 0.45
    heading_lead: float = 0.1  # a holonomic base turns to the path's heading this far ahead
    heading_lag: float = 0.1  # [rad] holonomic: translation stops this far off the path's heading
    turn_in_place: float = math.radians(35)
    aligned: float = math.radians(1.5)  # a turn in place goes on until this close
    approach: float = 0.35  # holonomic: below this distance from the goal, straight at it
    corner_tolerance: float = 0.01  # differential: a leg's end is reached this close along it
    join: float = 0.15  # differential: a first leg this short is pursued through
    creep: float = 0.02  # [m/s] the least speed nearing a leg's end, or in step with a turn
    gain: float = 1.5  # [1/s] of heading and of the final approach
    slow_clearance: float = 0.5  # footprint to the nearest point: full speed beyond
    stop_clearance: float = 0.02  # a command that would come closer than this is refused
    horizon: float = 1.0  # [s] a command is checked this far ahead
    curvature_speed: float = 0.5  # [m] v <= v_max / (1 + |curvature| this)
    position_tolerance: float = 0.02
    heading_tolerance: float = math.radians(2)
    settle: float = 0.25  # [s] at rest this long within both tolerances before it counts
    rest_speed: float = 0.01  # [m/s] and rest_speed x 2 [rad/s]: slower counts as at rest
    progress_patience: float = 8.0
    min_gain: float = 0.05
    blocked_patience: float = 1.5
    spin: float = math.radians(90)
    backup: float = 0.2
    recoveries: int = 2

    def __post_init__(self) -> None:
        for name in ("lookahead", "approach", "gain", "horizon", "progress_patience"):
            if not getattr(self, name) > 0:
                raise InvalidValueError(f"follower {name} must be > 0, got {getattr(self, name)}")
        if not 0 <= self.stop_clearance < self.slow_clearance or self.recoveries < 0:
            raise InvalidValueError("0 <= stop_clearance < slow_clearance; recoveries >= 0")


def rectangle_clearance(
    footprint: Footprint,
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    obstacles: np.ndarray,
) -> np.ndarray:
    """Smallest distance (K,) from a rectangle moved along K arcs (K, S poses) to N points."""
    (x0, x1), (y0, y1) = footprint
    if not len(obstacles):
        return np.full(len(x), np.inf)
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
    ranges = np.asarray(ranges, dtype=float)
    if len(ranges) != len(mounts):
        raise InvalidValueError(f"{len(ranges)} ranges for {len(mounts)} sensors")
    mount = np.array([(m.x, m.y, m.theta) for m in mounts]).reshape(-1, 3)  # (N, 3)
    seen = ranges < max_range - 1e-6
    r, x, y, theta = ranges[seen], mount[seen, 0], mount[seen, 1], mount[seen, 2]
    return np.column_stack([x + r * np.cos(theta), y + r * np.sin(theta)])


def twist_poses(
    twist: np.ndarray,
    horizon: float,
    samples: int = 10,
    straight: bool = False,
    turn_for: float | None = None,
) -> np.ndarray:
    """Poses (samples, 3) in the base frame of holding ``twist`` (vx, vy, wz) for ``horizon`` [s].

    Exact for a constant twist (the arc, or the line). ``straight``: the translation holds its
    direction in the world while the base turns, as a holonomic base re-aiming at its carrot
    every period does (and as the planner swept it); then ``turn_for`` [s] (None: all along)
    is how long the turn lasts, the heading it aims at reached.
    """
    vx, vy, wz = (float(v) for v in twist)
    t = np.linspace(horizon / samples, horizon, samples)
    theta = wz * (np.minimum(t, turn_for) if straight and turn_for is not None else t)
    if straight or abs(wz) < 1e-9:
        return np.column_stack([vx * t, vy * t, theta])
    sin, cos = np.sin(theta), np.cos(theta)
    x = (vx * sin - vy * (1 - cos)) / wz
    y = (vx * (1 - cos) + vy * sin) / wz
    return np.column_stack([x, y, theta])


TURN_GAIN = math.radians(3.0)  # [rad] progress of a turn at the goal within the patience


@dataclass
class GoalProgress:
    """Watches a distance still to go: stuck after ``patience`` [s] without ``min_gain`` [m]."""

    patience: float = 8.0
    min_gain: float = 0.05
    _best: float = math.inf
    _since: float = 0.0

    def stuck(self, distance: float, now: float) -> bool:
        """Feed the distance [m] still to go at time ``now`` [s]; True once progress stalled."""
        if distance < self._best - self.min_gain or self._best == math.inf:
            self._best, self._since = distance, now
            return False
        return now - self._since > self.patience

    def reset(self) -> None:
        """Start watching afresh (after a recovery)."""
        self._best = math.inf


@dataclass
class _Track:
    """A path resampled every ``spacing`` metres: positions, headings, travel directions."""

    xy: np.ndarray  # (N, 2) [m]
    heading: np.ndarray  # (N,) [rad] the base's heading there
    direction: np.ndarray  # (N,) +1 forward, -1 backing up (differential)
    s: np.ndarray  # (N,) [m] along the path
    goal: Pose2D
    corners: np.ndarray  # indices where the path bends by more than a few degrees
    turned: np.ndarray  # (N,) [rad] the heading's turn since the start, unwrapped

    @property
    def ends(self) -> np.ndarray:
        """The indices where each leg ends: the corners, then the goal."""
        return np.append(self.corners, len(self.s) - 1)

    @classmethod
    def of(cls, path: Sequence[Pose2D], holonomic: bool, spacing: float = 0.025) -> _Track:
        xy, heading, direction = [np.array([path[0].x, path[0].y])], [path[0].theta], [1.0]
        for a, b in zip(path, path[1:], strict=False):
            dx, dy = b.x - a.x, b.y - a.y
            length = math.hypot(dx, dy)
            if length < 1e-9:
                continue
            n = max(1, int(math.ceil(length / spacing)))
            t = np.linspace(1.0 / n, 1.0, n)
            bearing = math.atan2(dy, dx)
            if holonomic:
                turn = wrap_angle(b.theta - a.theta)
                headings = a.theta + t * turn
                sign = 1.0
            else:
                sign = -1.0 if math.cos(wrap_angle(bearing - b.theta)) < 0 else 1.0
                headings = np.full(n, bearing if sign > 0 else wrap_angle(bearing + math.pi))
            xy.extend(np.column_stack([a.x + t * dx, a.y + t * dy]))
            heading.extend(headings)
            direction.extend([sign] * n)
        points = np.array(xy).reshape(-1, 2)
        steps = np.hypot(*np.diff(points, axis=0).T) if len(points) > 1 else np.zeros(0)
        travel = np.arctan2(*np.diff(points, axis=0).T[::-1]) if len(points) > 1 else np.zeros(0)
        bends = np.abs(np.angle(np.exp(1j * np.diff(travel)))) > math.radians(5)
        turns = np.angle(np.exp(1j * np.diff(np.array(heading))))
        return cls(
            points,
            np.array(heading),
            np.array(direction),
            np.concatenate([[0.0], np.cumsum(steps)]),
            path[-1],
            np.nonzero(bends)[0] + 1,
            np.concatenate([[0.0], np.cumsum(turns)]),
        )

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def heading_at(self, along: float) -> float:
        """[rad] the path's heading ``along`` [m] it, between samples (unwrapped)."""
        return float(self.heading[0] + np.interp(along, self.s, self.turned))


@dataclass
class PathFollower:
    """Drives a base along a path to its goal pose (see the module's docstring)."""

    limits: MotionLimits
    footprint: Footprint
    holonomic: bool
    settings: FollowerSettings = field(default_factory=FollowerSettings)
    status: NavigationStatus = NavigationStatus.IDLE
    reason: str = ""
    recovered: int = 0  # recovery rounds done on this path
    _track: _Track | None = None
    _index: int = 0
    _leg: int = 0  # differential: which leg (of ``_Track.ends``) the base is on
    _cornering: bool = False  # differential: at the leg's end, turning to the next one
    _progress: GoalProgress = field(default_factory=GoalProgress)
    _turn_progress: GoalProgress = field(default_factory=GoalProgress)  # of the turn at the goal
    _blocked_since: float | None = None
    _aligning: bool = False
    _blocked_by: float = math.inf  # [m] the clearance a refused command would have left
    _phase: str = ""  # recovery: "spin", "backup"
    _phase_target: Pose2D | None = None
    _phase_started: float = 0.0
    _last: tuple[float, Pose2D] | None = None  # the previous step's time [s] and pose
    _still_since: float | None = None  # [s] when the base last came to rest

    @property
    def goal(self) -> Pose2D | None:
        """Where the path ends."""
        return None if self._track is None else self._track.goal

    def start(
        self,
        path: Sequence[Pose2D],
        now: float,
        position_tolerance: float | None = None,
        heading_tolerance: float | None = None,
    ) -> None:
        """Follow ``path`` (waypoints from the current pose to the goal); ``now`` [s].

        The tolerances [m, rad] at the goal replace the settings' for this path.
        """
        if not path:
            raise InvalidValueError("a path needs at least its goal")
        if position_tolerance is not None:
            self.settings = replace(self.settings, position_tolerance=position_tolerance)
        if heading_tolerance is not None:
            self.settings = replace(self.settings, heading_tolerance=heading_tolerance)
        self._track = track = _Track.of(path, self.holonomic)
        self._index, self.recovered = 0, 0
        self._leg, self._cornering = 0, False
        ends = track.ends
        if len(ends) > 1 and track.s[ends[0]] < self.settings.join:  # the planner's join
            self._leg, self._index = 1, int(ends[0])
        self.status, self.reason = NavigationStatus.MOVING, ""
        s = self.settings
        self._progress = GoalProgress(s.progress_patience, s.min_gain)
        self._progress.stuck(math.inf, now)
        self._turn_progress = GoalProgress(s.progress_patience, TURN_GAIN)
        self._blocked_since, self._phase = None, ""
        self._last, self._still_since = None, None

    def cancel(self) -> None:
        """Stop following."""
        self._track, self.status = None, NavigationStatus.IDLE

    def remaining(self, pose: Pose2D) -> float:
        """[m] still to go along the path from ``pose``."""
        track = self._track
        if track is None:
            return 0.0
        return float(track.length - track.s[self._index]) + float(
            np.hypot(*(track.xy[self._index] - (pose.x, pose.y)))
        )

    # -- one control period ----------------------------------------------------------------

    def step(self, pose: Pose2D, points: np.ndarray, now: float) -> np.ndarray:
        """The twist (vx, vy, wz) [m/s, m/s, rad/s] for this period; updates ``status``.

        ``points`` (N, 2): what the range sensors see now, in the base frame.
        """
        track = self._track
        if track is None or self.status.done or self.status is NavigationStatus.IDLE:
            return np.zeros(3)
        self._note_motion(pose, now)
        if self.status is NavigationStatus.RECOVERING:
            return self._recover(pose, points, now)
        self._advance(pose)
        goal = track.goal
        to_goal = pose.inverse() @ goal
        distance = math.hypot(to_goal.x, to_goal.y)
        s = self.settings
        error = wrap_angle(goal.theta - pose.theta)
        turned_out = abs(error) <= s.heading_tolerance and distance > s.position_tolerance
        # at the goal only on the path's last leg: a path may pass by its goal before it comes
        # back to it (a differential base that must turn round somewhere with room for it)
        last_leg = (
            self._on_last_leg() if not self.holonomic else not (track.corners > self._index).any()
        )
        if self._at_position(to_goal, distance) and not turned_out and last_leg:
            self.status = NavigationStatus.TURNING
            if abs(error) <= s.heading_tolerance:  # stop, and count once at rest within both
                at_rest = self._still_since is not None and now - self._still_since >= s.settle
                if at_rest:
                    self.status = NavigationStatus.REACHED
                return np.zeros(3)
            if self._turn_progress.stuck(abs(error), now):  # the turn is held back (a corner)
                return self._begin_recovery(pose, points, now, "no progress turning at the goal")
            return self._checked(self._turn(error), (0.0, abs(error)), points, now, pose)
        self.status = NavigationStatus.MOVING
        if self._progress.stuck(self.remaining(pose), now):
            return self._begin_recovery(pose, points, now, "no progress along the path")
        if not self.holonomic:
            twist, reach = self._follow_leg(pose, points, to_goal, distance)
            return self._checked(twist, reach, points, now, pose)
        # straight at the goal only on the path's last leg: cutting its last corner would take
        # the base where the planner did not check the footprint
        if distance < s.approach and last_leg:
            twist, reach = self._approach(pose, to_goal, distance)
        else:
            twist, reach = self._pursue(pose, points)
        return self._checked(twist, reach, points, now, pose)

    def _advance(self, pose: Pose2D) -> None:
        """Move the path index to the nearest point within a metre ahead (never back).

        A differential base's index stays on its leg until it has turned at the leg's end.
        """
        track = self._track
        assert track is not None
        window = int(np.searchsorted(track.s, track.s[self._index] + 1.0))
        if not self.holonomic:
            window = min(window, int(track.ends[self._leg]))
        ahead = track.xy[self._index : window + 1]
        if len(ahead):
            nearest = int(np.argmin(np.hypot(ahead[:, 0] - pose.x, ahead[:, 1] - pose.y)))
            self._index += nearest

    def _at_position(self, to_goal: Pose2D, distance: float) -> bool:
        """Close enough to the goal's position to turn to its heading there.

        Within half the tolerance (room to spare for the turn); within the tolerance if
        getting closer would take a differential base a turn in place (the goal lies off to
        the side); once turning, until the turn has carried it out of 1.5 tolerances.
        """
        tolerance = self.settings.position_tolerance
        if self.status is NavigationStatus.TURNING:
            return distance <= 1.5 * tolerance
        if distance <= tolerance / 2:
            return True
        if not self.holonomic and distance <= tolerance and self._on_last_leg():
            leg = self._leg_line()
            if leg is not None and leg[2] <= tolerance / 2:  # at the goal along its last leg
                return True
        bearing = abs(math.atan2(to_goal.y, to_goal.x))
        sideways = min(bearing, math.pi - bearing) > math.radians(30)
        return distance <= tolerance and sideways and not self.holonomic

    def _note_motion(self, pose: Pose2D, now: float) -> None:
        """Track whether the base is at rest, from its pose since the previous step."""
        last, self._last = self._last, (now, pose)
        if last is None or now <= last[0]:
            return
        dt = now - last[0]
        moved = last[1].inverse() @ pose
        rest = self.settings.rest_speed
        if math.hypot(moved.x, moved.y) <= rest * dt and abs(moved.theta) <= 2 * rest * dt:
            if self._still_since is None:
                self._still_since = last[0]
        else:
            self._still_since = None

    def _turn(self, error: float) -> np.ndarray:
        """Turn in place by ``error`` [rad]: no faster than half the braking allows to stop."""
        lim = self.limits
        brake = math.sqrt(lim.max_angular_acceleration * abs(error))  # sqrt(2 (a/2) |e|)
        w = min(self.settings.gain * 2 * abs(error), brake, lim.max_turn)
        return np.array([0.0, 0.0, math.copysign(w, error)])

    def _approach(
        self, pose: Pose2D, to_goal: Pose2D, distance: float
    ) -> tuple[np.ndarray, _Reach]:
        """Straight at the goal, slowing as it nears (the last ``approach`` metres)."""
        s, lim = self.settings, self.limits
        brake = math.sqrt(lim.max_acceleration * distance)  # half the braking: room to stop
        speed = min(lim.max_speed, s.gain * distance, brake)
        bearing = math.atan2(to_goal.y, to_goal.x)
        if self.holonomic:
            track = self._track
            assert track is not None
            end, foot = len(track.s) - 1, self._foot(pose)
            speed = self._in_step(foot, pose, speed)
            w = self._turn_in_step(foot, pose, end, speed)
            twist = np.array([speed * math.cos(bearing), speed * math.sin(bearing), w])
            return twist, (distance, self._turn_to(foot, pose, end))
        reverse = math.cos(bearing) < 0 and abs(wrap_angle(to_goal.theta)) < math.pi / 2
        if reverse:  # the goal is behind and faces the way we face: back into it
            bearing = wrap_angle(bearing + math.pi)
        if abs(bearing) > math.radians(30):
            return self._turn(bearing), (0.0, abs(bearing))
        w = float(np.clip(s.gain * 2 * bearing, -lim.max_turn, lim.max_turn))
        v = speed * math.cos(bearing)
        return np.array([-v if reverse else v, 0.0, w]), (distance, abs(bearing))

    def _on_last_leg(self) -> bool:
        track = self._track
        return track is not None and self._leg >= len(track.ends) - 1

    def _leg_line(self, pose: Pose2D | None = None) -> tuple[np.ndarray, np.ndarray, float] | None:
        """The leg's end point (2,), its way of travel (2,), and [m] to go along it from ``pose``.

        ``pose`` None: the distance from the last pose stepped. None if the leg has no length.
        """
        track = self._track
        assert track is not None
        end = int(track.ends[self._leg])
        if end < 1:
            return None
        u = track.xy[end] - track.xy[end - 1]
        norm = float(np.hypot(*u))
        if norm < 1e-9:
            return None
        if pose is None:
            if self._last is None:
                return None
            pose = self._last[1]
        u = u / norm
        return track.xy[end], u, float(np.dot(track.xy[end] - (pose.x, pose.y), u))

    def _follow_leg(
        self, pose: Pose2D, points: np.ndarray, to_goal: Pose2D, distance: float
    ) -> tuple[np.ndarray, _Reach]:
        """A differential base along its leg, then turned at its end to the next one."""
        track = self._track
        assert track is not None
        s, lim = self.settings, self.limits
        leg = self._leg_line(pose)
        if leg is None:  # a leg of no length: only a turn, done at its end below
            end, u, along = track.xy[int(track.ends[self._leg])], np.zeros(2), 0.0
        else:
            end, u, along = leg
        if not self._on_last_leg() and (self._cornering or along <= s.corner_tolerance):
            self._cornering = True  # at the leg's end: turn in place to the next leg
            error = wrap_angle(float(track.heading[int(track.ends[self._leg]) + 1]) - pose.theta)
            if abs(error) > s.aligned:
                return self._turn(error), (0.0, abs(error))
            self._cornering, self._aligning = False, False
            self._index = int(track.ends[self._leg])
            self._leg += 1
            return self._follow_leg(pose, points, to_goal, distance)
        if self._on_last_leg() and along <= s.position_tolerance / 2:
            return self._approach(pose, to_goal, distance)  # a side error left at the goal
        sign = float(track.direction[int(track.ends[self._leg])])
        carrot = end - (along - s.lookahead) * u  # ahead of the base's foot on the leg's line
        local = pose.inverse().transform_point(carrot[None])[0]
        cx, cy = sign * float(local[0]), sign * float(local[1])  # backing: with the rear
        bearing = math.atan2(cy, cx)
        if abs(bearing) > s.turn_in_place or (self._aligning and abs(bearing) > s.aligned):
            self._aligning = True  # turn until aligned, then drive
            return self._turn(bearing), (0.0, abs(bearing))
        self._aligning = False
        distance2 = cx * cx + cy * cy
        curvature = 2.0 * cy / distance2 if distance2 > 1e-12 else 0.0
        stop = max(along, 0.0)  # slow to a stop at the leg's end: half the braking, room to spare
        brake = max(s.creep, min(s.gain * stop, math.sqrt(lim.max_acceleration * stop)))
        v = min(
            lim.max_speed * self._nearness(points),
            lim.max_speed / (1.0 + abs(curvature) * s.curvature_speed),
            brake,
        )
        w = v * curvature
        if abs(w) > lim.max_turn:
            v, w = v * lim.max_turn / abs(w), math.copysign(lim.max_turn, w)
        return np.array([sign * v, 0.0, w]), (stop, abs(bearing))

    def _pursue(self, pose: Pose2D, points: np.ndarray) -> tuple[np.ndarray, _Reach]:
        """A holonomic base's regulated pure pursuit of the carrot ``lookahead`` ahead."""
        track = self._track
        assert track is not None
        s, lim = self.settings, self.limits
        carrot = int(np.searchsorted(track.s, track.s[self._index] + s.lookahead))
        carrot = min(carrot, len(track.s) - 1)
        corner = track.corners[track.corners > self._index]  # not past the next bend
        if len(corner) and corner[0] < carrot:
            carrot = int(corner[0])
        local = pose.inverse().transform_point(track.xy[carrot][None])[0]
        cx, cy = float(local[0]), float(local[1])
        distance = math.hypot(cx, cy)
        if distance < 1e-9:
            return np.zeros(3), (0.0, 0.0)
        foot = self._foot(pose)
        speed = min(lim.max_speed * self._nearness(points), max(0.05, s.gain * distance))
        speed = self._in_step(foot, pose, speed)
        w = self._turn_in_step(foot, pose, carrot, speed)
        twist = np.array([speed * cx / distance, speed * cy / distance, w])
        return twist, (distance, self._turn_to(foot, pose, carrot))

    def _turn_in_step(self, foot: _Foot, pose: Pose2D, ahead: int, speed: float) -> float:
        """[rad/s] a holonomic base's turn: the path's own at ``speed`` [m/s], and its error's."""
        s, lim = self.settings, self.limits
        error = self._heading_error(foot, pose, ahead)
        return float(np.clip(s.gain * error + speed * foot.per_metre, -lim.max_turn, lim.max_turn))

    def _turn_to(self, foot: _Foot, pose: Pose2D, ahead: int) -> float:
        """[rad] a holonomic base turns from its heading to the path's at index ``ahead``."""
        track = self._track
        assert track is not None
        here = foot.heading
        return abs(track.heading_at(float(track.s[ahead])) - here + wrap_angle(here - pose.theta))

    def _foot(self, pose: Pose2D) -> _Foot:
        """Where ``pose`` stands along the track: on the sample segment it is on, not at one."""
        track = self._track
        assert track is not None
        i, last = self._index, len(track.s) - 1
        if not last:
            return _Foot(0.0, float(track.heading[0]), 0.0)
        j = i - 1 if i > 0 and (i == last or self._behind(pose, i)) else i  # segment j -> j + 1
        a, b = track.xy[j], track.xy[j + 1]
        length = float(track.s[j + 1] - track.s[j])
        t = float(np.clip(np.dot((pose.x, pose.y) - a, b - a) / max(length**2, 1e-12), 0.0, 1.0))
        along = float(track.s[j]) + t * length
        per_metre = float(track.turned[j + 1] - track.turned[j]) / max(length, 1e-9)
        return _Foot(along, track.heading_at(along), per_metre)

    def _behind(self, pose: Pose2D, i: int) -> bool:
        """Whether ``pose`` lies before sample ``i`` along the track's way there."""
        track = self._track
        assert track is not None
        return float(np.dot((pose.x, pose.y) - track.xy[i], track.xy[i] - track.xy[i - 1])) < 0

    def _heading_error(self, foot: _Foot, pose: Pose2D, ahead: int) -> float:
        """[rad] from the heading to the path's where the base is, led a little (holonomic).

        The lead (the heading ``heading_lead`` on, no further than index ``ahead``) is at most
        half of ``heading_lag``: the planner swept the footprint turning along the way, so the
        base neither turns early nor, where the path turns fast, the other way round.
        """
        track = self._track
        assert track is not None
        s, here = self.settings, foot.heading
        led = track.heading_at(min(foot.along + s.heading_lead, float(track.s[ahead])))
        half = s.heading_lag / 2
        return wrap_angle(here + float(np.clip(led - here, -half, half)) - pose.theta)

    def _in_step(self, foot: _Foot, pose: Pose2D, speed: float) -> float:
        """``speed`` [m/s] cut to keep a holonomic base's turn in step with the path's.

        No faster than the path's turn per metre lets ``max_turn`` follow (but a creep), here
        and, braking for it, on the next ``lookahead`` of the path; and down to nothing as the
        heading falls ``heading_lag`` behind the path's.
        """
        track = self._track
        assert track is not None
        s, lim = self.settings, self.limits
        along, here = foot.along, foot.heading
        first = max(int(np.searchsorted(track.s, along, side="right")) - 1, 0)
        last = min(int(np.searchsorted(track.s, along + s.lookahead)), len(track.s) - 1)
        steps = np.diff(track.s[first : last + 1])
        if len(steps):
            per_metre = np.abs(np.diff(track.turned[first : last + 1])) / np.maximum(steps, 1e-9)
            cap = np.maximum(s.creep, 0.8 * lim.max_turn / np.maximum(per_metre, 1e-9))
            to = np.maximum(track.s[first:last] - along, 0.0)  # [m] to each step's start
            speed = min(speed, float(np.min(np.sqrt(cap**2 + lim.max_acceleration * to))))
        lag = abs(wrap_angle(here - pose.theta))
        return speed * float(np.clip((s.heading_lag - lag) / (s.heading_lag / 2), 0.0, 1.0))

    def _nearness(self, points: np.ndarray) -> float:
        """The speed factor [0.25, 1] from the footprint's distance to the nearest point."""
        s = self.settings
        if not len(points):
            return 1.0
        clear = self._clearance_now(points)
        return float(
            np.clip((clear - s.stop_clearance) / (s.slow_clearance - s.stop_clearance), 0.25, 1.0)
        )

    def _clearance_now(self, points: np.ndarray) -> float:
        """[m] between the footprint rectangle where it stands and the nearest point."""
        if not len(points):
            return math.inf
        zero = np.zeros((1, 1))
        return float(rectangle_clearance(self.footprint, zero, zero, zero, points)[0])

    def safe(
        self,
        twist: np.ndarray,
        points: np.ndarray,
        horizon: float | None = None,
        turn_for: float | None = None,
    ) -> float:
        """The clearance [m] left by holding ``twist`` for ``horizon`` [s] (inf: nothing near).

        ``turn_for`` [s]: a holonomic base's turn ends then (see :func:`twist_poses`).
        """
        if not len(points) or not np.any(twist):
            return math.inf
        horizon = self.settings.horizon if horizon is None else horizon
        poses = twist_poses(twist, horizon, straight=self.holonomic, turn_for=turn_for)
        return float(
            rectangle_clearance(
                self.footprint, poses[None, :, 0], poses[None, :, 1], poses[None, :, 2], points
            )[0]
        )

    def _checked(
        self, twist: np.ndarray, reach: _Reach, points: np.ndarray, now: float, pose: Pose2D
    ) -> np.ndarray:
        """``twist`` if holding it until it has done ``reach`` keeps clear of every point.

        ``reach`` (distance [m], turn [rad]) is what the command aims at (the carrot, the
        goal, a heading), checked at least a tenth of a second and at most ``horizon`` ahead
        (a holonomic base's turn only until it has turned its part, at least a tenth);
        a blocked command becomes a stop, and a recovery if it stays blocked. Closer than
        ``stop_clearance`` already, a command that only opens the gap passes (a way out).
        """
        s = self.settings
        distance, turn = reach
        speed, rate = math.hypot(twist[0], twist[1]), abs(float(twist[2]))
        times = [distance / speed if speed > 1e-9 else 0.0, turn / rate if rate > 1e-9 else 0.0]
        horizon = float(np.clip(max(times), 0.1, s.horizon))
        clearance = self.safe(twist, points, horizon, max(times[1], 0.1))
        if clearance >= s.stop_clearance or clearance > self._clearance_now(points):
            self._blocked_since = None
            return twist
        if self._blocked_since is None:
            self._blocked_since = now
        elif now - self._blocked_since > s.blocked_patience:
            return self._begin_recovery(
                pose, points, now, f"an obstacle {max(clearance, 0.0):.2f} m from the footprint"
            )
        return np.zeros(3)

    # -- recovery --------------------------------------------------------------------------

    def _begin_recovery(self, pose: Pose2D, points: np.ndarray, now: float, why: str) -> np.ndarray:
        s = self.settings
        if self.recovered >= s.recoveries:
            tried = (
                f"turning in place {math.degrees(s.spin):.0f} deg and backing up {s.backup:.2f} m"
            )
            rounds = "once" if s.recoveries == 1 else f"{s.recoveries} times"
            self.status = NavigationStatus.FAILED
            self.reason = (
                f"blocked at ({pose.x:.2f}, {pose.y:.2f}), {self.remaining(pose):.2f} m short of "
                f"the goal: {why}; tried {tried}, {rounds}"
                if s.recoveries
                else f"blocked at ({pose.x:.2f}, {pose.y:.2f}): {why}"
            )
            return np.zeros(3)
        self.recovered += 1
        self.status = NavigationStatus.RECOVERING
        self._start_phase("spin", pose, now, points)
        return self._recover(pose, points, now)

    def _start_phase(self, phase: str, pose: Pose2D, now: float, points: np.ndarray) -> None:
        s = self.settings
        self._phase, self._phase_started = phase, now
        if phase == "spin":
            left, right = (
                self.safe(self._turn(math.copysign(1.0, d)), points, s.spin / self.limits.max_turn)
                for d in (1, -1)
            )
            side = 1.0 if left >= right else -1.0
            self._phase_target = Pose2D(pose.x, pose.y, wrap_angle(pose.theta + side * s.spin))
        elif phase == "backup":
            self._phase_target = pose @ Pose2D(-s.backup, 0.0, 0.0)
        else:
            self._phase_target = None

    def _recover(self, pose: Pose2D, points: np.ndarray, now: float) -> np.ndarray:
        s, lim = self.settings, self.limits
        target = self._phase_target
        if self._phase == "spin" and target is not None:
            error = wrap_angle(target.theta - pose.theta)
            twist = self._turn(error)
            if (
                abs(error) > s.heading_tolerance * 2
                and now - self._phase_started < 2 * s.spin / lim.max_turn + 2
            ):
                if self.safe(twist, points, 0.5) >= s.stop_clearance:
                    return twist
            self._start_phase("backup", pose, now, points)
            target = self._phase_target
        if self._phase == "backup" and target is not None:
            back = pose.inverse() @ target
            if back.x < -0.01 and now - self._phase_started < s.backup / 0.05 + 2:
                twist = np.array([-min(lim.max_speed, 0.1), 0.0, 0.0])
                if self.safe(twist, points, 0.5) >= s.stop_clearance:
                    return twist
        self._phase, self._phase_target = "", None
        self.status = NavigationStatus.MOVING
        self._blocked_since = None
        self._progress.reset()
        self._progress.stuck(self.remaining(pose), now)
        self._turn_progress.reset()
        track = self._track
        first = 0 if self.holonomic or not self._leg or track is None else track.ends[self._leg - 1]
        self._index = max(int(first), self._index - int(s.backup / 0.025))
        self._cornering = self._aligning = False
        return np.zeros(3)


__all__ = [
    "FollowerSettings",
    "GoalProgress",
    "NavigationStatus",
    "PathFollower",
    "points_from_ranges",
    "rectangle_clearance",
    "twist_poses",
]
