"""Replay a message log onto the bus with its recorded timing.

Every message goes back on its recorded key, as recorded (the clock included, so agents on the
simulation's clock follow the replayed time). ``rate`` scales time (0: as fast as possible,
still in order and lossless: publications block under congestion); ``start``/``end`` [s from
the log's first message] cut a window; ``keys``/``exclude`` (key expressions) filter;
``replace`` drops what those agents sent (their streams and their envelopes), so live agents of
those names can run against their recorded peers. Every message is counted in and out.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from agents.runtime import Bus, Key, key_matches

from .foxglove import TF_TOPIC
from .reader import LogMessage, LogReading, iter_log


@dataclass
class ReplayStats:
    """Counts of one replay: read from the log, published, skipped by the filters."""

    read: int = 0
    published: int = 0
    skipped: int = 0
    loops: int = 0
    truncated: str = ""
    per_key: dict[str, int] = field(default_factory=dict)


@dataclass
class Replayer:
    """Publishes a log's messages on a bus (see the module's docstring)."""

    bus: Bus
    path: Path
    rate: float = 1.0
    start: float | None = None  # [s] from the first message
    end: float | None = None
    keys: Sequence[str] = ()
    exclude: Sequence[str] = ()
    replace: Sequence[str] = ()
    loop: bool = False
    paused: threading.Event = field(default_factory=threading.Event)  # set: hold
    step: threading.Event = field(default_factory=threading.Event)  # set: one message, then hold

    def wanted(self, message: LogMessage) -> bool:
        """Passes the key filters and was not sent by a replaced agent."""
        key = message.key
        if key == TF_TOPIC or not key.startswith(self.bus.prefix + "/"):
            return False
        if self.keys and not any(key_matches(k, key) for k in self.keys):
            return False
        if any(key_matches(k, key) for k in self.exclude):
            return False
        if self.replace:
            if message.inbox:  # what a replaced agent sent is left out; its inbox it gets, live
                header = message.header()
                return header is None or header.sender not in self.replace
            parsed = Key.try_parse(key)
            if parsed is not None and parsed.agent in self.replace:
                return False  # a replaced agent's own stream
        return True

    def run(self, stop: threading.Event | None = None) -> ReplayStats:
        """Replay (once, or until ``stop`` with ``loop``); the counts."""
        stop = stop or threading.Event()
        stats = ReplayStats()
        while True:
            reading = LogReading()
            self._once(iter_log(self.path, reading), stats, stop)
            stats.truncated = reading.truncated
            stats.loops += 1
            if not self.loop or stop.is_set():
                return stats

    def _once(
        self, messages: Iterable[LogMessage], stats: ReplayStats, stop: threading.Event
    ) -> None:
        first: int | None = None
        wall0 = time.monotonic()
        for message in messages:
            stats.read += 1
            if first is None:
                first = message.log_time
            offset = (message.log_time - first) * 1e-9
            if (self.start is not None and offset < self.start) or (
                self.end is not None and offset > self.end
            ):
                stats.skipped += 1
                continue
            if not self.wanted(message):
                stats.skipped += 1
                continue
            while self.paused.is_set() and not self.step.is_set() and not stop.is_set():
                time.sleep(0.01)
                wall0 = time.monotonic() - (offset - (self.start or 0.0)) / max(self.rate, 1e-9)
            if self.step.is_set():
                self.step.clear()
            if self.rate > 0:
                due = wall0 + (offset - (self.start or 0.0)) / self.rate
                wait = due - time.monotonic()
                if wait > 0 and stop.wait(wait):
                    return
            if stop.is_set():
                return
            self.bus.publish_raw(message.key, message.data)
            stats.published += 1
            stats.per_key[message.key] = stats.per_key.get(message.key, 0) + 1


__all__ = ["ReplayStats", "Replayer"]
