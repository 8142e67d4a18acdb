"""Clocks: wall time, or simulation time followed from ``mm/<robot>/clock``. Integer ns."""

from __future__ import annotations

import logging
import os
import threading
import time
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterable

from .bus import Bus, Handle
from .envelope import ClockTick

log = logging.getLogger("mobman.clock")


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
            bus.key("clock"), ClockTick, lambda _key, tick: self.advance(tick.time)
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


class RateLoop:
    """Calls ``step()`` every ``period`` [s] of ``clock`` from its own thread.

    For loops that must keep their rate whatever the agent's thread is doing (the HRI loop):
    ``step`` runs outside the agent's turn, so it must only touch state of its own, latest-value
    subscriptions and publications. Records its lateness [ns]; an overrun skips the missed
    periods instead of bursting.
    """

    def __init__(
        self,
        clock: Clock,
        period: float,
        step: Callable[[], None],
        name: str,
        priority: int | None = None,
    ) -> None:
        """Configure; :meth:`start` starts the thread.

        ``priority``: ask the kernel for real-time scheduling (SCHED_FIFO at this priority,
        1-99) for the loop's thread, as robot control loops do; without the privilege the
        loop runs at normal priority (``realtime`` says which).
        """
        self.clock, self.period, self.step, self.name = clock, int(period * 1e9), step, name
        self.priority = priority
        self.realtime = False
        self.lateness: deque[int] = deque(maxlen=20_000)
        self.overruns = 0
        self.errors = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> RateLoop:
        """Start the loop's thread."""
        self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout: float = 1.0) -> None:
        """Stop and join the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def _run(self) -> None:
        if self.priority is not None and hasattr(os, "sched_setscheduler"):
            try:  # Linux: pid 0 is the calling thread
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.priority))
                self.realtime = True
            except (PermissionError, OSError):
                self.realtime = False
        due = self.clock.now() + self.period
        while self.clock.sleep_until(due, self._stop):
            now = self.clock.now()
            self.lateness.append(now - due)
            try:
                self.step()
            except Exception:  # noqa: BLE001 - the loop outlives a bad step; counted
                self.failed()
            due += self.period
            if now - due >= self.period:  # more than a period behind: skip, do not burst
                self.overruns += 1
                due = now + self.period

    def failed(self) -> None:
        """Count a step that raised (call from its ``except``); the first is logged whole."""
        self.errors += 1
        if self.errors == 1:
            log.exception("%s: a step failed (further failures are only counted)", self.name)

    def percentile(self, q: float) -> int:
        """The q-th percentile [0, 100] of the lateness [us]."""
        return percentile_us(self.lateness, q)


def percentile_us(samples: Iterable[int], q: float) -> int:
    """The q-th percentile [0, 100] of durations in ns, in us (0 without samples)."""
    ordered = sorted(samples)
    if not ordered:
        return 0
    return int(ordered[min(len(ordered) - 1, int(q / 100 * len(ordered)))] / 1000)
