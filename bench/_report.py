"""What every bench script ends with: its figures one a line, then one JSON object."""

from __future__ import annotations

import json
from typing import Any


def report(figures: dict[str, Any]) -> None:
    """Print each figure (but the goals) aligned, then all of them as the last line, JSON."""
    width = max(len(key) for key in figures) + 2
    for key, value in figures.items():
        if key != "goals":
            print(f"{key:{width}s}{value}")
    print(json.dumps(figures))
