"""An agent kind of one's own: answers Greet with a Greeting (docs/runtime.md)."""

from typing import Literal

from agents.runtime import AGENTS, OPERATORS, Agent, Content


class Greet(Content):
    """Ask for a greeting."""

    kind: Literal["Greet"] = "Greet"
    name: str


class Greeting(Content):
    """The answer."""

    kind: Literal["Greeting"] = "Greeting"
    text: str


class Greeter(Agent):
    """Greets whoever asks."""

    kind = "greeter"
    accepts = {Greet: (AGENTS, OPERATORS)}  # who may ask: any agent of the swarm, a person's tools

    def on_setup(self) -> None:
        """One handler: the content it returns answers the request."""
        self.decision.on(Greet, lambda _request, greet: Greeting(text=f"hello, {greet.name}"))
