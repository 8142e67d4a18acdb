"""A scripted person: a force profile on the delta's end effector, in the world frame.

A profile is a list of segments played one after the other: ``push`` (a force along a
direction), ``press`` (down), ``lift`` (up), ``hold`` (keep the last force), ``release`` (let
go: zero at once, so the spring's rebound is the SEA's own). Each segment may ramp from the
previous force over ``ramp`` [s]. The simulator applies the force through the SEA dynamics,
turned into the delta's frame by the base's heading.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from agents.errors import InvalidValueError


class Segment(BaseModel):
    """One part of the profile. ``force`` [N]; ``direction`` (push only, world frame)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    action: Literal["push", "press", "lift", "hold", "release"]
    duration: float = Field(gt=0, description="[s]")
    force: float = Field(default=0.0, ge=0, description="[N]")
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    ramp: float = Field(default=0.0, ge=0, description="[s] from the previous force")

    @model_validator(mode="after")
    def _meaningful(self) -> Segment:
        if self.action in ("push", "press", "lift") and self.force <= 0:
            raise InvalidValueError(f"a {self.action} needs a force > 0 [N]")
        if self.action == "push" and np.linalg.norm(self.direction) < 1e-9:
            raise InvalidValueError("a push needs a non-zero direction")
        if self.ramp > self.duration:
            raise InvalidValueError(
                f"ramp {self.ramp} s is longer than the segment ({self.duration} s)"
            )
        return self


class Person:
    """Plays a profile: :meth:`force` at a time since the start [s]."""

    def __init__(self, segments: list[Segment]) -> None:
        """Args: the segments, in order."""
        self.segments = segments
        self.targets: list[np.ndarray] = []
        last = np.zeros(3)
        for s in segments:
            if s.action == "push":
                direction = np.asarray(s.direction, dtype=float)
                last = s.force * direction / np.linalg.norm(direction)
            elif s.action == "press":
                last = np.array([0.0, 0.0, -s.force])
            elif s.action == "lift":
                last = np.array([0.0, 0.0, s.force])
            elif s.action == "release":
                last = np.zeros(3)
            self.targets.append(last)
        self.duration = float(sum(s.duration for s in segments))

    def force(self, t: float) -> np.ndarray:
        """The force (3,) [N] in the world at ``t`` [s] after the start (zero outside)."""
        begin = 0.0
        previous = np.zeros(3)
        for segment, target in zip(self.segments, self.targets, strict=True):
            if t < begin + segment.duration:
                if t < begin or segment.ramp <= 0 or t >= begin + segment.ramp:
                    return target.copy() if t >= begin else np.zeros(3)
                return previous + (target - previous) * (t - begin) / segment.ramp
            begin += segment.duration
            previous = target
        return np.zeros(3)

    def releases(self) -> list[float]:
        """Times [s] at which a release segment begins (for plots)."""
        out, begin = [], 0.0
        for segment in self.segments:
            if segment.action == "release":
                out.append(begin)
            begin += segment.duration
        return out
