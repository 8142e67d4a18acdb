"""What the settings of every agent of the robot have in common (a swarm file's ``settings``)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from agents.runtime import Agent

from .world import ObstacleSpec


class RobotSettings(Agent.Settings):
    """An agent of the robot: it reads the robot file (geometry, limits, sensors, camera)."""

    robot_config: Path


class MapSettings(RobotSettings):
    """An agent that places the base: the known map and the clearance kept around the base."""

    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    clearance: float = Field(default=0.05, ge=0, description="[m] around the footprint")


__all__ = ["MapSettings", "RobotSettings"]
