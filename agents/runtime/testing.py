"""Small agents that exercise the runtime (the real six come with the mission issues)."""

from __future__ import annotations

from typing import Literal

from .agent import Agent
from .envelope import Content, Envelope, Failure, Performative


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

    def on_setup(self) -> None:
        """Register the handlers."""
        self.decision.on(Echo, lambda envelope: envelope.content)
        self.decision.on(Slow, self._slow)
        self.decision.on(Note, self._note)
        self.decision.on(Relay, self._relay)

    def _note(self, envelope: Envelope) -> None:
        self.supervision.count("notes")

    def _relay(self, request: Envelope) -> None:
        relay: Relay = request.content  # type: ignore[assignment]
        if relay.note:
            self.action.tell(relay.target, Note(text=relay.text))

        def forward(reply: Envelope) -> None:
            self.action.reply(request, reply.content, reply.performative)

        def failed(error: Exception) -> None:
            self.action.reply(
                request, Failure(reason=str(error), error="deadline"), Performative.FAILURE
            )

        self.action.ask(relay.target, Echo(text=relay.text), 1.0, forward, failed)

    def _slow(self, request: Envelope) -> Content | None:
        delay = request.content.delay  # type: ignore[attr-defined]
        if delay >= 0:
            due = self.clock.now() + int(delay * 1e9)

            def answer() -> None:
                if request.id in self.supervision.open_requests and self.clock.now() >= due:
                    self.action.reply(request, Echo(text="late"))

            self.every(max(delay / 4, 0.001), answer)
        return None


class IdleAgent(Agent):
    """Does nothing but live: heartbeats, Ping, Shutdown (the launcher's dummy)."""

    kind = "idle"
