"""The agent base: lifecycle, the paper's five modules, handlers, periodic behaviours.

Hentout et al. (Fig. 5) give every agent five modules; here each is a small object with one
job, and :class:`Agent` wires them:

- :class:`Communication` receives from the inbox (a transport thread) and queues envelopes for
  the agent's own thread; rejected input is answered and counted by the bus.
- :class:`Perception` keeps the agent's view of the streams it subscribes to.
- :class:`Decision` maps content kinds to handlers.
- :class:`Action` sends: tell, ask, reply, publish.
- :class:`Supervision` counts, tracks conversations (an open request past its ``reply_by``
  gets a ``failure``), expires the agent's own requests, beats the heartbeat.

Lifecycle (py_trees style): ``__init__`` configures (no I/O), :meth:`Agent.setup` opens the bus
and declares liveliness, :meth:`Agent.run` loops (steps never block on the bus),
:meth:`Agent.shutdown` releases everything.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel, ConfigDict

from .bus import Bus, Handle, in_handler
from .clock import Clock, SimClock, WallClock, percentile_us
from .directory import Directory
from .envelope import (
    ClockAck,
    Content,
    Envelope,
    Failure,
    Heartbeat,
    Performative,
    Ping,
    Pong,
    Shutdown,
    Status,
    StatusRequest,
)

M = TypeVar("M", bound=BaseModel)
Handler = Callable[[Envelope], Content | None]
log = logging.getLogger("mobman.agent")


class Communication:
    """Inbox to agent: one item at a time, in arrival order, never two at once.

    While the agent runs, a message that finds it idle (nothing queued or in hand, its turn
    free) is handled at once on the transport thread that brought it, which saves a hand-over
    between threads (40-80 us on these machines, a third of a request's round trip); otherwise
    it is queued for the agent's own thread. The turn lock serialises handlers and timers, so
    handlers need no locks of their own, but they must not block: a handler that needs an
    answer uses ``action.ask`` with callbacks (a blocking ``bus.ask`` from a handler raises).
    """

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self.queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.turn = threading.Lock()
        # items put and not yet handled: queued, or taken by the agent's thread and not yet
        # handled (an empty queue alone would let a message overtake the one in hand)
        self._unhandled = 0
        self._count = threading.Lock()

    def open(self, bus: Bus) -> None:
        """Start receiving on the agent's inbox."""
        bus.open_inbox(self.deliver)

    def deliver(self, item: Any) -> None:
        """Handle ``item`` now if the agent is idle, else queue it."""
        if self.agent.state == "running" and self.turn.acquire(blocking=False):
            try:
                idle = self._unhandled == 0
                if idle:
                    with in_handler():
                        self.agent._handle(item)  # noqa: SLF001 - the agent's own module
            finally:
                self.turn.release()
            if idle:
                return
        self.put(item)

    def put(self, item: Any) -> None:
        """Queue ``item`` for the agent's thread."""
        with self._count:
            self._unhandled += 1
        self.queue.put(item)

    def handled(self) -> None:
        """The agent's thread is done with an item it took from the queue."""
        with self._count:
            self._unhandled -= 1

    def wake(self) -> None:
        """Make the agent's loop look at its timers now."""
        self.queue.put(None)


class Perception:
    """The agent's view of the streams it follows."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self.values: dict[str, Any] = {}
        self._followed: list[str] = []
        self._heard: set[str] = set()

    def follow(
        self, key_expr: str, model: type[M], callback: Callable[[str, M], None] | None = None
    ) -> Handle:
        """Keep the last message of each key under ``key_expr``.

        The stream is an input the agent waits for (:meth:`waiting_for`) until it has handled a
        valid message from it. ``callback(key, message)``, if given, runs on the agent's thread.
        """
        self._followed.append(key_expr)

        def handle(key: str, message: M) -> None:  # on the agent's thread: heard once handled
            self._heard.add(key_expr)
            if callback is not None:
                callback(key, message)

        def deliver(key: str, message: M) -> None:
            self.agent.communication.put(("stream", key, message, handle))

        return self.agent.bus.subscribe(key_expr, model, deliver)

    def waiting_for(self) -> list[str]:
        """The followed key expressions with no message handled yet."""
        return [key for key in self._followed if key not in self._heard]


class Decision:
    """Which handler decides on which content kind."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self.handlers: dict[str, Handler] = {}

    def on(self, content: type[Content], handler: Handler) -> None:
        """Handle envelopes carrying ``content``; a returned content answers a request."""
        kind = content.model_fields["kind"].default
        self.handlers[kind] = handler

    def decide(self, envelope: Envelope) -> None:
        """Run the handler of ``envelope``'s kind; reply for requests; never raise."""
        agent = self.agent
        handler = self.handlers.get(envelope.content.kind)
        request = envelope.performative == Performative.REQUEST
        if handler is None:
            agent.supervision.count("unhandled")
            if request:
                agent.action.reply(
                    envelope,
                    Failure(
                        reason=f"{agent.name} does not handle {envelope.content.kind}",
                        error="refused",
                    ),
                    Performative.REFUSE,
                )
            return
        try:
            answer = handler(envelope)
        except Exception as exc:  # noqa: BLE001 - a handler error must not kill the agent
            agent.supervision.count("handler_errors")
            log.exception("%s: handler for %s failed", agent.name, envelope.content.kind)
            if request:
                agent.action.reply(
                    envelope,
                    Failure(reason=f"{type(exc).__name__}: {exc}"[:500]),
                    Performative.FAILURE,
                )
            return
        if answer is not None and request:
            agent.action.reply(envelope, answer)


class Action:
    """What the agent sends."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent

    def tell(self, receiver: str, content: Content, conversation_id: str | None = None) -> Envelope:
        """Inform ``receiver``."""
        return self.agent.bus.tell(receiver, content, conversation_id)

    def ask(
        self,
        receiver: str,
        content: Content,
        timeout: float,
        on_reply: Callable[[Envelope], None] | None = None,
        on_failure: Callable[[Exception], None] | None = None,
        conversation_id: str | None = None,
    ) -> Future[Envelope]:
        """Request without blocking; ``on_reply``/``on_failure`` run on the agent's thread.

        The deadline is ``timeout`` [s] on the agent's clock; past it the request fails with
        NoReply.
        """
        agent = self.agent
        future = agent.bus.ask_async(receiver, content, timeout, conversation_id)

        def done(f: Future[Envelope]) -> None:
            agent.communication.put(("done", f, on_reply, on_failure))

        future.add_done_callback(done)
        return future

    def reply(
        self, request: Envelope, content: Content, performative: Performative = Performative.INFORM
    ) -> Envelope:
        """Answer ``request`` (and close it for the conversation tracker)."""
        self.agent.supervision.answered(request.id)
        return self.agent.bus.reply(request, content, performative)

    def publish(self, stream: str, message: BaseModel) -> None:
        """Publish on ``mm/<robot>/<agent>/<stream>``."""
        self.agent.bus.publish(self.agent.bus.key(self.agent.name, stream), message)


@dataclass
class Supervision:
    """Counters, open conversations and the heartbeat."""

    agent: Agent
    counts: dict[str, int] = field(default_factory=dict)
    open_requests: dict[str, Envelope] = field(default_factory=dict)
    beat: int = 0
    lateness: deque[int] = field(default_factory=lambda: deque(maxlen=4096))  # [ns] of clock timers

    def late_percentile(self, q: float) -> int:
        """The q-th percentile [0, 100] of the periodic behaviours' lateness [us]."""
        return percentile_us(self.lateness, q)

    def count(self, name: str, by: int = 1) -> None:
        """Add to a counter."""
        self.counts[name] = self.counts.get(name, 0) + by

    def opened(self, request: Envelope) -> None:
        """Track a request until it is answered or its ``reply_by`` passes."""
        if request.reply_by is not None:
            self.open_requests[request.id] = request

    def answered(self, request_id: str) -> None:
        """The request was answered."""
        self.open_requests.pop(request_id, None)

    def check_deadlines(self) -> None:
        """Answer ``failure`` to requests left open past their deadline; expire own asks."""
        agent = self.agent
        now = agent.clock.now()
        for request in [
            r for r in self.open_requests.values() if r.reply_by is not None and r.reply_by <= now
        ]:
            self.count("deadline_failures")
            agent.action.reply(
                request,
                Failure(
                    reason=f"{agent.name} did not finish "
                    f"{request.content.kind} before its deadline",
                    error="deadline",
                ),
                Performative.FAILURE,
            )
        agent.bus.expire(now)

    def heartbeat(self) -> None:
        """Publish a :class:`Heartbeat` with the counters."""
        agent = self.agent
        counters = agent.bus.counters
        agent.action.publish(
            "status",
            Heartbeat(
                agent=agent.name,
                state=agent.state,
                beat=self.beat,
                activity=agent.activity,
                waiting_for=agent.perception.waiting_for(),
                received=counters.received,
                sent=counters.sent,
                rejected=counters.rejected,
            ),
        )
        self.beat += 1


@dataclass(order=True)
class _Timer:
    due: int
    order: int
    period: int = field(compare=False)
    callback: Callable[[], None] = field(compare=False)
    wall: bool = field(compare=False, default=False)


class Agent:
    """Base of every agent; subclasses register handlers and behaviours in :meth:`on_setup`.

    Attributes:
        name: the agent's name (its inbox is ``mm/<robot>/<name>/inbox``).
        robot: the robot it belongs to. state: configured, ready, running, stopping, stopped.
    """

    class Settings(BaseModel):
        """An agent's settings (the ``settings`` of its swarm-file entry); subclasses extend it."""

        model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    kind: ClassVar[str] = "agent"
    clock_owner: ClassVar[bool] = False  # the simulator advances its own clock
    heartbeat_hz: ClassVar[float] = 20.0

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
        self.state = "configured"
        self.activity = ""  # shown in the heartbeat: what the agent is doing
        self.communication = Communication(self)
        self.perception = Perception(self)
        self.decision = Decision(self)
        self.action = Action(self)
        self.supervision = Supervision(self)
        # two heaps: deadlines on the wall clock and on the agent's clock are not comparable
        self._timers: dict[bool, list[_Timer]] = {True: [], False: []}
        self._order = itertools.count()
        self._stop = threading.Event()
        self._bus: Bus | None = None
        self._directory: Directory | None = None
        self._worker: ThreadPoolExecutor | None = None
        self.decision.on(Ping, lambda envelope: Pong(payload=envelope.content.payload))  # type: ignore[attr-defined]
        self.decision.on(Shutdown, self._on_shutdown)
        self.decision.on(StatusRequest, lambda _envelope: self.status())

    @property
    def bus(self) -> Bus:
        """The bus (after :meth:`setup`)."""
        if self._bus is None:
            raise RuntimeError(f"{self.name}: setup() has not been called")
        return self._bus

    # -- lifecycle ---------------------------------------------------------------------------

    def setup(self, bus: Bus) -> None:
        """Open the inbox, declare liveliness, start the heartbeat, then :meth:`on_setup`."""
        self._bus = bus
        self.clock.on_tick(lambda _now: self.communication.wake())
        self.communication.open(bus)
        self.on_setup()
        bus.declare_token()
        self.every(1.0 / self.heartbeat_hz, self.supervision.heartbeat, wall=True)
        self.every(0.01, self.supervision.check_deadlines, wall=True)
        self.state = "ready"

    def on_setup(self) -> None:
        """Register handlers (``self.decision.on``) and behaviours (``self.every``)."""

    def every(self, period: float, callback: Callable[[], None], wall: bool = False) -> None:
        """Run ``callback`` every ``period`` [s] on the agent's clock (``wall``: wall time)."""
        period_ns = max(1, int(period * 1e9))
        now = time.monotonic_ns() if wall else self.clock.now()
        heapq.heappush(
            self._timers[wall],
            _Timer(now + period_ns, next(self._order), period_ns, callback, wall),
        )

    def background(
        self,
        work: Callable[[], Any],
        on_done: Callable[[Any], None],
        on_error: Callable[[Exception], None] | None = None,
    ) -> Future[Any]:
        """Run ``work()`` on the agent's worker thread; ``on_done(result)`` on the agent's thread.

        For computations that would hold the agent's loop too long (IK searches, base
        placement): the loop goes on handling messages and beating its heartbeat meanwhile.
        Work items run one at a time, in order. ``on_error(exc)`` gets an exception (default:
        counted and logged).
        """
        if self._worker is None:
            self._worker = ThreadPoolExecutor(1, thread_name_prefix=f"{self.name}-work")
        future = self._worker.submit(work)

        def done(f: Future[Any]) -> None:
            error = f.exception()
            if error is None:
                self.communication.put(("call", on_done, (f.result(),)))
            elif on_error is not None:
                self.communication.put(("call", on_error, (error,)))
            else:
                self.supervision.count("background_errors")
                log.error("%s: background work failed: %r", self.name, error)

        future.add_done_callback(done)
        return future

    def watch_peers(self, on_lost: Callable[[str, str], None], grace: float = 1.0) -> Directory:
        """Follow who is alive; ``on_lost(agent, reason)`` runs on the agent's thread.

        A peer whose token is gone (its process died) or that stopped is lost at once; one
        that only fell silent is lost ``grace`` [s] later than the directory's usual silence,
        so that a moment of load on a busy machine does not abort a mission.
        """
        if self._directory is None:
            period = 1.0 / self.heartbeat_hz
            missed = Directory.MISSED_BEATS + round(grace / period)
            self._directory = Directory(self.bus, period, missed).start()
        self._directory.on_leave(
            lambda name, reason: self.communication.put(("call", on_lost, (name, reason)))
        )
        return self._directory

    def stop(self) -> None:
        """Ask :meth:`run` to return (thread- and signal-safe)."""
        self._stop.set()
        self.communication.wake()

    def run(self, stop: threading.Event | None = None) -> None:
        """Process messages and timers until :meth:`stop` (or ``stop`` is set)."""
        self.state = "running"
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
                            self._handle(item)
                    finally:
                        self.communication.handled()
                    handled += 1
                item = self.communication.queue.get_nowait()
        except queue.Empty:
            pass
        with self.communication.turn, in_handler():
            self._run_timers()
        return handled

    def shutdown(self) -> None:
        """Say goodbye (a last heartbeat, state stopped) and release the bus."""
        self.state = "stopped"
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

    def _handle(self, item: Any) -> None:
        if isinstance(item, Envelope):
            self.supervision.count("handled")
            if item.performative == Performative.REQUEST:
                self.supervision.opened(item)
            self.decision.decide(item)
        elif item[0] == "stream":
            _, key, message, callback = item
            self.perception.values[key] = message
            if callback is not None:
                self._guard(callback, key, message)
        elif item[0] == "call":
            _, callback, args = item
            self._guard(callback, *args)
        elif item[0] == "done":
            _, future, on_reply, on_failure = item
            error = future.exception()
            if error is None and on_reply is not None:
                self._guard(on_reply, future.result())
            elif error is not None and on_failure is not None:
                self._guard(on_failure, error)

    def _guard(self, callback: Callable[..., Any], *args: Any) -> None:
        try:
            callback(*args)
        except Exception:  # noqa: BLE001
            self.supervision.count("handler_errors")
            log.exception("%s: callback failed", self.name)

    def _run_timers(self) -> None:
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
        wait = 0.05
        if self._timers[True]:
            wait = min(wait, max(0.0, (self._timers[True][0].due - time.monotonic_ns()) * 1e-9))
        if self._timers[False]:
            wait = min(wait, self.clock.wall_seconds_until(self._timers[False][0].due))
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

    def _on_shutdown(self, envelope: Envelope) -> Content | None:
        self.stop()
        return None


__all__ = ["Action", "Agent", "Communication", "Decision", "Perception", "Supervision"]
