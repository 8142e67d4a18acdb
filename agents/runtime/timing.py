"""Timing: a loop that keeps its rate on its own thread, and percentiles of lateness."""

from __future__ import annotations

import logging
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable

from .clock import Clock

log = logging.getLogger("mobman.timing")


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


def cpu_seconds(pid: int | None = None) -> float | None:
    """CPU time [s] (user and system, all threads) used so far by process ``pid``.

    This process when ``pid`` is None; from ``/proc`` for another one (Linux), None where it
    cannot be read (gone, or no ``/proc``).
    """
    if pid is None or pid == os.getpid():
        return time.process_time()
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime


def percentile_us(samples: Iterable[int], q: float) -> int:
    """The q-th percentile [0, 100] of durations in ns, in us (0 without samples)."""
    ordered = sorted(samples)
    if not ordered:
        return 0
    return int(ordered[min(len(ordered) - 1, int(q / 100 * len(ordered)))] / 1000)


__all__ = ["RateLoop", "cpu_seconds", "percentile_us"]
