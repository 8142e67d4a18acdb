"""What the generators of mission benchmarks share: the robot, the cube, the start, a frame.

A generated setup stands in a :class:`Facing` frame (its centre out from the start along u,
v to its left); :func:`mission_file` makes the mission file every such bench launches.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "configs" / "robuter_ulm.yaml"
CUBE = 0.04  # [m] the side of every generated cube
START_ARM = {  # the paper's start of the arm (its Table I pose)
    "pose": {
        "position": [51.63, -10.85, 66.5],
        "length_unit": "cm",
        "euler": {"seq": "ZXZ", "deg": [-90, -90, -90]},
    }
}


def rounded(value: float) -> float:
    """``value`` [m] to a tenth of a millimetre, as a generated file writes it."""
    return round(float(value), 4)


class Facing:
    """A setup's frame: its centre ``d`` [m] from the start at bearing ``angle`` [rad]; u away
    from the start, v to its left."""

    def __init__(self, angle: float, d: float) -> None:
        """From a bearing [rad] and a distance [m]."""
        self.angle, self.d = angle, d
        self.u = np.array([math.cos(angle), math.sin(angle)])
        self.v = np.array([-self.u[1], self.u[0]])

    @classmethod
    def random(cls, rng: np.random.Generator, near: float, far: float) -> Facing:
        """A bearing drawn from all round, then a distance in [``near``, ``far``] [m]."""
        angle = float(rng.uniform(-math.pi, math.pi))
        return cls(angle, float(rng.uniform(near, far)))

    def at(self, along: float, left: float) -> tuple[float, float]:
        """The world point [m] ``along`` beyond the centre (away from the start), ``left`` of it."""
        x, y = (self.d + along) * self.u + left * self.v
        return (rounded(x), rounded(y))

    def box(
        self, along: float, left: float, half_along: float, half_left: float
    ) -> list[list[float]]:
        """A rectangle's vertices [m], its sides along u and v."""
        return [
            list(self.at(along + a * half_along, left + b * half_left))
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]


def mission_file(
    name: str,
    description: str,
    obstacles: list[dict[str, Any]],
    objects: list[dict[str, Any]],
    mission: dict[str, Any],
    timeout: float = 600,
) -> dict[str, Any]:
    """A mission file: the robot, the world, the paper's start at the origin, ``--speed 5``."""
    return {
        "name": name,
        "description": description,
        "robot": str(ROBOT),
        "world": {"obstacles": obstacles, "objects": objects},
        "start": {"base": {"x": 0, "y": 0, "theta": 0}, "arm": START_ARM},
        "mission": mission,
        "speed": 5,
        "timeout": timeout,
    }
