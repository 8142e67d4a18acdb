"""Arm motions: collision-free free moves (OMPL), straight Cartesian lines, and their timing.

- **Free moves** go straight in joint space when that line is clear; otherwise OMPL's
  RRT-Connect plans in the joint box, every state and every edge checked by
  :class:`~agents.control.collision_model.ArmCollision` (three times coarser than
  ``resolution``: the path found is then checked at ``resolution``, and searched for again
  at it if it touches), and OMPL's rope shortcutting shortens the path (its B-spline
  smoothing is left out: the timing's spline smooths, and the timed samples are checked).
- **Lines** (pre-grasp to grasp, lift, retreat): the tool's pose interpolated along the line
  (position linearly, orientation by slerp) every ``line_step``, each solved by IK from the
  one before; a jump of a joint by more than ``max_joint_step`` (a branch change or a
  singularity) or a pose that misses the line ends it with a reason.
- **Timing**: TOPP-RA (toppra) times a path within the joints' velocity and acceleration
  limits, every joint synchronised on the one path; a line is then slowed, if need be, so that
  the tool moves no faster than ``line_speed``. The trajectory is sampled every ``sample``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from agents.errors import ArmPlanningError
from kinematics import IKResult, MDHArm

from .collision_model import ArmCollision, Clearance


@dataclass(frozen=True)
class ArmTrajectory:
    """Joint angles ``q`` (N, n) [rad] at times ``t`` (N,) [s] from the start (t[0] = 0)."""

    t: np.ndarray
    q: np.ndarray

    @property
    def duration(self) -> float:
        """[s]."""
        return float(self.t[-1])

    def at(self, t: float) -> np.ndarray:
        """q (n,) at ``t`` [s], linear between samples, held at the ends."""
        return np.array([np.interp(t, self.t, column) for column in self.q.T])

    def then(self, other: ArmTrajectory) -> ArmTrajectory:
        """This trajectory followed by ``other`` (which starts where this one ends)."""
        return ArmTrajectory(
            np.concatenate([self.t, self.duration + other.t[1:]]),
            np.vstack([self.q, other.q[1:]]),
        )


@dataclass(frozen=True)
class GraspMotion:
    """The pre-grasp's joints, and the line of joint configurations from it to the grasp."""

    pre: np.ndarray  # (n,) [rad]
    approach: list[np.ndarray]

    @property
    def grasp(self) -> np.ndarray:
        """The grasp's joints (n,) [rad]."""
        return self.approach[-1]


@dataclass(frozen=True)
class PlanReport:
    """What a free move took: the planner's time [s], states checked, waypoints."""

    planner: str  # "direct" (the joint line was clear) or "RRTConnect"
    seconds: float
    checks: int
    waypoints: int


