"""``mobman agent``, ``swarm``, ``router``, ``schema``: the runtime from the command line."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from agents.errors import CredentialError, UsageError

from ._common import (
    DEFAULT_CONNECT,
    ERRORS,
    CredentialsOption,
    JsonOption,
    app,
    console,
    fail,
    is_loopback,
    print_json,
    tool_credential,
)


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
    credentials: CredentialsOption = None,
) -> None:
    """Run one agent in this process until Ctrl-C or SIGTERM (for multi-machine setups).

    An agent of a secure swarm (the default) authenticates with its own credential: the file
    ``NAME.json`` from the keyring of the router it joins (``mobman router --config``).
    """
    from agents.runtime import load_swarm, run_agent

    try:
        spec = load_swarm(config)
        if profile is not None:
            spec = spec.model_copy(update={"profile": profile})
        spec.agent(name)
        endpoints = connect or spec.connect or [DEFAULT_CONNECT]
        credential = tool_credential(name, endpoints, credentials) if spec.secure else None
        if spec.secure and credential is None:
            raise CredentialError(
                f"agent {name!r} of a secure swarm needs its credential: --credentials "
                f"<keyring>/{name}.json (from `mobman router --config {config}`)"
            )
    except ERRORS as exc:
        raise fail(exc) from None
    raise typer.Exit(run_agent(spec, name, connect or None, credential))


@app.command("swarm")
def swarm_command(
    config: Annotated[Path, typer.Argument(help="Swarm file: robot, profile, agents.")],
    timeout: Annotated[float, typer.Option(help="Seconds to wait for all agents.")] = 10.0,
    log_dir: Annotated[
        Path | None, typer.Option(help="Where each agent's output goes (NAME.log).")
    ] = None,
    json_out: JsonOption = False,
) -> None:
    """Start every agent of a swarm file, one process each, until Ctrl-C.

    Exit codes: 0 once stopped, 4 if an agent died during start-up or not all came up.
    """
    from agents.runtime import Swarm, load_swarm

    try:
        spec = load_swarm(config)
    except ERRORS as exc:
        raise fail(exc) from None
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
    swarm = Swarm(spec, config, log_dir=log_dir)
    swarm.forward_signals()
    summary = swarm.start(timeout)
    if summary.died is not None:
        console.print(f"[red]{escape(str(summary.died))}[/red]", highlight=False, soft_wrap=True)
    elif summary.alive_after is None:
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
    raise typer.Exit(0 if summary.alive_after is not None and summary.died is None else 4)


@app.command("router")
def router_command(
    listen: Annotated[
        list[str] | None,
        typer.Option(help="Endpoint to listen on (repeatable; default tcp/127.0.0.1:7447)."),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config",
            "-c",
            help="Swarm file: authenticate its agents and tools, enforce its rules.",
        ),
    ] = None,
    credentials: Annotated[
        Path | None,
        typer.Option(help="Where the keyring goes (default: runs/router-<time>/credentials)."),
    ] = None,
    tls_certificate: Annotated[
        Path | None, typer.Option(help="PEM certificate the tls/ endpoints present.")
    ] = None,
    tls_key: Annotated[
        Path | None, typer.Option(help="PEM private key of the certificate.")
    ] = None,
    tls_root_ca: Annotated[
        Path | None, typer.Option(help="PEM CA the clients verify the certificate with.")
    ] = None,
) -> None:
    """Run a Zenoh router (no zenohd binary needed) until Ctrl-C or SIGTERM.

    With --config, a session must authenticate as one of the swarm's identities (the keyring is
    written 0600; copy each agent its own NAME.json) and may do only what the swarm's access
    rules grant. Off loopback it listens only on tls/ endpoints. Without --config it is an open
    router for logs (replay, record), on loopback only.
    """
    from agents.runtime import Keyring, load_swarm, on_signals
    from agents.runtime.bus import open_router
    from agents.runtime.security import TlsFiles, advertise, withdraw

    endpoints = listen or [DEFAULT_CONNECT]
    try:
        tls = _router_tls(endpoints, config, tls_certificate, tls_key)
        keyring = None
        if config is not None:
            spec = load_swarm(config)
            stamp = time.strftime("%Y%m%d-%H%M%S")
            keyring = Keyring.issue(
                credentials or Path("runs") / f"router-{stamp}" / "credentials",
                spec.robot,
                spec.clock_owners(),
                endpoints,
                tls_root_ca=None if tls_root_ca is None else str(tls_root_ca.resolve()),
                inboxes=spec.permissions().inboxes(),
            )
        session = open_router(
            endpoints,
            keyring=keyring,
            tls=None if tls is None else TlsFiles(str(tls[0]), str(tls[1])),
        )
    except ERRORS as exc:
        raise fail(exc) from None
    except Exception as exc:  # noqa: BLE001 - zenoh's error: an endpoint taken, a bad certificate
        raise fail(
            UsageError(f"the router cannot start on {', '.join(endpoints)}: {exc}")
        ) from None
    pointers = [] if keyring is None else advertise(keyring, endpoints)
    stop = threading.Event()
    on_signals(stop.set)
    where = ", ".join(endpoints)
    if keyring is None:
        console.print(
            f"open router {session.zid()} on {where} (no authentication: logs only)",
            highlight=False,
            soft_wrap=True,
        )
    else:
        console.print(
            f"router {session.zid()} on {where} for robot {keyring.robot}; credentials (0600) in "
            f"{keyring.directory}: give each agent its own with --credentials",
            highlight=False,
            soft_wrap=True,
        )
    stop.wait()
    withdraw(pointers)
    session.close()


def _router_tls(
    endpoints: list[str], config: Path | None, certificate: Path | None, key: Path | None
) -> tuple[Path, Path] | None:
    """The certificate and key, checked against the endpoints (UsageError says what is wrong)."""
    for endpoint in endpoints:
        protocol, _, address = endpoint.partition("/")
        loopback = is_loopback(endpoint)
        if not loopback and config is None:
            raise UsageError(
                f"an open router listens on loopback only, not {endpoint}: give --config SWARM"
            )
        if not loopback and protocol != "tls":
            raise UsageError(
                f"refusing to listen on {endpoint} without TLS: use tls/{address} with "
                "--tls-certificate and --tls-key (docs/security.md)"
            )
        if protocol == "tls" and (certificate is None or key is None):
            raise UsageError(f"{endpoint} needs --tls-certificate and --tls-key")
    if certificate is None or key is None:
        return None
    for path in (certificate, key):
        if not path.is_file():
            raise UsageError(f"{path}: no such file")
    return certificate.resolve(), key.resolve()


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
