"""The agent base: lifecycle, the paper's five modules wired together, periodic behaviours.

Hentout et al. (Fig. 5) give every agent five modules (:mod:`agents.runtime.modules`);
:class:`Agent` wires them, runs the timers and owns the lifecycle (py_trees style):
``__init__`` configures (no I/O), :meth:`Agent.setup` opens the bus and declares liveliness,
:meth:`Agent.run` loops (steps never block on the bus), :meth:`Agent.shutdown` releases
everything. A subclass says who may send it what (:attr:`Agent.accepts`, see
:mod:`~agents.runtime.permissions`) and registers its handlers and behaviours in
:meth:`Agent.on_setup`::

    class Greeter(Agent):
        kind = "greeter"
        accepts = {Hello: (AGENTS, OPERATORS)}

        def on_setup(self) -> None:
            self.decision.on(Hello, lambda envelope, hello: Hello(text=f"hi {envelope.sender}"))
"""

from __future__ import annotations

import heapq
import itertools
import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel, ConfigDict

from agents.errors import NotSetUpError

from .bus import Bus, in_handler
from .clock import Clock, SimClock, WallClock
from .contents import AgentState, ClockAck, Ping, Pong, Shutdown, Status, StatusRequest
from .directory import Directory
from .envelope import Content, Envelope, Performative
from .modules import (
    Action,
    CallItem,
    Communication,
    Decision,
    Item,
    Perception,
    StreamItem,
    Supervision,
)
from .permissions import OPERATORS, Permissions, Senders, merged

T = TypeVar("T")
log = logging.getLogger("mobman.agent")


@dataclass(order=True)
class Timer:
    """A periodic behaviour of an agent (:meth:`Agent.every`): due next at ``due`` [ns]."""

    due: int
    order: int
    period: int = field(compare=False)
    callback: Callable[[], None] = field(compare=False)
    wall: bool = field(compare=False, default=False)


