"""The virtual robot: the default embedded backend behind the driver interfaces.

:class:`~agents.virtual.sim.SimAgent` (``kind: sim``) steps a :class:`VirtualRobot` (base,
range sensors, arm and gripper or SEA delta, camera) in a world, owns the simulation clock and
publishes the readings that a physical robot's drivers would give (``mm/<robot>/sim/*``).
"""

from .person import Person, Segment
from .robot import VirtualRobot
from .sim import STREAM_RATES, SimAgent

__all__ = ["STREAM_RATES", "Person", "Segment", "SimAgent", "VirtualRobot"]
