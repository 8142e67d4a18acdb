"""The bus without its transport: typed streams, inbox conversations, replies, bad input.

:class:`Bus` holds everything but the transport: typed publish/subscribe of pydantic models,
``tell``/``ask``/``reply`` over inboxes with envelopes, replies matched to pending requests,
latest-value subscriptions, the wildcard guard, and the rejection path for bad input. A
transport (:class:`~agents.runtime.bus.LocalBus`, :class:`~agents.runtime.bus.ZenohBus`)
gives six primitives.
"""

from __future__ import annotations

import itertools
import queue
import threading
import time
import uuid
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from concurrent.futures import Future
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Generic, NamedTuple, Protocol, TypeVar

from pydantic import BaseModel, ValidationError

from agents.errors import (
    BlockingCallError,
    BusClosedError,
    InvalidValueError,
    KeyGuardError,
    NoReply,
)
from agents.runtime.contents import Failure
from agents.runtime.envelope import Content, Envelope, EnvelopeHeader, Performative, describe_error
from agents.runtime.keys import ANY, Key, check_name

from ._fanout import FanOut

M = TypeVar("M", bound=BaseModel)
_FORBIDDEN = set("*$?#")
_context = threading.local()


@contextmanager
def in_handler() -> Iterator[None]:
    """Mark this thread as running an agent's handler: blocking asks are refused in it."""
    previous = getattr(_context, "handler", False)
    _context.handler = True
    try:
        yield
    finally:
        _context.handler = previous


class Handle(Protocol):
    """Something declared on the bus that can be released."""

    def close(self) -> None:
        """Undeclare it."""


def check_key(key: str) -> str:
    """``key`` if it is a concrete key one may publish on, else KeyGuardError."""
    if not key or _FORBIDDEN & set(key) or "//" in key or key.startswith("/") or key.endswith("/"):
        raise KeyGuardError(f"refusing to publish on {key!r}: not a concrete key (no wildcards)")
    return key


COUNTER_NAMES = ("received", "sent", "published", "rejected", "stream_rejected", "callback_errors")


@dataclass
class Counters:
    """Message counters of one bus endpoint."""

    received: int = 0  # valid envelopes into the inbox
    sent: int = 0  # envelopes sent
    published: int = 0  # stream messages published
    rejected: int = 0  # undecodable, invalid or misaddressed messages
    stream_rejected: int = 0  # stream payloads that did not validate
    callback_errors: int = 0  # exceptions raised by subscriber callbacks (caught)
    last_rejection: str = ""
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def bump(self, name: str, by: int = 1) -> None:
        """Thread-safe increment."""
        with self.lock:
            setattr(self, name, getattr(self, name) + by)

    def snapshot(self) -> dict[str, int]:
        """The counts, consistent with each other."""
        with self.lock:
            return {name: int(getattr(self, name)) for name in COUNTER_NAMES}


class _Waiter(Protocol):
    """Where a reply goes: a Future (ask_async) or a _Slot (ask)."""

    def set_result(self, result: Envelope) -> None: ...

    def set_exception(self, exception: BaseException) -> None: ...


class _Pending(NamedTuple):
    """A request sent and not yet answered."""

    waiter: _Waiter
    deadline: int  # [ns] on the bus's clock
    receiver: str
    kind: str

    def expired(self) -> NoReply:
        """The error of a request whose deadline has passed."""
        return NoReply(f"{self.receiver} did not answer {self.kind} before its deadline")


class _Slot:
    """A one-reply mailbox for a blocking ask: a C-level queue wakes faster than a Future."""

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[Envelope | BaseException] = queue.SimpleQueue()

    def set_result(self, result: Envelope) -> None:
        self._queue.put(result)

    def set_exception(self, exception: BaseException) -> None:
        self._queue.put(exception)

    def wait(self, timeout: float) -> Envelope:
        """The reply; raises what :meth:`set_exception` was given, or queue.Empty."""
        value = self._queue.get(timeout=timeout)
        if isinstance(value, BaseException):
            raise value
        return value