class Agent:
    """Base of every agent; subclasses register handlers and behaviours in :meth:`on_setup`.

    Attributes:
        name: the agent's name (its inbox is ``mm/<robot>/<name>/inbox``).
        robot: the robot it belongs to.
        state: where it is in its lifecycle (:class:`AgentState`).
        config: its validated settings (the subclass's :class:`Agent.Settings`).
    """

    class Settings(BaseModel):
        """An agent's settings (the ``settings`` of its swarm-file entry); subclasses extend it."""

        model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    kind: ClassVar[str] = "agent"
    clock_owner: ClassVar[bool] = False  # the simulator advances its own clock
    deliver_inline: ClassVar[bool] = True  # a message finding the agent idle: handled at once
    heartbeat_hz: ClassVar[float] = 5.0  # and at once whenever state, activity or inputs change
    MAX_WAIT: ClassVar[float] = 0.25  # [s] of wall time the loop waits at most before it looks
    lockstep_followers: list[str]  # a clock owner in lock-step waits for these agents
    # who may send which content (a subclass's rows add to its bases'; permissions.py)
    accepts: ClassVar[dict[type[Content], Senders]] = {
        Ping: (OPERATORS,),
        StatusRequest: (OPERATORS,),
        Shutdown: ("launcher",),
    }

    def __init__(
        self,
        name: str,
        robot: str = "robot",
        settings: dict[str, Any] | None = None,
        clock: Clock | None = None,
    ) -> None:
        """Configure only: no I/O here."""
        self.name, self.robot = name, robot
        self.settings = dict(settings or {})
        self.config = self.Settings.model_validate(self.settings)  # ValidationError names the field
        self.clock = SimClock() if self.clock_owner else (clock or WallClock())
        self.state = AgentState.CONFIGURED
        self.activity = ""  # shown in the heartbeat: what the agent is doing
        self.communication = Communication(self)
        self.perception = Perception(self)
        self.decision = Decision(self)
        self.action = Action(self)
        self.supervision = Supervision(self)
        # two heaps: deadlines on the wall clock and on the agent's clock are not comparable
        self._timers: dict[bool, list[Timer]] = {True: [], False: []}
        self._order = itertools.count()
        self._stop = threading.Event()
        self._bus: Bus | None = None
        self._directory: Directory | None = None
        self._listen_while_serving = False  # its directory hears beats only while serving
        self._worker: ThreadPoolExecutor | None = None
        self.lockstep_followers = []
        self.permissions = Permissions(self.grants())  # run_agent resolves it for the swarm
        self.decision.on(Ping, lambda _envelope, ping: Pong(payload=ping.payload))
        self.decision.on(Shutdown, self._on_shutdown)
        self.decision.on(StatusRequest, lambda _envelope, _request: self.status())

    @classmethod
    def grants(cls) -> dict[str, Senders]:
        """Content kind name → who may send it: :attr:`accepts` of this kind and its bases."""
        return merged(
            {content.kind_name(): who for content, who in klass.__dict__["accepts"].items()}
            for klass in reversed(cls.__mro__)
            if "accepts" in klass.__dict__
        )

    @property
    def bus(self) -> Bus:
        """The bus (after :meth:`setup`)."""
        if self._bus is None:
            raise NotSetUpError(f"{self.name}: setup() has not been called: no bus yet")
        return self._bus

    # -- lifecycle ---------------------------------------------------------------------------

    def setup(self, bus: Bus) -> None:
        """Open the inbox, declare liveliness, start the heartbeat, then :meth:`on_setup`."""
        self._bus = bus
        if not self.clock_owner:  # a tick may bring a timer's time; the owner's loop is its own
            self.clock.on_tick(self._on_tick)
        self.communication.open(bus)
        bus.watch_tokens(self.action.joined)  # a newcomer hears the quiet readings soon
        self.on_setup()
        bus.declare_token()
        self.every(1.0 / self.heartbeat_hz, self.supervision.heartbeat, wall=True)
        self.state = AgentState.READY

    def on_setup(self) -> None:
        """Register handlers (``self.decision.on``) and behaviours (``self.every``)."""

    def on_deadline(self, request: Envelope) -> None:
        """Hook: ``request`` passed its deadline unanswered and was answered ``failure``.

        An agent whose request drives something (a move) stops it here.
        """

    def every(self, period: float, callback: Callable[[], None], wall: bool = False) -> Timer:
        """Run ``callback`` every ``period`` [s] on the agent's clock (``wall``: wall time).

        Returns the timer, whose period :meth:`set_period` changes.
        """
        period_ns = max(1, int(period * 1e9))
        now = time.monotonic_ns() if wall else self.clock.now()
        timer = Timer(now + period_ns, next(self._order), period_ns, callback, wall)
        heapq.heappush(self._timers[wall], timer)
        return timer

    def set_period(self, timer: Timer, period: float) -> None:
        """Run ``timer`` every ``period`` [s] from now on; a shorter one takes effect at once.

        For a behaviour with nothing to do at times: a loop that slows down while idle wakes
        its agent, and the machine, less often (each wake costs tens of microseconds here).
        """
        period_ns = max(1, int(period * 1e9))
        if period_ns == timer.period:
            return
        timer.period = period_ns
        now = time.monotonic_ns() if timer.wall else self.clock.now()
        if timer.due > now + period_ns:
            timer.due = now + period_ns
            heapq.heapify(self._timers[timer.wall])

    def lengthened_to_wall(self, period: float) -> float:
        """``period`` [s] of the agent's clock, made long enough to be ``period`` of wall time too.

        For the period of a loop with nothing to do: at ``--speed 5``, 0.2 s of robot time
        would wake the machine 25 times a wall second for nothing.
        """
        clock = self.clock
        return period * max(1.0, clock.rate) if isinstance(clock, SimClock) else period

    def background(
        self,
        work: Callable[[], T],
        on_done: Callable[[T], None],
        on_error: Callable[[BaseException], None] | None = None,
    ) -> Future[T]:
        """Run ``work()`` on the agent's worker thread; ``on_done(result)`` on the agent's thread.

        For computations that would hold the agent's loop too long (IK searches, base
        placement): the loop goes on handling messages and beating its heartbeat meanwhile.
        Work items run one at a time, in order. ``on_error(exc)`` gets an exception (default:
        counted and logged).
        """
        if self._worker is None:
            self._worker = ThreadPoolExecutor(1, thread_name_prefix=f"{self.name}-work")
        future = self._worker.submit(work)

        def done(f: Future[T]) -> None:
            error = f.exception()
            if error is None:
                self.communication.call(on_done, f.result())
            elif on_error is not None:
                self.communication.call(on_error, error)
            else:
                self.supervision.count("background_errors")
                log.error("%s: background work failed: %r", self.name, error)

        future.add_done_callback(done)
        return future

    def watch_peers(
        self,
        on_lost: Callable[[str, str], None],
        grace: float = 0.25,
        while_serving: bool = False,
    ) -> Directory:
        """Follow who is alive; ``on_lost(agent, reason)`` runs on the agent's thread.

        A peer whose token is gone (its process died) or that stopped is lost at once; one
        that only fell silent is lost ``grace`` [s] later than the directory's usual silence,
        so that a moment of load on a busy machine does not abort a mission.
        ``while_serving``: hear the heartbeats (and so see a frozen peer) only while a request
        is open here; an idle agent then sees deaths (tokens) alone, and receives no beats.
        """
        if self._directory is None:
            self._directory = Directory(self.bus, Directory.PATIENCE + grace).start(
                listening=not while_serving
            )
            self._listen_while_serving = while_serving
        self._directory.on_leave(
            lambda name, reason: self.communication.call(on_lost, name, reason)
        )
        return self._directory

    def stop(self) -> None:
        """Ask :meth:`run` to return (from any thread)."""
        if self.state is AgentState.RUNNING:
            self.state = AgentState.STOPPING
        self._stop.set()
        self.communication.wake()

    def run(self, stop: threading.Event | None = None) -> None:
        """Process messages and timers until :meth:`stop` (or ``stop`` is set)."""
        self.state = AgentState.RUNNING
        stop_flags = [self._stop] + ([stop] if stop is not None else [])
        lockstep = isinstance(self.clock, SimClock) and self.clock.lockstep and not self.clock_owner
        acked = -1
        while not any(flag.is_set() for flag in stop_flags):
            self.step(self._wait())
            if lockstep and self.clock.now() > acked:  # tell the simulator this tick is done
                acked = self.clock.now()
                self.action.publish("clock_ack", ClockAck(agent=self.name, time=acked))

    def step(self, timeout: float = 0.0) -> int:
        """Handle what is queued, then the due timers; returns the number of items handled.

        Waits at most ``timeout`` [s] for the first item.
        """
        handled = 0
        if timeout <= 0 and self.communication.queue.empty():
            if self._timers_due():
                with self.communication.turn, in_handler():
                    self._run_timers()
                    self.supervision.beat_on_change()
            return 0
        try:
            item = (
                self.communication.queue.get(timeout=timeout)
                if timeout > 0
                else self.communication.queue.get_nowait()
            )
            while True:
                if item is not None:
                    try:
                        with self.communication.turn, in_handler():
                            self.handle(item)
                    finally:
                        self.communication.handled()
                    handled += 1
                item = self.communication.queue.get_nowait()
        except queue.Empty:
            pass
        with self.communication.turn, in_handler():
            self._run_timers()
            self.supervision.beat_on_change()
        if self._listen_while_serving and self._directory is not None:
            serving = bool(self.supervision.open_requests)
            if serving != self._directory.listening:
                self._directory.listen(serving)
        return handled

    def shutdown(self) -> None:
        """Say goodbye (a last heartbeat, state stopped) and release the bus."""
        self.state = AgentState.STOPPED
        if self._directory is not None:
            self._directory.close()
        if self._worker is not None:
            self._worker.shutdown(wait=False, cancel_futures=True)
        if self._bus is not None:
            try:
                self.supervision.heartbeat()
            except Exception:  # noqa: BLE001 - the bus may already be gone
                pass
            self._bus.close()
        self.on_shutdown()

    def on_shutdown(self) -> None:
        """Release what :meth:`on_setup` acquired."""

    # -- internals ---------------------------------------------------------------------------

    def handle(self, item: Item) -> None:
        """Handle one item of the queue (the caller holds the turn)."""
        if isinstance(item, Envelope):
            self.supervision.count("handled")
            if item.performative is Performative.REQUEST:
                self.supervision.opened(item)
            self.decision.decide(item)
        elif isinstance(item, StreamItem):
            self._guard(item.callback, item.key, item.message)
        elif isinstance(item, CallItem):
            self._guard(item.callback, *item.args)

    def _guard(self, callback: Callable[..., Any], *args: Any) -> None:
        try:
            callback(*args)
        except Exception:  # noqa: BLE001
            self.supervision.count("handler_errors")
            log.exception("%s: callback failed", self.name)

    def _on_tick(self, now: int) -> None:
        """A tick came: wake the loop if it may let something come due (a transport thread).

        A loop waiting on the local clock wakes by itself; one waiting for time the last tick
        did not allow, or for time standing still (lock-step), needs the tick.
        """
        clock = self.clock
        try:  # the agent's thread may be changing the heap meanwhile: read, never rely
            due: int | None = self._timers[False][0].due
        except IndexError:
            due = None
        until = clock.until if isinstance(clock, SimClock) else now
        standing = not isinstance(clock, SimClock) or not clock.rate
        if standing or (due is not None and due <= until) or self.supervision.next_deadline():
            self.communication.wake()

    def _timers_due(self) -> bool:
        wall, clock = self._timers[True], self._timers[False]
        if wall and wall[0].due <= time.monotonic_ns():
            return True
        due = self.supervision.next_deadline()
        now = self.clock.now()
        return bool((clock and clock[0].due <= now) or (due is not None and due <= now))

    def _run_timers(self) -> None:
        """The due timers, then the deadlines that have passed (a request's, an ask's)."""
        deadline = self.supervision.next_deadline()
        if deadline is not None and deadline <= self.clock.now():
            self._guard(self.supervision.check_deadlines)
        for wall, timers in self._timers.items():
            now = time.monotonic_ns() if wall else self.clock.now()
            while timers and timers[0].due <= now:
                timer = heapq.heappop(timers)
                if not wall:
                    self.supervision.lateness.append(now - timer.due)
                timer.due = max(timer.due + timer.period, now)  # no burst after a stall
                heapq.heappush(timers, timer)
                self._guard(timer.callback)

    def _wait(self) -> float:
        """Wall seconds until the next timer or deadline is due (at most MAX_WAIT).

        A message, a tick that brings something due, or :meth:`stop` wakes it sooner.
        """
        wait = self.MAX_WAIT
        if self._timers[True]:
            wait = min(wait, max(0.0, (self._timers[True][0].due - time.monotonic_ns()) * 1e-9))
        due = [t[0].due for t in (self._timers[False],) if t]
        deadline = self.supervision.next_deadline()
        if deadline is not None:
            due.append(deadline)
        if due:
            wait = min(wait, self.clock.wall_seconds_until(min(due)))
        return wait

    def status(self) -> Status:
        """State and counters: the bus's and the supervision's."""
        counters = {
            **self.bus.counters.snapshot(),
            "late_p50_us": self.supervision.late_percentile(50),
            "late_p99_us": self.supervision.late_percentile(99),
            **self.supervision.counts,
        }
        return Status(agent=self.name, state=self.state, counters=counters)

    def _on_shutdown(self, _envelope: Envelope, _shutdown: Shutdown) -> Content | None:
        self.stop()
        return None


__all__ = ["Agent"]
