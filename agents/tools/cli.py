"""The ``mobman`` command line: one module per verb group, put together here.

``arm`` (:mod:`.arm`); ``agent``, ``swarm``, ``router``, ``schema`` (:mod:`.swarm`);
``launch``, ``validate``, ``missions``, ``init`` (:mod:`.missions`); ``log``, ``replay``,
``record`` (:mod:`.logs`); ``repl`` (:mod:`.repl`); ``view`` (:mod:`.view`); ``plot``
(:mod:`.plots`). Each imports
what its commands need when they run, so that ``mobman --help`` starts at once.
"""

from __future__ import annotations

from . import arm, logs, missions, plots, repl, swarm, view
from ._common import app

VERB_GROUPS = (arm, swarm, missions, logs, repl, view, plots)  # registered on ``app`` when imported


def main() -> None:
    """Entry point."""
    app()


if __name__ == "__main__":
    main()

__all__ = ["VERB_GROUPS", "app", "main"]
