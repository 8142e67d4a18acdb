"""The ``mobman`` command line."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from kinematics.errors import KinematicsError

if TYPE_CHECKING:
    from kinematics import MDHArm

DEFAULT_ROBOT = Path("configs/robuter_ulm.yaml")

app = typer.Typer(help="mobman: coordinated control of mobile manipulators.", no_args_is_help=True)
arm_app = typer.Typer(help="The arm's kinematics: fk, ik, urdf, workspace.", no_args_is_help=True)
app.add_typer(arm_app, name="arm")
console = Console()
NUMBERS = {"ignore_unknown_options": True}  # so that -90 is a number, not an option

ConfigOption = Annotated[Path, typer.Option("--config", "-c", help="Robot config file.")]
DegOption = Annotated[bool, typer.Option("--deg", help="Angles in degrees (default radians).")]
JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object as the last line.")]


def _load_arm(config: Path) -> MDHArm:
    from kinematics import MDHArm  # Pinocchio: loaded only by the commands that need it

    try:
        return MDHArm.from_config(config)
    except KinematicsError as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(2) from None


def _fail(exc: Exception) -> typer.Exit:
    console.print(f"[red]error:[/red] {exc}")
    return typer.Exit(2)


def _pose_table(title: str, armMee: np.ndarray, seq: str, deg: bool) -> Table:  # noqa: N803
    from kinematics import matrix_to_euler

    table = Table(title=title)
    table.add_column("x [m]")
    table.add_column("y [m]")
    table.add_column("z [m]")
    unit = "deg" if deg else "rad"
    table.add_column(f"{seq} [{unit}]")
    angles = matrix_to_euler(seq, armMee[:3, :3], degrees=deg)
    table.add_row(*(f"{v:.5f}" for v in armMee[:3, 3]), " ".join(f"{a:.3f}" for a in angles))
    return table


@arm_app.command("fk", context_settings=NUMBERS)
def fk_command(
    q: Annotated[list[float], typer.Argument(help="Joint angles q1..qn.")],
    config: ConfigOption = DEFAULT_ROBOT,
    deg: DegOption = False,
    euler: Annotated[str, typer.Option(help="Euler sequence to print the orientation in.")] = "ZXZ",
    json_out: JsonOption = False,
) -> None:
    """Forward kinematics: the pose armMee of the end effector in the arm frame R_M."""
    from kinematics import matrix_to_euler

    arm = _load_arm(config)
    scale = math.pi / 180 if deg else 1.0
    try:
        armMee = arm.fk(np.array(q) * scale)  # noqa: N806
        angles = matrix_to_euler(euler, armMee[:3, :3], degrees=deg)
    except KinematicsError as exc:
        raise _fail(exc) from None
    if json_out:
        print(
            json.dumps(
                {
                    "position": armMee[:3, 3].tolist(),
                    "euler": {
                        "seq": euler,
                        "angles": angles.tolist(),
                        "unit": "deg" if deg else "rad",
                    },
                    "armMee": armMee.tolist(),
                    "within_limits": arm.within_limits(np.array(q) * scale),
                }
            )
        )
        return
    console.print(_pose_table("armMee", armMee, euler, deg))
    if not arm.within_limits(np.array(q) * scale):
        console.print("[yellow]warning:[/yellow] q is outside the joint limits")


@arm_app.command("ik", context_settings=NUMBERS)
def ik_command(
    x: float,
    y: float,
    z: float,
    euler: Annotated[
        tuple[str, float, float, float], typer.Option(help="SEQ A B C: orientation.")
    ] = ("ZXZ", 0.0, 0.0, 0.0),
    config: ConfigOption = DEFAULT_ROBOT,
    deg: DegOption = False,
    json_out: JsonOption = False,
) -> None:
    """Inverse kinematics of the pose (x, y, z [m]; Euler SEQ A B C) in the arm frame R_M."""
    from kinematics import euler_to_matrix
    from kinematics.frames import homogeneous

    arm = _load_arm(config)
    seq, *angles = euler
    try:
        target = homogeneous(euler_to_matrix(seq, angles, degrees=deg), (x, y, z))
        result = arm.ik(target)
    except KinematicsError as exc:
        raise _fail(exc) from None
    q_out = np.degrees(result.q) if deg else result.q
    summary = {
        "success": result.success,
        "q": q_out.tolist(),
        "unit": "deg" if deg else "rad",
        "position_error": result.position_error,
        "orientation_error": result.orientation_error,
        "iterations": result.iterations,
        "restarts": result.restarts,
    }
    if json_out:
        print(json.dumps(summary))
    else:
        table = Table(title=f"IK of ({x}, {y}, {z}) m, {seq} {angles} {'deg' if deg else 'rad'}")
        for name in arm.joint_names:
            table.add_column(f"{name} [{summary['unit']}]")
        table.add_row(*(f"{v:.4f}" for v in q_out))
        console.print(table)
        colour = "green" if result.success else "red"
        console.print(
            f"[{colour}]success={result.success}[/{colour}] position error "
            f"{result.position_error:.2e} m, orientation error {result.orientation_error:.2e} rad, "
            f"{result.iterations} iterations, {result.restarts} restarts"
        )
    if not result.success:
        raise typer.Exit(1)


@arm_app.command("urdf")
def urdf_command(
    config: ConfigOption = DEFAULT_ROBOT,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write to a file.")] = None,
) -> None:
    """Print (or write) a URDF of the arm."""
    text = _load_arm(config).to_urdf()
    if output is None:
        print(text, end="")
    else:
        output.write_text(text)


@arm_app.command("workspace")
def workspace_command(
    config: ConfigOption = DEFAULT_ROBOT,
    samples: Annotated[int, typer.Option(help="Joint vectors sampled within the limits.")] = 20000,
    json_out: JsonOption = False,
) -> None:
    """Sample the reachable workspace: height range, reach, radial reach per height band."""
    from kinematics.workspace import ArmWorkspace

    if samples < 1:
        raise _fail(ValueError("--samples must be >= 1"))
    workspace = ArmWorkspace.sample(_load_arm(config), samples=samples)
    lo, hi = workspace.z_range
    summary = {
        "samples": samples,
        "z_min": lo,
        "z_max": hi,
        "reach": workspace.reach,
        "radial_max": float(np.nanmax(workspace.radial_max)),
    }
    if json_out:
        print(json.dumps(summary))
        return
    table = Table(title=f"workspace in R_M from {samples} samples")
    table.add_column("z band [m]")
    table.add_column("radial reach [m]")
    for i in range(0, len(workspace.radial_min), 4):
        rmin, rmax = workspace.radial_min[i], workspace.radial_max[i]
        if not np.isnan(rmin):
            table.add_row(f"{workspace.z_edges[i]:+.2f}", f"{rmin:.2f} .. {rmax:.2f}")
    console.print(table)
    console.print(f"height {lo:.3f} .. {hi:.3f} m, reach {workspace.reach:.3f} m")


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
    from agents.runtime.swarm import load_swarm, run_agent

    try:
        spec = load_swarm(config)
        if profile is not None:
            spec = spec.model_copy(update={"profile": profile})
        spec.agent(name)
    except (KinematicsError, KeyError) as exc:
        raise _fail(exc) from None
    raise typer.Exit(run_agent(spec, name, connect or None))


@app.command("swarm")
def swarm_command(
    config: Annotated[Path, typer.Argument(help="Swarm file: robot, profile, agents.")],
    timeout: Annotated[float, typer.Option(help="Seconds to wait for all agents.")] = 10.0,
    json_out: JsonOption = False,
) -> None:
    """Start every agent of a swarm file, one process each, until Ctrl-C."""
    from agents.runtime.swarm import Swarm, load_swarm

    try:
        spec = load_swarm(config)
    except KinematicsError as exc:
        raise _fail(exc) from None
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
        print(
            json.dumps(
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
    import signal
    import threading

    from agents.runtime.bus import open_router

    endpoints = listen or ["tcp/0.0.0.0:7447"]
    session = open_router(endpoints)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    console.print(f"router {session.zid()} listening on {', '.join(endpoints)}", highlight=False)
    stop.wait()
    session.close()


@app.command("launch")
def launch_command(
    mission: Annotated[Path, typer.Argument(help="Mission file (missions/*.yaml).")],
    speed: Annotated[
        float | None, typer.Option(help="x real time (0: as fast as it can); default: the file's.")
    ] = None,
    profile: Annotated[str, typer.Option(help="Zenoh profile: local, client, router.")] = "local",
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
    json_out: JsonOption = False,
) -> None:
    """Run a mission: the virtual robot and the six agents, live progress, the outcome.

    Exit codes: 0 accomplished, 3 impossible, 4 failed or aborted, 2 bad input.
    """
    import signal
    import time

    from agents.mission.file import load_mission
    from agents.mission.run import MessageRecord, MissionRun

    out = Console(stderr=True) if json_out else console
    try:
        loaded = load_mission(mission)
    except KinematicsError as exc:
        out.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(2) from None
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
            endpoint=endpoint or ("tcp/127.0.0.1:7447" if idle else None),
            on_message=message,
            on_event=event,
        )
    except KinematicsError as exc:
        out.print(f"[red]error:[/red] {exc}", highlight=False)
        raise typer.Exit(2) from None
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: run.stop_requested.set())
    out.print(
        f"mission [bold]{loaded.file.name}[/bold]: {loaded.file.description} "
        f"(speed {run.speed}x; logs in {directory}" + (f", messages to {log}" if log else "") + ")",
        highlight=False,
    )
    report = run.run()
    colour = {"accomplished": "green", "impossible": "yellow"}.get(report.outcome, "red")
    what = (
        f"; {report.hri.get('steps', 0)} HRI steps" + (f", trace in {trace}" if trace else "")
        if loaded.collaborative
        else f"; object grasped: {report.object_grasped}"
    )
    out.print(
        f"[{colour}]{report.outcome}[/{colour}]: {report.reason} "
        f"({report.duration_s.get('sim', 0):.1f} s robot time, "
        f"{report.duration_s.get('wall', 0):.1f} s wall{what})",
        highlight=False,
    )
    if json_out:
        print(report.to_json())
    raise typer.Exit(report.exit_code)


@app.command("validate")
def validate_command(
    files: Annotated[list[Path], typer.Argument(help="Mission, swarm or robot files.")],
) -> None:
    """Validate files against their schemas; errors name the file, the line and the field."""
    import yaml

    from agents.mission.file import load_mission
    from agents.runtime.swarm import load_swarm
    from kinematics.config import load_robot

    failed = 0
    for path in files:
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8")) if path.is_file() else None
            if isinstance(data, dict) and "mission" in data:
                load_mission(path)
            elif isinstance(data, dict) and "agents" in data:
                load_swarm(path)
            else:
                load_robot(path)
            console.print(f"[green]ok[/green] {path}", highlight=False)
        except (KinematicsError, yaml.YAMLError) as exc:
            failed += 1
            console.print(f"[red]error:[/red] {exc}", highlight=False)
    raise typer.Exit(2 if failed else 0)


@app.command("repl")
def repl_command(
    robot: Annotated[str, typer.Option(help="The robot's name.")] = "robuter_ulm",
    profile: Annotated[str, typer.Option(help="Zenoh profile.")] = "local",
    connect: Annotated[
        list[str] | None, typer.Option(help="Endpoint (default: tcp/127.0.0.1:7447).")
    ] = None,
) -> None:
    """Talk to a running swarm: missions, moves, any message (commands from stdin if piped)."""
    import time

    from agents.runtime.bus import ZenohBus
    from agents.runtime.clock import SimClock

    from .repl import run

    clock = SimClock()  # stamps on the robot's clock when there is a simulator, else wall time
    try:
        bus = ZenohBus(
            robot,
            "repl",
            profile=profile,
            connect=connect or ["tcp/127.0.0.1:7447"],
            now=lambda: clock.now() or time.time_ns(),
        )
        clock.attach(bus)
    except Exception as exc:  # noqa: BLE001 - zenoh's error when the swarm is not there
        raise _fail(RuntimeError(f"cannot reach the swarm: {exc}")) from None
    try:
        code = run(bus)
    finally:
        bus.close()
    raise typer.Exit(code)


log_app = typer.Typer(help="Message logs (MCAP): info, echo.", no_args_is_help=True)
app.add_typer(log_app, name="log")


@log_app.command("info")
def log_info_command(
    log: Annotated[Path, typer.Argument(help="An MCAP log.")],
    json_out: JsonOption = False,
) -> None:
    """Channels, kinds, counts and time span of a log (a cut-short log: up to its last chunk)."""
    from agents.logs.recorder import log_info

    try:
        info = log_info(log)
    except OSError as exc:
        raise _fail(exc) from None
    if info["truncated"]:
        console.print(
            f"[yellow]warning:[/yellow] {log} ends early ({info['truncated']}); "
            f"read up to its last complete chunk",
            highlight=False,
        )
    if json_out:
        print(json.dumps(info))
        return
    table = Table(title=f"{log}: {info['messages']} messages, {info['duration_s']:.2f} s")
    table.add_column("channel (zenoh key)")
    table.add_column("schema")
    table.add_column("messages", justify="right")
    for topic, channel in sorted(info["channels"].items()):
        table.add_row(topic, channel["schema"], str(channel["count"]))
    console.print(table)
    console.print(
        "kinds: " + ", ".join(f"{k} {n}" for k, n in info["kinds"].items()), highlight=False
    )


@log_app.command("echo")
def log_echo_command(
    log: Annotated[Path, typer.Argument(help="An MCAP log.")],
    key: Annotated[str | None, typer.Option(help="Only keys matching this expression.")] = None,
    kind: Annotated[str | None, typer.Option(help="Only this content kind.")] = None,
) -> None:
    """One JSON message a line (envelopes as the REPL's ``send`` takes them)."""
    import sys

    from agents.logs.recorder import LogReading, iter_log
    from agents.runtime.bus import key_matches

    reading = LogReading()
    try:
        for message in iter_log(log, reading):
            if key is not None and not key_matches(key, message.key):
                continue
            if kind is not None:
                found = f'"content":{{"kind":"{kind}"' if message.key.endswith("/inbox") else None
                if (found is None and message.kind != kind) or (
                    found is not None and found.encode() not in message.data
                ):
                    continue
            sys.stdout.write(message.data.decode("utf-8", "replace") + "\n")
    except OSError as exc:
        raise _fail(exc) from None
    if reading.truncated:
        Console(stderr=True).print(f"warning: {log} ends early ({reading.truncated})")


def _replay_keys(replayer: Any, stop: Any) -> Any:
    """Read keys from the terminal for a replay: space pauses and resumes, n steps, q quits.

    Puts the terminal in cbreak mode and reads on a thread; returns the function that
    restores the terminal.
    """
    import termios
    import threading
    import tty

    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)
    tty.setcbreak(fd)

    def read() -> None:
        while not stop.is_set():
            key = sys.stdin.read(1)
            if key == " ":
                if replayer.paused.is_set():
                    replayer.paused.clear()
                else:
                    replayer.paused.set()
            elif key == "n":
                replayer.step.set()
            elif key in ("q", ""):
                stop.set()

    threading.Thread(target=read, name="replay-keys", daemon=True).start()
    return lambda: termios.tcsetattr(fd, termios.TCSADRAIN, saved)


