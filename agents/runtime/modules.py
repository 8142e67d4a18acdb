"""The five modules of an agent (Hentout et al., Fig. 5), each a small object with one job.

- :class:`Communication` receives from the inbox (a transport thread) and queues envelopes for
  the agent's own thread; rejected input is answered and counted by the bus.
- :class:`Perception` keeps the agent's view of the streams it follows.
- :class:`Decision` maps content kinds to typed handlers.
- :class:`Action` sends: tell, ask (replies typed, or a failure), reply, publish.
- :class:`Supervision` counts, tracks conversations (an open request past its ``reply_by``
  gets a ``failure``), expires the agent's own requests, beats the heartbeat.

What the agent's thread takes from its queue is an :data:`Item`: an envelope, a stream message
(:class:`StreamItem`) or a call to make on the agent's thread (:class:`CallItem`).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar

from pydantic import BaseModel

from agents.errors import AgentError, InvalidValueError, NoReply, ReplyError

from .bus import Bus, Handle, Latest, in_handler
from .contents import AgentState, Failure, Heartbeat
from .envelope import Content, Envelope, Performative
from .timing import percentile_us

if TYPE_CHECKING:
    from .agent import Agent

M = TypeVar("M", bound=BaseModel)
C = TypeVar("C", bound=Content)
R = TypeVar("R", bound=Content)
Handler = Callable[[Envelope, Any], Content | None]  # (request, its typed content) -> answer
log = logging.getLogger("mobman.agent")
# [s] of wall time after an agent's token comes during which a repeated reading counts only by
# its stamps: the newcomer has subscribed (its token follows its setup) but heard nothing yet
JOIN_WINDOW = 1.0


class StreamItem(NamedTuple):
    """A message from a followed stream, for the agent's thread."""

    key: str
    message: BaseModel
    callback: Callable[[str, Any], None]


class CallItem(NamedTuple):
    """A call to make on the agent's thread (a reply's callback, background work done)."""

    callback: Callable[..., None]
    args: tuple[Any, ...]


Item = Envelope | StreamItem | CallItem


def expect_reply(reply: Envelope, expect: type[C]) -> C:
    """The reply's content if it grants the request with an ``expect``; else ReplyError.

    A ``failure`` or ``refuse``, or a content of another kind, is a ReplyError whose reason is
    the answer's own explanation (its ``reason``) or, if it gives none, what came instead.
    """
    content = reply.content
    if not reply.refused and isinstance(content, expect):
        return content
    reason = content.explanation()
    if reason == content.kind:
        reason = (
            f"answered {content.kind} ({reply.performative}) where {expect.kind_name()} was due"
        )
    code = content.error if isinstance(content, Failure) else ""
    raise ReplyError(reply.sender, reason, content.kind, code)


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
        self.queue: queue.SimpleQueue[Item | None] = queue.SimpleQueue()  # None: look at timers
        self.turn = threading.Lock()
        # items put and not yet handled: queued, or taken by the agent's thread and not yet
        # handled (an empty queue alone would let a message overtake the one in hand)
        self._unhandled = 0
        self._count = threading.Lock()

    def open(self, bus: Bus) -> None:
        """Start receiving on the agent's inbox."""
        bus.open_inbox(self.deliver)

    def deliver(self, item: Item) -> None:
        """Handle ``item`` now if the agent is idle, else queue it."""
        agent = self.agent
        inline = agent.deliver_inline and agent.state is AgentState.RUNNING
        if inline and self.turn.acquire(blocking=False):
            try:
                idle = self._unhandled == 0
                if idle:
                    with in_handler():
                        agent.handle(item)
            finally:
                self.turn.release()
            if idle:
                return
        self.put(item)

    def put(self, item: Item) -> None:
        """Queue ``item`` for the agent's thread."""
        with self._count:
            self._unhandled += 1
        self.queue.put(item)

    def call(self, callback: Callable[..., None], *args: Any) -> None:
        """Have the agent's thread call ``callback(*args)``."""
        self.put(CallItem(callback, args))

    def handled(self) -> None:
        """The agent's thread is done with an item it took from the queue."""
        with self._count:
            self._unhandled -= 1

    def wake(self) -> None:
        """Make the agent's loop look at its timers now."""
        self.queue.put(None)


