"""Test doubles of the runtime: agents that exercise it, and the contents they speak.

``kind: echo`` answers :class:`Echo`, late or never with :class:`Slow`, counts :class:`Note`
and relays through another agent (:class:`Relay`); ``kind: idle`` only lives (heartbeats,
Ping, Shutdown). Tests and ``configs/swarms/demo.yaml`` use them; the in-memory bus
(:class:`~agents.runtime.bus.LocalBus`) is the other double.
"""

from __future__ import annotations

from typing import Literal

from agents.errors import AgentError

from .agent import Agent
from .envelope import Content, Envelope
from .permissions import AGENTS, OPERATORS


class Echo(Content):
    """Say it back."""

    kind: Literal["Echo"] = "Echo"
    text: str = ""
    value: float = 0.0


class Slow(Content):
    """Answer after ``delay`` [s] on the agent's clock (or never, if ``delay`` < 0)."""

    kind: Literal["Slow"] = "Slow"
    delay: float = 0.0


class Note(Content):
    """A one-way message (tell); the echo agent counts them."""

    kind: Literal["Note"] = "Note"
    text: str = ""


class Relay(Content):
    """Ask ``target`` to echo ``text`` and answer with what it said."""

    kind: Literal["Relay"] = "Relay"
    target: str
    text: str = ""
    note: bool = False  # also tell the target a Note


class EchoAgent(Agent):
    """Answers :class:`Echo` with the same content, :class:`Slow` late or never, relays."""

    kind = "echo"
    accepts = {
        Echo: (AGENTS, OPERATORS),
        Slow: (AGENTS, OPERATORS),
        Note: (AGENTS, OPERATORS),
        Relay: (AGENTS, OPERATORS),
    }

    def on_setup(self) -> None:
        """Register the handlers."""
        self.decision.on(Echo, lambda _envelope, echo: echo)
        self.decision.on(Slow, self._slow)
        self.decision.on(Note, self._note)
        self.decision.on(Relay, self._relay)

    def _note(self, _envelope: Envelope, _note: Note) -> None:
        self.supervision.count("notes")

    def _relay(self, request: Envelope, relay: Relay) -> None:
        if relay.note:
            self.action.tell(relay.target, Note(text=relay.text))

        def answered(echo: Echo) -> None:
            self.action.reply(request, echo)

        def failed(error: AgentError) -> None:
            self.action.fail(request, str(error), "deadline")

        self.action.ask(
            relay.target, Echo(text=relay.text), Echo, 1.0, on_reply=answered, on_failure=failed
        )

    def _slow(self, request: Envelope, slow: Slow) -> None:
        if slow.delay >= 0:
            due = self.clock.now() + int(slow.delay * 1e9)

            def answer() -> None:
                if request.id in self.supervision.open_requests and self.clock.now() >= due:
                    self.action.reply(request, Echo(text="late"))

            self.every(max(slow.delay / 4, 0.001), answer)


class IdleAgent(Agent):
    """Does nothing but live: heartbeats, Ping, Shutdown (the launcher's dummy)."""

    kind = "idle"


__all__ = ["Echo", "EchoAgent", "IdleAgent", "Note", "Relay", "Slow"]
