"""What every bench script ends with: its figures one a line, then one JSON object.

And what bounds a bench's waits: :func:`patience`.
"""

from __future__ import annotations

import json
import os
from typing import Any


def patience(seconds: float) -> float:
    """A time limit [s] of a bench, on this machine: times ``MOBMAN_SLOWDOWN`` (the tests set it).

    A limit bounds a hang; a slower machine waits longer (tests/slowdown.py).
    """
    return seconds * max(1.0, float(os.environ.get("MOBMAN_SLOWDOWN", "1")))


def report(figures: dict[str, Any]) -> None:
    """Print each figure (but the goals) aligned, then all of them as the last line, JSON."""
    width = max(len(key) for key in figures) + 2
    for key, value in figures.items():
        if key != "goals":
            print(f"{key:{width}s}{value}")
    print(json.dumps(figures))
