"""Pure control, on arrays: navigation, the vision pipeline, the HRI laws, limits, world model.

No bus and no I/O: each part takes readings and returns commands or estimates, so it is
tested on its own and reused by any agent. Imports kinematics and the ground floor
(:mod:`agents.errors`) only, never :mod:`agents.runtime`.
"""

from .hri import HRIController, HRIStep
from .limits import MotionLimits, TwistLimiter
from .navigation import DynamicWindow, NavigationStatus, Navigator, points_from_ranges
from .vision import PinholeCamera, locate_box
from .world_model import ObstacleMap

__all__ = [
    "DynamicWindow",
    "HRIController",
    "HRIStep",
    "MotionLimits",
    "NavigationStatus",
    "Navigator",
    "ObstacleMap",
    "PinholeCamera",
    "TwistLimiter",
    "locate_box",
    "points_from_ranges",
]
