"""The key scheme (DESIGN.md, "Bus conventions") as one type: build a key, or parse one.

    mm/<robot>/<agent>/inbox/<sender>   messages to an agent, from sender
    mm/<robot>/<agent>/<stream>    an agent's telemetry (odom, joints, status, ...)
    mm/<robot>/clock               simulation time
    mm/<robot>/alive/<agent>       an agent's liveliness token

``alive`` and ``clock`` are therefore not agent names. A :class:`Key` whose agent (or stream,
or sender) is ``*`` is a key *expression* for subscribing, never a key to publish on.

An inbox key ends in its sender's name so that the router's access rules can bind a sender to
the identity it authenticated as (docs/security.md): ``hara`` may put on ``*/inbox/hara`` only,
and a bus takes an envelope only if its ``sender`` is the key's. Logs of the older scheme,
``mm/<robot>/<agent>/inbox``, still parse (sender ``""``).
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

from agents.errors import InvalidNameError, KeyGuardError

NAME = re.compile(r"^[a-z][a-z0-9_]{0,31}$")  # robot, agent and stream names
RESERVED = frozenset({"alive", "clock"})  # chunks of the scheme itself
PREFIX = "mm"
ANY = "*"


def check_name(name: str, what: str = "agent name") -> str:
    """``name`` if it can be a chunk of a key, else InvalidNameError saying why."""
    if not isinstance(name, str) or not NAME.match(name):
        raise InvalidNameError(f"{what} {name!r} must match [a-z][a-z0-9_]*, at most 32 characters")
    if what == "agent name" and name in RESERVED:
        raise InvalidNameError(f"{name!r} is a word of the key scheme, not an agent name")
    return name


def key_matches(expr: str, key: str) -> bool:
    """Zenoh key-expression matching for ``*`` (one chunk) and ``**`` (any chunks)."""

    def match(e: list[str], k: list[str]) -> bool:
        if not e:
            return not k
        if e[0] == "**":
            return any(match(e[1:], k[i:]) for i in range(len(k) + 1))
        return bool(k) and (e[0] == "*" or e[0] == k[0]) and match(e[1:], k[1:])

    return match(expr.split("/"), key.split("/"))


class KeyKind(enum.StrEnum):
    """What a key addresses."""

    INBOX = "inbox"
    STREAM = "stream"
    CLOCK = "clock"
    ALIVE = "alive"


@dataclass(frozen=True)
class Key:
    """One key of a robot: its kind, the agent it belongs to and, for a stream, its name."""

    robot: str
    kind: KeyKind
    agent: str = ""  # the inbox's, the stream's or the token's agent ("" for the clock)
    stream: str = ""  # a stream's name
    sender: str = ""  # an inbox key's sender ("" in logs of the older scheme)

    def __post_init__(self) -> None:
        """Every chunk a name (or ``*``); InvalidNameError says which is not."""
        if self.robot != ANY:
            check_name(self.robot, "robot name")
        if self.kind is not KeyKind.CLOCK and self.agent != ANY:
            check_name(self.agent)
        if self.kind is KeyKind.STREAM and self.stream != ANY:
            check_name(self.stream, "stream name")
            if self.stream == "inbox":
                raise InvalidNameError("'inbox' is a word of the key scheme, not a stream name")
        if self.kind is KeyKind.INBOX and self.sender not in (ANY, ""):
            check_name(self.sender, "sender name")

    @classmethod
    def inbox(cls, robot: str, agent: str, sender: str = ANY) -> Key:
        """``mm/<robot>/<agent>/inbox/<sender>`` (``*``: every inbox, from every sender)."""
        return cls(robot, KeyKind.INBOX, agent, sender=sender)

    @classmethod
    def of_stream(cls, robot: str, agent: str, stream: str) -> Key:
        """``mm/<robot>/<agent>/<stream>`` (agent ``*``: that stream of every agent)."""
        return cls(robot, KeyKind.STREAM, agent, stream)

    @classmethod
    def clock(cls, robot: str) -> Key:
        """``mm/<robot>/clock``."""
        return cls(robot, KeyKind.CLOCK)

    @classmethod
    def alive(cls, robot: str, agent: str) -> Key:
        """``mm/<robot>/alive/<agent>`` (agent ``*``: every token)."""
        return cls(robot, KeyKind.ALIVE, agent)

    @staticmethod
    def everything(robot: str) -> str:
        """The expression ``mm/<robot>/**``: every key of the robot (recorders, monitors)."""
        return f"{PREFIX}/{robot}/**"

    @classmethod
    def parse(cls, text: str) -> Key:
        """The key ``text`` is; KeyGuardError if it is not one of the scheme's."""
        parts = text.split("/")
        if len(parts) < 3 or parts[0] != PREFIX or not parts[1]:
            raise KeyGuardError(f"{text!r} is not a key of the scheme mm/<robot>/...")
        robot, rest = parts[1], parts[2:]
        try:
            if rest == ["clock"]:
                return cls.clock(robot)
            if len(rest) == 2 and rest[0] == "alive":
                return cls.alive(robot, rest[1])
            if len(rest) == 3 and rest[1] == "inbox":
                return cls.inbox(robot, rest[0], rest[2])
            if len(rest) == 2 and rest[1] == "inbox":
                return cls.inbox(robot, rest[0], "")
            if len(rest) == 2 and rest[0] not in RESERVED:
                return cls.of_stream(robot, rest[0], rest[1])
        except InvalidNameError as exc:
            raise KeyGuardError(f"{text!r} is not a key of the scheme: {exc}") from None
        raise KeyGuardError(
            f"{text!r} is not a key of the scheme: mm/<robot>/<agent>/inbox/<sender>, "
            "mm/<robot>/<agent>/<stream>, mm/<robot>/clock or mm/<robot>/alive/<agent>"
        )

    @classmethod
    def try_parse(cls, text: str) -> Key | None:
        """The key ``text`` is, or None if it is not one of the scheme's."""
        try:
            return cls.parse(text)
        except KeyGuardError:
            return None

    @property
    def concrete(self) -> bool:
        """A key one may publish on (no wildcard chunk)."""
        return ANY not in (self.robot, self.agent, self.stream, self.sender)

    def __str__(self) -> str:
        base = f"{PREFIX}/{self.robot}"
        if self.kind is KeyKind.INBOX:
            return f"{base}/{self.agent}/inbox" + (f"/{self.sender}" if self.sender else "")
        if self.kind is KeyKind.STREAM:
            return f"{base}/{self.agent}/{self.stream}"
        if self.kind is KeyKind.CLOCK:
            return f"{base}/clock"
        return f"{base}/alive/{self.agent}"


def is_inbox(key: str) -> bool:
    """``key`` is an agent's inbox (``mm/<robot>/<agent>/inbox/<sender>``)."""
    parsed = Key.try_parse(key)
    return parsed is not None and parsed.kind is KeyKind.INBOX


__all__ = ["ANY", "NAME", "RESERVED", "Key", "KeyKind", "check_name", "is_inbox"]
