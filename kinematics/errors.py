"""Exceptions of the kinematics package: one root, structured fields, messages that help."""

from __future__ import annotations


class KinematicsError(Exception):
    """Root of every error raised by :mod:`kinematics`."""


class InvalidInputError(KinematicsError, ValueError):
    """An argument has the wrong shape, a non-finite entry, or an impossible value.

    Attributes:
        argument: name of the offending argument.
    """

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class JointLimitError(KinematicsError, ValueError):
    """A joint value lies outside its limits.

    Attributes:
        joint: joint name; value, lower, upper: [rad].
    """

    def __init__(self, joint: str, value: float, lower: float, upper: float) -> None:
        self.joint, self.value, self.lower, self.upper = joint, value, lower, upper
        super().__init__(
            f"joint {joint} = {value:.6g} rad is outside its limits [{lower:.6g}, {upper:.6g}] rad"
        )


class UnreachableError(KinematicsError):
    """A target lies outside the workspace (no solution exists)."""


class UnknownFrameError(KinematicsError, KeyError):
    """A frame name is not in the model; the message lists the known ones."""

    def __init__(self, name: str, known: list[str]) -> None:
        self.name, self.known = name, known
        super().__init__(f"unknown frame {name!r}; known frames: {', '.join(known)}")

    def __str__(self) -> str:
        return str(self.args[0])


class ConfigError(KinematicsError):
    """A configuration file is unreadable or invalid.

    Attributes:
        path: the file; line: 1-based line of the offending entry (None if unknown);
        field: dotted path of the offending field (None for file-level errors).
    """

    def __init__(self, path: str, line: int | None, field: str | None, message: str) -> None:
        self.path, self.line, self.field, self.problem = path, line, field, message
        where = path if line is None else f"{path}:{line}"
        super().__init__(f"{where}: {field}: {message}" if field else f"{where}: {message}")
