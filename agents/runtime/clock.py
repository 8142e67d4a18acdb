"""Clocks: wall time, or simulation time followed from ``mm/<robot>/clock``. Integer ns."""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable

from .bus import Bus, Handle
from .contents import ClockTick


class Clock(ABC):
    """The time an agent's timers, stamps and deadlines follow."""

    @abstractmethod
    def now(self) -> int:
        """Current time [ns]."""

    def on_tick(self, callback: Callable[[int], None]) -> None:  # noqa: B027 - optional hook
        """Call ``callback(now)`` whenever time jumps (simulation ticks); wall time never does."""

    def wall_seconds_until(self, deadline: int) -> float:
        """Wall seconds to wait before ``deadline`` [ns] may have come (an upper bound)."""
        return max(0.0, (deadline - self.now()) * 1e-9)

    @abstractmethod
    def sleep_until(self, deadline: int, stop: threading.Event) -> bool:
        """Block until ``now() >= deadline`` [ns]; False if ``stop`` was set first."""


class WallClock(Clock):
    """The machine's clock (``time.time_ns``): a physical robot, or 1x real time."""

    spin = 300_000  # [ns] the last stretch before a deadline is spun, not slept

    def now(self) -> int:
        """Wall time [ns] since the epoch."""
        return time.time_ns()

    def sleep_until(self, deadline: int, stop: threading.Event) -> bool:
        """Sleep, then spin the last ``spin`` ns (a sleep alone is up to 0.5 ms late here)."""
        left = deadline - time.time_ns()
        if left > self.spin and stop.wait((left - self.spin) * 1e-9):
            return False
        while time.time_ns() < deadline:  # a pure spin: a sleep(0) gives the core away
            pass
        return not stop.is_set()


class SimClock(Clock):
    """Follows the simulation's :class:`ClockTick` messages on ``mm/<robot>/clock``.

    Time stands still between ticks; timers fire when a tick carries time past them, so
    ``--speed N`` runs an agent N times faster than real time and lock-step (N = 0) works.
    """

    def __init__(self, start: int = 0, lockstep: bool = False) -> None:
        """Follow the simulation.

        Args:
            start: time before the first tick [ns].
            lockstep: the agent acknowledges every tick it has handled (``ClockAck``), and the
                simulator waits for it.
        """
        self.lockstep = lockstep
        self._now = start
        self._lock = threading.Lock()
        self._callbacks: list[Callable[[int], None]] = []
        self._handle: Handle | None = None
        self._ticked = threading.Condition(self._lock)

    def attach(self, bus: Bus) -> SimClock:
        """Subscribe to the robot's clock on ``bus``."""
        self._handle = bus.subscribe(
            bus.clock_key, ClockTick, lambda _key, tick: self.advance(tick.time)
        )
        return self

    def advance(self, time_ns: int) -> None:
        """Move to ``time_ns`` (never backwards) and wake the tick listeners."""
        with self._lock:
            if time_ns <= self._now:
                return
            self._now = time_ns
            callbacks = list(self._callbacks)
            self._ticked.notify_all()
        for callback in callbacks:
            callback(time_ns)

    def now(self) -> int:
        """The last simulation time received [ns]."""
        return self._now

    def on_tick(self, callback: Callable[[int], None]) -> None:
        """Call ``callback(now)`` on every tick."""
        self._callbacks.append(callback)

    def wall_seconds_until(self, deadline: int) -> float:
        """Unknown: the next tick decides; wake at least every 50 ms to look."""
        return 0.05 if deadline > self._now else 0.0

    def sleep_until(self, deadline: int, stop: threading.Event) -> bool:
        """Wait for the tick that carries time to ``deadline`` (checking ``stop`` every 50 ms)."""
        with self._ticked:
            while self._now < deadline:
                if stop.is_set():
                    return False
                self._ticked.wait(0.05)
        return not stop.is_set()


__all__ = ["Clock", "SimClock", "WallClock"]
