"""The handle's reading at rest, taken once at the start and subtracted from then on.

The springs carry the platform and the handle: at rest, with nobody touching it, the delta reads
their weight (a force up, a sag down). Left in, it would turn the base by the z law and bias
every push. A tare averages ``samples`` consecutive still readings (each force within
``tolerance`` of the first of the run); it refuses a force above ``limit`` (a hand on the handle
at start) and starts over, so that a push is never taken for the rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Tare:
    """The offsets of the displacement [m] and the force [N] at rest, once known."""

    samples: int  # consecutive still readings averaged
    tolerance: float = 0.5  # [N] a still reading's force is this close to the run's first
    limit: float = 20.0  # [N] the most it tares
    displacement: np.ndarray | None = None  # (3,) [m], once tared
    force: np.ndarray | None = None  # (3,) [N], once tared
    refused: int = 0  # runs of still readings above the limit
    _run: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)

    @property
    def done(self) -> bool:
        """The offsets are known."""
        return self.force is not None

    def add(self, displacement: np.ndarray, force: np.ndarray) -> str:
        """Take one reading at rest; '' once tared, else why not yet."""
        d, f = np.asarray(displacement, dtype=float), np.asarray(force, dtype=float)
        if not (np.isfinite(d).all() and np.isfinite(f).all()):
            self._run = []
            return "taring: the handle's reading is non-finite"
        if self._run and float(np.linalg.norm(f - self._run[0][1])) > self.tolerance:
            self._run = []
        self._run.append((d, f))
        if len(self._run) < self.samples:
            return "taring: keep the handle still"
        mean_d = np.mean([r[0] for r in self._run], axis=0)
        mean_f = np.mean([r[1] for r in self._run], axis=0)
        self._run = []
        if float(np.linalg.norm(mean_f)) > self.limit:
            self.refused += 1
            return (
                f"taring: {np.linalg.norm(mean_f):.0f} N on the handle, more than its weight "
                f"({self.limit:.0f} N at most): let go of it"
            )
        self.displacement, self.force = mean_d, mean_f
        return ""

    def describe(self) -> str:
        """What was tared, for a status line."""
        if self.displacement is None or self.force is None:
            return "not tared yet"
        return (
            f"tared the handle at rest: {np.linalg.norm(self.force):.1f} N, "
            f"{np.linalg.norm(self.displacement) * 1e3:.2f} mm"
        )

    def apply(self, displacement: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The readings less the offsets (unchanged before the tare)."""
        if self.displacement is None or self.force is None:
            return displacement, force
        return displacement - self.displacement, force - self.force
