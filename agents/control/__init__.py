"""Pure control, on arrays: navigation, the vision pipeline, the HRI laws, limits, world model.

No bus and no I/O: each part takes readings and returns commands or estimates, so it is
tested on its own and reused by any agent. Imports kinematics and the ground floor
(:mod:`agents.errors`) only, never :mod:`agents.runtime`.

Names load on first use (:mod:`agents._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    ".hri": ("HRIController", "HRIStep"),
    ".limits": ("MotionLimits", "TwistLimiter"),
    ".costmap": ("Costmap", "CostmapSettings"),
    ".navigation": ("FollowerSettings", "NavigationStatus", "PathFollower", "points_from_ranges"),
    ".placement": ("PlacementPlan", "plan_placement"),
    ".planner": ("LatticePlanner", "PlannedPath", "PlannerSettings"),
    ".vision": ("PinholeCamera", "locate_box"),
    ".world_model": ("ObstacleMap",),
}

if TYPE_CHECKING:
    from .costmap import Costmap, CostmapSettings
    from .hri import HRIController, HRIStep
    from .limits import MotionLimits, TwistLimiter
    from .navigation import FollowerSettings, NavigationStatus, PathFollower, points_from_ranges
    from .placement import PlacementPlan, plan_placement
    from .planner import LatticePlanner, PlannedPath, PlannerSettings
    from .vision import PinholeCamera, locate_box
    from .world_model import ObstacleMap

__all__ = [
    "Costmap",
    "CostmapSettings",
    "FollowerSettings",
    "LatticePlanner",
    "HRIController",
    "HRIStep",
    "MotionLimits",
    "NavigationStatus",
    "PathFollower",
    "PlacementPlan",
    "PlannedPath",
    "PlannerSettings",
    "ObstacleMap",
    "PinholeCamera",
    "TwistLimiter",
    "locate_box",
    "plan_placement",
    "points_from_ranges",
]
__getattr__ = lazy_exports(__name__, _EXPORTS)
