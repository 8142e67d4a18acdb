"""What every verb group of the command line shares: the app, the console, options, errors."""

from __future__ import annotations

import ipaddress
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from agents.errors import AgentError, SwarmStartError
from kinematics.errors import KinematicsError

if TYPE_CHECKING:
    from agents.runtime import Credential, ZenohBus

app = typer.Typer(help="mobman: coordinated control of mobile manipulators.", no_args_is_help=True)
console = Console()
NUMBERS = {"ignore_unknown_options": True}  # so that -90 is a number, not an option
ERRORS = (AgentError, KinematicsError)  # what a command reports as a bad input (exit 2)
DEFAULT_CONNECT = "tcp/127.0.0.1:7447"  # where a launcher with --idle, and a router, listen

JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object as the last line.")]
ProfileOption = Annotated[
    str, typer.Option(help="Zenoh profile: local, client, router, or a .json5 file.")
]
ConnectOption = Annotated[list[str] | None, typer.Option(help="Endpoint (repeatable).")]
CredentialsOption = Annotated[
    Path | None,
    typer.Option(
        "--credentials",
        help="A credential file or a swarm's keyring directory (default: $MOBMAN_CREDENTIALS, "
        "or the keyring the launcher on the endpoint left for this user).",
    ),
]


def tool_credential(
    identity: str, connect: list[str] | None, credentials: Path | None
) -> Credential | None:
    """The credential ``identity`` (a tool) joins the swarm on ``connect`` with, if it has one."""
    from agents.runtime import find_credential

    return find_credential(identity, (connect or [DEFAULT_CONNECT])[0], credentials)


def is_loopback(endpoint: str) -> bool:
    """The endpoint (``tcp/HOST:PORT``) is on this machine only (a host name may not be)."""
    host = endpoint.partition("/")[2].rpartition(":")[0].strip("[]")
    try:
        return host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def tool_bus(
    identity: str,
    robot: str | None,
    default_robot: str,
    profile: str,
    connect: list[str] | None,
    credentials: Path | None,
    now: Callable[[], int] = time.time_ns,
    rendezvous: bool = False,
    downsample: dict[str, float] | None = None,
) -> ZenohBus:
    """A tool's bus on a running swarm, authenticated as ``identity`` where there is a keyring.

    The robot is ``robot``, else the credential's, else ``default_robot``. ``rendezvous``: where
    nothing listens on a loopback endpoint and no keyring was found, this tool becomes the
    rendezvous (a router listening there), so that replay, record, view and repl meet in any
    order. Its session ends with the tool's. ``downsample``: key -> the most Hz taken in.

    Raises:
        CredentialError: a credential named but unreadable or too open.
        SwarmStartError: the swarm cannot be reached, or refused this session.
    """
    from agents.runtime import ZenohBus

    endpoints = connect or [DEFAULT_CONNECT]
    credential = tool_credential(identity, endpoints, credentials)
    name = robot or (credential.robot if credential is not None else default_robot)
    try:
        return ZenohBus(
            name,
            identity,
            profile=profile,
            connect=endpoints,
            now=now,
            credential=credential,
            downsample=downsample,
        )
    except AgentError:
        raise
    except Exception as exc:  # noqa: BLE001 - zenoh's own error when nobody answers or refuses
        if rendezvous and credential is None and all(is_loopback(e) for e in endpoints):
            return _rendezvous(name, identity, endpoints, now, profile, downsample)
        hint = (
            f"; no credentials for {identity!r} were found (a secured swarm refuses a session "
            "without them: give --credentials runs/<run>/credentials)"
            if credential is None
            else ""
        )
        raise SwarmStartError(f"cannot reach the swarm on {', '.join(endpoints)}{hint}") from exc


def _rendezvous(
    robot: str,
    identity: str,
    endpoints: list[str],
    now: Callable[[], int],
    profile: str,
    downsample: dict[str, float] | None = None,
) -> ZenohBus:
    """A bus that is the router on ``endpoints``, or, if another tool got there first, its client.

    Raises:
        SwarmStartError: neither listening nor connecting works.
    """
    from agents.runtime import ZenohBus

    try:
        return ZenohBus(
            robot,
            identity,
            profile="router",
            connect=[],
            listen=endpoints,
            now=now,
            downsample=downsample,
        )
    except Exception:  # noqa: BLE001 - the port was taken meanwhile: another tool's router
        pass
    try:
        return ZenohBus(
            robot, identity, profile=profile, connect=endpoints, now=now, downsample=downsample
        )
    except Exception as exc:  # noqa: BLE001
        raise SwarmStartError(f"cannot listen nor connect on {', '.join(endpoints)}") from exc


def fail(exc: BaseException, out: Console | None = None) -> typer.Exit:
    """Print ``exc`` as an error line; the exit (code 2, a bad input) to raise."""
    (out or console).print(f"[red]error:[/red] {escape(str(exc))}", highlight=False, soft_wrap=True)
    return typer.Exit(2)


def table(title: str, *columns: str) -> Table:
    """A rich table with these column headers (a header ending in ``>`` is right-aligned)."""
    out = Table(title=title)
    for column in columns:
        right = column.endswith(">")
        out.add_column(column.rstrip(">"), justify="right" if right else "left")
    return out


def print_json(summary: Any) -> None:
    """One line of JSON, the last of the output (``--json``): NaN and infinities become null."""
    print(json.dumps(_finite(summary), allow_nan=False))


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


__all__ = [
    "DEFAULT_CONNECT",
    "ERRORS",
    "NUMBERS",
    "ConnectOption",
    "CredentialsOption",
    "JsonOption",
    "ProfileOption",
    "app",
    "console",
    "fail",
    "is_loopback",
    "print_json",
    "table",
    "tool_bus",
    "tool_credential",
]