@app.command("replay")
def replay_command(
    log: Annotated[Path, typer.Argument(help="An MCAP log.")],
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
    profile: Annotated[str, typer.Option(help="Zenoh profile.")] = "local",
    connect: Annotated[list[str] | None, typer.Option(help="Endpoint (repeatable).")] = None,
    json_out: JsonOption = False,
) -> None:
    """Republish a log onto the bus with its recorded timing; every message counted."""
    import signal
    import threading

    from agents.logs.recorder import iter_log
    from agents.logs.replay import Replayer
    from agents.runtime.bus import ZenohBus

    if robot is None:
        try:
            first = next(iter(iter_log(log)), None)
        except OSError as exc:
            raise _fail(exc) from None
        if first is None:
            raise _fail(ValueError(f"{log}: no messages"))
        robot = first.key.split("/")[1]
    bus = ZenohBus(robot, "replay", profile=profile, connect=connect or None)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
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
    terminal = sys.stdin.isatty()
    if paused:
        if not terminal:
            bus.close()
            raise _fail(ValueError("--paused needs a terminal: its keys step and resume"))
        replayer.paused.set()
    restore = _replay_keys(replayer, stop) if terminal else None
    try:
        stats = replayer.run(stop)
    finally:
        if restore is not None:
            restore()
    bus.close()
    summary = {
        "read": stats.read,
        "published": stats.published,
        "skipped": stats.skipped,
        "loops": stats.loops,
        "truncated": stats.truncated,
    }
    if json_out:
        print(json.dumps(summary))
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
    robot: Annotated[str, typer.Option(help="The robot whose keys to record.")] = "robot",
    duration: Annotated[float | None, typer.Option(help="[s]; default: until Ctrl-C.")] = None,
    profile: Annotated[str, typer.Option(help="Zenoh profile.")] = "local",
    connect: Annotated[list[str] | None, typer.Option(help="Endpoint (repeatable).")] = None,
) -> None:
    """Record every message of a robot (``mm/<robot>/**``) to MCAP until Ctrl-C."""
    import signal
    import threading

    from agents.logs.recorder import Recorder
    from agents.runtime.bus import ZenohBus

    bus = ZenohBus(robot, "recorder", profile=profile, connect=connect or None)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    recorder = Recorder(bus, out).start()
    stop.wait(duration)
    recorder.stop()
    bus.close()
    console.print(f"recorded {recorder.written} messages to {out}", highlight=False)


