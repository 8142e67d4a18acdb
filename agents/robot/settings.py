"""What the settings of every agent of the robot have in common (a swarm file's ``settings``)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from agents.control.arm_planner import ArmPlanner
from agents.control.collision_model import ArmCollision
from agents.control.costmap import CostmapSettings
from agents.control.planner import LatticePlanner
from agents.runtime import Agent
from kinematics import MobileManipulator, drive_from_config
from kinematics.config import MobileManipulatorConfig, load_yaml

from .world import ObjectSpec, ObstacleSpec, WorldSpec


class RobotSettings(Agent.Settings):
    """An agent of the robot: it reads the robot file (geometry, limits, sensors, camera)."""

    robot_config: Path


class WorldSettings(RobotSettings):
    """An agent that knows the world: its obstacles (with heights) and its objects."""

    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    objects: list[ObjectSpec] = Field(default_factory=list)

    def world(self) -> WorldSpec:
        """The obstacles and objects as a world."""
        return WorldSpec(obstacles=self.obstacles, objects=self.objects)

    def arm_planner(
        self, manipulator: MobileManipulator, line_speed: float = 0.05, extra_margin: float = 0.0
    ) -> ArmPlanner:
        """The arm's planner on this world's collision model (the robot file's shapes).

        ``extra_margin`` [m]: kept on top of the robot file's margin (a base placement's, so
        that the grasp still clears from wherever within its tolerance the base stops).
        """
        config = load_yaml(self.robot_config, MobileManipulatorConfig)
        margin = config.collision.si(config.collision.margin) + extra_margin
        collision = ArmCollision(config, manipulator.arm, self.world().solids(), margin=margin)
        acceleration = config.arm.acceleration_limits()
        if acceleration is None:  # none in the file: full speed in half a second
            acceleration = 2.0 * manipulator.arm.max_velocity
        return ArmPlanner(collision, acceleration, line_speed=line_speed)


class MapSettings(WorldSettings):
    """An agent that places the base: the known map and the clearance kept around the base."""

    clearance: float = Field(default=0.05, ge=0, description="[m] around the footprint")
    grasp_slack: float = Field(
        default=0.005,
        ge=0,
        description="[m] a placement's grasp clears by this more than the arm's margin, from "
        "the placement and from its tolerance's corners: the base stops anywhere within it, "
        "and HARA checks again from there",
    )
    reach_tolerance: tuple[float, float] = Field(
        default=(0.03, 0.05),
        description="[m, rad] a New Position counts if the arm reaches from anywhere this "
        "close to it (more than LMRA's goal tolerance)",
    )

    def load(self) -> tuple[MobileManipulator, LatticePlanner]:
        """The robot file's mobile manipulator, and a planner for its base (footprint, drive)."""
        config = load_yaml(self.robot_config, MobileManipulatorConfig)
        manipulator = MobileManipulator.from_schema(config)
        planner = LatticePlanner(
            manipulator.footprint,
            drive_from_config(config.base).holonomic,
            CostmapSettings(clearance=self.clearance),
        )
        return manipulator, planner


__all__ = ["MapSettings", "RobotSettings", "WorldSettings"]
