"""The bus: typed publish/subscribe and inbox messaging, over Zenoh or in memory."""

from ._base import (
    Bus,
    Counters,
    Handle,
    Latest,
    LocalBus,
    LocalHub,
    NoReply,
    ZenohBus,
    check_key,
    in_handler,
    key_matches,
    open_hub,
    open_router,
    zenoh_config,
)

__all__ = [
    "Bus",
    "Counters",
    "Handle",
    "Latest",
    "LocalBus",
    "LocalHub",
    "NoReply",
    "ZenohBus",
    "check_key",
    "in_handler",
    "key_matches",
    "open_hub",
    "open_router",
    "zenoh_config",
]