plot_app = typer.Typer(help="Figures from traces.", no_args_is_help=True)
app.add_typer(plot_app, name="plot")


@plot_app.command("hri")
def plot_hri_command(
    trace: Annotated[Path, typer.Argument(help="A trace from mobman launch --trace.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The PNG to write.")],
    title: Annotated[str | None, typer.Option(help="Figure title.")] = None,
) -> None:
    """Velocity command and displacement against time, the releases marked (Figs. 7-10)."""
    from .plots import plot_hri

    try:
        written = plot_hri(trace, out, title)
    except (OSError, ValueError, KeyError, ImportError) as exc:
        raise _fail(exc) from None
    console.print(f"wrote {written}", highlight=False)


@app.command("schema")
def schema_command(
    kind: Annotated[str | None, typer.Argument(help="One content kind (default: all).")] = None,
) -> None:
    """Print the JSON schemas of the envelope and of every content kind."""
    import agents.robot.protocol  # noqa: F401
    import agents.robot.streams  # noqa: F401
    import agents.runtime.testing  # noqa: F401 - registers its contents
    from agents.runtime.envelope import Content, Envelope, content_class

    if kind is not None:
        try:
            print(json.dumps(content_class(kind).model_json_schema(), indent=2))
        except KeyError as exc:
            raise _fail(exc) from None
        return
    schemas = {"Envelope": Envelope.model_json_schema()}
    schemas.update(
        {name: model.model_json_schema() for name, model in sorted(Content.registry.items())}
    )
    print(json.dumps(schemas, indent=2))


def main() -> None:
    """Entry point."""
    app()


if __name__ == "__main__":
    main()