class Latest(Generic[M]):
    """The newest value on a key: a slow consumer never acts on a stale command."""

    def __init__(
        self, pull: Callable[[], bytes | None], model: type[M], counters: Counters, handle: Handle
    ) -> None:
        self._pull, self._model, self._counters, self._handle = pull, model, counters, handle
        self._value: M | None = None

    def get(self) -> M | None:
        """The newest valid value received so far (None before the first)."""
        payload = self._pull()
        if payload is not None:
            try:
                self._value = self._model.model_validate_json(payload)
            except ValidationError:
                self._counters.bump("stream_rejected")
        return self._value

    def close(self) -> None:
        """Undeclare the subscription."""
        self._handle.close()


class Bus(ABC):
    """Typed messaging for one endpoint (an agent, or a tool) of one robot."""

    def __init__(self, robot: str, name: str, now: Callable[[], int] = time.time_ns) -> None:
        """Args: robot, name: [a-z][a-z0-9_]* names; now: the clock stamping envelopes [ns]."""
        self.robot = check_name(robot, "robot name")
        self.name = check_name(name)
        self.now = now
        self.prefix = f"mm/{robot}"
        self.inbox_key = str(Key.inbox(robot, name))  # from every sender: mm/<robot>/<name>/inbox/*
        self.clock_key = str(Key.clock(robot))
        self.counters = Counters()
        self._seq = itertools.count()
        self._lamport = 0  # the logical clock: past every envelope sent or received
        self._id_prefix = f"{name}-{uuid.uuid4().hex[:12]}-"  # ids: unique per bus, then a count
        self._ids = itertools.count()
        self._checked_keys: set[str] = set()
        self._inboxes: dict[str, str] = {}  # receiver -> its inbox key
        self._pending: dict[str, _Pending] = {}
        self._lock = threading.Lock()
        self._handles: list[Handle] = []
        self._inbox: Handle | None = None
        self._on_message: Callable[[Envelope], None] | None = None
        self._fan_out: FanOut | None = None  # while a subscription on every key is open
        self._fan_out_lock = threading.Lock()
        self._closed = False

    # -- transport primitives -------------------------------------------------------------

    @abstractmethod
    def _put(self, key: str, payload: bytes) -> None:
        """Send bytes on a concrete key, reliably (blocking under congestion)."""

    @abstractmethod
    def _subscribe(self, key_expr: str, callback: Callable[[str, bytes], None]) -> Handle:
        """Call ``callback(key, payload)`` for every sample on ``key_expr``."""

    @abstractmethod
    def _subscribe_latest(self, key_expr: str) -> tuple[Callable[[], bytes | None], Handle]:
        """A one-slot ring: the returned pull gives the newest payload not yet pulled."""

    @abstractmethod
    def _declare_token(self, key: str) -> Handle:
        """A liveliness token at ``key``, alive until closed or the process dies."""

    @abstractmethod
    def _watch_tokens(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """``callback(key, alive)`` for tokens on ``key_expr``, the current ones first."""

    @abstractmethod
    def _matching(self, key: str) -> bool:
        """Whether any subscriber (this endpoint's own included) would receive a put on ``key``."""

    @abstractmethod
    def _close_transport(self) -> None:
        """Release the transport."""

    # -- keys ------------------------------------------------------------------------------

    def key(self, agent: str, stream: str) -> str:
        """The key of ``agent``'s ``stream`` on this robot (agent ``*``: of every agent)."""
        return str(Key.of_stream(self.robot, agent, stream))

    def inbox_of(self, agent: str) -> str:
        """The key expression of ``agent``'s inbox, from every sender (``*``: every inbox)."""
        return str(Key.inbox(self.robot, agent))

    @property
    def all_keys(self) -> str:
        """``mm/<robot>/**``: every key of this robot."""
        return Key.everything(self.robot)

    # -- streams ---------------------------------------------------------------------------

    def _check_publishable(self, key: str) -> None:
        if key not in self._checked_keys:
            if not check_key(key).startswith(self.prefix + "/"):
                raise KeyGuardError(f"refusing to publish on {key!r}: outside {self.prefix}/")
            if len(self._checked_keys) < 4096:
                self._checked_keys.add(key)

    def publish(self, key: str, message: BaseModel) -> None:
        """Publish a model as JSON on a concrete key of this robot."""
        self._check_open()
        self._check_publishable(key)
        self._put(key, message.__pydantic_serializer__.to_json(message))
        with self.counters.lock:
            self.counters.published += 1

    def has_subscribers(self, key: str) -> bool:
        """Whether anyone subscribes to ``key`` now.

        A stream costly to make (a camera's frames) is made only then. A recorder on
        ``mm/<robot>/**`` counts: what it records, it gets.
        """
        self._check_open()
        self._check_publishable(key)
        return self._matching(key)

    def publish_raw(self, key: str, payload: bytes) -> None:
        """Publish bytes as they are on a concrete key of this robot (replay)."""
        self._check_open()
        self._check_publishable(key)
        self._put(key, payload)
        with self.counters.lock:
            self.counters.published += 1

    def _guarded(self, callback: Callable[[str, bytes], None]) -> Callable[[str, bytes], None]:
        """``callback`` with its exceptions caught and counted (``callback_errors``)."""

        def deliver(key: str, payload: bytes) -> None:
            try:
                callback(key, payload)
            except Exception as exc:  # noqa: BLE001 - a callback must never kill the transport
                self.counters.bump("callback_errors")
                self.counters.last_rejection = f"callback error on {key}: {exc!r}"

        return deliver

    def subscribe(
        self, key_expr: str, model: type[M], callback: Callable[[str, M], None]
    ) -> Handle:
        """Call ``callback(key, message)`` for each valid message on ``key_expr``.

        Payloads that do not validate are counted (``stream_rejected``) and dropped;
        exceptions in ``callback`` are caught and counted (``callback_errors``).
        """
        self._check_open()

        def decode(key: str, payload: bytes) -> None:
            try:
                message = model.model_validate_json(payload)
            except ValidationError:
                self.counters.bump("stream_rejected")
                return
            callback(key, message)

        return self._keep(self._route(key_expr, self._guarded(decode)))

    def subscribe_raw(self, key_expr: str, callback: Callable[[str, bytes], None]) -> Handle:
        """``callback(key, payload)`` for every payload on ``key_expr``, undecoded (monitors).

        Exceptions in ``callback`` are caught and counted (``callback_errors``).
        """
        self._check_open()
        return self._keep(self._route(key_expr, self._guarded(callback)))

    def _route(self, key_expr: str, callback: Callable[[str, bytes], None]) -> Handle:
        """A subscription of its own, or a route of the open one on every key (:class:`FanOut`).

        The first subscription on :attr:`all_keys` opens a fan-out; until its last route is
        closed, every later subscription on a key expression of this robot is one of its routes.
        """
        with self._fan_out_lock:
            fan_out = self._fan_out
            if fan_out is None and key_expr == self.all_keys:
                fan_out = self._fan_out = FanOut(self._fan_out_empty)
                fan_out.transport = self._subscribe(key_expr, fan_out.deliver)
            if fan_out is not None and key_expr.startswith(self.prefix + "/"):
                return fan_out.add(key_expr, callback)
        return self._subscribe(key_expr, callback)

    def _fan_out_empty(self, fan_out: FanOut) -> None:
        """Its last route is closed: undeclare its subscription (unless a route came since)."""
        with self._fan_out_lock:
            if not fan_out.empty:
                return
            if self._fan_out is fan_out:
                self._fan_out = None
        if fan_out.transport is not None:
            fan_out.transport.close()

    def latest(self, key_expr: str, model: type[M]) -> Latest[M]:
        """A latest-value subscription (one-slot ring) for command streams."""
        self._check_open()
        pull, handle = self._subscribe_latest(key_expr)
        return Latest(pull, model, self.counters, self._keep(handle))

    def declare_token(self) -> Handle:
        """Declare this endpoint alive at ``mm/<robot>/alive/<name>``."""
        return self._keep(self._declare_token(str(Key.alive(self.robot, self.name))))

    def watch_tokens(self, callback: Callable[[str, bool], None]) -> Handle:
        """``callback(agent, alive)`` for every liveliness token of this robot."""

        def on_token(key: str, alive: bool) -> None:
            callback(Key.parse(key).agent, alive)

        return self._keep(self._watch_tokens(str(Key.alive(self.robot, ANY)), on_token))

    # -- conversations ---------------------------------------------------------------------

    def open_inbox(self, on_message: Callable[[Envelope], None]) -> None:
        """Receive on ``mm/<robot>/<name>/inbox/*``.

        Replies resolve pending asks; everything else valid goes to ``on_message``, called on
        a transport thread (keep it short).
        """
        self._check_open()
        self._on_message = on_message
        self._listen()

    def _listen(self) -> None:
        if self._inbox is None:
            self._inbox = self._keep(self._subscribe(self.inbox_key, self._receive))

    def send(
        self,
        receiver: str,
        content: Content,
        performative: Performative = Performative.INFORM,
        conversation_id: str | None = None,
        in_reply_to: str | None = None,
        reply_by: int | None = None,
    ) -> Envelope:
        """Put one envelope into ``receiver``'s inbox; returns it."""
        self._check_open()
        envelope = self._envelope(
            receiver, content, performative, conversation_id, in_reply_to, reply_by
        )
        self._deliver(envelope)
        return envelope

    def _deliver(self, envelope: Envelope) -> None:
        key = self._inboxes.get(envelope.receiver)
        if key is None:
            key = str(Key.inbox(self.robot, envelope.receiver, self.name))
            if len(self._inboxes) < 1024:
                self._inboxes[envelope.receiver] = key
        self._put(key, envelope.to_json())
        with self.counters.lock:
            self.counters.sent += 1

    def _envelope(
        self,
        receiver: str,
        content: Content,
        performative: Performative,
        conversation_id: str | None,
        in_reply_to: str | None,
        reply_by: int | None,
        envelope_id: str | None = None,
    ) -> Envelope:
        """An envelope from this bus: the parts are checked here, so no full validation."""
        check_name(receiver, "receiver")
        if not isinstance(content, Content):
            raise InvalidValueError(
                f"content must be a Content model, not {type(content).__name__}"
            )
        return Envelope.model_construct(
            id=envelope_id or self._id_prefix + str(next(self._ids)),
            performative=Performative(performative),
            sender=self.name,
            receiver=receiver,
            conversation_id=conversation_id or self._id_prefix + str(next(self._ids)),
            in_reply_to=in_reply_to,
            reply_by=reply_by,
            stamp=self.now(),
            seq=next(self._seq),
            clock=self._tick(),
            content=content,
        )

    def _tick(self, seen: int = 0) -> int:
        """Advance the Lamport clock past ``seen`` (a received envelope's) and this event."""
        with self._lock:
            self._lamport = max(self._lamport, seen) + 1
            return self._lamport

    def tell(self, receiver: str, content: Content, conversation_id: str | None = None) -> Envelope:
        """Inform ``receiver``; no reply expected."""
        return self.send(receiver, content, Performative.INFORM, conversation_id)

    def reply(
        self, request: Envelope, content: Content, performative: Performative = Performative.INFORM
    ) -> Envelope:
        """Answer ``request`` in its conversation."""
        return self.send(request.sender, content, performative, request.conversation_id, request.id)

    def ask_async(
        self, receiver: str, content: Content, timeout: float, conversation_id: str | None = None
    ) -> Future[Envelope]:
        """Send a request; the future gets the reply.

        Or NoReply, once :meth:`expire` sees its deadline (``timeout`` [s] on this bus's
        clock) pass.
        """
        future: Future[Envelope] = Future()
        self._request(receiver, content, timeout, future, conversation_id)
        return future

    def _request(
        self,
        receiver: str,
        content: Content,
        timeout: float,
        waiter: _Waiter,
        conversation_id: str | None = None,
    ) -> str:
        """Register ``waiter`` for the reply and send the request; returns its id."""
        deadline = self.now() + int(timeout * 1e9)
        request_id = self._id_prefix + str(next(self._ids))
        with self._lock:
            self._pending[request_id] = _Pending(waiter, deadline, receiver, content.kind)
        try:
            self._check_open()
            envelope = self._envelope(
                receiver, content, Performative.REQUEST, conversation_id, None, deadline, request_id
            )
            self._listen()
            self._deliver(envelope)
        except Exception:
            with self._lock:
                self._pending.pop(request_id, None)
            raise
        return request_id

    def ask(self, receiver: str, content: Content, timeout: float) -> Envelope:
        """Send a request and wait for the reply (wall time); NoReply after ``timeout`` [s].

        Not from an agent's handler or behaviour, which must not block: use
        ``agent.action.ask`` with callbacks there.
        """
        if getattr(_context, "handler", False):
            raise BlockingCallError(
                f"{self.name}: a blocking ask from a handler would stall the agent; "
                "use agent.action.ask(..., on_reply=...) instead"
            )
        slot = _Slot()
        request_id = self._request(receiver, content, timeout, slot)
        try:
            return slot.wait(timeout)
        except queue.Empty:
            with self._lock:
                self._pending.pop(request_id, None)
            raise NoReply(f"{receiver} did not answer {content.kind} within {timeout} s") from None

    def expire(self, now: int | None = None) -> int:
        """Fail every pending request whose deadline has passed; returns how many."""
        now = self.now() if now is None else now
        with self._lock:
            late = [(rid, p) for rid, p in self._pending.items() if p.deadline <= now]
            for rid, _ in late:
                del self._pending[rid]
        for _, pending in late:
            pending.waiter.set_exception(pending.expired())
        return len(late)

    @property
    def pending(self) -> int:
        """Requests sent and not yet answered or expired."""
        return len(self._pending)

    def next_deadline(self) -> int | None:
        """The earliest deadline [ns] of the requests pending (None: none pending)."""
        with self._lock:
            return min((p.deadline for p in self._pending.values()), default=None)

    # -- inbound ---------------------------------------------------------------------------

    def _receive(self, key: str, payload: bytes) -> None:
        try:
            envelope = Envelope.from_json(payload)
        except ValidationError as exc:
            self._reject(payload, describe_error(exc), "invalid")
            return
        if envelope.receiver != self.name:
            self._reject(
                payload,
                f"misaddressed: receiver {envelope.receiver!r} on {self.name}'s inbox",
                "misaddressed",
                envelope,
            )
            return
        put_by = key[key.rfind("/") + 1 :]
        if put_by != envelope.sender:
            forged = envelope.model_copy(update={"sender": put_by})  # answer who put it
            reason = f"forged: sender {envelope.sender!r} in an envelope put by {put_by!r}"
            self._reject(payload, reason, "forged", forged)
            return
        with self.counters.lock:
            self.counters.received += 1
        self._tick(envelope.clock)
        if envelope.in_reply_to is not None:
            with self._lock:
                entry = self._pending.pop(envelope.in_reply_to, None)
            if entry is not None:
                entry.waiter.set_result(envelope)
                return
        if self._on_message is not None:
            self._on_message(envelope)

    def _reject(
        self, payload: bytes, reason: str, error: str, envelope: Envelope | None = None
    ) -> None:
        """Count a bad message and answer ``failure`` to its sender, where one is known."""
        self.counters.bump("rejected")
        self.counters.last_rejection = reason
        sender, request_id, performative = (
            self._salvage(payload)
            if envelope is None
            else (envelope.sender, envelope.id, envelope.performative.value)
        )
        if sender is None or sender == self.name or performative == Performative.FAILURE.value:
            return  # nobody to tell, or a failure about a failure
        try:
            self.send(
                sender,
                Failure(reason=reason[:500], error=error),
                Performative.FAILURE,
                in_reply_to=request_id,
            )
        except Exception:  # noqa: BLE001 - the rejection path must not raise
            pass

    @staticmethod
    def _salvage(payload: bytes) -> tuple[str | None, str | None, str | None]:
        """Sender, id and performative of a message that did not validate, if readable."""
        header = EnvelopeHeader.read(payload)
        if header is None or header.sender is None:
            return None, None, None
        try:
            sender = check_name(header.sender)
        except ValueError:
            return None, None, None
        request_id = header.id if header.id is not None and len(header.id) <= 64 else None
        return sender, request_id, header.performative

    # -- lifecycle -------------------------------------------------------------------------

    def release(self, handle: Handle) -> None:
        """Undeclare ``handle`` now (a subscription wanted only for a while) and forget it."""
        if handle in self._handles:
            self._handles.remove(handle)
        handle.close()

    def _keep(self, handle: Handle) -> Handle:
        self._handles.append(handle)
        return handle

    def _check_open(self) -> None:
        if self._closed:
            raise BusClosedError(f"the bus of {self.name} is closed")

    def close(self) -> None:
        """Undeclare everything and release the transport (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for handle in reversed(self._handles):
            try:
                handle.close()
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
        self._handles.clear()
        with self._lock:
            pending, self._pending = list(self._pending.values()), {}
        for entry in pending:
            entry.waiter.set_exception(NoReply("the bus was closed"))
        self._close_transport()

    def __enter__(self) -> Bus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Release:
    """A :class:`Handle` that runs a function once closed."""

    def __init__(self, release: Callable[[], object]) -> None:
        self._release = release

    def close(self) -> None:
        """Run the release."""
        self._release()
