"""The top floor: the ``mobman`` command line (one module per verb group), the REPL, plots.

Nothing below imports it. ``agents.tools.cli:app`` is the ``mobman`` console script, and
``python -m agents.tools.cli`` runs it too (so this package imports nothing at import time).
"""

from __future__ import annotations

from typing import Any

__all__ = ["app", "main"]


def __getattr__(name: str) -> Any:
    """``app`` and ``main`` from :mod:`agents.tools.cli`, on first use."""
    if name in __all__:
        from . import cli

        return getattr(cli, name)
    raise AttributeError(f"module 'agents.tools' has no attribute {name!r}")
