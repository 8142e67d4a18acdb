"""The HRI trace of a collaborative run: one row per step of LARA's loop, as CSV.

Written by :class:`Trace` (``mobman launch --trace``) and read back by :func:`read_trace`
(``mobman plot hri``, the benchmarks): the columns are :data:`TRACE_COLUMNS`, in SI units.
"""

from __future__ import annotations

import csv
import math
import threading
from pathlib import Path

import numpy as np

from agents.errors import FileError
from agents.robot.protocol import PersonStarted
from agents.robot.streams import HRIState, HumanForce

from .truth import Truth

TRACE_COLUMNS = (
    "t dx dy dz fx fy fz vx vy wz base_x base_y base_theta human_fx human_fy human_fz".split()
)


class Trace:
    """The HRI loop's steps joined with the ground truth and the person's force (SI units).

    One row per step, ``t`` [s] from the person's start; the base pose is the simulator's
    truth, the human force the person's, in the world frame.
    """

    def __init__(self, truth: Truth) -> None:
        """``truth``: where the run keeps the simulator's newest ground truth."""
        self.truth = truth
        self.rows: list[tuple[float, ...]] = []
        self.releases: list[float] = []
        self._start: int | None = None
        self._human = (0.0, 0.0, 0.0)
        self._stops = 0
        self._stopped = False
        self._lock = threading.Lock()

    def start(self, started: PersonStarted) -> None:
        """The person started: rows from now on."""
        self.releases = list(started.releases)
        self._start = started.stamp

    def on_person(self, _key: str, person: HumanForce) -> None:
        """The person's newest force."""
        self._human = person.force

    def on_step(self, _key: str, step: HRIState) -> None:
        """One HRI step: a row."""
        if self._start is None or step.stamp < self._start:
            return
        truth = self.truth.pose
        pose = (0.0, 0.0, 0.0) if truth is None else (truth.x, truth.y, truth.theta)
        row = (
            (step.stamp - self._start) * 1e-9,
            *step.displacement,
            *step.force,
            *step.twist,
            *pose,
            *self._human,
        )
        with self._lock:
            self.rows.append(row)
            if step.stopped and not self._stopped:
                self._stops += 1
            self._stopped = step.stopped

    def peak_speed(self) -> float:
        """The largest commanded planar speed [m/s]."""
        vx, vy = TRACE_COLUMNS.index("vx"), TRACE_COLUMNS.index("vy")
        with self._lock:
            return max((math.hypot(r[vx], r[vy]) for r in self.rows), default=0.0)

    def stops(self) -> int:
        """Protective stops seen."""
        return self._stops

    def write(self, path: Path) -> None:
        """CSV with a header row (:data:`TRACE_COLUMNS`); :func:`read_trace` reads it back."""
        path.parent.mkdir(parents=True, exist_ok=True)
        with self._lock, open(path, "w", newline="", encoding="utf-8") as out:
            writer = csv.writer(out)
            writer.writerow(TRACE_COLUMNS)
            writer.writerows([f"{v:.9g}" for v in row] for row in self.rows)


def read_trace(path: str | Path) -> dict[str, np.ndarray]:
    """A trace written by :meth:`Trace.write`, as columns (:data:`TRACE_COLUMNS`).

    Raises:
        FileError: the file cannot be read, has no rows, or lacks a column.
    """
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise FileError(str(path), None, None, f"cannot read the trace: {exc}") from None
    if len(rows) < 2:
        raise FileError(str(path), None, None, "no rows in the trace")
    header = rows[0]
    missing = [name for name in TRACE_COLUMNS if name not in header]
    if missing:
        raise FileError(str(path), 1, None, f"not a trace: no column {', '.join(missing)}")
    try:
        data = np.array(rows[1:], dtype=float)
    except ValueError as exc:
        raise FileError(str(path), None, None, f"a row that is not numbers: {exc}") from None
    return {name: data[:, i] for i, name in enumerate(header)}


__all__ = ["TRACE_COLUMNS", "Trace", "read_trace"]
