"""The robot: the six agents of Hentout et al., their protocol and streams, drivers, world.

SA (:mod:`.sa`), HMRA (:mod:`.hmra`), HARA (:mod:`.hara`), VSA (:mod:`.vsa`), LMRA
(:mod:`.lmra`) and LARA (:mod:`.lara`, with the HRI loop of :mod:`.hri_loop`) exchange the
messages of :mod:`.protocol` (Fig. 6) and read the streams of :mod:`.streams`; the low-level
agents reach the robot's parts through the interfaces of :mod:`.drivers`. The agent kinds are
registered as ``mobman.agents`` entry points (``pyproject.toml``), so that the runtime below
never names them. World specs (:mod:`.world`) and the range sensors' layout
(:mod:`.sensors`) describe what the agents and the virtual robot both work with.

Names load on first use (:mod:`agents._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    ".drivers": ("ArmDriver", "BaseDriver", "GripperDriver", "RangeDriver", "SEADriver"),
    ".hara": ("HARA",),
    ".hmra": ("HMRA",),
    ".lara": ("LARA",),
    ".lmra": ("LMRA",),
    ".protocol": ("FIG6", "GraspMission", "MissionAccomplished", "MissionImpossible", "Pose3D"),
    ".sa": ("SA",),
    ".sensors": ("RangeSensorRing", "RangeSensors"),
    ".vsa": ("VSA",),
    ".world": ("ObjectSpec", "ObstacleSpec", "WorldSpec"),
}

if TYPE_CHECKING:
    from .drivers import ArmDriver, BaseDriver, GripperDriver, RangeDriver, SEADriver
    from .hara import HARA
    from .hmra import HMRA
    from .lara import LARA
    from .lmra import LMRA
    from .protocol import FIG6, GraspMission, MissionAccomplished, MissionImpossible, Pose3D
    from .sa import SA
    from .sensors import RangeSensorRing, RangeSensors
    from .vsa import VSA
    from .world import ObjectSpec, ObstacleSpec, WorldSpec

__all__ = [
    "ArmDriver",
    "BaseDriver",
    "FIG6",
    "GraspMission",
    "GripperDriver",
    "HARA",
    "HMRA",
    "LARA",
    "LMRA",
    "MissionAccomplished",
    "MissionImpossible",
    "ObjectSpec",
    "ObstacleSpec",
    "Pose3D",
    "RangeDriver",
    "RangeSensorRing",
    "RangeSensors",
    "SA",
    "SEADriver",
    "VSA",
    "WorldSpec",
]
__getattr__ = lazy_exports(__name__, _EXPORTS)
