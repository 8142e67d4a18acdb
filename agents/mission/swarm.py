"""The swarm of a mission: the simulator and the six agents, with the mission's settings."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from pydantic import ValidationError

from agents.control.limits import MotionLimits
from agents.runtime import SwarmSpec

from .file import CollaborateTask, Mission, mission_file_error


def swarm_for(mission: Mission, speed: float | None = None, profile: str = "local") -> SwarmSpec:
    """The swarm of a mission: the simulator and the six agents on the robot's clock."""
    spec = mission.file
    robot = str(mission.robot_path)
    obstacles = [o.model_dump() for o in spec.world.obstacles]
    objects = [o.model_dump() for o in spec.world.objects]
    start = spec.start.base.pose()
    defaults: dict[str, tuple[str, dict[str, Any]]] = {
        "sim": (
            "sim",
            {
                "robot_config": robot,
                "world": spec.world.model_dump(),
                "start": start,
                "arm_start": mission.arm_start,
                "speed": spec.speed if speed is None else speed,
                "command_timeout": 0.2,
            },
        ),
        "lmra": (
            "lmra",
            {"robot_config": robot, "start": start, "bounds": spec.world.bounds(start[:2])},
        ),
        "lara": ("lara", {"robot_config": robot}),
        "hmra": ("hmra", {"robot_config": robot, "obstacles": obstacles, "objects": objects}),
        "hara": ("hara", {"robot_config": robot, "obstacles": obstacles, "objects": objects}),
        "vsa": ("vsa", {"robot_config": robot}),
        "sa": ("sa", {"robot_config": robot, "obstacles": obstacles, "objects": objects}),
    }
    if mission.hri is not None:  # collaborative: the simulator, LMRA, LARA and the person
        assert isinstance(spec.mission, CollaborateTask)
        hri = mission.hri
        sim = defaults["sim"][1]
        sim.update(
            person=[segment.model_dump() for segment in spec.mission.person],
            rates={"truth": hri.rate},
        )
        del sim["arm_start"]
        defaults = {
            "sim": defaults["sim"],
            "lmra": (
                "lmra",
                {
                    "robot_config": robot,
                    "start": start,
                    "control_rate": hri.rate,  # the loop's twists reach the wheels at once
                    **asdict(MotionLimits.of_hri(hri)),
                },
            ),
            "lara": ("lara", {"robot_config": robot, "hri": spec.mission.hri}),
        }
    unknown = sorted(set(spec.agents) - set(defaults))
    if unknown:
        raise mission_file_error(
            mission.path, ("agents", unknown[0]), f"no such agent; known: {sorted(defaults)}"
        )
    agents = [
        {"name": name, "kind": kind, "settings": {**settings, **spec.agents.get(name, {})}}
        for name, (kind, settings) in defaults.items()
    ]
    try:
        # --speed 0, as fast as the swarm can: the simulator waits for every agent at each tick
        # (free-running, a still world would go a hundred times faster than its agents think)
        clock = "lockstep" if (spec.speed if speed is None else speed) == 0 else "sim"
        return SwarmSpec.model_validate(
            {"robot": mission.robot_name, "profile": profile, "clock": clock, "agents": agents}
        )
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        index = first["loc"][1] if len(first["loc"]) > 1 else 0
        name = agents[int(index)]["name"] if isinstance(index, int) else "?"
        raise mission_file_error(
            mission.path, ("agents", str(name)), first["msg"].removeprefix("Value error, ")
        ) from None


__all__ = ["swarm_for"]
