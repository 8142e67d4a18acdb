"""Typed messages: the envelope every message travels in, and the registry of content kinds.

An envelope (DESIGN.md, "Bus conventions") carries FIPA-style performatives and one typed
content, a pydantic model discriminated by its ``kind`` field. Each content class registers
itself by subclassing :class:`Content` with a ``kind`` literal; ``Envelope`` validates the
content against the class registered for its kind. JSON goes through pydantic-core.
"""

from __future__ import annotations

import enum
import re
import uuid
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, SerializeAsAny, ValidationError, field_validator

NAME = re.compile(r"^[a-z][a-z0-9_]{0,31}$")  # agent and robot names: safe in key expressions


class Performative(enum.StrEnum):
    """FIPA-style communicative acts."""

    REQUEST = "request"
    AGREE = "agree"
    REFUSE = "refuse"
    INFORM = "inform"
    FAILURE = "failure"
    CANCEL = "cancel"


class Content(BaseModel):
    """Base of every message content. Subclasses set ``kind: Literal["Name"] = "Name"``."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    registry: ClassVar[dict[str, type[Content]]] = {}
    kind: str

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        field = cls.model_fields.get("kind")
        kind = None if field is None else field.default
        if not isinstance(kind, str) or not kind:
            raise TypeError(f"{cls.__name__} needs a default kind, e.g. kind: Literal['X'] = 'X'")
        known = Content.registry.get(kind)
        if known is not None and known.__qualname__ != cls.__qualname__:
            raise TypeError(f"content kind {kind!r} is already registered by {known.__name__}")
        Content.registry[kind] = cls


def content_class(kind: str) -> type[Content]:
    """The content class registered for ``kind``; KeyError lists the known kinds."""
    try:
        return Content.registry[kind]
    except KeyError:
        raise KeyError(
            f"unknown content kind {kind!r}; known: {sorted(Content.registry)}"
        ) from None


class Envelope(BaseModel):
    """One message: who, to whom, which act, which conversation, when, and the content."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    id: str = Field(default_factory=lambda: uuid.uuid4().hex)
    performative: Performative
    sender: str
    receiver: str
    conversation_id: str
    in_reply_to: str | None = None
    reply_by: int | None = Field(default=None, description="deadline [ns] on the sender's clock")
    stamp: int = Field(description="send time [ns] on the sender's clock")
    seq: int = Field(ge=0, description="per-sender sequence number")
    clock: int = Field(
        default=0, ge=0, description="Lamport clock: orders messages causally across senders"
    )
    content: SerializeAsAny[Content]

    @field_validator("sender", "receiver")
    @classmethod
    def _name(cls, value: str) -> str:
        if not NAME.match(value):
            raise ValueError(f"{value!r} is not an agent name ([a-z][a-z0-9_]*, at most 32)")
        return value

    @field_validator("content", mode="before")
    @classmethod
    def _typed_content(cls, value: Any) -> Any:
        if isinstance(value, Content):
            return value
        if not isinstance(value, dict) or not isinstance(value.get("kind"), str):
            raise ValueError("content must be an object with a string 'kind'")
        try:
            model = content_class(value["kind"])
        except KeyError as exc:
            raise ValueError(str(exc.args[0])) from None
        return model.model_validate(value)

    def to_json(self) -> bytes:
        """Encode (pydantic-core), content included with all its fields."""
        return self.__pydantic_serializer__.to_json(self)

    @classmethod
    def from_json(cls, data: bytes | str) -> Envelope:
        """Decode and validate; raises pydantic.ValidationError."""
        return cls.model_validate_json(data)


def describe_error(exc: Exception) -> str:
    """One line for a decoding or validation error, fit for a ``failure`` reply."""
    if isinstance(exc, ValidationError):
        first = exc.errors(include_url=False)[0]
        where = ".".join(str(part) for part in first["loc"]) or "(envelope)"
        more = f" (+{exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        return f"invalid message: {where}: {first['msg']}{more}"
    return f"invalid message: {exc}"


# -- contents of the runtime itself -----------------------------------------------------------


class Failure(Content):
    """Why a request failed (performative ``failure``), or why a message was rejected."""

    kind: Literal["Failure"] = "Failure"
    reason: str
    error: str = "error"  # a short class: invalid, unknown_kind, deadline, refused, error


class Ping(Content):
    """Are you there? Answered by :class:`Pong` with the same payload."""

    kind: Literal["Ping"] = "Ping"
    payload: str = ""


class Pong(Content):
    """Answer to :class:`Ping`."""

    kind: Literal["Pong"] = "Pong"
    payload: str = ""


class Heartbeat(Content):
    """Published by every agent on ``mm/<robot>/<agent>/status``."""

    kind: Literal["Heartbeat"] = "Heartbeat"
    agent: str
    state: str
    beat: int = Field(ge=0)
    activity: str = ""  # what the agent is doing, in its own words (e.g. a mission phase)
    waiting_for: list[str] = Field(default_factory=list)  # followed keys not heard from yet
    received: int = 0
    sent: int = 0
    rejected: int = 0


class ClockTick(Content):
    """Simulation time [ns], published on ``mm/<robot>/clock`` by the clock owner."""

    kind: Literal["ClockTick"] = "ClockTick"
    time: int = Field(ge=0)


class StatusRequest(Content):
    """Ask an agent for its :class:`Status`."""

    kind: Literal["StatusRequest"] = "StatusRequest"


class Status(Content):
    """An agent's state and counters."""

    kind: Literal["Status"] = "Status"
    agent: str
    state: str
    counters: dict[str, int]


class ClockAck(Content):
    """Lock-step: an agent has handled everything up to ``time`` [ns] of simulation time."""

    kind: Literal["ClockAck"] = "ClockAck"
    agent: str
    time: int = Field(ge=0)


class Shutdown(Content):
    """Ask an agent to stop (the launcher's polite path before a signal)."""

    kind: Literal["Shutdown"] = "Shutdown"
    reason: str = ""
