"""One transport subscription on every key of a robot, serving an endpoint's narrower ones.

The launcher records every key (``mm/<robot>/**``) and follows some of the same keys too (the
ground truth, the heartbeats, the clock, the inboxes): each of those samples reached it once
per subscription, each time a Zenoh delivery, a Python thread's wake and the GIL. While a
subscription on every key is open, a :class:`~agents.runtime.bus.Bus` serves its later,
narrower subscriptions from that one's samples (:class:`FanOut`): one delivery, the callbacks
one after the other on its thread, in the order they subscribed. Each still validates what it
gets as its own subscription would.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

from agents.runtime.keys import key_matches

if TYPE_CHECKING:
    from ._base import Handle

Callback = Callable[[str, bytes], None]
CACHED_KEYS = 4096  # concrete keys whose callbacks are remembered (a robot has a few dozen)


class _Route:
    """One subscription served by a fan-out: its handle too (closing it ends the route)."""

    __slots__ = ("_fan_out", "callback", "key_expr")

    def __init__(self, fan_out: FanOut, key_expr: str, callback: Callback) -> None:
        self._fan_out, self.key_expr, self.callback = fan_out, key_expr, callback

    def close(self) -> None:
        """No more samples for this route."""
        self._fan_out._remove(self)  # noqa: SLF001 - the route is the fan-out's own


class FanOut:
    """The routes of one transport subscription, matched to each sample's key.

    ``transport`` is that subscription; ``on_empty`` is called once the last route is gone
    (the bus then undeclares it).
    """

    def __init__(self, on_empty: Callable[[FanOut], None]) -> None:
        self.transport: Handle | None = None
        self._on_empty = on_empty
        self._routes: list[_Route] = []
        self._by_key: dict[str, tuple[Callback, ...]] = {}
        self._lock = threading.Lock()

    @property
    def empty(self) -> bool:
        """Whether no route is left."""
        with self._lock:
            return not self._routes

    def add(self, key_expr: str, callback: Callback) -> Handle:
        """Serve ``callback(key, payload)`` the samples on ``key_expr``, until closed."""
        route = _Route(self, key_expr, callback)
        with self._lock:
            self._routes.append(route)
            self._by_key.clear()
        return route

    def _remove(self, route: _Route) -> None:
        with self._lock:
            if route not in self._routes:
                return
            self._routes.remove(route)
            self._by_key.clear()
            empty = not self._routes
        if empty:
            self._on_empty(self)

    def deliver(self, key: str, payload: bytes) -> None:
        """The transport's callback: every route whose expression matches ``key``."""
        callbacks = self._by_key.get(key)
        if callbacks is None:
            with self._lock:
                callbacks = tuple(r.callback for r in self._routes if key_matches(r.key_expr, key))
                if len(self._by_key) < CACHED_KEYS:
                    self._by_key[key] = callbacks
        for callback in callbacks:
            callback(key, payload)


__all__ = ["FanOut"]
