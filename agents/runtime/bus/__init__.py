"""The bus: typed publish/subscribe and inbox messaging, over Zenoh or in memory.

Agents and tools see :class:`Bus`; :class:`ZenohBus` is the transport of real processes
(``_zenoh.py`` is the only module of mobman that imports zenoh), :class:`LocalBus` the
in-memory one for unit tests of agent logic.
"""

from agents.runtime.keys import key_matches

from ._base import Bus, Counters, Handle, Latest, Release, check_key, in_handler
from ._local import LocalBus, LocalHub
from ._zenoh import ZenohBus, open_router, zenoh_config

__all__ = [
    "Bus",
    "Counters",
    "Handle",
    "Latest",
    "LocalBus",
    "LocalHub",
    "Release",
    "ZenohBus",
    "check_key",
    "in_handler",
    "key_matches",
    "open_router",
    "zenoh_config",
]