class Perception:
    """The agent's view of the streams it follows: the last message of each key."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self.values: dict[str, BaseModel] = {}
        self._followed: list[str] = []
        self._heard: set[str] = set()
        self._latest: dict[str, Latest[Any]] = {}

    def follow(
        self, key_expr: str, model: type[M], callback: Callable[[str, M], None] | None = None
    ) -> Handle:
        """Keep the last message of each key under ``key_expr``.

        The stream is an input the agent waits for (:meth:`waiting_for`) until it has handled a
        valid message from it. ``callback(key, message)``, if given, runs on the agent's thread.
        """
        self._followed.append(key_expr)

        def handle(key: str, message: M) -> None:  # on the agent's thread: heard once handled
            self.values[key] = message
            self._heard.add(key_expr)
            if callback is not None:
                callback(key, message)

        def deliver(key: str, message: M) -> None:
            self.agent.communication.put(StreamItem(key, message, handle))

        return self.agent.bus.subscribe(key_expr, model, deliver)

    def latest(self, key: str, model: type[M]) -> Latest[M]:
        """The newest valid message on ``key``, taken when asked for (``.get()``).

        For an input only read when deciding (the base's pose when a mission comes): nothing
        runs per message on the agent's thread, and the transport keeps one message. It is an
        input the agent waits for until a valid message has been taken.
        """
        latest = self.agent.bus.latest(key, model)
        self._followed.append(key)
        self._latest[key] = latest
        return latest

    def waiting_for(self) -> list[str]:
        """The followed key expressions with no message handled (or taken) yet."""
        waiting = []
        for key in self._followed:
            if key in self._heard:
                continue
            latest = self._latest.get(key)
            if latest is not None and latest.get() is not None:
                self._heard.add(key)
                continue
            waiting.append(key)
        return waiting


class Decision:
    """Which handler decides on which content kind."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self.handlers: dict[str, Handler] = {}
        self._refused: set[tuple[str, str]] = set()  # (sender, kind) pairs refused and logged

    def on(self, content: type[C], handler: Callable[[Envelope, C], Content | None]) -> None:
        """Handle envelopes carrying ``content``: ``handler(envelope, content)``.

        A content the handler returns answers a request (``inform``); one that answers later,
        or otherwise, returns None and replies through :class:`Action`. The agent's kind must
        say who may send it (:attr:`Agent.accepts`): a handler nobody may reach is an error.
        """
        kind = content.kind_name()
        if kind not in self.agent.permissions.grants:
            raise InvalidValueError(
                f"{type(self.agent).__name__} handles {kind} but grants it to no sender: "
                f"add {kind}: (senders, ...) to its accepts (agents.runtime.permissions)"
            )
        self.handlers[kind] = handler

    def decide(self, envelope: Envelope) -> None:
        """Run the handler of ``envelope``'s kind; reply for requests; never raise."""
        agent = self.agent
        handler = self.handlers.get(envelope.content.kind)
        request = envelope.performative is Performative.REQUEST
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
        if not agent.permissions.permits(envelope.sender, envelope.content.kind):
            self._not_permitted(envelope)
            return
        try:
            answer = handler(envelope, envelope.content)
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

    def _not_permitted(self, envelope: Envelope) -> None:
        """Refuse what the sender's role does not allow: counted, answered, never acted on."""
        agent, kind = self.agent, envelope.content.kind
        agent.supervision.count("not_permitted")
        pair = (envelope.sender, kind)
        if pair not in self._refused and len(self._refused) < 256:  # a flood is no log flood
            self._refused.add(pair)
            log.warning("%s: %s may not send %s here; refused", agent.name, envelope.sender, kind)
        if envelope.performative in (Performative.FAILURE, Performative.REFUSE):
            return
        agent.action.reply(
            envelope,
            Failure(
                reason=f"{envelope.sender} may not send {kind} to {agent.name}",
                error="not_permitted",
            ),
            Performative.FAILURE,
        )


class Action:
    """What the agent sends."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self._keys: dict[str, str] = {}  # stream -> its key
        self._sent: dict[str, tuple[BaseModel, int]] = {}  # stream -> (last sent, wall ns)
        self._joined = time.monotonic_ns()  # [ns] when an agent of the robot last came

    def tell(self, receiver: str, content: Content, conversation_id: str | None = None) -> Envelope:
        """Inform ``receiver``."""
        return self.agent.bus.tell(receiver, content, conversation_id)

    def ask(
        self,
        receiver: str,
        content: Content,
        expect: type[R],
        timeout: float,
        on_reply: Callable[[R], None] | None = None,
        on_failure: Callable[[AgentError], None] | None = None,
        conversation_id: str | None = None,
    ) -> Future[Envelope]:
        """Request without blocking; ``on_reply`` or ``on_failure`` runs on the agent's thread.

        ``on_reply(content)`` gets the answer when it is an ``expect``; anything else ends in
        ``on_failure(error)``: a :class:`~agents.errors.ReplyError` for a ``failure``, a
        ``refuse`` or another kind (its message is the answer's reason), a
        :class:`~agents.errors.NoReply` once ``timeout`` [s] on the agent's clock has passed.
        """
        agent = self.agent
        future = agent.bus.ask_async(receiver, content, timeout, conversation_id)

        def settle(done: Future[Envelope]) -> None:
            try:
                answer = expect_reply(done.result(), expect)
            except (ReplyError, NoReply) as error:
                if on_failure is not None:
                    on_failure(error)
                return
            if on_reply is not None:
                on_reply(answer)

        future.add_done_callback(lambda done: agent.communication.call(settle, done))
        return future

    def reply(
        self, request: Envelope, content: Content, performative: Performative = Performative.INFORM
    ) -> Envelope:
        """Answer ``request`` (and close it for the conversation tracker)."""
        self.agent.supervision.answered(request.id)
        return self.agent.bus.reply(request, content, performative)

    def fail(self, request: Envelope, reason: str, error: str = "error") -> Envelope:
        """Answer ``request`` with a ``failure`` saying why (``error``: a short class of it)."""
        return self.reply(request, Failure(reason=reason, error=error), Performative.FAILURE)

    def joined(self, _agent: str, present: bool) -> None:
        """An agent's token came (or went): readers may be subscribing (:meth:`joining`)."""
        if present:
            self._joined = time.monotonic_ns()

    def joining(self) -> bool:
        """Whether an agent of the robot came less than :data:`JOIN_WINDOW` of wall time ago."""
        return time.monotonic_ns() - self._joined < JOIN_WINDOW * 1e9

    def publish(self, stream: str, message: BaseModel) -> None:
        """Publish on ``mm/<robot>/<agent>/<stream>``."""
        key = self._keys.get(stream)
        if key is None:
            key = self._keys[stream] = self.agent.bus.key(self.agent.name, stream)
        self.agent.bus.publish(key, message)
        self._sent[stream] = (message, time.monotonic_ns())

    def publish_changed(self, stream: str, message: BaseModel, keepalive: float = 1.0) -> bool:
        """Publish ``message`` unless it repeats the last one sent on ``stream``; True if sent.

        A repeat (every field the same but ``stamp`` [ns], which the message must have) goes
        out again only once the last one sent is ``keepalive`` [s] old, both by the stamps and
        on the wall clock: a robot at rest in a still world does not say the same thing 100
        times a second, nor 5 times a wall second at ``--speed 5``, and a reader that joins
        late, or looks at the stamps, still hears it. Every message sent is a whole reading.
        While agents join (:meth:`joining`) only the stamps count: their readers hear soon.
        """
        last = self._sent.get(stream)
        if last is not None and repeats(message, last[0]):
            period = int(keepalive * 1e9)
            age = getattr(message, "stamp") - getattr(last[0], "stamp")  # noqa: B009
            if age < period or (time.monotonic_ns() - last[1] < period and not self.joining()):
                return False
        self.publish(stream, message)
        return True


def repeats(message: BaseModel, last: BaseModel) -> bool:
    """Whether ``message`` says what ``last`` said: every field the same but ``stamp``."""
    return type(message) is type(last) and all(
        getattr(message, name) == getattr(last, name)
        for name in type(message).model_fields
        if name != "stamp"
    )


@dataclass
class Supervision:
    """Counters, open conversations and the heartbeat."""

    agent: Agent
    counts: dict[str, int] = field(default_factory=dict)
    open_requests: dict[str, Envelope] = field(default_factory=dict)
    beat: int = 0
    lateness: deque[int] = field(default_factory=lambda: deque(maxlen=4096))  # [ns] of clock timers
    _said: tuple[AgentState, str, tuple[str, ...]] | None = None  # what the last beat said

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

    def next_deadline(self) -> int | None:
        """The earliest deadline [ns] on the agent's clock: of an open request or its own ask."""
        bus = self.agent.bus
        if not self.open_requests and not bus.pending:
            return None  # the common case, without a lock
        deadlines = [r.reply_by for r in self.open_requests.values() if r.reply_by is not None]
        own = bus.next_deadline()
        if own is not None:
            deadlines.append(own)
        return min(deadlines, default=None)

    def check_deadlines(self) -> None:
        """Answer ``failure`` to requests left open past their deadline; expire own asks."""
        agent = self.agent
        now = agent.clock.now()
        for request in [
            r for r in self.open_requests.values() if r.reply_by is not None and r.reply_by <= now
        ]:
            self.count("deadline_failures")
            agent.action.fail(
                request,
                f"{agent.name} did not finish {request.content.kind} before its deadline",
                "deadline",
            )
            agent.on_deadline(request)
        agent.bus.expire(now)

    def heartbeat(self) -> None:
        """Publish a :class:`Heartbeat` with the counters."""
        agent = self.agent
        counters = agent.bus.counters
        waiting = agent.perception.waiting_for()
        self._said = (agent.state, agent.activity, tuple(waiting))
        agent.action.publish(
            "status",
            Heartbeat(
                agent=agent.name,
                state=agent.state,
                beat=self.beat,
                activity=agent.activity,
                waiting_for=waiting,
                received=counters.received,
                sent=counters.sent,
                rejected=counters.rejected,
            ),
        )
        self.beat += 1

    def beat_on_change(self) -> None:
        """Beat now if state, activity or the inputs waited for changed since the last beat.

        The periodic beat is slow (liveness); news is not kept waiting for it.
        """
        agent = self.agent
        said = self._said
        if said is None or said[0] is not agent.state or said[1] != agent.activity:
            self.heartbeat()
        elif said[2] and tuple(agent.perception.waiting_for()) != said[2]:
            self.heartbeat()


__all__ = [
    "Action",
    "CallItem",
    "Communication",
    "Decision",
    "Item",
    "Perception",
    "StreamItem",
    "Supervision",
    "expect_reply",
]
