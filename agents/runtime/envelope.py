"""Typed messages: the envelope every message travels in, and the registry of content kinds.

An envelope (DESIGN.md, "Bus conventions") carries FIPA-style performatives and one typed
content, a pydantic model discriminated by its ``kind`` field. Each content class registers
itself by subclassing :class:`Content` with a ``kind`` literal; ``Envelope`` validates the
content against the class registered for its kind. JSON goes through pydantic-core.

:class:`EnvelopeHeader` and :class:`StreamHeader` read the few fields a monitor needs (who sent
it, its kind, its stamp) without knowing the content's class: recorders, replays and log tools
use them instead of matching patterns in the JSON bytes.
"""

from __future__ import annotations

import enum
import uuid
from typing import Any, ClassVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializeAsAny,
    ValidationError,
    field_validator,
)

from agents.errors import ContentDefinitionError, InvalidValueError, UnknownNameError

from .keys import check_name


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

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        field = cls.model_fields.get("kind")
        kind = None if field is None else field.default
        if not isinstance(kind, str) or not kind:
            raise ContentDefinitionError(
                f"{cls.__name__} needs a default kind, e.g. kind: Literal['X'] = 'X'"
            )
        known = Content.registry.get(kind)
        if known is not None and known.__qualname__ != cls.__qualname__:
            raise ContentDefinitionError(
                f"content kind {kind!r} is already registered by {known.__name__}"
            )
        Content.registry[kind] = cls

    @classmethod
    def kind_name(cls) -> str:
        """The kind this class registers (its ``kind`` field's default)."""
        kind = cls.model_fields["kind"].default
        assert isinstance(kind, str)
        return kind

    def explanation(self) -> str:
        """What this content says, in words, when it answers a request it does not grant.

        Contents that carry a reason (a failure, a refusal) return it; others, their kind.
        """
        return self.kind


def content_class(kind: str) -> type[Content]:
    """The content class registered for ``kind``; UnknownNameError lists the known kinds."""
    try:
        return Content.registry[kind]
    except KeyError:
        raise UnknownNameError("content kind", kind, sorted(Content.registry)) from None


def _agent_name(value: str) -> str:
    check_name(value, "agent name")
    return value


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
        return _agent_name(value)

    @field_validator("content", mode="before")
    @classmethod
    def _typed_content(cls, value: Any) -> Any:
        if isinstance(value, Content):
            return value
        if not isinstance(value, dict) or not isinstance(value.get("kind"), str):
            raise InvalidValueError("content must be an object with a string 'kind'")
        try:
            model = content_class(value["kind"])
        except UnknownNameError as exc:
            raise InvalidValueError(str(exc)) from None
        return model.model_validate(value)

    @property
    def refused(self) -> bool:
        """The act is a ``failure`` or a ``refuse``: the request was not granted."""
        return self.performative in (Performative.FAILURE, Performative.REFUSE)

    def to_json(self) -> bytes:
        """Encode (pydantic-core), content included with all its fields."""
        return self.__pydantic_serializer__.to_json(self)

    @classmethod
    def from_json(cls, data: bytes | str) -> Envelope:
        """Decode and validate; raises pydantic.ValidationError."""
        return cls.model_validate_json(data)


class _Lenient(BaseModel):
    model_config = ConfigDict(extra="ignore", frozen=True)


class ContentHeader(_Lenient):
    """A content's kind alone."""

    kind: str


class EnvelopeHeader(_Lenient):
    """The parts of an envelope a monitor needs, read from JSON without knowing its content.

    Every field may be missing from a bad message, so every field is optional.
    """

    id: str | None = None
    sender: str | None = None
    receiver: str | None = None
    performative: str | None = None
    stamp: int | None = None
    content: ContentHeader | None = None

    @property
    def kind(self) -> str | None:
        """The content's kind, if it has one."""
        return None if self.content is None else self.content.kind

    @classmethod
    def read(cls, payload: bytes) -> EnvelopeHeader | None:
        """The header of ``payload``; None if it is not a JSON object or a field is mistyped."""
        try:
            return cls.model_validate_json(payload)
        except ValidationError:
            return None


class StreamHeader(_Lenient):
    """The kind and stamp of a stream message, read without knowing its class."""

    kind: str | None = None
    stamp: int | None = None

    @classmethod
    def read(cls, payload: bytes) -> StreamHeader:
        """The header of ``payload``; empty if it is not a JSON object with these fields."""
        try:
            return cls.model_validate_json(payload)
        except ValidationError:
            return cls()


def describe_error(exc: Exception) -> str:
    """One line for a decoding or validation error, fit for a ``failure`` reply."""
    if isinstance(exc, ValidationError):
        first = exc.errors(include_url=False)[0]
        where = ".".join(str(part) for part in first["loc"]) or "(envelope)"
        more = f" (+{exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        return f"invalid message: {where}: {first['msg']}{more}"
    return f"invalid message: {exc}"


__all__ = [
    "Content",
    "ContentHeader",
    "Envelope",
    "EnvelopeHeader",
    "Performative",
    "StreamHeader",
    "content_class",
    "describe_error",
]
