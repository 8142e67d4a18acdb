"""mobman's distributed system, floor by floor (docs/architecture.md).

- :mod:`agents.runtime`: envelopes, keys, the bus, the agent base, directory, clocks, swarms;
- :mod:`agents.control`: navigation, vision, the HRI laws, limits, the world model (pure);
- :mod:`agents.robot`: the six agents, their protocol and streams, drivers, world specs;
- :mod:`agents.logs`: MCAP recording, reading and replay;
- :mod:`agents.virtual`: the virtual robot behind the driver interfaces;
- :mod:`agents.mission`: mission files, their swarm, the run and its report;
- :mod:`agents.tools`: the ``mobman`` command line, the REPL, plots.

The names below are loaded on first use, so that ``import agents.runtime`` does not load the
floors above it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from agents._lazy import lazy_exports

_EXPORTS = {  # module: the names it gives
    "agents.errors": (
        "AgentError",
        "FileError",
        "MissionFileError",
        "NoReply",
        "ReplyError",
        "SwarmFileError",
    ),
    "agents.runtime": (
        "Agent",
        "AgentState",
        "Bus",
        "Content",
        "Directory",
        "Envelope",
        "Key",
        "LocalBus",
        "LocalHub",
        "Performative",
        "SimClock",
        "Swarm",
        "SwarmSpec",
        "WallClock",
        "ZenohBus",
        "load_swarm",
    ),
    "agents.robot": (
        "HARA",
        "HMRA",
        "LARA",
        "LMRA",
        "SA",
        "VSA",
        "GraspMission",
        "Pose3D",
        "WorldSpec",
    ),
    "agents.logs": ("Recorder", "Replayer", "iter_log", "log_info"),
    "agents.virtual": ("SimAgent", "VirtualRobot"),
    "agents.mission": (
        "Mission",
        "MissionReport",
        "MissionRun",
        "Outcome",
        "find_mission",
        "load_mission",
        "swarm_for",
    ),
}

if TYPE_CHECKING:
    from agents.errors import (
        AgentError,
        FileError,
        MissionFileError,
        NoReply,
        ReplyError,
        SwarmFileError,
    )
    from agents.logs import Recorder, Replayer, iter_log, log_info
    from agents.mission import (
        Mission,
        MissionReport,
        MissionRun,
        Outcome,
        find_mission,
        load_mission,
        swarm_for,
    )
    from agents.robot import HARA, HMRA, LARA, LMRA, SA, VSA, GraspMission, Pose3D, WorldSpec
    from agents.runtime import (
        Agent,
        AgentState,
        Bus,
        Content,
        Directory,
        Envelope,
        Key,
        LocalBus,
        LocalHub,
        Performative,
        SimClock,
        Swarm,
        SwarmSpec,
        WallClock,
        ZenohBus,
        load_swarm,
    )
    from agents.virtual import SimAgent, VirtualRobot

__all__ = [
    "Agent",
    "AgentError",
    "AgentState",
    "Bus",
    "Content",
    "Directory",
    "Envelope",
    "FileError",
    "GraspMission",
    "HARA",
    "HMRA",
    "Key",
    "LARA",
    "LMRA",
    "LocalBus",
    "LocalHub",
    "Mission",
    "MissionFileError",
    "MissionReport",
    "MissionRun",
    "NoReply",
    "Outcome",
    "Performative",
    "Pose3D",
    "Recorder",
    "Replayer",
    "ReplyError",
    "SA",
    "SimAgent",
    "SimClock",
    "Swarm",
    "SwarmFileError",
    "SwarmSpec",
    "VSA",
    "VirtualRobot",
    "WallClock",
    "WorldSpec",
    "ZenohBus",
    "find_mission",
    "iter_log",
    "load_mission",
    "load_swarm",
    "log_info",
    "swarm_for",
]

__getattr__ = lazy_exports(__name__, _EXPORTS)
