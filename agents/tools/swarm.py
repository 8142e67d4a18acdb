"""``mobman agent``, ``swarm``, ``router``, ``schema``: the runtime from the command line."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Annotated

import typer

from ._common import ERRORS, JsonOption, app, console, fail, print_json


@app.command("agent")
def agent_command(
    name: Annotated[str, typer.Argument(help="The agent's name in the swarm file.")],
    config: Annotated[Path, typer.Option("--config", "-c", help="Swarm file naming the agent.")],
    profile: Annotated[
        str | None, typer.Option(help="Zenoh profile: local, client, router or a .json5.")
    ] = None,
    connect: Annotated[
        list[str] | None, typer.Option(help="Endpoint to connect to (repeatable).")
    ] = None,
) -> None:
    """Run one agent in this process until Ctrl-C or SIGTERM (for multi-machine setups)."""
    from agents.runtime import load_swarm, run_agent

    try:
        spec = load_swarm(config)
        if profile is not None:
            spec = spec.model_copy(update={"profile": profile})
        spec.agent(name)
    except ERRORS as exc:
        raise fail(exc) from None
    raise typer.Exit(run_agent(spec, name, connect or None))


@app.command("swarm")
def swarm_command(
    config: Annotated[Path, typer.Argument(help="Swarm file: robot, profile, agents.")],
    timeout: Annotated[float, typer.Option(help="Seconds to wait for all agents.")] = 10.0,
    json_out: JsonOption = False,
) -> None:
    """Start every agent of a swarm file, one process each, until Ctrl-C."""
    from agents.runtime import Swarm, load_swarm

    try:
        spec = load_swarm(config)
    except ERRORS as exc:
        raise fail(exc) from None
    swarm = Swarm(spec, config)
    swarm.forward_signals()
    summary = swarm.start(timeout)
    if summary.alive_after is None:
        console.print(
            f"[red]not all agents came up within {timeout} s:[/red] alive {sorted(swarm.alive())}"
        )
    else:
        console.print(
            f"{len(spec.agents)} agents alive after {summary.alive_after:.2f} s; Ctrl-C stops them"
        )
        if summary.waiting:
            console.print(f"[yellow]still waiting for inputs:[/yellow] {summary.waiting_text()}")
        swarm.wait()
    summary = swarm.stop()
    if json_out:
        print_json(
            {
                "agents": summary.agents,
                "alive_after": summary.alive_after,
                "ready_after": summary.ready_after,
                "waiting": summary.waiting,
                "stopped_after": summary.stopped_after,
                "exit_codes": summary.exit_codes,
                "killed": summary.killed,
                "lost": summary.lost,
            }
        )
    else:
        console.print(f"stopped in {summary.stopped_after:.2f} s; exit codes {summary.exit_codes}")
    raise typer.Exit(0 if summary.alive_after is not None else 4)


@app.command("router")
def router_command(
    listen: Annotated[
        list[str] | None, typer.Option(help="Endpoint to listen on (repeatable).")
    ] = None,
) -> None:
    """Run a Zenoh router (no zenohd binary needed) until Ctrl-C or SIGTERM."""
    from agents.runtime import on_signals
    from agents.runtime.bus import open_router

    endpoints = listen or ["tcp/0.0.0.0:7447"]
    session = open_router(endpoints)
    stop = threading.Event()
    on_signals(stop.set)
    console.print(f"router {session.zid()} listening on {', '.join(endpoints)}", highlight=False)
    stop.wait()
    session.close()


@app.command("schema")
def schema_command(
    kind: Annotated[str | None, typer.Argument(help="One content kind (default: all).")] = None,
) -> None:
    """Print the JSON schemas of the envelope and of every content kind."""
    import agents.robot.protocol  # noqa: F401 - registers its contents
    import agents.robot.streams  # noqa: F401
    import agents.runtime.testing  # noqa: F401
    from agents.runtime import Content, Envelope, content_class

    if kind is not None:
        try:
            print(json.dumps(content_class(kind).model_json_schema(), indent=2))
        except ERRORS as exc:
            raise fail(exc) from None
        return
    schemas = {"Envelope": Envelope.model_json_schema()}
    schemas.update(
        {name: model.model_json_schema() for name, model in sorted(Content.registry.items())}
    )
    print(json.dumps(schemas, indent=2))


__all__ = ["agent_command", "router_command", "schema_command", "swarm_command"]
