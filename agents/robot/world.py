"""The world of the virtual robot: floor obstacles and objects (a mission's ``world``)."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat

from kinematics import Circle, Polygon, euler_to_matrix
from kinematics.frames import homogeneous

MAX_OBSTACLES = 1000  # of a world: a floor plan, not a point cloud (the planner's grid is 10 cm)
MAX_OBJECTS = 100
MAX_VERTICES = 256  # of a polygon


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class CircleSpec(_Spec):
    """A round obstacle [m]."""

    type: Literal["circle"] = "circle"
    center: tuple[float, float]
    radius: float = Field(gt=0)

    def obstacle(self) -> Circle:
        """As a kinematics obstacle."""
        return Circle(self.center[0], self.center[1], self.radius)


class PolygonSpec(_Spec):
    """A polygonal obstacle: vertices in order [m]."""

    type: Literal["polygon"] = "polygon"
    vertices: list[tuple[float, float]] = Field(min_length=3, max_length=MAX_VERTICES)

    def obstacle(self) -> Polygon:
        """As a kinematics obstacle."""
        return Polygon(self.vertices)


ObstacleSpec = Annotated[CircleSpec | PolygonSpec, Field(discriminator="type")]


def extent_points(obstacles: list[ObstacleSpec]) -> list[tuple[float, float]]:
    """Points [m] whose bounding box is the obstacles': a polygon's vertices, a circle's box."""
    xy: list[tuple[float, float]] = []
    for spec in obstacles:
        if isinstance(spec, CircleSpec):
            (x, y), r = spec.center, spec.radius
            xy += [(x - r, y - r), (x + r, y + r)]
        else:
            xy += list(spec.vertices)
    return xy


class EulerSpec(_Spec):
    """Orientation as Euler angles with their sequence named (never an unnamed triple)."""

    seq: str = "ZYX"
    deg: tuple[float, float, float] = (0.0, 0.0, 0.0)


class ObjectSpec(_Spec):
    """An object: a box of ``size`` [m] at ``position`` [m] with an orientation, and a colour."""

    name: str = Field(min_length=1, max_length=64)
    position: tuple[float, float, float]
    euler: EulerSpec = EulerSpec()
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        description="[m] along the object's x, y, z"
    )
    color: tuple[int, int, int] = (220, 40, 40)  # RGB

    def pose(self) -> np.ndarray:
        """worldMobject (4, 4)."""
        rotation = euler_to_matrix(self.euler.seq, self.euler.deg, degrees=True)
        return homogeneous(rotation, self.position)


class WorldSpec(_Spec):
    """Floor obstacles and objects."""

    obstacles: list[ObstacleSpec] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    objects: list[ObjectSpec] = Field(default_factory=list, max_length=MAX_OBJECTS)

    def obstacle_list(self) -> list[Circle | Polygon]:
        """The obstacles as kinematics shapes."""
        return [o.obstacle() for o in self.obstacles]

    def bounds(
        self, *points: tuple[float, float], margin: float = 5.0
    ) -> tuple[float, float, float, float]:
        """[m] (xmin, ymin, xmax, ymax) around the obstacles, the objects and ``points``.

        Grown by ``margin`` [m]: the known map a goal must lie in.
        """
        xy = [p[:2] for p in points] + [o.position[:2] for o in self.objects]
        xy += extent_points(self.obstacles)
        xs, ys = [p[0] for p in xy] or [0.0], [p[1] for p in xy] or [0.0]
        return (min(xs) - margin, min(ys) - margin, max(xs) + margin, max(ys) + margin)
