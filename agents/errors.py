"""Every error :mod:`agents` raises, under one root: :class:`AgentError`.

The ground floor of the package: it imports nothing of mobman, so every floor may raise these.
Each message says what went wrong and how to put it right; structured fields carry the parts
(a file's path, line and field; a request's sender and reason) for code that handles them.
Python's own classes are mixed in where callers expect them (``NoReply`` is a
``TimeoutError``, a bad value a ``ValueError``, so that pydantic turns it into a field error).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Self

if TYPE_CHECKING:
    from kinematics.errors import ConfigError


class AgentError(Exception):
    """Root of every error raised by :mod:`agents`."""


# -- files ------------------------------------------------------------------------------------


class FileError(AgentError):
    """A file is unreadable or invalid.

    Attributes:
        path: the file; line: 1-based line of the offending entry (None if unknown);
        field: dotted path of the offending field (None for a file-level problem);
        problem: what is wrong with it.
    """

    def __init__(self, path: str, line: int | None, field: str | None, problem: str) -> None:
        self.path, self.line, self.field, self.problem = path, line, field, problem
        where = path if line is None else f"{path}:{line}"
        super().__init__(f"{where}: {field}: {problem}" if field else f"{where}: {problem}")

    @classmethod
    def from_config(cls, error: ConfigError) -> Self:
        """The same place and problem as a :class:`~kinematics.errors.ConfigError`."""
        return cls(error.path, error.line, error.field, error.problem)


class MissionFileError(FileError):
    """A mission file (``missions/*.yaml``) that cannot be run as it is."""


class SwarmFileError(FileError):
    """A swarm file (``configs/swarms/*.yaml``) that cannot be launched as it is."""


class InvalidValueError(AgentError, ValueError):
    """A value a schema or a constructor refuses (pydantic reports it with its field)."""


class InvalidNameError(InvalidValueError):
    """A robot or agent name that cannot be a chunk of a key: ``[a-z][a-z0-9_]*``, at most 32."""


class UnknownNameError(AgentError, LookupError):
    """A name that is not among the known ones; the message lists the known ones.

    A content kind, an agent kind, an agent of a swarm, a Zenoh profile, a shipped mission.
    """

    def __init__(self, what: str, name: str, known: list[str], hint: str = "") -> None:
        self.what, self.name, self.known = what, name, known
        listed = ", ".join(known) if known else "none"
        super().__init__(f"unknown {what} {name!r}; known: {listed}{hint}")


# -- the runtime ------------------------------------------------------------------------------


class KeyGuardError(AgentError, ValueError):
    """A key expression that must not be published on (a wildcard, or outside ``mm/<robot>``)."""


class BusClosedError(AgentError, RuntimeError):
    """The bus was used after :meth:`Bus.close`."""


class NoReply(AgentError, TimeoutError):
    """A request got no answer before its deadline."""


class ReplyError(AgentError):
    """A request was answered, but not as asked: a ``failure`` or ``refuse``, or another kind.

    Attributes:
        sender: who answered; reason: why, in its words; kind: the content kind it sent;
        code: a failure's short class (``blocked``, ``busy``, ...), "" for other answers.
    """

    def __init__(self, sender: str, reason: str, kind: str, code: str = "") -> None:
        self.sender, self.reason, self.kind, self.code = sender, reason, kind, code
        super().__init__(f"{sender}: {reason}")


class BlockingCallError(AgentError, RuntimeError):
    """A blocking call from an agent's handler, which must never block the agent."""


class NotSetUpError(AgentError, RuntimeError):
    """An agent's bus was used before :meth:`Agent.setup`."""


class ContentDefinitionError(AgentError, TypeError):
    """A :class:`Content` subclass without a ``kind`` of its own, or with one already taken."""


class SwarmStartError(AgentError, RuntimeError):
    """A swarm's agents did not come alive, or did not hear their inputs, in time."""


# -- control and the robot --------------------------------------------------------------------


class VisionError(AgentError, ValueError):
    """The object cannot be located in this image (say why)."""


class ArmPlanningError(AgentError, RuntimeError):
    """No arm motion was found; the message says why (the pair that collides, the joint)."""


class TaskError(AgentError):
    """A step of a task cannot be done (the reason says why)."""


class DriverError(AgentError, ValueError):
    """A command a driver cannot pass to the robot's part."""


# -- tools ------------------------------------------------------------------------------------


class MissingExtraError(AgentError, ImportError):
    """An optional part needs a package that is not installed: the message names the extra."""


class ReplError(AgentError, ValueError):
    """A bad REPL command: the message says what is wrong and how to write it."""


class LogError(AgentError, ValueError):
    """A message log that cannot be read or replayed as asked."""


class UsageError(AgentError, ValueError):
    """A command-line option or argument that cannot work (the message says which)."""


class CredentialError(AgentError):
    """A credential file missing, unreadable, readable by others, or refused by the swarm."""


__all__ = [
    "AgentError",
    "BlockingCallError",
    "BusClosedError",
    "ContentDefinitionError",
    "CredentialError",
    "ArmPlanningError",
    "DriverError",
    "FileError",
    "InvalidNameError",
    "InvalidValueError",
    "KeyGuardError",
    "LogError",
    "MissingExtraError",
    "MissionFileError",
    "NoReply",
    "NotSetUpError",
    "ReplError",
    "ReplyError",
    "SwarmFileError",
    "SwarmStartError",
    "TaskError",
    "UnknownNameError",
    "UsageError",
    "VisionError",
]
