"""The runtime, domain-free: envelopes, keys, the bus, the agent base, directory, clocks, swarms.

It knows no agent, robot or mission by name: agent kinds come from the ``mobman.agents``
entry points (:mod:`agents.runtime.registry`), content kinds from the :class:`Content`
subclasses that are imported. It imports the ground floor (:mod:`agents.errors`,
:mod:`agents.shipped`) and kinematics only, never :mod:`agents.control`; ``bus/_zenoh.py``
is the one module of mobman that imports zenoh.
"""

from .agent import Agent
from .bus import Bus, Handle, Latest, LocalBus, LocalHub, ZenohBus, key_matches
from .clock import Clock, SimClock, WallClock
from .contents import (
    AgentState,
    ClockAck,
    ClockTick,
    Failure,
    Heartbeat,
    Ping,
    Pong,
    Shutdown,
    Status,
    StatusRequest,
)
from .directory import Directory, Member
from .envelope import (
    Content,
    Envelope,
    EnvelopeHeader,
    Performative,
    StreamHeader,
    content_class,
)
from .keys import Key, KeyKind, is_inbox
from .modules import expect_reply
from .permissions import AGENTS, OPERATORS, Grant, Permissions, PermissionTable
from .process import on_signals, run_agent
from .registry import agent_class
from .security import Credential, Keyring, advertised_keyring, find_credential
from .swarm import AgentSpec, LaunchSummary, Swarm, SwarmSpec, free_port, load_swarm
from .timing import RateLoop, cpu_seconds, percentile_us

__all__ = [
    "AGENTS",
    "OPERATORS",
    "Grant",
    "PermissionTable",
    "Permissions",
    "Credential",
    "Keyring",
    "advertised_keyring",
    "find_credential",
    "Agent",
    "AgentSpec",
    "AgentState",
    "Bus",
    "Clock",
    "ClockAck",
    "ClockTick",
    "Content",
    "Directory",
    "Envelope",
    "EnvelopeHeader",
    "Failure",
    "Handle",
    "Heartbeat",
    "Key",
    "KeyKind",
    "LaunchSummary",
    "Latest",
    "LocalBus",
    "LocalHub",
    "Member",
    "Performative",
    "Ping",
    "Pong",
    "RateLoop",
    "Shutdown",
    "SimClock",
    "Status",
    "StatusRequest",
    "StreamHeader",
    "Swarm",
    "SwarmSpec",
    "WallClock",
    "ZenohBus",
    "agent_class",
    "content_class",
    "cpu_seconds",
    "expect_reply",
    "free_port",
    "is_inbox",
    "key_matches",
    "load_swarm",
    "on_signals",
    "percentile_us",
    "run_agent",
]
