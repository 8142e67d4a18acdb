"""Small agents that exercise the runtime (the real six come with the mission issues)."""

from __future__ import annotations

from typing import Literal

from .agent import Agent
from .messages import Content, Envelope


class Echo(Content):
    """Say it back."""

    kind: Literal["Echo"] = "Echo"
    text: str = ""
    value: float = 0.0


class Slow(Content):
    """Answer after ``delay`` [s] on the agent's clock (or never, if ``delay`` < 0)."""

    kind: Literal["Slow"] = "Slow"
    delay: float = 0.0


class EchoAgent(Agent):
    """Answers :class:`Echo` with the same content; :class:`Slow` late or never."""

    kind = "echo"

    def on_setup(self) -> None:
        """Register the handlers."""
        self.decision.on(Echo, lambda envelope: envelope.content)
        self.decision.on(Slow, self._slow)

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
