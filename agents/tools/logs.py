"""``mobman log info|echo``, ``replay``, ``record``: message logs from the command line."""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from agents.errors import LogError, UsageError

from ._common import (
    DEFAULT_CONNECT,
    ERRORS,
    ConnectOption,
    CredentialsOption,
    JsonOption,
    ProfileOption,
    app,
    console,
    fail,
    print_json,
    table,
    tool_bus,
    tool_credential,
)

DRAIN = 0.5  # [s] a replay waits before closing its session, for the last puts to leave

log_app = typer.Typer(help="Message logs (MCAP): info, echo.", no_args_is_help=True)
app.add_typer(log_app, name="log")
LogArgument = Annotated[Path, typer.Argument(help="An MCAP log.")]


@log_app.command("info")
def log_info_command(log: LogArgument, json_out: JsonOption = False) -> None:
    """Channels, kinds, counts and time span of a log (a cut-short log: up to its last chunk)."""
    from agents.logs import log_info

    try:
        info = log_info(log)
    except ERRORS as exc:
        raise fail(exc) from None
    if info["truncated"]:
        console.print(
            f"[yellow]warning:[/yellow] {log} ends early ({info['truncated']}); "
            f"read up to its last complete chunk",
            highlight=False,
        )
    if json_out:
        print_json(info)
        return
    channels = table(
        f"{log}: {info['messages']} messages, {info['duration_s']:.2f} s",
        "channel (zenoh key)",
        "schema",
        "messages>",
    )
    for topic, channel in sorted(info["channels"].items()):
        channels.add_row(topic, channel["schema"], str(channel["count"]))
    console.print(channels)
    console.print(
        "kinds: " + ", ".join(f"{k} {n}" for k, n in info["kinds"].items()), highlight=False
    )


@log_app.command("echo")
def log_echo_command(
    log: LogArgument,
    key: Annotated[str | None, typer.Option(help="Only keys matching this expression.")] = None,
    kind: Annotated[str | None, typer.Option(help="Only this content kind.")] = None,
) -> None:
    """One JSON message a line (envelopes as the REPL's ``send`` takes them)."""
    from agents.logs import LogReading, iter_log
    from agents.runtime import key_matches

    reading = LogReading()
    try:
        for message in iter_log(log, reading):
            if key is not None and not key_matches(key, message.key):
                continue
            if kind is not None and message.content_kind() != kind:
                continue
            if message.encoding != "json":  # a Foxglove channel (protobuf): for viewers
                continue
            sys.stdout.write(message.data.decode("utf-8", "replace") + "\n")
    except ERRORS as exc:
        raise fail(exc) from None
    if reading.truncated:
        Console(stderr=True).print(f"warning: {log} ends early ({reading.truncated})")


