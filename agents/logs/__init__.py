"""Message logs: record every message on a robot's keys to MCAP, read it back, replay it.

:class:`Recorder` writes, :func:`iter_log` and :func:`log_info` read (a file cut short reads
up to its last chunk), :class:`Replayer` puts a log back on the bus with its timing, and
:mod:`.foxglove` gives the robot's frames for a 3D view.

Names load on first use (:mod:`agents._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    ".foxglove": ("TF_TOPIC", "Transforms"),
    ".reader": ("LogMessage", "LogReading", "iter_log", "log_info", "read_log"),
    ".recorder": ("Recorder",),
    ".replay": ("Replayer", "ReplayStats"),
}

if TYPE_CHECKING:
    from .foxglove import TF_TOPIC, Transforms
    from .reader import LogMessage, LogReading, iter_log, log_info, read_log
    from .recorder import Recorder
    from .replay import Replayer, ReplayStats

__all__ = [
    "LogMessage",
    "LogReading",
    "Recorder",
    "ReplayStats",
    "Replayer",
    "TF_TOPIC",
    "Transforms",
    "iter_log",
    "log_info",
    "read_log",
]
__getattr__ = lazy_exports(__name__, _EXPORTS)
