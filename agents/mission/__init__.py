"""Missions: a mission file's schema, the swarm that runs it, the run, its report and trace.

:func:`find_mission` and :func:`load_mission` read a file (or a shipped mission by name) into
a :class:`Mission`; :func:`swarm_for` gives the simulator and the six agents it needs;
:class:`MissionRun` runs it to a :class:`MissionReport` with its :class:`Outcome`.

Names load on first use (:mod:`agents._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    ".file": (
        "CollaborateTask",
        "GraspTask",
        "Mission",
        "MissionFile",
        "find_mission",
        "load_mission",
    ),
    ".report": ("BAD_INPUT", "MessageRecord", "MissionReport", "Outcome"),
    ".run": ("MissionRun",),
    ".swarm": ("swarm_for",),
    ".trace": ("TRACE_COLUMNS", "Trace", "read_trace"),
}

if TYPE_CHECKING:
    from .file import CollaborateTask, GraspTask, Mission, MissionFile, find_mission, load_mission
    from .report import BAD_INPUT, MessageRecord, MissionReport, Outcome
    from .run import MissionRun
    from .swarm import swarm_for
    from .trace import TRACE_COLUMNS, Trace, read_trace

__all__ = [
    "BAD_INPUT",
    "CollaborateTask",
    "GraspTask",
    "MessageRecord",
    "Mission",
    "MissionFile",
    "MissionReport",
    "MissionRun",
    "Outcome",
    "TRACE_COLUMNS",
    "Trace",
    "find_mission",
    "load_mission",
    "read_trace",
    "swarm_for",
]
__getattr__ = lazy_exports(__name__, _EXPORTS)
