"""The in-memory transport: endpoints of one :class:`LocalHub`, for unit tests of agent logic.

Delivery is synchronous, in the publisher's thread, so a test sees every effect of a message
before its ``publish`` or ``send`` returns.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable

from agents.runtime.keys import key_matches

from ._base import Bus, Handle, Release


class LocalHub:
    """The shared medium of :class:`LocalBus` endpoints (one per test): synchronous delivery."""

    def __init__(self) -> None:
        self._subscribers: dict[int, tuple[str, Callable[[str, bytes], None]]] = {}
        self._tokens: dict[int, str] = {}
        self._watchers: dict[int, tuple[str, Callable[[str, bool], None]]] = {}
        self._ids = itertools.count()
        self._lock = threading.RLock()

    def put(self, key: str, payload: bytes) -> None:
        """Deliver to every matching subscriber, in the caller's thread."""
        with self._lock:
            targets = [cb for expr, cb in self._subscribers.values() if key_matches(expr, key)]
        for callback in targets:
            callback(key, payload)

    def matching(self, key: str) -> bool:
        """Whether a put on ``key`` would reach a subscriber."""
        with self._lock:
            return any(key_matches(expr, key) for expr, _ in self._subscribers.values())

    def subscribe(self, key_expr: str, callback: Callable[[str, bytes], None]) -> Handle:
        """Register a subscriber."""
        with self._lock:
            ident = next(self._ids)
            self._subscribers[ident] = (key_expr, callback)
        return Release(lambda: self._subscribers.pop(ident, None))

    def declare_token(self, key: str) -> Handle:
        """Register a liveliness token and tell the watchers."""
        with self._lock:
            ident = next(self._ids)
            self._tokens[ident] = key
            watchers = [cb for expr, cb in self._watchers.values() if key_matches(expr, key)]
        for callback in watchers:
            callback(key, True)

        def release() -> None:
            with self._lock:
                gone = self._tokens.pop(ident, None)
                watchers = [
                    cb for expr, cb in self._watchers.values() if gone and key_matches(expr, gone)
                ]
            for callback in watchers:
                callback(key, False)

        return Release(release)

    def watch(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """Register a liveliness watcher; it hears the current tokens first."""
        with self._lock:
            ident = next(self._ids)
            self._watchers[ident] = (key_expr, callback)
            current = [key for key in self._tokens.values() if key_matches(key_expr, key)]
        for key in current:
            callback(key, True)
        return Release(lambda: self._watchers.pop(ident, None))


class LocalBus(Bus):
    """In-memory bus for unit tests of agent logic: endpoints sharing one :class:`LocalHub`."""

    def __init__(
        self, hub: LocalHub, robot: str, name: str, now: Callable[[], int] = time.time_ns
    ) -> None:
        """Args: hub: the shared medium; robot, name, now: as :class:`Bus`."""
        super().__init__(robot, name, now)
        self.hub = hub

    def _put(self, key: str, payload: bytes) -> None:
        self.hub.put(key, payload)

    def _subscribe(self, key_expr: str, callback: Callable[[str, bytes], None]) -> Handle:
        return self.hub.subscribe(key_expr, callback)

    def _subscribe_latest(self, key_expr: str) -> tuple[Callable[[], bytes | None], Handle]:
        slot: list[bytes | None] = [None]

        def keep(_key: str, payload: bytes) -> None:
            slot[0] = payload

        def pull() -> bytes | None:
            value, slot[0] = slot[0], None
            return value

        return pull, self.hub.subscribe(key_expr, keep)

    def _matching(self, key: str) -> bool:
        return self.hub.matching(key)

    def _declare_token(self, key: str) -> Handle:
        return self.hub.declare_token(key)

    def _watch_tokens(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        return self.hub.watch(key_expr, callback)

    def _close_transport(self) -> None:
        pass