@app.command("replay")
def replay_command(
    log: LogArgument,
    rate: Annotated[float, typer.Option(help="x recorded time; 0: as fast as possible.")] = 1.0,
    start: Annotated[float | None, typer.Option(help="[s] from the first message.")] = None,
    end: Annotated[float | None, typer.Option(help="[s] from the first message.")] = None,
    key: Annotated[list[str] | None, typer.Option(help="Only these key expressions.")] = None,
    exclude: Annotated[list[str] | None, typer.Option(help="Not these key expressions.")] = None,
    replace: Annotated[
        list[str] | None, typer.Option(help="Leave out what this agent sent (repeatable).")
    ] = None,
    loop: Annotated[bool, typer.Option(help="Start over at the end, until Ctrl-C.")] = False,
    paused: Annotated[
        bool, typer.Option(help="Start paused; keys: space pause/resume, n one message, q quit.")
    ] = False,
    robot: Annotated[str | None, typer.Option(help="The robot (default: the log's).")] = None,
    view: Annotated[
        bool, typer.Option("--view", help="Serve a live Foxglove view of the replay.")
    ] = False,
    port: Annotated[int, typer.Option(help="The live view's WebSocket port.")] = 8765,
    profile: ProfileOption = "local",
    connect: ConnectOption = None,
    credentials: CredentialsOption = None,
    json_out: JsonOption = False,
) -> None:
    """Republish a log onto the bus with its recorded timing; every message counted.

    Where nothing listens on the endpoint, the replay becomes the rendezvous (record, view
    and repl then join it). ``--view``: a Foxglove view of it, drawn from the log's scene.

    Onto a `mobman router` (or a swarm of one's own that expects it), never into a live
    swarm of this machine: its access rules let no log drive its robot (docs/security.md).
    """
    from agents.logs import Replayer, iter_log
    from agents.runtime import Key, on_signals

    from .terminal import ReplayKeys

    terminal = sys.stdin.isatty()
    try:
        if paused and not terminal:
            raise UsageError("--paused needs a terminal: its keys step and resume")
        if robot is None:
            parsed = (Key.try_parse(m.key) for m in iter_log(log))
            first = next((k for k in parsed if k is not None), None)
            if first is None:
                raise LogError(f"{log}: no messages of a robot's keys (mm/<robot>/...)")
            robot = first.robot
        if tool_credential("replay", connect, credentials) is not None:
            raise UsageError(
                f"{(connect or [DEFAULT_CONNECT])[0]} is a live swarm's: a log is not replayed "
                "into a robot (replay onto a `mobman router` on another endpoint)"
            )
        bus = tool_bus("replay", robot, robot, profile, connect, credentials, rendezvous=True)
    except ERRORS as exc:
        raise fail(exc) from None
    stop = threading.Event()
    on_signals(stop.set)
    viewer = None
    if view:
        from .view import ViewProcess

        endpoints = connect or [DEFAULT_CONNECT]
        where = [a for endpoint in endpoints for a in ("--connect", endpoint)]
        viewer = ViewProcess(["--log", str(log), "--robot", bus.robot, *where], port)
        try:
            console.print(f"view: {viewer.start()} (open it in Foxglove)", highlight=False)
        except ERRORS as exc:
            bus.close()
            raise fail(exc) from None
    replayer = Replayer(
        bus,
        log,
        rate,
        start,
        end,
        tuple(key or ()),
        tuple(exclude or ()),
        tuple(replace or ()),
        loop,
    )
    if paused:
        replayer.paused.set()
    reader = ReplayKeys(replayer.paused, replayer.step, stop).start() if terminal else None
    try:
        stats = replayer.run(stop)
    finally:
        if reader is not None:
            reader.restore()
        if viewer is not None:
            viewer.stop()
        time.sleep(DRAIN)  # closing a session drops what its transport still queues
        bus.close()
    if json_out:
        print_json(
            {
                "read": stats.read,
                "published": stats.published,
                "skipped": stats.skipped,
                "loops": stats.loops,
                "truncated": stats.truncated,
            }
        )
    else:
        console.print(
            f"replayed {stats.published} of {stats.read} messages ({stats.skipped} filtered out)",
            highlight=False,
        )
    if stats.read != stats.published + stats.skipped and not stop.is_set():
        raise typer.Exit(4)  # a loss


@app.command("record")
def record_command(
    out: Annotated[Path, typer.Option("--out", "-o", help="The MCAP file.")],
    robot: Annotated[
        str | None, typer.Option(help="The robot whose keys to record (default: the swarm's).")
    ] = None,
    duration: Annotated[float | None, typer.Option(help="[s]; default: until Ctrl-C.")] = None,
    profile: ProfileOption = "local",
    connect: ConnectOption = None,
    credentials: CredentialsOption = None,
) -> None:
    """Record every message of a robot (``mm/<robot>/**``) to MCAP until Ctrl-C."""
    import agents.robot.protocol  # noqa: F401 - the robot's content kinds: their schemas
    import agents.robot.streams  # noqa: F401
    from agents.logs import Recorder
    from agents.runtime import on_signals

    try:
        bus = tool_bus("recorder", robot, "robot", profile, connect, credentials, rendezvous=True)
    except ERRORS as exc:
        raise fail(exc) from None
    stop = threading.Event()
    on_signals(stop.set)
    recorder = Recorder(bus, out).start()
    stop.wait(duration)
    recorder.stop()
    bus.close()
    console.print(f"recorded {recorder.written} messages to {out}", highlight=False)


__all__ = ["log_echo_command", "log_info_command", "record_command", "replay_command"]
