"""Message logs: record every message on a robot's keys to MCAP, read it back, replay it.

:class:`Recorder` writes, :func:`iter_log` and :func:`log_info` read (a file cut short reads
up to its last chunk), :class:`Replayer` puts a log back on the bus with its timing, and
:mod:`.foxglove` gives the robot's frames for a 3D view.
"""

from .foxglove import TF_TOPIC, Transforms
from .reader import LogMessage, LogReading, iter_log, log_info, read_log
from .recorder import Recorder
from .replay import Replayer, ReplayStats

__all__ = [
    "TF_TOPIC",
    "LogMessage",
    "LogReading",
    "Recorder",
    "ReplayStats",
    "Replayer",
    "Transforms",
    "iter_log",
    "log_info",
    "read_log",
]
