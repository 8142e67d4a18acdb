import json
import math
from typing import Literal

import pytest
from pydantic import ValidationError

from agents.errors import ContentDefinitionError, UnknownNameError
from agents.runtime import Content, Envelope, Failure, Performative, Ping, content_class
from agents.runtime.envelope import describe_error


def envelope(**overrides):
    fields = dict(
        performative="request",
        sender="alice",
        receiver="bob",
        conversation_id="c1",
        stamp=123,
        seq=0,
        content=Ping(payload="x"),
    )
    fields.update(overrides)
    return Envelope(**fields)


def test_round_trip_keeps_the_typed_content():
    original = envelope(reply_by=456, in_reply_to="abc")
    decoded = Envelope.from_json(original.to_json())
    assert decoded == original and isinstance(decoded.content, Ping)
    assert json.loads(original.to_json())["content"] == {"kind": "Ping", "payload": "x"}


def test_registry_and_duplicate_kinds():
    assert content_class("Failure") is Failure
    with pytest.raises(UnknownNameError, match="unknown content kind 'Nope'; known:"):
        content_class("Nope")
    with pytest.raises(ContentDefinitionError, match="already registered"):

        class Another(Content):  # noqa: F841 - the definition is the test
            kind: Literal["Ping"] = "Ping"


@pytest.mark.parametrize(
    ("mutate", "words"),
    [
        (lambda d: d.update(sender="Alice*"), "sender"),
        (lambda d: d.update(performative="shout"), "performative"),
        (lambda d: d["content"].update(kind="Nope"), "unknown content kind"),
        (lambda d: d["content"].update(payload=3), "payload"),
        (lambda d: d["content"].update(extra=1), "extra"),
        (lambda d: d.pop("stamp"), "stamp"),
        (lambda d: d.update(seq=-1), "seq"),
    ],
)
def test_invalid_envelopes_are_rejected_with_the_field(mutate, words):
    data = json.loads(envelope().to_json())
    mutate(data)
    with pytest.raises(ValidationError) as info:
        Envelope.from_json(json.dumps(data))
    assert words in describe_error(info.value)


def test_non_finite_numbers_are_rejected():
    raw = envelope().to_json().replace(b'"stamp":123', b'"stamp":NaN')
    with pytest.raises(ValidationError):
        Envelope.from_json(raw)

    class Reading(Content):
        kind: Literal["TestReading"] = "TestReading"
        value: float

    with pytest.raises(ValidationError, match="finite"):
        Reading(value=math.nan)


def test_performatives_are_fipa():
    assert {p.value for p in Performative} == {
        "request",
        "agree",
        "refuse",
        "inform",
        "failure",
        "cancel",
    }


def test_headers_read_sender_kind_and_stamp_without_the_content_class():
    from agents.runtime import EnvelopeHeader, StreamHeader

    message = envelope(content=Failure(reason="no", error="refused"))
    header = EnvelopeHeader.read(message.to_json())
    assert (header.sender, header.kind, header.stamp, header.id) == (
        "alice",
        "Failure",
        123,
        message.id,
    )
    unknown = b'{"sender": "bob", "content": {"kind": "NotRegistered", "x": 1}, "extra": 2}'
    assert EnvelopeHeader.read(unknown).kind == "NotRegistered"  # no class needed
    for bad in (b"not json", b"[1, 2]", b'{"sender": 5}', b"\xff\xfe"):
        assert EnvelopeHeader.read(bad) is None
    assert StreamHeader.read(b'{"kind": "OdometryReading", "stamp": 7, "x": 0}').stamp == 7
    assert StreamHeader.read(b"garbage") == StreamHeader()


def test_a_refusal_explains_itself_and_other_contents_name_their_kind():
    assert Failure(reason="the arm is busy").explanation() == "the arm is busy"
    assert Ping().explanation() == "Ping"
