"""Who is alive: liveliness tokens plus heartbeats, with join and leave events.

A process killed outright loses its token at once (the socket closes); a process that hangs
keeps its token (the Zenoh session lives in its own threads) but stops beating, and is
declared lost after ``patience`` seconds of silence. Runs on wall time: liveness is about
real processes, whatever the simulation clock does.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TypeVar

from .bus import Bus, Handle
from .contents import AgentState, Heartbeat


@dataclass
class Member:
    """What the directory knows of one agent."""

    name: str
    token: bool = False
    last_beat: float = 0.0  # time.monotonic() of the last heartbeat
    state: AgentState | None = None  # from its last heartbeat; None before the first
    alive: bool = False
    waiting_for: tuple[str, ...] = ()  # inputs its last heartbeat said it has not heard yet
    activity: str = ""  # what its last heartbeat said it is doing


Event = Callable[[str, str], None]  # (agent, reason)
_P = TypeVar("_P", set[str], dict[str, list[str]])  # what a wait still lacks; empty: done


class Directory:
    """Tracks the agents of one robot on a bus."""

    PATIENCE = 0.6  # [s] of silence: three beats missed at 5 Hz
    FIRST_BEAT = 2.0  # [s] from its token to its first beat, whatever the patience (its setup)

    def __init__(self, bus: Bus, patience: float = PATIENCE) -> None:
        """Watch a robot.

        Args:
            bus: where to watch.
            patience: seconds of silence after which an agent with a token is lost.
        """
        self.bus, self.patience = bus, patience
        self._members: dict[str, Member] = {}
        self._lock = threading.Lock()
        self._on_join: list[Event] = []
        self._on_leave: list[Event] = []
        self._on_activity: list[Event] = []
        self._changed = threading.Condition(self._lock)
        self._stop = threading.Event()
        self._rescan = threading.Event()  # a member's patience got shorter: look again
        self._watcher: threading.Thread | None = None
        self._beats: Handle | None = None  # the heartbeats' subscription, while listening

    def start(self, listening: bool = True) -> Directory:
        """Subscribe to tokens (and heartbeats, ``listening``) and start the silence check."""
        self.bus.watch_tokens(self._token)
        self.listen(listening)
        self._watcher = threading.Thread(target=self._watch, name="directory", daemon=True)
        self._watcher.start()
        return self

    @property
    def listening(self) -> bool:
        """Whether it hears the heartbeats (and so judges silence)."""
        return self._beats is not None

    def listen(self, on: bool) -> None:
        """Hear the heartbeats (on), or follow the tokens alone (off: nobody falls silent).

        For a watcher that needs a frozen peer only while it serves a request: idle, it
        receives no heartbeats at all, and still sees a death (a token that goes). Back on,
        every member's silence counts from now.
        """
        if on and self._beats is None:
            with self._lock:
                now = time.monotonic()
                for member in self._members.values():
                    member.last_beat = now
            self._beats = self.bus.subscribe(self.bus.key("*", "status"), Heartbeat, self._beat)
            self._rescan.set()
        elif not on and self._beats is not None:
            self.bus.release(self._beats)
            self._beats = None

    def on_join(self, callback: Event) -> None:
        """Call ``callback(agent, reason)`` when an agent becomes alive."""
        self._on_join.append(callback)

    def on_activity(self, callback: Event) -> None:
        """Call ``callback(agent, activity)`` when an agent's heartbeat says something new."""
        self._on_activity.append(callback)

    def on_leave(self, callback: Event) -> None:
        """Call ``callback(agent, reason)`` when an agent is lost (token gone or silent)."""
        self._on_leave.append(callback)

    def alive(self) -> set[str]:
        """Names of the agents alive now."""
        with self._lock:
            return {m.name for m in self._members.values() if m.alive}

    def member(self, name: str) -> Member | None:
        """The record of ``name``, if ever seen."""
        with self._lock:
            return self._members.get(name)

    def wait_for(
        self,
        names: Iterable[str],
        timeout: float,
        alive: bool = True,
        patient: bool = False,
        give_up: Callable[[], bool] | None = None,
    ) -> bool:
        """Block until all ``names`` are alive (or all gone, ``alive=False``); False on timeout.

        ``patient``: ``timeout`` [s] counts from the last progress (one more there), so that a
        slow machine is slow, not failed. ``give_up()``, asked at each change and every quarter
        of the patience, ends the wait at once (False) when true: a process known dead.
        """
        wanted = set(names)

        def pending() -> set[str]:
            current = {m.name for m in self._members.values() if m.alive}
            return wanted - current if alive else wanted & current

        return not self._wait(pending, timeout, patient, give_up)

    def wait_until_ready(
        self,
        names: Iterable[str],
        timeout: float,
        patient: bool = False,
        give_up: Callable[[], bool] | None = None,
    ) -> dict[str, list[str]]:
        """Block until all ``names`` are alive and have heard every input they follow.

        Returns what is still missing after ``timeout`` [s], ``{agent: [key, ...]}``: an agent
        not alive waits for ``["alive"]``, one alive by its token but not heard beating yet for
        ``["heartbeat"]``; empty when all are ready. ``patient``, ``give_up``: as
        :meth:`wait_for`.
        """
        wanted = sorted(set(names))
        return self._wait(
            lambda: {name: keys for name in wanted if (keys := self._missing(name))},
            timeout,
            patient,
            give_up,
        )

    def _wait(
        self,
        pending: Callable[[], _P],
        timeout: float,
        patient: bool = False,
        give_up: Callable[[], bool] | None = None,
    ) -> _P:
        """Wait until ``pending()`` (run under the lock at each change) is empty; its last value.

        Gives up after ``timeout`` [s]; ``patient``: after ``timeout`` without a change of what
        is pending; at once when ``give_up()`` is true.
        """
        deadline = time.monotonic() + timeout
        last: _P | None = None
        with self._changed:
            while True:
                left_over = pending()
                if patient and last is not None and left_over != last:
                    deadline = time.monotonic() + timeout  # progress: the wait starts again
                last = left_over
                left = deadline - time.monotonic()
                if not left_over or left <= 0 or (give_up is not None and give_up()):
                    return left_over
                self._changed.wait(min(left, self.patience / 4))

    def _missing(self, name: str) -> list[str]:
        """What ``name`` still lacks to be ready (hold the lock)."""
        member = self._members.get(name)
        if member is None or not member.alive:
            return ["alive"]
        if member.state is None:  # set by a heartbeat, cleared by a new token
            return ["heartbeat"]
        return list(member.waiting_for)

    def close(self) -> None:
        """Stop the silence check (the bus owns the subscriptions)."""
        self._stop.set()
        self._rescan.set()

    # -- inputs ------------------------------------------------------------------------------

    def _token(self, name: str, present: bool) -> None:
        with self._lock:
            member = self._members.setdefault(name, Member(name))
            member.token = present
            if present:
                member.last_beat = time.monotonic()  # grace until its first beat
                member.state = None
                member.waiting_for = ()
        self._update(name, "token gone" if not present else "token")

    def _beat(self, _key: str, beat: Heartbeat) -> None:
        with self._lock:
            member = self._members.setdefault(beat.agent, Member(beat.agent))
            member.last_beat = time.monotonic()
            if member.state is None:  # set up: from FIRST_BEAT to the usual patience
                self._rescan.set()
            member.state = beat.state
            news = bool(beat.activity) and beat.activity != member.activity
            member.activity = beat.activity
            waiting = tuple(beat.waiting_for)
            if waiting != member.waiting_for:
                member.waiting_for = waiting
                self._changed.notify_all()
        if news:
            for callback in self._on_activity:
                callback(beat.agent, beat.activity)
        self._update(beat.agent, "heartbeat")

    def _watch(self) -> None:
        """Declare the silent lost, waking when the first alive one may have fallen silent."""
        wait: float | None = self.patience / 4
        while True:
            self._rescan.wait(wait)
            self._rescan.clear()
            if self._stop.is_set():
                return
            with self._lock:
                names = [m.name for m in self._members.values() if m.alive]
            for name in names:
                self._update(name, "silent")
            with self._lock:  # a member that joins later falls silent later: no need to wake
                ends = [m.last_beat + self._patience(m) for m in self._members.values() if m.alive]
            if not self.listening:
                wait = None  # nobody falls silent: until it listens again (or closes)
            elif ends:
                wait = max(0.005, min(ends) - time.monotonic() + 0.001)
            else:
                wait = self.patience / 4

    def _patience(self, member: Member) -> float:
        """[s] of silence after which ``member`` is lost (longer while it sets up)."""
        return self.patience if member.state is not None else max(self.patience, self.FIRST_BEAT)

    def _update(self, name: str, cause: str) -> None:
        now = time.monotonic()
        with self._lock:
            member = self._members[name]
            silent = self.listening and now - member.last_beat > self._patience(member)
            alive = member.token and not silent and member.state is not AgentState.STOPPED
            changed = alive != member.alive
            member.alive = alive
            if changed:
                self._changed.notify_all()
        if not changed:
            return
        if alive:
            for callback in self._on_join:
                callback(name, cause)
            return
        if not member.token:
            reason = "token gone"
        elif silent:
            reason = f"silent for {now - member.last_beat:.2f} s"
        else:
            reason = f"state {member.state}"
        for callback in self._on_leave:
            callback(name, reason)


__all__ = ["Directory", "Member"]
