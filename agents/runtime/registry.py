"""Agent kinds by name: the ``mobman.agents`` entry points, or a ``module:Class`` path.

The runtime knows no agent by name. A package registers its kinds in its ``pyproject.toml``::

    [project.entry-points."mobman.agents"]
    greeter = "my_robot.greeter:Greeter"

and a swarm file may then say ``kind: greeter``. mobman registers its own the same way (the
six agents, the simulator, the runtime's test doubles).
"""

from __future__ import annotations

import importlib
from functools import cache
from importlib.metadata import entry_points
from typing import TYPE_CHECKING

from agents.errors import InvalidValueError, UnknownNameError

if TYPE_CHECKING:
    from .agent import Agent

GROUP = "mobman.agents"


@cache
def kinds() -> dict[str, str]:
    """Every registered kind and its ``module:Class`` (the first registration of a name wins)."""
    found: dict[str, str] = {}
    for point in entry_points(group=GROUP):
        found.setdefault(point.name, point.value)
    return found


def agent_class(kind: str) -> type[Agent]:
    """The class registered for an agent ``kind``, or named by a ``module:Class`` path.

    Raises:
        UnknownNameError: no such kind (the message lists the registered ones).
        InvalidValueError: the path names something that is not an Agent subclass.
    """
    from .agent import Agent

    path = kinds().get(kind, kind)
    module, _, name = path.partition(":")
    if not name:
        raise UnknownNameError(
            "agent kind", kind, sorted(kinds()), f" (or a module:Class path; entry points {GROUP})"
        )
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise InvalidValueError(f"agent kind {kind!r}: cannot load {path}: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, Agent)):
        raise InvalidValueError(f"agent kind {kind!r}: {path} is not an Agent subclass")
    return cls


__all__ = ["GROUP", "agent_class", "kinds"]
