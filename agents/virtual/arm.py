"""The virtual arm (joint position servos with speed limits) and two-finger gripper."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class VirtualArm:
    """Joint servos: each joint moves toward its target at no more than its speed limit."""

    lower: np.ndarray  # (n,) [rad]
    upper: np.ndarray  # (n,) [rad]
    max_velocity: np.ndarray  # (n,) [rad/s]
    start: np.ndarray | None = None  # (n,) [rad]; default: zero clipped to the limits

    def __post_init__(self) -> None:
        zero = np.zeros(len(self.lower))
        self.q = np.clip(
            zero if self.start is None else np.asarray(self.start, dtype=float),
            self.lower,
            self.upper,
        )
        self.target = self.q.copy()
        self.velocity = np.zeros_like(self.q)
        self._settled = True  # on the target, still: a step changes nothing
        self._path: tuple[int, np.ndarray, np.ndarray] | None = None  # start [ns], times, path
        self.version = 0  # counts the steps that moved a joint

    def command_positions(self, q: np.ndarray) -> bool:
        """Set a target (n,) [rad]; refused (False) if non-finite or out of limits."""
        q = np.asarray(q, dtype=float)
        if (
            q.shape != self.q.shape
            or not np.isfinite(q).all()
            or (q < self.lower).any()
            or (q > self.upper).any()
        ):
            return False
        self.target = q.copy()
        self._settled = False
        self._path = None
        return True

    def follow(self, start: int, times: np.ndarray, path: np.ndarray) -> bool:
        """Follow a trajectory: at ``start`` + t [ns] the target is the ``path`` (N, n) at t.

        ``times`` (N,) [s] from 0, increasing. Refused (False) if anything is non-finite or
        out of limits, or the times do not increase; the last row is the final target.
        """
        times, path = np.asarray(times, dtype=float), np.asarray(path, dtype=float)
        if (
            path.ndim != 2
            or path.shape[1:] != self.q.shape
            or times.shape != path.shape[:1]
            or not (np.isfinite(times).all() and np.isfinite(path).all())
            or (path < self.lower).any()
            or (path > self.upper).any()
            or (np.diff(times) <= 0).any()
        ):
            return False
        self._path = (start, times, path)
        self.target = path[0].copy()
        self._settled = False
        return True

    def hold(self) -> None:
        """Stop where it is: the target becomes the present joint angles."""
        self.target = self.q.copy()
        self.velocity = np.zeros_like(self.q)
        self._settled = True
        self._path = None

    def positions(self) -> np.ndarray:
        """Joint angles (n,) [rad]."""
        return self.q.copy()

    def step(self, dt: float, now: int = 0) -> None:
        """Advance ``dt`` [s] toward the target at the speed limits (``now`` [ns]: the time)."""
        if self._settled:
            return
        self.version += 1
        if self._path is not None:  # the trajectory's point at the end of this step
            start, times, path = self._path
            t = (now - start) * 1e-9 + dt
            if t >= times[-1]:
                self.target, self._path = path[-1].copy(), None
            else:
                self.target = np.array([np.interp(t, times, column) for column in path.T])
        error = self.target - self.q
        move = np.clip(error, -self.max_velocity * dt, self.max_velocity * dt)
        self.velocity = move / dt if dt > 0 else np.zeros_like(move)
        self.q = np.clip(self.q + move, self.lower, self.upper)
        if not move.any() and self._path is None:
            self._settled = True

    @property
    def settled(self) -> bool:
        """On the target and still: a step changes nothing."""
        return self._settled

    @property
    def moving(self) -> bool:
        """True until every joint is on its target (and a trajectory is done)."""
        return self._path is not None or bool(np.abs(self.target - self.q).max() > 1e-12)


@dataclass
class VirtualGripper:
    """Two fingers closing at a constant speed; they stop on an object between them."""

    stroke: float  # [m] full opening
    stroke_time: float  # [s] open to closed
    opening: float = 0.0  # [m] 0 = closed
    target: float = 0.0
    held: str | None = None  # the object between the closed fingers
    _block: float = 0.0  # width of the object the fingers are closing on [m]

    version: int = 0  # counts the changes: commands, and steps that moved the fingers

    def open(self) -> None:
        """Open fully (releases what it holds)."""
        self.target, self.held, self._block = self.stroke, None, 0.0
        self.version += 1

    def close(self, object_name: str | None = None, width: float = 0.0) -> None:
        """Close; with an object of ``width`` [m] between the fingers, stop on it and hold it."""
        self.target = 0.0
        self.version += 1
        if object_name is not None and 0.0 < width < self.opening:
            self.held, self._block = object_name, width

    def step(self, dt: float) -> None:
        """Advance ``dt`` [s]."""
        step = self.stroke / self.stroke_time * dt
        goal = max(self.target, self._block)
        if goal != self.opening:
            self.version += 1
            self.opening = float(self.opening + max(-step, min(step, goal - self.opening)))

    @property
    def moving(self) -> bool:
        """True while the fingers travel."""
        return abs(max(self.target, self._block) - self.opening) > 1e-9

    @property
    def is_open(self) -> bool:
        """Fully open."""
        return self.target == self.stroke and not self.moving
