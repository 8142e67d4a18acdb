"""How much slower than the machine the tests' time limits were set on this one runs, now.

A time limit in a test bounds a hang, not slowness: each is multiplied by :data:`SLOWDOWN`,
measured once per session (the best of five runs of a small workload of Python, NumPy and
pydantic, against what it took on a two-core CI machine), so a machine three times slower waits
three times longer and never fails for it. The processes a test starts get it in
``MOBMAN_SLOWDOWN`` (the bench scripts scale their own limits by it).
"""

from __future__ import annotations

import os
import time

import numpy as np
from pydantic import BaseModel

REFERENCE = 0.025  # [s] the workload on the CI machine (2 vCPU), 2026-12-17: 0.019-0.035
VARIABLE = "MOBMAN_SLOWDOWN"


class _Reading(BaseModel):
    stamp: int
    q: list[float]


def _workload() -> float:
    """[s] of a fixed mix of interpreted loops, small NumPy products and pydantic parsing."""
    begun = time.perf_counter()
    total = 0
    for i in range(100_000):
        total += i * i % 7
    a = np.arange(9.0).reshape(3, 3)
    for _ in range(2_000):
        a = a @ a / (a.sum() + 1.0)
    payload = b'{"stamp": 1, "q": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]}'
    for _ in range(2_000):
        _Reading.model_validate_json(payload)
    return time.perf_counter() - begun


def _measure() -> float:
    if VARIABLE in os.environ:  # a parent measured it (a test's own subprocess)
        return max(1.0, float(os.environ[VARIABLE]))
    factor = max(1.0, min(_workload() for _ in range(5)) / REFERENCE)
    os.environ[VARIABLE] = f"{factor:.3f}"
    return factor


SLOWDOWN = _measure()


def patience(seconds: float) -> float:
    """``seconds`` [s] of a time limit, on this machine."""
    return seconds * SLOWDOWN


__all__ = ["SLOWDOWN", "patience"]
