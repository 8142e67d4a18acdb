"""Exceptions of the agents package: one root."""

from __future__ import annotations


class AgentError(Exception):
    """Root of every error raised by :mod:`agents`."""


class NoReply(AgentError, TimeoutError):
    """A request got no answer before its deadline."""


class KeyGuardError(AgentError, ValueError):
    """A key expression that must not be published on (a wildcard, or outside ``mm/<robot>``)."""


class BusClosedError(AgentError, RuntimeError):
    """The bus was used after :meth:`Bus.close`."""
