"""The runtime's own message contents: failures, pings, heartbeats, status, clock, shutdown."""

from __future__ import annotations

import enum
from typing import Literal

from pydantic import Field, model_validator

from agents.errors import InvalidValueError

from .envelope import Content


class AgentState(enum.StrEnum):
    """Where an agent is in its lifecycle (configure, setup, run, shutdown)."""

    CONFIGURED = "configured"  # built: settings validated, no I/O yet
    READY = "ready"  # set up: bus open, token declared, handlers registered
    RUNNING = "running"  # its loop handles messages and timers
    STOPPING = "stopping"  # asked to stop: its loop ends after the current item
    STOPPED = "stopped"  # shut down: bus released


class Failure(Content):
    """Why a request failed (performative ``failure``), or why a message was rejected."""

    kind: Literal["Failure"] = "Failure"
    reason: str
    error: str = (
        "error"  # a short class: invalid, unknown_kind, deadline, refused, not_permitted, error
    )

    def explanation(self) -> str:
        """The reason."""
        return self.reason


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
    state: AgentState
    beat: int = Field(ge=0)
    activity: str = ""  # what the agent is doing, in its own words (e.g. a mission phase)
    waiting_for: list[str] = Field(default_factory=list)  # followed keys not heard from yet
    received: int = 0
    sent: int = 0
    rejected: int = 0


class ClockTick(Content):
    """Simulation time, published on ``mm/<robot>/clock`` by the clock owner.

    A follower's time goes on between ticks at ``rate`` (the owner's simulated seconds per
    wall second), never past ``until`` before the next tick comes: a stalled owner stops its
    followers' time within one tick. ``rate`` 0 (lock-step, a paused owner): time stands
    still until the next tick.
    """

    kind: Literal["ClockTick"] = "ClockTick"
    time: int = Field(ge=0)  # [ns]
    rate: float = Field(default=0.0, ge=0.0, le=1e6)  # [s/s] simulated per wall second
    until: int | None = Field(default=None, ge=0)  # [ns] the next tick's time at the latest

    @model_validator(mode="after")
    def _ahead(self) -> ClockTick:
        if self.until is not None and self.until < self.time:
            raise InvalidValueError(f"until ({self.until} ns) is before time ({self.time} ns)")
        return self


class StatusRequest(Content):
    """Ask an agent for its :class:`Status`."""

    kind: Literal["StatusRequest"] = "StatusRequest"


class Status(Content):
    """An agent's state and counters."""

    kind: Literal["Status"] = "Status"
    agent: str
    state: AgentState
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


__all__ = [
    "AgentState",
    "ClockAck",
    "ClockTick",
    "Failure",
    "Heartbeat",
    "Ping",
    "Pong",
    "Shutdown",
    "Status",
    "StatusRequest",
]
