"""LMRA, the Low Mobile Robot Agent: wheels, odometry, obstacle avoidance, command watchdog.

It reads the base through its encoders and range sensors (streams of the robot's driver, the
virtual robot by default: ``mm/<robot>/sim/*``) and commands wheel rates on
``mm/<robot>/lmra/wheel_cmd``. Requests: :class:`MoveTo` (answered :class:`PositionReached`
or ``failure`` with a reason), :class:`CancelMove`. Streams in: :class:`VelocityCommand` on
``mm/<robot>/<cmd_vel_from>/cmd_vel`` (velocity mode; LARA's by default). Streams out:
:class:`OdometryReading` on
``mm/<robot>/lmra/odom``, :class:`ObstaclePoints` (what the range sensors see) on
``mm/<robot>/lmra/obstacles``.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
from pydantic import Field

from agents.control.collision import CollisionMonitor
from agents.control.costmap import CostmapSettings
from agents.control.limits import MotionLimits, TwistLimiter
from agents.control.navigation import NavigationStatus, PathFollower, points_from_ranges
from agents.control.planner import LatticePlanner, PlannedPath
from agents.control.world_model import ObstacleMap
from agents.runtime import OPERATORS, Agent, Envelope, Handle
from kinematics import Odometry, Pose2D, drive_from_config
from kinematics.config import LENGTH_SCALE, load_robot
from kinematics.frames import wrap_angle

from .bus_drivers import BusBaseDriver, BusRangeDriver
from .protocol import CancelMove, MoveTo, PositionReached, ProtectiveStop, ResumeMotion
from .sensors import RangeSensors
from .settings import RobotSettings
from .streams import ObstaclePoints, OdometryReading, VelocityCommand, path_message

LIMITS = MotionLimits()  # the defaults of the settings
ODOM_KEEPALIVE = 1.0  # [s] an unchanged odometry reading goes out again after this
IDLE_PERIOD = 0.2  # [s] of the odometry and control loops while LMRA has nothing to do
IDLE_AFTER = 2.0  # [s] without a velocity command (and from the start) before LMRA idles
TRACK = 200  # odometry poses kept, to place a scan where it was taken (4 s at 50 Hz)


class LMRA(Agent):
    """The low mobile agent.

    Settings: ``robot_config`` (path); ``watchdog`` [s] (0.2); ``control_rate`` [Hz] (20);
    ``odom_rate`` [Hz] (50); ``max_speed`` [m/s] (0.5); ``max_turn`` [rad/s] (1.0);
    ``max_acceleration`` [m/s^2] (0.5); ``driver`` (the stream prefix of the base, ``sim``).
    """

    kind = "lmra"
    accepts = {
        MoveTo: ("hmra", OPERATORS),
        CancelMove: ("hmra", OPERATORS),
        ProtectiveStop: ("sa", OPERATORS),
        ResumeMotion: (OPERATORS,),
    }

    class Settings(RobotSettings):
        """LMRA's settings."""

        watchdog: float = Field(
            default=0.2, gt=0, description="[s] without a fresh velocity command"
        )
        control_rate: float = Field(default=20.0, gt=0, description="[Hz]")
        odom_rate: float = Field(default=50.0, gt=0, description="[Hz]")
        max_speed: float = Field(default=LIMITS.max_speed, gt=0, description="[m/s]")
        max_turn: float = Field(default=LIMITS.max_turn, gt=0, description="[rad/s]")
        max_acceleration: float = Field(
            default=LIMITS.max_acceleration, gt=0, description="[m/s^2]"
        )
        max_angular_acceleration: float = Field(
            default=LIMITS.max_angular_acceleration, gt=0, description="[rad/s^2]"
        )
        driver: str = Field(default="sim", description="the robot process whose streams it reads")
        obstacle_rate: float = Field(default=5.0, gt=0, description="[Hz] obstacle points out")
        start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m, m, rad] odometry's first pose
        clearance: float = Field(
            default=0.05, ge=0, description="[m] kept by a path it plans itself"
        )
        replans: int = Field(default=3, ge=0, description="of a MoveTo without a path")
        cmd_vel_from: str = Field(
            default="lara", description="the agent whose velocity commands it follows"
        )
        max_goal_distance: float = Field(
            default=30.0, gt=0, description="[m] a MoveTo farther from the base is refused"
        )
        bounds: tuple[float, float, float, float] | None = Field(
            default=None,
            description="[m] (xmin, ymin, xmax, ymax): the known map; goals and "
            "paths outside it are refused",
        )

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        c = self.config
        self.watchdog = int(c.watchdog * 1e9)
        self.control_period = 1.0 / c.control_rate
        self.odom_period = 1.0 / c.odom_rate
        self.limits = MotionLimits(
            c.max_speed, c.max_turn, c.max_acceleration, c.max_angular_acceleration
        )
        self.limiter = TwistLimiter(self.limits)
        self.driver = c.driver
        self.goal_request: Envelope | None = None
        self.goal: MoveTo | None = None  # the MoveTo being served
        self.replans = 0  # of a MoveTo that came without a path
        self.twist = np.zeros(3)
        self._stepped: int | None = None  # [ns] robot time of the last control step
        self.stopped = ""  # the reason of a latched protective stop: no velocity mode until reset
        self.following = False  # fresh velocity commands come in (within the watchdog)
        self.commanded = False  # velocity commands came lately: odometry at its full rate
        self._odom_said: tuple[int, str] = (-(2**62), "")  # stamp and hold of the last odometry
        # the laser's last obstacle message: (pose, scan, message, times the map counted it)
        self._seen_last: tuple[Pose2D, np.ndarray, ObstaclePoints, int] | None = None

    def on_setup(self) -> None:
        """Load the base's geometry; subscribe; register handlers and loops."""
        c = self.config
        robot = load_robot(self.config.robot_config)
        base = robot.base
        self.drive = drive_from_config(base)
        self._still = np.zeros(self.drive.n_wheels)  # [rad/s] the wheel rates of rest
        self.odometry = Odometry(self.drive, Pose2D(*c.start), counts_per_rev=base.encoder_counts)
        fp = base.footprint_m()
        self.sensors = RangeSensors.from_config(robot.sensors, fp)
        self.follower = PathFollower(self.limits, fp, self.drive.holonomic)
        monitor = robot.collision_monitor
        scale = LENGTH_SCALE[monitor.length_unit]
        self.monitor = CollisionMonitor(
            fp,
            self.drive.holonomic,
            stop_margin=monitor.stop_margin * scale,
            time_to_collision=monitor.time_to_collision,
            enabled=monitor.enabled,
        )
        self.monitored = ""  # why the monitor holds the base back now (empty: it does not)
        self.planner = LatticePlanner(
            fp, self.drive.holonomic, CostmapSettings(clearance=c.clearance)
        )
        self.seen = ObstacleMap(cell=0.05)  # what the sensors have seen, for a MoveTo without path
        bus = self.bus
        self.base = BusBaseDriver(self, self.driver)
        self.ranges = BusRangeDriver(self, self.driver)
        self._cmd_vel_key = bus.key(c.cmd_vel_from, "cmd_vel")
        self._cmd_vel = bus.latest(self._cmd_vel_key, VelocityCommand)
        self._doorbell: Handle | None = None  # while idle: the first velocity command wakes
        self._counts: np.ndarray | None = None
        self._track: deque[tuple[int, Pose2D]] = deque(maxlen=TRACK)  # (stamp [ns], pose)
        self.decision.on(MoveTo, self._move_to)
        self.decision.on(CancelMove, self._cancel)
        self.decision.on(ProtectiveStop, self._protective_stop)
        self.decision.on(ResumeMotion, self._resume)
        self.watch_peers(self._peer_lost, while_serving=True)
        self._loops = (  # (timer, its period when busy) of the loops that slow when idle
            (self.every(self.odom_period, self._odometry), self.odom_period),
            (self.every(self.control_period, self._control), self.control_period),
            (self.every(1.0 / c.obstacle_rate, self._publish_obstacles), 1.0 / c.obstacle_rate),
        )
        self._awake_until = self.clock.now() + int(IDLE_AFTER * 1e9)  # a commander may start

    # -- perception ------------------------------------------------------------------------

    def _odometry(self) -> None:
        counts = self.base.encoder_counts()
        moved = False
        if counts is not None and counts is not self._counts:  # a new reading
            if self._counts is not None and (increments := counts - self._counts).any():
                self.odometry.update_counts(increments)
                moved = True
            self._counts = counts
            stamp = self.base.encoder_stamp()
            self._track.append((self.clock.now() if stamp is None else stamp, self.odometry.pose))
        now = self.clock.now()
        quiet = not (self.commanded or moved or self.twist.any())
        said = self._odom_said
        if quiet and said[1] == self.monitored and now - said[0] < ODOM_KEEPALIVE * 1e9:
            return  # at rest, nothing new, and said not long ago
        pose = self.odometry.pose
        vx, vy, wz = self.twist.tolist()
        reading = OdometryReading(
            stamp=now,
            x=pose.x,
            y=pose.y,
            theta=pose.theta,
            vx=vx,
            vy=vy,
            wz=wz,
            held=self.monitored[:200],
        )
        if self.commanded:  # a velocity commander (LARA's HRI loop) steps on each reading
            self.action.publish("odom", reading)
        elif not self.action.publish_changed("odom", reading, ODOM_KEEPALIVE):
            return  # at rest, an unchanged pose goes out at ODOM_KEEPALIVE
        self._odom_said = (now, self.monitored)

    def _obstacles(self, ultrasonic: bool = True) -> np.ndarray:
        """Points (N, 2) the range sensors see now, in the base frame.

        All of them for the live checks; the laser's alone (``ultrasonic`` False) for a map:
        a ranger's echo comes from somewhere in a 25 degree cone, placed on its axis.
        """
        parts = []
        rings = [(self.ranges.laser(), self.sensors.laser)]
        if ultrasonic:
            rings.append((self.ranges.ultrasonic(), self.sensors.ultrasonic))
        for ranges, ring in rings:
            if len(ranges) == len(ring.mounts):
                parts.append(points_from_ranges(ranges, list(ring.mounts), ring.max_range))
        return np.vstack(parts) if parts else np.zeros((0, 2))

    def _publish_obstacles(self) -> None:
        """What the laser sees, for HMRA's world model (and LMRA's own).

        At rest with the same scan, the last message again once a second: its points are the
        same, and the maps have counted them often enough to hold them.
        """
        scan, now = self.ranges.laser(), self.clock.now()
        pose = self._pose_at(self.ranges.laser_stamp())
        if pose is None:
            return  # a scan older than the odometry kept: where it was taken is not known
        last = self._seen_last
        if last is not None and last[0] == pose and last[1] is scan and last[3] >= 2:
            repeat = last[2].model_copy(update={"stamp": now})
            self.action.publish_changed("obstacles", repeat)  # once a second
            return
        points = self._obstacles(ultrasonic=False)
        self.seen.add_points(pose, points)
        message = ObstaclePoints(
            stamp=now, pose=(pose.x, pose.y, pose.theta), points=points.tolist()
        )
        same = last is not None and last[0] == pose and last[1] is scan
        self._seen_last = (pose, scan, message, last[3] + 1 if same and last else 1)
        self.action.publish("obstacles", message)

    def _pose_at(self, stamp: int | None) -> Pose2D | None:
        """The odometry's pose [m, rad] at ``stamp`` [ns] (between readings, interpolated).

        A scan taken while the base turned, paired with the pose of a later reading, puts
        its points off by the turn times their range (a halo 0.15-0.4 m around a bin was
        seen on HMRA's map, which then shut out every base pose near it). None: older than
        the odometry kept; ``stamp`` None (a driver that does not say): the newest pose.
        """
        track = self._track
        if stamp is None or not track or stamp >= track[-1][0]:
            return self.odometry.pose if stamp is None or not track else track[-1][1]
        if stamp < track[0][0]:
            return None
        later = next(i for i, (t, _) in enumerate(track) if t >= stamp)
        if later == 0:
            return track[0][1]
        (t0, a), (t1, b) = track[later - 1], track[later]
        f = (stamp - t0) / (t1 - t0) if t1 > t0 else 1.0
        return Pose2D(
            a.x + f * (b.x - a.x),
            a.y + f * (b.y - a.y),
            a.theta + f * wrap_angle(b.theta - a.theta),
        )

    # -- decision --------------------------------------------------------------------------

    def _move_to(self, request: Envelope, goal: MoveTo) -> None:
        refused = self._out_of_bounds(goal)
        if refused:
            self.supervision.count("refused_goals")
            self.action.fail(request, refused, "refused")
            return
        self.stopped = ""  # a new goal is a deliberate command: the protective stop is reset
        if self.goal_request is not None:
            self.action.fail(self.goal_request, "replaced by a new MoveTo", "cancelled")
        self.goal_request = request  # answered when the base arrives or gives up
        self._pace(busy=True)
        self.goal, self.replans = goal, 0
        if goal.path:
            self._follow(request, goal, [Pose2D(*p) for p in goal.path])
            return
        self._plan(request, goal, "goto")

    def _out_of_bounds(self, goal: MoveTo) -> str:
        """Why ``goal`` may not be driven to (empty: it may)."""
        pose = self.odometry.pose
        distance = math.hypot(goal.x - pose.x, goal.y - pose.y)
        if distance > self.config.max_goal_distance:
            return (
                f"the goal ({goal.x:.4g}, {goal.y:.4g}) is {distance:.4g} m away, beyond "
                f"max_goal_distance {self.config.max_goal_distance:g} m"
            )
        bounds = self.config.bounds
        if bounds is not None:
            xmin, ymin, xmax, ymax = bounds
            for x, y, *_ in [(goal.x, goal.y), *goal.path]:
                if not (xmin <= x <= xmax and ymin <= y <= ymax):
                    return (
                        f"({x:.4g}, {y:.4g}) is outside the known map "
                        f"[{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}] m"
                    )
        return ""

    def _plan(self, request: Envelope, goal: MoveTo, purpose: str) -> None:
        """A MoveTo without a path: plan one on what the sensors have seen (worker thread).

        What the laser sees now counts at once, whatever the readings before.
        """
        self.seen.add_points(self.odometry.pose, self._obstacles(False), self.seen.min_hits)
        start, cells = self.odometry.pose, self.seen.cells()
        target = Pose2D(goal.x, goal.y, goal.theta)
        self.follower.cancel()  # hold still while planning
        self.activity = "planning"

        def plan() -> PlannedPath:
            return self.planner.plan(
                self.planner.prepare([], [start, target], cells), start, target
            )

        self.background(
            plan,
            lambda path: self._planned(request, goal, start, path, purpose),
            lambda exc: self._moved(request, f"planning failed: {exc!r}", "error"),
        )

    def _planned(
        self, request: Envelope, goal: MoveTo, start: Pose2D, path: PlannedPath, purpose: str
    ) -> None:
        """Follow the path planned on what LMRA has seen (or say there is none)."""
        if self.goal_request is not request:
            return  # replaced or cancelled meanwhile
        target = (goal.x, goal.y, goal.theta)
        self.action.publish("path", path_message(path, self.clock.now(), start, target, purpose))
        if not path.success:
            self._moved(request, f"no path on what the sensors have seen: {path.reason}", "no_path")
            return
        self._follow(request, goal, list(path.poses))

    def _follow(self, request: Envelope, goal: MoveTo, path: list[Pose2D]) -> None:
        self.activity = f"driving to ({goal.x:.2f}, {goal.y:.2f})"
        self.follower.start(
            path, self.clock.now() * 1e-9, goal.position_tolerance, goal.heading_tolerance
        )

    def _moved(self, request: Envelope, reason: str, error: str) -> None:
        """End a MoveTo with a failure (if it is still the one being served)."""
        if self.goal_request is request:
            self.goal_request = None
            self.activity = ""
            self.action.fail(request, reason, error)

    def _cancel(self, _request: Envelope, cancel: CancelMove) -> CancelMove:
        self._halt("cancelled", "cancelled", "cancel_stops")
        return cancel

    def _protective_stop(self, request: Envelope, stop: ProtectiveStop) -> ProtectiveStop:
        reason = stop.reason or f"requested by {request.sender}"
        self._halt(f"protective stop: {reason}", "stopped", "protective_stops")
        self.stopped = reason
        self.activity = f"protective stop ({reason})"
        return stop

    def _resume(self, _request: Envelope, resume: ResumeMotion) -> ResumeMotion:
        self.stopped = ""
        self.activity = ""
        return resume

    def on_deadline(self, request: Envelope) -> None:
        """A MoveTo past its deadline has been answered ``failure``: the base stops too."""
        if request is self.goal_request:
            self._halt("", "", "deadline_stops")

    def _peer_lost(self, name: str, reason: str) -> None:
        """Whoever commanded the move is gone: nobody is left to stop it, so stop."""
        request = self.goal_request
        if request is not None and request.sender == name:
            self._halt(
                f"{name}, who commanded the move, was lost ({reason})",
                "commander_lost",
                "commander_lost_stops",
            )

    def _halt(self, reason: str, error: str, counter: str) -> None:
        """End the current MoveTo (``failure`` with ``reason``, where given) and brake fully."""
        if self.goal_request is not None:
            if reason:
                self._moved(self.goal_request, reason, error)
            self.goal_request = None
        self.follower.cancel()
        self.activity = ""
        if self.twist.any():  # a protective stop: full braking, not the comfortable ramp
            self.supervision.count(counter)
            self.limiter.reset()
            self.twist = np.zeros(3)
            self.base.command_wheel_rates(self.drive.inverse(self.twist))

    # -- action ----------------------------------------------------------------------------

    def _control(self) -> None:
        now = self.clock.now()
        velocity = self._cmd_vel.get()
        self.following = velocity is not None and now - velocity.stamp <= self.watchdog
        # a commander heard lately may step on every odometry reading (LARA's HRI loop)
        self.commanded = velocity is not None and now - velocity.stamp <= IDLE_AFTER * 1e9
        idle = not (self.commanded or self.twist.any() or now < self._awake_until)
        if self.goal_request is None and idle:
            if self.monitored:
                self._monitored("")
            self.base.command_wheel_rates(self._still)  # at rest, nothing asked: nothing to do
            self._pace(busy=False)
            return
        self._pace(busy=True)
        wanted = np.zeros(3)
        source = None
        points: np.ndarray | None = None  # the range sensors' points: read once a step
        if self.goal_request is not None:
            points = self._obstacles()
            wanted = self.follower.step(self.odometry.pose, points, now * 1e-9)
            if self.follower.status.done:
                self._finish()
                wanted = np.zeros(3)
        elif velocity is not None and self.following and not self.stopped:
            wanted = np.array(
                [velocity.vx, velocity.vy if self.drive.holonomic else 0.0, velocity.wz]
            )
            source = velocity.source_stamp
            if velocity.stop and self.twist.any():  # the commander's protective stop
                self.supervision.count("commanded_stops")
                self.limiter.reset()
        elif self.twist.any():  # the watchdog: no fresh command, a protective stop (full braking)
            self.supervision.count("watchdog_stops")
            self.limiter.reset()
        if wanted.any():  # below every mode: nothing toward what is near, slower toward it
            points = self._obstacles() if points is None else points
            checked = self.monitor.limit(wanted, points)
            self._monitored(checked.reason)
            wanted = checked.twist
            if checked.limited and not wanted.any():  # held still: brake at once, no ramp
                self.limiter.reset()
        elif self.monitored:
            self._monitored("")
        # the acceleration limits over the robot time since the last step, as the base has had
        # it (a loaded machine steps late: a nominal period would brake too late, and overshoot)
        last, self._stepped = self._stepped, now
        dt = self.control_period if last is None else min((now - last) * 1e-9, self.watchdog * 1e-9)
        self.twist = self.limiter(wanted, max(dt, 0.0))
        self.base.command_wheel_rates(self.drive.inverse(self.twist), source)

    def _pace(self, busy: bool) -> None:
        """Odometry, control and obstacles at their rates while busy, slower while idle.

        Idle: at rest, no MoveTo, no velocity command for IDLE_AFTER. The loops then run every
        IDLE_PERIOD of robot time and of wall time (the longer), and a doorbell on the
        velocity commands wakes them: a MoveTo or the first command after idle speeds them up
        at once.
        """
        idle = self.lengthened_to_wall(IDLE_PERIOD)
        for timer, period in self._loops:
            self.set_period(timer, period if busy else max(period, idle))
        if busy and self._doorbell is not None:
            self.bus.release(self._doorbell)
            self._doorbell = None
        elif not busy and self._doorbell is None:
            self._doorbell = self.bus.subscribe_raw(
                self._cmd_vel_key, lambda _key, _payload: self.communication.call(self._rung)
            )

    def _rung(self) -> None:
        """A velocity command came while idle: run the loops at their rates (from now on)."""
        if self._doorbell is not None:
            self._pace(busy=True)

    def _monitored(self, reason: str) -> None:
        """Note the monitor's reason (the status shows it) and count each new hold."""
        if reason and not self.monitored:
            self.supervision.count("monitor_holds")
        if reason != self.monitored:
            self.monitored = reason
            goal = self.goal if self.goal_request is not None else None
            driving = f"driving to ({goal.x:.2f}, {goal.y:.2f})" if goal is not None else ""
            self.activity = reason or driving

    def _finish(self) -> None:
        request, self.goal_request = self.goal_request, None
        assert request is not None
        self.activity = ""
        if self.follower.status is NavigationStatus.REACHED:
            pose, goal = self.odometry.pose, self.follower.goal
            assert goal is not None
            self.action.reply(
                request,
                PositionReached(
                    x=pose.x,
                    y=pose.y,
                    theta=pose.theta,
                    position_error=pose.distance(goal),
                    heading_error=abs(math.remainder(goal.theta - pose.theta, math.tau)),
                ),
            )
        elif self.goal is not None and not self.goal.path and self.replans < self.config.replans:
            self.replans += 1  # planned here: replan on what the sensors see now, with what
            self.supervision.count("replans")  # blocked the base (every ranger's) marked at once
            self.seen.add_points(self.odometry.pose, self._obstacles(), self.seen.min_hits)
            self.goal_request = request
            self._plan(request, self.goal, f"replan {self.replans}")
            return
        else:
            reason = self.follower.reason
            if self.replans:
                reason += f" (after {self.replans} replan{'s' if self.replans > 1 else ''})"
            self.action.fail(request, reason, "blocked")
        self.follower.cancel()