def _interpolate(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    """Points from a to b (both included), no joint moving more than ``step`` between two."""
    count = max(1, int(math.ceil(float(np.abs(b - a).max()) / step)))
    points: np.ndarray = a + np.linspace(0.0, 1.0, count + 1)[:, None] * (b - a)
    return points


class ArmPlanner:
    """Plans the arm's motions on one base pose, with the collision model given.

    Args:
        collision: placed at the base's pose, holding what the gripper holds.
        acceleration: joint acceleration limits (n,) [rad/s^2]; the velocity limits are the arm's.
        resolution: [rad] the largest joint step between two states checked along an edge.
        planning_time: [s] OMPL's budget for one free move.
    """

    def __init__(
        self,
        collision: ArmCollision,
        acceleration: np.ndarray,
        *,
        resolution: float = 0.01,
        planning_time: float = 1.0,
        line_step: float = 0.002,
        max_joint_step: float = 0.05,
        line_speed: float = 0.05,
        sample: float = 0.02,
    ) -> None:
        """Keep the settings; nothing is planned yet."""
        self.collision = collision
        self.arm: MDHArm = collision.arm
        self.velocity = np.asarray(self.arm.max_velocity, dtype=float)
        self.acceleration = np.asarray(acceleration, dtype=float)
        self.resolution = resolution
        self.planning_time = planning_time
        self.line_step = line_step
        self.max_joint_step = max_joint_step
        self.line_speed = line_speed
        self.sample = sample
        self.last: PlanReport | None = None

    def warm_up(self) -> None:
        """Time a short path: loads what a first plan would (toppra, ~0.5 s) ahead of it."""
        q = 0.5 * (self.arm.lower + self.arm.upper)
        self.timed([q, q + 0.1], checked=False)

    # -- checks ----------------------------------------------------------------------------

    def edge(self, a: np.ndarray, b: np.ndarray) -> Clearance:
        """The joint-space segment a → b, checked every ``resolution``."""
        for q in _interpolate(a, b, self.resolution)[1:]:
            if not self.collision.free(q):
                return self.collision.check(q)
        return Clearance(True)

    def path_clear(self, path: Sequence[np.ndarray]) -> Clearance:
        """Every edge of a path of joint configurations, and its first state."""
        first = self.collision.check(path[0])
        if not first.free:
            return first
        for a, b in zip(path, path[1:], strict=False):
            result = self.edge(a, b)
            if not result.free:
                return result
        return Clearance(True)

    # -- free moves ------------------------------------------------------------------------

    def free(self, start: np.ndarray, goal: np.ndarray, seed: int = 1) -> list[np.ndarray]:
        """A collision-free path of joint configurations from ``start`` to ``goal``.

        Raises:
            ArmPlanningError: the goal collides, or nothing was found in ``planning_time``.
        """
        begin = time.perf_counter()
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        at_goal = self.collision.check(goal)
        if not at_goal.free:
            raise ArmPlanningError(f"the goal collides: {at_goal.reason()}")
        if self.edge(start, goal).free:
            self.last = PlanReport("direct", time.perf_counter() - begin, 0, 2)
            return [start, goal]
        at_start = self.collision.check(start)
        if not at_start.free:
            raise ArmPlanningError(f"the start collides: {at_start.reason()}")
        path, checks = self._rrt_connect(start, goal, seed, self.LAZY * self.resolution)
        if not self.path_clear(path).free:  # the coarse search missed a touch: search finely
            path, more = self._rrt_connect(start, goal, seed, self.resolution)
            checks += more
        self.last = PlanReport("RRTConnect", time.perf_counter() - begin, checks, len(path))
        return path

    LAZY = 3.0  # the search checks edges this many times coarser; its path is checked finely

    def _rrt_connect(
        self, start: np.ndarray, goal: np.ndarray, seed: int, resolution: float
    ) -> tuple[list[np.ndarray], int]:
        """OMPL RRT-Connect, edges checked every ``resolution`` [rad]; rope shortcutting."""
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_WARN)
        _seed_once(ou, seed)
        n = self.arm.nq
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(self.arm.lower[i]))
            bounds.setHigh(i, float(self.arm.upper[i]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        checks = [0]

        def valid(state: object) -> bool:
            checks[0] += 1
            return self.collision.free([state[i] for i in range(n)])  # type: ignore[index]

        setup.setStateValidityChecker(valid)
        information = setup.getSpaceInformation()
        information.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
        a, b = space.allocState(), space.allocState()
        for i in range(n):
            a[i], b[i] = float(start[i]), float(goal[i])
        setup.setStartAndGoalStates(a, b)
        setup.setPlanner(og.RRTConnect(information))
        solved = setup.solve(self.planning_time)
        if not setup.haveExactSolutionPath():
            raise ArmPlanningError(
                f"no collision-free arm motion found in {self.planning_time:g} s ({solved})"
            )
        found = setup.getSolutionPath()
        og.PathSimplifier(information).ropeShortcutPath(found)
        path = [
            np.array([found.getState(k)[i] for i in range(n)]) for k in range(found.getStateCount())
        ]
        path[0], path[-1] = start, goal
        return path, checks[0]

    # -- lines -----------------------------------------------------------------------------

    def line(self, q_start: np.ndarray, armMgoal: np.ndarray) -> list[np.ndarray]:  # noqa: N803
        """Joint configurations that take the tool along the straight line to ``armMgoal``.

        Raises:
            ArmPlanningError: a pose on the line is not reachable, a joint jumps, or a
                configuration collides (naming the pair).
        """
        armMstart = self.arm.fk(q_start)  # noqa: N806
        start, goal = pin.SE3(armMstart), pin.SE3(armMgoal)
        distance = float(np.linalg.norm(goal.translation - start.translation))
        angle = float(np.linalg.norm(pin.log3(start.rotation.T @ goal.rotation)))
        count = max(1, int(math.ceil(max(distance / self.line_step, angle / 0.01))))
        path, q = [np.asarray(q_start, dtype=float)], np.asarray(q_start, dtype=float)
        for k in range(1, count + 1):
            pose = pin.SE3.Interpolate(start, goal, k / count).homogeneous
            result = self.arm.ik(pose, q, restarts=0, max_iterations=40)
            if not result.success:
                raise ArmPlanningError(
                    f"the line leaves the arm's reach {k / count * distance:.3f} m along it"
                )
            jump = float(np.abs(result.q - q).max())
            if jump > self.max_joint_step:
                raise ArmPlanningError(
                    f"a joint jumps {jump:.3f} rad {k / count * distance:.3f} m along the line "
                    "(a singularity or another branch of the IK)"
                )
            clear = self.collision.check(result.q)
            if not clear.free:
                raise ArmPlanningError(
                    f"{clear.reason()} {k / count * distance:.3f} m along the line"
                )
            q = result.q
            path.append(q)
        return path

    # -- grasps ----------------------------------------------------------------------------

    def grasp(
        self,
        armMgrasp: np.ndarray,  # noqa: N803
        armMpre: np.ndarray,  # noqa: N803
        q_now: np.ndarray,
        target: str | None = None,
        support: str | None = None,
        seeds: int | None = None,
        hints: Sequence[np.ndarray] = (),
    ) -> GraspMotion:
        """A pre-grasp configuration clear of everything and a clear line from it to the grasp.

        The pre-grasp's IK starts from ``q_now``, then from the arm's fixed seeds, until one
        solution is clear and its line reaches the grasp (``target`` between the fingers, the
        tool near ``support``: :meth:`ArmCollision.approach`); ``hints``: seeds to try after
        ``q_now``; ``seeds``: at most so many in all.

        Raises:
            ArmPlanningError: no seed gave both, with the reason seen most often.
        """
        reasons: dict[str, int] = {}
        starts = [np.asarray(q_now, dtype=float), *hints, *self.arm.seeds][:seeds]
        tried: list[np.ndarray] = []
        for solution in self._solutions(armMpre, starts, 1 + len(hints)):
            if not solution.success or any(np.abs(solution.q - t).max() < 1e-3 for t in tried):
                continue
            tried.append(solution.q)
            self.collision.approach()
            clear = self.collision.check(solution.q)
            if not clear.free:
                why = f"at the pre-grasp: {clear.reason()}"
                reasons[why] = reasons.get(why, 0) + 1
                continue
            self.collision.approach(target, support)
            try:
                line = self.line(solution.q, armMgrasp)
            except ArmPlanningError as exc:
                why = f"on the approach: {exc}"
                reasons[why] = reasons.get(why, 0) + 1
                continue
            finally:
                self.collision.approach()
            return GraspMotion(solution.q, line)
        if not tried:
            raise ArmPlanningError("the pre-grasp is out of the arm's reach")
        reason = max(reasons, key=lambda r: reasons[r])
        solutions = f"{len(tried)} arm solution{'s' if len(tried) > 1 else ''}"
        raise ArmPlanningError(f"{reason} ({solutions} tried)")

    def _solutions(
        self,
        armMgoal: np.ndarray,  # noqa: N803
        starts: Sequence[np.ndarray],
        first: int,
    ) -> Iterator[IKResult]:
        """IK of ``armMgoal`` from each start in order: the ``first`` few, then the rest at once."""
        yield from self.arm.ik_seeds(armMgoal, np.asarray(starts[:first]))
        if len(starts) > first:
            yield from self.arm.ik_seeds(armMgoal, np.asarray(starts[first:]))

    def lift(
        self,
        q_grasp: np.ndarray,
        up: float,
        back: float,
        support: str | None = None,
        target: str | None = None,
    ) -> list[np.ndarray]:
        """Lift and retreat: the tool straight up by ``up`` [m], then back by ``back`` [m].

        Back is against the approach axis turned horizontal (up again if that axis is near
        vertical); the checks count what the gripper holds, resting on ``support`` at first.
        ``target``: an object just let go, between the open fingers as they rise.
        """
        armMgrasp = self.arm.fk(q_grasp)  # noqa: N806
        raised = armMgrasp.copy()
        raised[:3, 3] += up * self._up
        approach = armMgrasp[:3, 2] - (armMgrasp[:3, 2] @ self._up) * self._up
        away = -approach / n if (n := float(np.linalg.norm(approach))) > 0.3 else self._up
        retreat = raised.copy()
        retreat[:3, 3] += back * away
        self.collision.approach(target, support)
        try:
            first = self.line(q_grasp, raised)
            return first if back <= 0 else first + self.line(first[-1], retreat)[1:]
        finally:
            self.collision.approach()

    @property
    def _up(self) -> np.ndarray:
        """The world's z in the arm's frame (the base stands on level floor)."""
        return np.linalg.inv(self.collision.config.mount.homogeneous())[:3, 2]

    # -- timing ----------------------------------------------------------------------------

    SHORT = 0.01  # [rad] a two-point path shorter than this is timed without TOPP-RA
    DENSE = 0.05  # [rad] waypoints this close keep the timing's spline near a free path

    def timed(
        self, path: Sequence[np.ndarray], *, line: bool = False, checked: bool = True
    ) -> ArmTrajectory:
        """The path timed within the limits (TOPP-RA), sampled every ``sample`` [s].

        ``line``: the path is a tool line (its IK points 2 mm apart, each checked); it is
        slowed so that the tool moves no faster than ``line_speed``. Otherwise the timing's
        spline through the waypoints rounds the path's corners: the timed samples are
        checked (``checked``), and if they touch, the path is timed again through waypoints
        ``DENSE`` apart, which keep the spline near the checked edges.

        Raises:
            ArmPlanningError: the timed path still touches, or cannot be timed.
        """
        if not line and checked:
            trajectory = self.timed(path, checked=False)
            if self.path_clear(list(trajectory.q)).free:
                return trajectory
            trajectory = self.timed(list(_densified(np.asarray(path), self.DENSE)), checked=False)
            clear = self.path_clear(list(trajectory.q))
            if not clear.free:
                raise ArmPlanningError(f"the timed path leaves the planned one: {clear.reason()}")
            return trajectory
        points = _distinct(np.asarray(path, dtype=float))
        if len(points) == 1:
            return ArmTrajectory(np.zeros(1), points)
        if np.abs(points[-1] - points[0]).max() < self.SHORT and len(points) == 2:
            # too short for TOPP-RA's grid: a straight move at a quarter of the speed limits
            duration = max(
                self.sample, 4.0 * float((np.abs(points[1] - points[0]) / self.velocity).max())
            )
            return ArmTrajectory(np.array([0.0, duration]), points)
        times, q = _toppra(points, self.velocity, self.acceleration, self.sample)
        if line:
            tool = np.array([self.arm.fk(row)[:3, 3] for row in q])
            speed = np.linalg.norm(np.diff(tool, axis=0), axis=1) / np.diff(times)
            slower = float(speed.max()) / self.line_speed if len(speed) else 0.0
            if slower > 1.0:
                times = times * slower
                times, q = _resample(times, q, self.sample)
        return ArmTrajectory(times, q)


_SEEDED: list[int] = []  # OMPL's seed, once set (OMPL takes one per process, before any plan)


def _seed_once(ou: object, seed: int) -> None:
    """Seed OMPL's random numbers at the process's first plan, once.

    OMPL refuses a seed once it has drawn a number: the same plans, in the same order, give
    the same paths.
    """
    if not _SEEDED:
        ou.RNG.setSeed(seed)  # type: ignore[attr-defined]
        _SEEDED.append(seed)


def _densified(points: np.ndarray, step: float) -> np.ndarray:
    """The path's points with more between them, no joint moving more than ``step``."""
    parts = [_interpolate(a, b, step)[:-1] for a, b in zip(points, points[1:], strict=False)]
    dense: np.ndarray = np.vstack([*parts, points[-1:]])
    return dense


def _distinct(points: np.ndarray) -> np.ndarray:
    """The points without repeats (a path's consecutive duplicates)."""
    keep = np.concatenate([[True], np.abs(np.diff(points, axis=0)).max(axis=1) > 1e-9])
    distinct: np.ndarray = points[keep]
    return distinct


def _toppra(
    points: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, sample: float
) -> tuple[np.ndarray, np.ndarray]:
    """Time-optimal timing of the piecewise-linear joint path through ``points``.

    The path is parameterised by its arc length in joint space and interpolated by a cubic
    spline through the points (toppra's ``SplineInterpolator``), at rest at both ends.
    """
    import toppra
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s / s[-1], points, bc_type="clamped")
    limits = [
        constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity])),
        constraint.JointAccelerationConstraint(np.column_stack([-acceleration, acceleration])),
    ]
    grid = max(50, min(1000, 4 * len(points)))
    instance = algorithm.TOPPRA(
        limits,
        path,
        gridpoints=np.linspace(0.0, 1.0, grid + 1),
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = instance.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        raise ArmPlanningError("the path cannot be timed within the joint limits")
    count = max(2, int(math.ceil(trajectory.duration / sample)) + 1)
    times = np.linspace(0.0, trajectory.duration, count)
    return times, np.asarray(trajectory(times))


def _resample(times: np.ndarray, q: np.ndarray, sample: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples again every ``sample`` [s] (linear between the old ones)."""
    count = max(2, int(math.ceil(times[-1] / sample)) + 1)
    new = np.linspace(0.0, times[-1], count)
    return new, np.column_stack([np.interp(new, times, column) for column in q.T])


__all__ = ["ArmPlanner", "ArmPlanningError", "ArmTrajectory", "GraspMotion", "PlanReport"]
