"""The world of the virtual robot: obstacles with heights, and objects (a mission's ``world``).

An obstacle is a footprint (a circle or a polygon) standing from ``z[0]`` to ``z[1]`` [m] above
the floor: ``height: H`` is ``z: [0, H]``; with neither it stands from the floor to
:data:`FLOOR_TO_CEILING`. An object is a box that rests on the floor or on an obstacle's top.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Iterable
from typing import TYPE_CHECKING, Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, model_validator

from agents.control.placing import half_height
from agents.control.solids import Solid, box_solid, prism_solids, signed_distance
from agents.errors import InvalidValueError
from kinematics import Circle, Polygon, euler_to_matrix
from kinematics.frames import homogeneous, matrix_to_euler
from kinematics.geometry import Prism

if TYPE_CHECKING:
    from agents.control.collision_model import ArmCollision

    from .streams import ObjectPose

MAX_OBSTACLES = 1000  # of a world: a floor plan, not a point cloud (the planner's grid is 10 cm)
MAX_OBJECTS = 100
MAX_VERTICES = 256  # of a polygon
FLOOR_TO_CEILING = 2.5  # [m] the top of an obstacle that gives no height
MAX_HEIGHT = 100.0  # [m] of anything in a world
REST_TOLERANCE = 0.005  # [m] an object rests on a top (or the floor) this close to it


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class _SolidSpec(_Spec):
    """What every obstacle has: a name, and the heights it stands between [m]."""

    name: str | None = Field(default=None, min_length=1, max_length=64)
    height: float | None = Field(default=None, gt=0, le=MAX_HEIGHT, description="[m] floor to top")
    z: tuple[float, float] | None = Field(default=None, description="[m] bottom and top")

    @model_validator(mode="after")
    def _heights(self) -> _SolidSpec:
        if self.height is not None and self.z is not None:
            raise InvalidValueError("give height or z, not both")
        if self.z is not None:
            bottom, top = self.z
            if not 0.0 <= bottom < top <= MAX_HEIGHT:
                raise InvalidValueError(
                    f"z must be [bottom, top] with 0 <= bottom < top, got {self.z}"
                )
        return self

    @property
    def z_range(self) -> tuple[float, float]:
        """(bottom, top) [m] above the floor."""
        if self.z is not None:
            return self.z
        return (0.0, FLOOR_TO_CEILING if self.height is None else self.height)

    @abstractmethod
    def obstacle(self) -> Circle | Polygon:
        """Its footprint, as a kinematics obstacle."""

    def prism(self, index: int) -> Prism:
        """As a solid, named by its ``name`` or by its place in the list."""
        bottom, top = self.z_range
        return Prism(self.obstacle(), bottom, top, self.name or f"obstacle {index}")


class CircleSpec(_SolidSpec):
    """A round obstacle [m]."""

    type: Literal["circle"] = "circle"
    center: tuple[float, float]
    radius: float = Field(gt=0)

    def obstacle(self) -> Circle:
        """As a kinematics obstacle."""
        return Circle(self.center[0], self.center[1], self.radius)


class PolygonSpec(_SolidSpec):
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
    """Obstacles with heights, and the objects that rest on them or on the floor."""

    obstacles: list[ObstacleSpec] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    objects: list[ObjectSpec] = Field(default_factory=list, max_length=MAX_OBJECTS)

    def obstacle_list(self) -> list[Circle | Polygon]:
        """The obstacles' footprints as kinematics shapes (the base's map: all of them)."""
        return [o.obstacle() for o in self.obstacles]

    def prisms(self) -> list[Prism]:
        """The obstacles as solids, with their heights."""
        return [o.prism(i) for i, o in enumerate(self.obstacles)]

    def solids(self) -> list[Solid]:
        """Everything the arm must clear: the obstacles' convex pieces and the objects' boxes."""
        pieces = [piece for prism in self.prisms() for piece in prism_solids(prism)]
        return pieces + [self.object_solid(i) for i in range(len(self.objects))]

    def support_name(self, name: str) -> str | None:
        """The name of what the object ``name`` rests on (None: the floor, or no such object)."""
        for i, spec in enumerate(self.objects):
            if spec.name == name:
                support = self.support_of(i)
                return None if support is None else support.name
        return None

    def seen_at(self, height: float) -> list[Circle | Polygon]:
        """The footprints of the obstacles that stand at ``height`` [m] (a range sensor's)."""
        return [p.shape for p in self.prisms() if p.spans(height)]

    def object_solid(self, index: int) -> Solid:
        """Object ``index`` as a solid box at its pose."""
        spec = self.objects[index]
        return box_solid(spec.name, spec.size, spec.pose())

    def object_at(self, point: tuple[float, float, float], reach: float = 0.03) -> int | None:
        """The index of the object whose centre is nearest ``point`` [m], within ``reach``."""
        gaps = [math.dist(o.position, point) for o in self.objects]
        if not gaps or min(gaps) > reach:
            return None
        return gaps.index(min(gaps))

    def support_of(self, index: int) -> Prism | None:
        """The obstacle object ``index`` rests on (None: the floor, or nothing)."""
        x, y, _ = self.objects[index].position
        return self._top_under(x, y, self.object_bottom(index))

    def object_bottom(self, index: int) -> float:
        """The height [m] of object ``index``'s lowest point."""
        spec = self.objects[index]
        return spec.position[2] - half_height(spec.pose()[:3, :3], spec.size)

    def object_problems(self) -> list[tuple[int, str]]:
        """(index, why) of each object that neither rests on a top or the floor, or overlaps.

        An object rests if its lowest point lies within :data:`REST_TOLERANCE` of the floor or
        of the top of an obstacle under its centre; it overlaps a solid (an obstacle or another
        object) that it enters by more than that.
        """
        problems: list[tuple[int, str]] = []
        for i, spec in enumerate(self.objects):
            problem = self.pose_problem(spec.name, spec.size, spec.pose())
            if problem is not None:
                problems.append((i, problem))
        return problems

    def pose_problem(
        self,
        name: str,
        size: tuple[float, float, float],
        worldMobject: np.ndarray,  # noqa: N803
    ) -> str | None:
        """Why the box ``name`` of ``size`` [m] cannot stand at ``worldMobject``, None if it can.

        It must rest (its lowest point within :data:`REST_TOLERANCE` of the floor or of the
        top of an obstacle under its centre) and enter no solid (an obstacle, or an object
        other than ``name``) by more than that.
        """
        box = box_solid(name, size, worldMobject)
        others = [(p.name, s) for p in self.prisms() for s in prism_solids(p)]
        others += [
            ("object " + o.name, self.object_solid(j))
            for j, o in enumerate(self.objects)
            if o.name != name
        ]
        for label, solid in others:
            depth = -signed_distance(box, solid)
            if depth > REST_TOLERANCE:
                return f"{name} overlaps {label} by {depth:.3f} m"
        x, y = float(worldMobject[0, 3]), float(worldMobject[1, 3])
        bottom = float(worldMobject[2, 3]) - half_height(worldMobject[:3, :3], size)
        if abs(bottom) <= REST_TOLERANCE or self._top_under(x, y, bottom) is not None:
            return None
        tops = [f"{p.name} (top {p.top:g} m)" for p in self.prisms() if p.under(x, y)]
        under = f"; under it: {', '.join(tops)}" if tops else "; nothing is under it"
        return (
            f"{name} does not rest on anything: its bottom is {bottom:.3f} m "
            f"above the floor{under} (within {REST_TOLERANCE} m)"
        )

    def _top_under(self, x: float, y: float, bottom: float) -> Prism | None:
        """The obstacle whose top is within REST_TOLERANCE of ``bottom`` [m] under (x, y)."""
        for prism in self.prisms():
            if abs(prism.top - bottom) <= REST_TOLERANCE and prism.under(x, y):
                return prism
        return None

    def tops(self, name: str) -> list[Prism]:
        """The obstacles called ``name``: what a place ``on: name`` stands on."""
        return [p for p, o in zip(self.prisms(), self.obstacles, strict=True) if o.name == name]

    def obstacle_names(self) -> list[str]:
        """The names the obstacles carry, each once, in order."""
        return list(dict.fromkeys(o.name for o in self.obstacles if o.name is not None))

    def index_of(self, name: str) -> int | None:
        """The index of the object ``name`` (None: no such object)."""
        return next((i for i, o in enumerate(self.objects) if o.name == name), None)

    def moved(self, name: str, worldMobject: np.ndarray) -> WorldSpec:  # noqa: N803
        """This world with the object ``name`` at ``worldMobject`` (4, 4) instead."""
        index = self.index_of(name)
        if index is None:
            raise InvalidValueError(f"no object {name!r} in the world")
        deg = matrix_to_euler("ZYX", worldMobject[:3, :3], degrees=True)
        spec = self.objects[index].model_copy(
            update={
                "position": tuple(float(v) for v in worldMobject[:3, 3]),
                "euler": EulerSpec(seq="ZYX", deg=tuple(float(v) for v in deg)),  # type: ignore[arg-type]
            }
        )
        objects = [*self.objects[:index], spec, *self.objects[index + 1 :]]
        return self.model_copy(update={"objects": objects})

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


def rearranged(world: WorldSpec, collision: ArmCollision, moved: Iterable[ObjectPose]) -> WorldSpec:
    """``world`` with the objects earlier steps put somewhere new, moved in ``collision`` too.

    A name ``world`` has no object of is passed over (it is not this world's to move).
    """
    for placed in moved:
        if world.index_of(placed.name) is not None:
            world = world.moved(placed.name, placed.matrix())
            collision.move_solid(placed.name, placed.matrix())
    return world
