"""``mobman launch``, ``validate``, ``missions``, ``init``: running and writing missions.

A mission is named by its file, or by the name of a shipped one (``mobman missions`` lists
them; ``mobman init DIR`` copies them and the robot files, to edit).
"""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape

from ._common import (
    DEFAULT_CONNECT,
    ERRORS,
    JsonOption,
    ProfileOption,
    app,
    console,
    fail,
    print_json,
    table,
)

if TYPE_CHECKING:
    from agents.mission import MissionRun

if TYPE_CHECKING:
    from agents.mission import MissionRun

OUTCOME_COLOURS = {"accomplished": "green", "impossible": "yellow", "idle": "green"}


@app.command("launch")
def launch_command(
    mission: Annotated[
        str, typer.Argument(help="Mission file, or a shipped mission's name (mobman missions).")
    ],
    speed: Annotated[
        float | None, typer.Option(help="x real time (0: as fast as it can); default: the file's.")
    ] = None,
    profile: ProfileOption = "local",
    log: Annotated[
        Path | None,
        typer.Option(help="Record every message to this MCAP file (default: in the run dir)."),
    ] = None,
    no_log: Annotated[bool, typer.Option("--no-log", help="Record nothing.")] = False,
    run_dir: Annotated[
        Path | None, typer.Option(help="Where the agents' logs go (default: runs/<time>-<name>).")
    ] = None,
    trace: Annotated[
        Path | None, typer.Option(help="Collaborative missions: the HRI loop's trace (CSV).")
    ] = None,
    idle: Annotated[
        bool, typer.Option(help="Start the swarm and wait for missions from `mobman repl`.")
    ] = False,
    endpoint: Annotated[
        str | None, typer.Option(help="Where the launcher listens (default with --idle: :7447).")
    ] = None,
    view: Annotated[
        bool, typer.Option("--view", help="Serve a live Foxglove view (ws://127.0.0.1:PORT).")
    ] = False,
    port: Annotated[int, typer.Option(help="The live view's WebSocket port.")] = 8765,
    view_commands: Annotated[
        bool,
        typer.Option(
            "--view-commands",
            help="The view serves grasp, goto, abort, behind a key it prints (implies --view).",
        ),
    ] = False,
    json_out: JsonOption = False,
) -> None:
    """Run a mission: the virtual robot and the six agents, live progress, the outcome.

    Exit codes: 0 accomplished, 3 impossible, 4 failed or aborted, 2 bad input.
    """
    from agents.mission import MessageRecord, MissionRun, find_mission, load_mission
    from agents.runtime import on_signals

    out = Console(stderr=True) if json_out else console
    try:
        loaded = load_mission(find_mission(mission))
    except ERRORS as exc:
        raise fail(exc, out) from None
    stamp = time.strftime("%Y%m%d-%H%M%S")
    directory = run_dir or Path("runs") / f"{stamp}-{loaded.file.name}"
    log = None if no_log else (log or directory / f"{loaded.file.name}.mcap")

    def message(record: MessageRecord) -> None:
        label = f"[bold cyan]{record.label:>3}[/bold cyan]" if record.label else "   "
        style = "red" if record.performative in ("failure", "refuse") else "white"
        out.print(
            f"{record.stamp * 1e-9:8.2f} s {label} {record.sender:>8} -> {record.receiver:<8} "
            f"[{style}]{record.kind}[/{style}] ({record.performative})",
            highlight=False,
        )

    def event(agent: str, text: str) -> None:
        out.print(f"           [dim]{agent}: {text}[/dim]", highlight=False)

    try:
        run = MissionRun(
            loaded,
            directory,
            speed=speed,
            profile=profile,
            log=log,
            trace=trace,
            idle=idle,
            endpoint=endpoint or (DEFAULT_CONNECT if idle else None),
            on_message=message,
            on_event=event,
        )
    except ERRORS as exc:
        raise fail(exc, out) from None
    if view or view_commands:
        _serve_view(run, port, out, view_commands)
    on_signals(run.stop_requested.set)
    out.print(
        f"mission [bold]{loaded.file.name}[/bold]: {loaded.file.description} "
        f"(speed {run.speed}x; logs in {directory}" + (f", messages to {log}" if log else "") + ")",
        highlight=False,
    )
    report = run.run()
    colour = OUTCOME_COLOURS.get(report.outcome, "red")
    if loaded.collaborative:
        what = f"; {report.hri.get('steps', 0)} HRI steps" + (
            f", trace in {trace}" if trace else ""
        )
    elif report.steps:
        done = sum(step["outcome"] == "accomplished" for step in report.steps)
        what = f"; steps done: {done} of {len(report.steps)}, drops: {report.drops}"
    else:
        what = f"; object grasped: {report.object_grasped}"
    for step in report.steps:
        time_s = "" if step["time_s"] is None else f" in {step['time_s']:.1f} s"
        why = f": {escape(step['reason'])}" if step["reason"] else ""
        out.print(
            f"           step {step['index']} ({step['step']}): {step['outcome']}{time_s}{why}",
            highlight=False,
            soft_wrap=True,
        )
    out.print(
        f"[{colour}]{report.outcome}[/{colour}]: {escape(report.reason)} "
        f"({report.duration_s.get('sim', 0):.1f} s robot time, "
        f"{report.duration_s.get('wall', 0):.1f} s wall{what})",
        highlight=False,
        soft_wrap=True,  # one line, whatever the terminal's width
    )
    if json_out:
        print_json(asdict(report))
    raise typer.Exit(report.exit_code)


