"""The key scheme as one type: every key built parses back to itself; others are refused."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agents.errors import InvalidNameError, KeyGuardError
from agents.runtime.keys import Key, KeyKind, check_name, is_inbox

names = st.from_regex(r"[a-z][a-z0-9_]{0,31}", fullmatch=True).filter(
    lambda n: n not in ("alive", "clock", "inbox")
)


@given(robot=names, agent=names, stream=names)
def test_every_key_parses_back_to_itself(robot, agent, stream):
    for key in (
        Key.inbox(robot, agent, stream),
        Key.of_stream(robot, agent, stream),
        Key.clock(robot),
        Key.alive(robot, agent),
    ):
        assert Key.parse(str(key)) == key and key.concrete
    assert is_inbox(str(Key.inbox(robot, agent, stream)))


def test_the_scheme_by_example():
    assert str(Key.inbox("robuter", "sa", "hara")) == "mm/robuter/sa/inbox/hara"
    assert str(Key.inbox("robuter", "sa")) == "mm/robuter/sa/inbox/*"  # from every sender
    assert Key.parse("mm/r/sa/inbox/hara").sender == "hara"
    assert Key.parse("mm/r/sa/inbox") == Key.inbox("r", "sa", "")  # logs of the older scheme
    assert str(Key.of_stream("robuter", "lmra", "odom")) == "mm/robuter/lmra/odom"
    assert str(Key.clock("robuter")) == "mm/robuter/clock"
    assert str(Key.alive("robuter", "hara")) == "mm/robuter/alive/hara"
    assert Key.parse("mm/r/lmra/odom").kind is KeyKind.STREAM
    assert not Key.inbox("r", "*").concrete and str(Key.inbox("r", "*")) == "mm/r/*/inbox/*"
    assert Key.everything("r") == "mm/r/**"
    assert is_inbox("mm/r/sa/inbox/lmra") and not is_inbox("mm/r/sa/odom") and not is_inbox("/tf")


@pytest.mark.parametrize(
    "text",
    [
        "",
        "mm",
        "mm/r",
        "xx/r/a/inbox",
        "mm//a/inbox",
        "mm/r/a/b/c",
        "mm/r/a/inbox/B",
        "mm/r/a/inbox/b/c",
        "mm/r/alive",
        "/tf",
        "mm/R/a/s",
    ],
)
def test_what_is_not_a_key_of_the_scheme(text):
    with pytest.raises(KeyGuardError, match="not a key of the scheme"):
        Key.parse(text)
    assert Key.try_parse(text) is None


def test_names_that_cannot_be_chunks():
    assert check_name("lmra") == "lmra"
    for bad in ("LMRA", "a/b", "a*", "", "1a", "x" * 33):
        with pytest.raises(InvalidNameError, match="must match"):
            check_name(bad)
    with pytest.raises(InvalidNameError, match="a word of the key scheme"):
        check_name("alive")
    with pytest.raises(InvalidNameError, match="'inbox' is a word of the key scheme"):
        Key.of_stream("r", "lmra", "inbox")
    with pytest.raises(InvalidNameError, match="stream name"):
        Key.of_stream("r", "lmra", "Odom")
