"""The virtual robot: the default embedded backend behind the driver interfaces.

:class:`~agents.virtual.sim.SimAgent` (``kind: sim``) steps a :class:`VirtualRobot` (base,
range sensors, arm and gripper or SEA delta, camera) in a world, owns the simulation clock and
publishes the readings that a physical robot's drivers would give (``mm/<robot>/sim/*``).

Names load on first use (:mod:`agents._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    ".person": ("Person", "Segment"),
    ".robot": ("VirtualRobot",),
    ".sim": ("STREAM_RATES", "SimAgent"),
}

if TYPE_CHECKING:
    from .person import Person, Segment
    from .robot import VirtualRobot
    from .sim import STREAM_RATES, SimAgent

__all__ = [
    "Person",
    "STREAM_RATES",
    "Segment",
    "SimAgent",
    "VirtualRobot",
]
__getattr__ = lazy_exports(__name__, _EXPORTS)
