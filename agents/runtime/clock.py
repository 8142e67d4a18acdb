"""Clocks: wall time, or simulation time followed from ``mm/<robot>/clock``. Integer ns."""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import NamedTuple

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


class _Anchor(NamedTuple):
    """The newest tick as a follower took it."""

    time: int  # [ns] simulation time of the tick
    mono: int  # [ns] local monotonic time it came
    rate: float  # [s/s] simulated per wall second from then on
    until: int  # [ns] never past this before the next tick
    floor: int  # [ns] shown before it came: time never goes back

    def at(self, mono: int) -> int:
        """Simulation time [ns] at local monotonic time ``mono`` [ns]."""
        ahead = self.time + int(self.rate * (mono - self.mono)) if self.rate else self.time
        return max(self.floor, min(ahead, self.until))


class SimClock(Clock):
    """Follows the simulation's :class:`ClockTick` messages on ``mm/<robot>/clock``.

    The owner ticks a few tens of times a wall second; between two ticks the follower's time
    goes on at the tick's ``rate`` on the local monotonic clock, and never past its ``until``
    (the next tick's time), so a stalled owner stops its followers within one tick. Timers
    wake on the local clock at their due time, not on a tick: a 50 Hz tick serves a 500 Hz
    loop. A tick with ``rate`` 0 (lock-step, or an owner's own clock) makes time stand still
    until the next, so ``--speed N`` (N = 0 too) and lock-step both work. Time never goes
    back: a tick behind what the follower has already shown holds it there until it passes.
    """

    MAX_WAIT = 0.05  # [s] of wall time a sleeper waits at most before it looks at its stop
    BEYOND = 1.0  # [s] of wall time: the bound given for a time no tick has allowed yet

    def __init__(self, start: int = 0, lockstep: bool = False) -> None:
        """Follow the simulation.

        Args:
            start: time before the first tick [ns].
            lockstep: the agent acknowledges every tick it has handled (``ClockAck``), and the
                simulator waits for it.
        """
        self.lockstep = lockstep
        # one tuple, replaced whole, so that a reader on another thread never mixes two ticks
        self._anchor = _Anchor(start, time.monotonic_ns(), 0.0, start, start)
        self._lock = threading.Lock()
        self._callbacks: list[Callable[[int], None]] = []
        self._handle: Handle | None = None
        self._ticked = threading.Condition(self._lock)

    def attach(self, bus: Bus) -> SimClock:
        """Subscribe to the robot's clock on ``bus``."""
        self._handle = bus.subscribe(bus.clock_key, ClockTick, lambda _key, tick: self.follow(tick))
        return self

    def follow(self, tick: ClockTick) -> None:
        """Take a tick: its time now, its rate until the next (never past ``until``)."""
        rate = 0.0 if self.lockstep else tick.rate
        self.advance(tick.time, rate, tick.time if tick.until is None else tick.until)

    def advance(self, time_ns: int, rate: float = 0.0, until: int | None = None) -> None:
        """Be at ``time_ns`` now, going on at ``rate`` [s/s] up to ``until`` [ns] (default: stay).

        Wakes the sleepers, then calls the tick listeners.
        """
        until = time_ns if until is None or not rate else max(time_ns, until)
        with self._lock:
            mono = time.monotonic_ns()
            shown = self._anchor.at(mono)
            if time_ns <= shown and until <= shown:
                return  # nothing new (never backwards)
            self._anchor = _Anchor(time_ns, mono, rate, until, shown)
            callbacks = list(self._callbacks)
            if callbacks:  # an owner's own clock has neither listeners nor sleepers
                self._ticked.notify_all()
        now = max(shown, time_ns)
        for callback in callbacks:
            callback(now)

    def now(self) -> int:
        """The simulation's time now [ns]: the newest tick's, going on at its rate."""
        return self._anchor.at(time.monotonic_ns())

    @property
    def rate(self) -> float:
        """Simulated seconds per wall second until the next tick (0: time stands still)."""
        return self._anchor.rate

    @property
    def until(self) -> int:
        """[ns] the time goes on to at most before the next tick."""
        return self._anchor.until

    def on_tick(self, callback: Callable[[int], None]) -> None:
        """Call ``callback(now)`` on every tick."""
        self._callbacks.append(callback)

    def wall_seconds_until(self, deadline: int) -> float:
        """Wall seconds until ``deadline`` [ns] comes at the current rate; a tick wakes the rest.

        Past the time the newest tick allows (or with time standing still), :data:`BEYOND`:
        only a tick can bring it, and a tick wakes the sleepers (:meth:`sleep_until`, and an
        agent's loop through :meth:`on_tick`). A tick that changes the rate wakes them too.
        """
        anchor = self._anchor
        now = anchor.at(time.monotonic_ns())
        if deadline <= now:
            return 0.0
        if anchor.rate and deadline <= anchor.until:
            return (deadline - now) * 1e-9 / anchor.rate
        return self.BEYOND

    def sleep_until(self, deadline: int, stop: threading.Event) -> bool:
        """Wait until time reaches ``deadline`` (checking ``stop`` every 50 ms at most)."""
        with self._ticked:
            while True:
                if stop.is_set():
                    return False
                wait = self.wall_seconds_until(deadline)
                if wait <= 0.0:
                    return True
                self._ticked.wait(min(wait, self.MAX_WAIT))


__all__ = ["Clock", "SimClock", "WallClock"]
