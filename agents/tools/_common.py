"""What every verb group of the command line shares: the app, the console, options, errors."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from agents.errors import AgentError
from kinematics.errors import KinematicsError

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


def fail(exc: BaseException, out: Console | None = None) -> typer.Exit:
    """Print ``exc`` as an error line; the exit (code 2, a bad input) to raise."""
    (out or console).print(f"[red]error:[/red] {exc}", highlight=False)
    return typer.Exit(2)


def table(title: str, *columns: str) -> Table:
    """A rich table with these column headers (a header ending in ``>`` is right-aligned)."""
    out = Table(title=title)
    for column in columns:
        right = column.endswith(">")
        out.add_column(column.rstrip(">"), justify="right" if right else "left")
    return out


def print_json(summary: Any) -> None:
    """One line of JSON, the last of the output (``--json``)."""
    print(json.dumps(summary))


__all__ = [
    "DEFAULT_CONNECT",
    "ERRORS",
    "NUMBERS",
    "ConnectOption",
    "JsonOption",
    "ProfileOption",
    "app",
    "console",
    "fail",
    "print_json",
    "table",
]
