"""Message logs: record every message on a robot's keys to MCAP, read it back, replay it.

:class:`Recorder` writes, :func:`iter_log` and :func:`log_info` read (a file cut short reads
up to its last chunk), :class:`Replayer` puts a log back on the bus with its timing, and
:mod:`.foxglove` holds the pieces of Foxglove's messages a view of the robot is made of.

Names load on first use (:mod:`agents._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    ".foxglove": ("FoxgloveMessage", "TF_TOPIC", "Translator"),
    ".reader": ("LogMessage", "LogReading", "iter_log", "log_info", "log_metadata", "read_log"),
    ".recorder": ("Recorder",),
    ".replay": ("Replayer", "ReplayStats"),
}

if TYPE_CHECKING:
    from .foxglove import TF_TOPIC, FoxgloveMessage, Translator
    from .reader import LogMessage, LogReading, iter_log, log_info, log_metadata, read_log
    from .recorder import Recorder
    from .replay import Replayer, ReplayStats

__all__ = [
    "FoxgloveMessage",
    "LogMessage",
    "LogReading",
    "Recorder",
    "ReplayStats",
    "Replayer",
    "TF_TOPIC",
    "Translator",
    "iter_log",
    "log_info",
    "log_metadata",
    "read_log",
]
__getattr__ = lazy_exports(__name__, _EXPORTS)
