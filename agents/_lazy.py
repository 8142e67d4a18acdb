"""Package front doors that load their names on first use (the ground floor's one helper).

A package's ``__init__`` lists what it offers and where it lives; ``import agents.robot``
then costs nothing until a name is used, so that an agent loads the modules it needs and not
every sibling's (OpenCV, Pinocchio and MCAP are each a tenth of a second or more).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, exports: dict[str, tuple[str, ...]]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package``: ``exports`` maps each module to its names.

    Module names are relative to ``package`` when they start with a dot.
    """
    where = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        setattr(importlib.import_module(package), name, value)
        return value

    return __getattr__


__all__ = ["lazy_exports"]