def _serve_view(run: MissionRun, port: int, out: Console, commands: bool) -> None:
    """Start the live view once the swarm is up, stop it before the swarm closes."""
    from agents.runtime import Swarm

    from .view import view_of_swarm
    from .view_access import PARAMETER

    def start(swarm: Swarm) -> None:
        scene = run.run_dir / "scene.json"
        process = view_of_swarm(swarm, scene, port, commands)
        swarm.before_close.insert(0, process.stop)
        url = process.start()
        if process.key:  # printed once, here; kept 0600 beside the run while the view serves
            out.print(
                f"           view key: {process.key} (in {scene.parent / 'view.key'}; in "
                f"Foxglove, set the parameter {PARAMETER} to it)",
                highlight=False,
                soft_wrap=True,
            )
        out.print(f"           [dim]view: {url} (open it in Foxglove)[/dim]", highlight=False)

    run.on_swarm.append(start)


@app.command("validate")
def validate_command(
    files: Annotated[list[Path], typer.Argument(help="Mission, swarm or robot files.")],
) -> None:
    """Validate files against their schemas; errors name the file, the line and the field."""
    from agents.mission import load_mission
    from agents.mission.file import check_robot
    from agents.runtime import load_swarm
    from kinematics.config import read_yaml

    failed = 0
    for path in files:
        try:
            _, data = read_yaml(path)
            if isinstance(data, dict) and "mission" in data:
                load_mission(path)
            elif isinstance(data, dict) and "agents" in data:
                load_swarm(path)
            else:
                check_robot(path)
            console.print(f"[green]ok[/green] {path}", highlight=False)
        except ERRORS as exc:
            failed += 1
            console.print(f"[red]error:[/red] {escape(str(exc))}", highlight=False, soft_wrap=True)
    raise typer.Exit(2 if failed else 0)


@app.command("permissions")
def permissions_command(
    file: Annotated[
        str, typer.Argument(help="A mission (a shipped name or a file) or a swarm file.")
    ],
    markdown: Annotated[bool, typer.Option(help="Print the table as Markdown.")] = False,
    json_out: JsonOption = False,
) -> None:
    """Who may send which content kind to which agent; the receivers refuse the rest.

    The rows come from each agent kind's grants (its ``accepts``), resolved for the file's
    swarm; the router opens only the inboxes they need (docs/security.md).
    """
    from agents.mission import find_mission, load_mission, swarm_for
    from agents.runtime import load_swarm
    from kinematics.config import read_yaml

    try:
        path = Path(file) if Path(file).is_file() else find_mission(file)
        _, data = read_yaml(path)
        is_swarm = isinstance(data, dict) and "agents" in data and "mission" not in data
        spec = load_swarm(path) if is_swarm else swarm_for(load_mission(path))
        grants = spec.permissions()
    except ERRORS as exc:
        raise fail(exc) from None
    if json_out:
        print_json({"robot": spec.robot, "permissions": [asdict(r) for r in grants.rows]})
        return
    if markdown:
        print(grants.markdown(), end="")
        return
    listing = table(
        f"who may send what to robot {spec.robot}'s agents", "receiver", "content", "senders"
    )
    for row in grants.rows:
        listing.add_row(row.receiver, row.content, ", ".join(row.senders))
    console.print(listing)


@app.command("missions")
def missions_command(json_out: JsonOption = False) -> None:
    """List the shipped missions: ``mobman launch NAME`` runs one, ``mobman init`` copies them."""
    from agents import shipped
    from agents.mission import load_mission

    rows = []
    for name, path in shipped.mission_files().items():
        try:
            mission = load_mission(path)
        except ERRORS as exc:  # a shipped file is tested, but say so rather than stop
            rows.append({"name": name, "task": "?", "description": f"invalid: {exc}"})
            continue
        task = mission.file.mission.type
        rows.append({"name": name, "task": task, "description": mission.file.description})
    if json_out:
        print_json({"missions": rows, "directory": str(shipped.missions_dir())})
        return
    listing = table(f"shipped missions ({shipped.missions_dir()})", "name", "task", "description")
    for row in rows:
        listing.add_row(row["name"], row["task"], row["description"])
    console.print(listing)


@app.command("init")
def init_command(
    directory: Annotated[Path, typer.Argument(help="Where to copy missions/ and configs/.")],
) -> None:
    """Copy the shipped missions and robot files into DIRECTORY, to edit and launch."""
    from agents import shipped

    try:
        written = shipped.copy_to(directory)
    except ERRORS as exc:
        raise fail(exc) from None
    missions = directory / "missions"
    console.print(
        f"wrote {len(written)} files to {directory}: missions in {missions}, robots and "
        f"profiles in {directory / 'configs'}; run one with "
        f"`mobman launch {missions / 'grasp_near.yaml'}`",
        highlight=False,
    )


__all__ = [
    "init_command",
    "launch_command",
    "missions_command",
    "permissions_command",
    "validate_command",
]
