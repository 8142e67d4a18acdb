"""The REPL: talk to a running swarm by hand — missions, moves, any message, status, streams.

Commands (``help`` lists them): ``agents``, ``grasp X Y Z [--euler SEQ A B C] [--object NAME]
[--size S]``, ``pick OBJECT``, ``place on NAME | at X Y Z [YAW]``, ``goto X Y THETA``,
``run FILE``, ``drive X Y THETA``, ``arm Q1 ... Qn``, ``gripper open|close``,
``send AGENT KIND JSON``, ``status [AGENT]``, ``watch KEY [SECONDS]``, ``abort``, ``help``,
``quit``. Lengths in metres, angles in degrees. A mission injected here runs like one from a
file (it goes to SA; SA remembers what the hand holds from one to the next, so ``pick`` then
``place`` is a pick and place). Every bad input gets a clear error and the session goes on.
On a terminal it is a prompt_toolkit prompt with history and completion of commands, agent
names, message kinds and their fields; otherwise it reads commands from standard input, one a
line.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
import time
from collections.abc import Callable, Iterable
from typing import Annotated, Any, TextIO

import numpy as np
import typer
from pydantic import ValidationError

from agents.errors import AgentError, NoReply, ReplError
from agents.mission.file import load_sequence
from agents.robot.protocol import (
    AbortMission,
    CloseGripper,
    GotoStep,
    GraspMission,
    MissionAccomplished,
    MoveArm,
    MoveTo,
    OpenGripper,
    PickStep,
    PlaceStep,
    Pose3D,
    ProtectiveStop,
    ResumeMotion,
    TaskMission,
)
from agents.runtime import (
    Bus,
    Content,
    Directory,
    Envelope,
    Status,
    StatusRequest,
    content_class,
    expect_reply,
)
from kinematics import euler_to_matrix
from kinematics.errors import KinematicsError
from kinematics.frames import homogeneous

from ._common import DEFAULT_CONNECT, ERRORS, CredentialsOption, ProfileOption, app, fail, tool_bus

MAX_LINE = 65_536  # [characters] of one command line
COMMANDS = {
    "agents": "who is alive, with their state and activity",
    "grasp": "grasp X Y Z [--euler SEQ A B C] [--object NAME] [--size S]: a mission [m, deg]",
    "pick": "pick OBJECT: grasp it and hold it (a task for SA)",
    "place": "place on NAME | at X Y Z [YAW]: put down what the hand holds [m, deg]",
    "goto": "goto X Y THETA: the base to a pose on a planned path, the arm folded [m, m, deg]",
    "run": "run FILE: a sequence file's steps (or a task mission file's), as one task",
    "drive": "drive X Y THETA: the base straight to a pose (LMRA's MoveTo) [m, m, deg]",
    "arm": "arm Q1 ... Qn: move the arm (LARA's MoveArm) [deg]",
    "gripper": "gripper open|close",
    "send": 'send AGENT KIND JSON: any request, e.g. send lara MoveArm {"q": [0, 0, 0, 0, 0, 0]}',
    "status": "status [AGENT]: state and counters",
    "watch": "watch KEY [SECONDS]: print the messages on a key expression (default 2 s)",
    "abort": "abort the running mission, and a protective stop: the base brakes, the arm holds",
    "resume": "let the base follow velocity commands again after a protective stop",
    "help": "this list",
    "quit": "leave",
}


class Repl:
    """Executes REPL commands on a bus; prints to ``out``."""

    def __init__(self, bus: Bus, out: TextIO | None = None, timeout: float = 600.0) -> None:
        """``timeout`` [s, wall] for a mission's outcome."""
        self.bus, self.out, self.timeout = bus, out or sys.stdout, timeout
        self.directory = Directory(bus).start()
        self._commands: dict[str, Callable[[list[str]], None]] = {
            "agents": self._agents,
            "grasp": self._grasp,
            "pick": self._pick,
            "place": self._place,
            "goto": self._goto,
            "run": self._run,
            "drive": self._drive,
            "arm": self._arm,
            "gripper": self._gripper,
            "send": self._send,
            "status": self._status,
            "watch": self._watch,
            "abort": self._abort,
            "resume": self._resume,
            "help": self._help,
        }  # "quit" ends the session before any of these

    def print(self, text: str) -> None:
        """One line of output."""
        self.out.write(text + "\n")
        self.out.flush()

    def settle(self, timeout: float = 5.0, quiet: float = 0.5) -> None:
        """Wait until the set of agents alive has not grown for ``quiet`` [s].

        At most ``timeout`` [s]: a new session hears the swarm's tokens and heartbeats in a
        moment, not at once.
        """
        deadline = time.monotonic() + timeout
        seen: set[str] = set()
        since = time.monotonic()
        while time.monotonic() < deadline:
            alive = self.directory.alive()
            if alive - seen:
                seen, since = seen | alive, time.monotonic()
            elif seen and time.monotonic() - since >= quiet:
                return
            time.sleep(0.05)

    def agents(self) -> list[str]:
        """The agents alive now, sorted."""
        return sorted(self.directory.alive())

    def execute(self, line: str) -> bool:
        """Run one command line; False to leave. Errors are printed, never raised."""
        line = line.strip()
        if not line or line.startswith("#"):
            return True
        if len(line) > MAX_LINE:
            self.print(f"error: a command of {len(line)} characters; at most {MAX_LINE}")
            return True
        try:
            words = (
                shlex.split(line, posix=True)
                if not line.startswith("send ")
                else line.split(maxsplit=3)
            )
        except ValueError as exc:
            self.print(f"error: {exc}")
            return True
        command, args = words[0], words[1:]
        if command in ("quit", "exit"):
            return False
        handler = self._commands.get(command)
        if handler is None:
            self.print(f"error: unknown command {command!r}; known: {', '.join(COMMANDS)}")
            return True
        try:
            handler(args)
        except NoReply as exc:
            self.print(f"error: no answer: {exc}")
        except (AgentError, KinematicsError, ValidationError) as exc:
            self.print(f"error: {describe(exc)}")
        return True

    # -- commands ----------------------------------------------------------------------------

    def _help(self, _args: list[str]) -> None:
        for name, text in COMMANDS.items():
            self.print(f"  {name:8s} {text}")

    def _agents(self, _args: list[str]) -> None:
        names = self.agents()
        if not names:
            self.print("no agents alive")
        for name in names:
            member = self.directory.member(name)
            state = "" if member is None or member.state is None else str(member.state)
            if member and member.waiting_for:
                state += f" (waiting for {', '.join(member.waiting_for)})"
            self.print(f"  {name:8s} {state}")

    def _grasp(self, args: list[str]) -> None:
        numbers, options = _split_options(args, {"--euler": 4, "--object": 1, "--size": 1})
        x, y, z = _floats(numbers, 3, "grasp X Y Z")
        seq, angles = "ZYX", [0.0, 0.0, 0.0]
        if "--euler" in options:
            seq, *rest = options["--euler"]
            angles = _floats(rest, 3, "--euler SEQ A B C")
        (size,) = _floats(options.get("--size", ["0.04"]), 1, "--size S")
        rotation = euler_to_matrix(seq, angles, degrees=True)
        mission = grasp_mission((x, y, z), rotation, options.get("--object", [""])[0], size)
        self._request("sa", mission, self.timeout)

    def _pick(self, args: list[str]) -> None:
        if len(args) != 1:
            raise ReplError("pick OBJECT: the object's name")
        self._request("sa", TaskMission(steps=[PickStep(object=args[0])]), self.timeout)

    def _place(self, args: list[str]) -> None:
        self._request("sa", TaskMission(steps=[place_step(args)]), self.timeout)

    def _goto(self, args: list[str]) -> None:
        x, y, theta = _floats(args, 3, "goto X Y THETA")
        step = GotoStep(x=x, y=y, theta=math.radians(theta))
        self._request("sa", TaskMission(steps=[step]), self.timeout)

    def _run(self, args: list[str]) -> None:
        if len(args) != 1:
            raise ReplError("run FILE: a sequence file (steps:) or a task mission file")
        self._request("sa", load_sequence(args[0]), self.timeout)

    def _drive(self, args: list[str]) -> None:
        x, y, theta = _floats(args, 3, "drive X Y THETA")
        self._request("lmra", goto_move(x, y, theta), self.timeout)

    def _arm(self, args: list[str]) -> None:
        if not args:
            raise ReplError("arm Q1 ... Qn: the joint angles [deg]")
        q = [math.radians(v) for v in _floats(args, len(args), "arm Q1 ... Qn")]
        self._request("lara", MoveArm(q=q), 120.0)

    def _gripper(self, args: list[str]) -> None:
        if args not in (["open"], ["close"]):
            raise ReplError("gripper open|close")
        self._request("lara", OpenGripper() if args == ["open"] else CloseGripper(), 60.0)

    def _send(self, args: list[str]) -> None:
        if len(args) < 2:
            raise ReplError("send AGENT KIND JSON (JSON may be left out for no fields)")
        agent, kind = args[0], args[1]
        model = content_class(kind)
        fields = args[2] if len(args) > 2 else "{}"
        try:
            data = json.loads(fields)
        except json.JSONDecodeError as exc:
            raise ReplError(f"malformed JSON for {kind}: {exc.msg} at column {exc.colno}") from None
        if not isinstance(data, dict):
            raise ReplError(f"the fields of {kind} must be a JSON object")
        content = model.model_validate({"kind": kind, **data})
        try:
            self._request(agent, content, 30.0)
        except NoReply as exc:  # the router drops, unanswered, a put on an inbox it may not
            raise ReplError(
                f"{exc}: if the REPL may not send {kind} to {agent}, the router drops it "
                "(`mobman permissions MISSION` lists who may send what)"
            ) from None

    def _status(self, args: list[str]) -> None:
        for name in args or self.agents():
            status = expect_reply(self._ask(name, StatusRequest(), 5.0), Status)
            shown = {k: v for k, v in status.counters.items() if v}
            self.print(f"  {name}: {status.state} {json.dumps(shown)}")

    def _watch(self, args: list[str]) -> None:
        if not args:
            raise ReplError("watch KEY [SECONDS], e.g. watch mm/robot/lmra/odom 1")
        key = args[0] if args[0].startswith("mm/") else f"{self.bus.prefix}/{args[0]}"
        (seconds,) = _floats(args[1:] or ["2"], 1, "watch KEY [SECONDS]")
        if "//" in key or key.endswith("/"):
            raise ReplError(f"{key!r} is not a key expression (an empty chunk)")
        handle = self.bus.subscribe_raw(key, lambda k, p: self.print(f"{k} {p.decode()[:300]}"))
        time.sleep(seconds)
        handle.close()

    def _abort(self, _args: list[str]) -> None:
        told = abort(self.bus, self.directory.alive(), "the REPL")
        self.print(f"abort sent to {', '.join(told) or 'nobody (no agent alive)'}")

    def _resume(self, _args: list[str]) -> None:
        self._request("lmra", ResumeMotion(), 10.0)

    # -- helpers -----------------------------------------------------------------------------

    def _ask(self, agent: str, content: Content, timeout: float) -> Envelope:
        return ask_alive(self.bus, self.directory, agent, content, timeout)

    def _request(self, agent: str, content: Content, timeout: float) -> None:
        reply = self._ask(agent, content, timeout)
        body = reply.content.model_dump(exclude={"kind"})
        if reply.refused:
            why = reply.content.explanation()
            self.print(f"{agent}: {reply.content.kind} ({reply.performative.value}): {why}")
        elif isinstance(reply.content, MissionAccomplished):
            self.print(f"{agent}: Mission accomplished: {json.dumps(body)}")
        else:
            self.print(f"{agent}: {reply.content.kind} {json.dumps(body)}")

    def close(self) -> None:
        """Stop following the directory."""
        self.directory.close()


def ask_alive(
    bus: Bus, directory: Directory, agent: str, content: Content, timeout: float
) -> Envelope:
    """``bus.ask`` of an agent the directory knows alive (else a clear error, nothing sent).

    Raises:
        ReplError: ``agent`` is not alive. NoReply: no answer within ``timeout`` [s].
    """
    alive = directory.alive()
    if agent not in alive:
        raise ReplError(f"no agent {agent!r} alive; alive: {', '.join(sorted(alive)) or 'none'}")
    return bus.ask(agent, content, timeout)


def grasp_mission(
    position: tuple[float, float, float],
    rotation: np.ndarray,
    name: str = "",
    size: float = 0.04,
) -> GraspMission:
    """The mission ``grasp`` sends SA: the gripper at ``position`` [m] with ``rotation`` (3, 3).

    ``name`` of the object (empty: whatever is there), ``size`` [m] of a cube.

    Raises:
        ValidationError: a size not > 0.
    """
    return GraspMission(
        object=name,
        target=Pose3D.from_matrix(homogeneous(rotation, position)),
        size=(size, size, size),
    )


def place_step(args: list[str]) -> PlaceStep:
    """``place on NAME`` or ``place at X Y Z [YAW]`` [m, deg] as a task's step.

    Without YAW the object keeps its orientation and its turn is the robot's to choose.

    Raises:
        ReplError: neither form.
    """
    usage = "place on NAME | at X Y Z [YAW]"
    if len(args) == 2 and args[0] == "on":
        return PlaceStep(on=args[1])
    if args[:1] == ["at"] and len(args) in (4, 5):
        numbers = _floats(args[1:], len(args) - 1, usage)
        yaw = math.radians(numbers[3]) if len(numbers) == 4 else 0.0
        pose = Pose3D(
            position=(numbers[0], numbers[1], numbers[2]),
            quaternion=(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
        )
        return PlaceStep(pose=pose, turn=len(numbers) == 3)
    raise ReplError(usage)


def goto_move(x: float, y: float, theta: float) -> MoveTo:
    """The move ``goto`` sends LMRA: to (x, y) [m] facing ``theta`` [deg]."""
    return MoveTo(x=x, y=y, theta=math.radians(theta))


def abort(bus: Bus, alive: set[str], source: str) -> list[str]:
    """SA drops the mission; LMRA and LARA stop at once, mission or not (a goto, an arm).

    Returns who was told (those of them alive).
    """
    told: list[str] = [name for name in ("sa", "lmra", "lara") if name in alive]
    for name in told:
        bus.tell(
            name,
            AbortMission(reason=f"aborted from {source}")
            if name == "sa"
            else ProtectiveStop(reason=f"abort from {source}"),
        )
    return told


def describe(exc: Exception) -> str:
    """One line on a bad command's error (a validation error names the field)."""
    if isinstance(exc, ValidationError):
        first = exc.errors(include_url=False)[0]
        where = ".".join(str(p) for p in first["loc"]) or "(content)"
        return f"{exc.title}.{where}: {first['msg']} (got {first.get('input')!r})"
    return str(exc)


def _floats(values: Iterable[str], n: int, usage: str) -> list[float]:
    values = list(values)
    if len(values) != n:
        raise ReplError(f"{usage}: needs {n} numbers, got {len(values)}")
    try:
        out = [float(v) for v in values]
    except ValueError:
        raise ReplError(f"{usage}: {values} are not all numbers") from None
    if not all(math.isfinite(v) for v in out):
        raise ReplError(f"{usage}: numbers must be finite, got {values}")
    return out


def _split_options(
    args: list[str], arity: dict[str, int]
) -> tuple[list[str], dict[str, list[str]]]:
    plain: list[str] = []
    options: dict[str, list[str]] = {}
    i = 0
    while i < len(args):
        if args[i] in arity:
            n = arity[args[i]]
            if len(args[i + 1 : i + 1 + n]) < n:
                raise ReplError(f"{args[i]} takes {n} value(s)")
            options[args[i]] = args[i + 1 : i + 1 + n]
            i += n + 1
        elif args[i].startswith("--") and not _is_number(args[i]):
            raise ReplError(f"unknown option {args[i]}; known: {', '.join(arity)}")
        else:
            plain.append(args[i])
            i += 1
    return plain, options


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


class Completions:
    """prompt_toolkit completion: commands, agents, kinds, and a kind's fields in ``send``."""

    def __init__(self, repl: Repl) -> None:
        self.repl = repl

    def candidates(self, text: str) -> list[str]:
        """What may follow ``text`` (the line up to the cursor)."""
        words = text.split()
        ending = text.endswith(" ")
        index = len(words) if ending else max(0, len(words) - 1)
        prefix = "" if ending or not words else words[-1]
        if index == 0:
            options: list[str] = list(COMMANDS)
        elif words[0] in ("send", "status") and index == 1:
            options = self.repl.agents()
        elif words[0] == "send" and index == 2:
            options = sorted(Content.registry)
        elif words[0] == "send" and index >= 3 and len(words) >= 3:
            model = Content.registry.get(words[2])
            fields = [] if model is None else [f for f in model.model_fields if f != "kind"]
            options = ['{"' + f + '": ' for f in fields] + ['"' + f + '": ' for f in fields]
        elif words[0] == "gripper" and index == 1:
            options = ["open", "close"]
        elif words[0] == "place" and index == 1:
            options = ["on", "at"]
        elif words[0] == "grasp" and index >= 4:
            options = ["--euler", "--object", "--size"]
        else:
            options = []
        return [o for o in options if o.startswith(prefix)]


def repl_session(bus: Bus, stream: TextIO | None = None, out: TextIO | None = None) -> int:
    """The REPL's loop: a prompt on a terminal, else one command a line from ``stream``."""
    stream = stream or sys.stdin
    repl = Repl(bus, out)
    repl.settle()
    try:
        if stream.isatty():
            return _interactive(repl)
        for line in stream:
            repl.print(f"> {line.rstrip()}")
            if not repl.execute(line):
                break
        return 0
    finally:
        repl.close()


def _interactive(repl: Repl) -> int:
    from pathlib import Path

    from prompt_toolkit import PromptSession
    from prompt_toolkit.completion import Completer, Completion
    from prompt_toolkit.history import FileHistory

    completions = Completions(repl)

    class _Completer(Completer):
        def get_completions(self, document: Any, _event: Any) -> Any:
            text = document.text_before_cursor
            word = "" if text.endswith(" ") else (text.split() or [""])[-1]
            for option in completions.candidates(text):
                yield Completion(option, start_position=-len(word))

    session: PromptSession[str] = PromptSession(
        history=FileHistory(str(Path.home() / ".mobman_history")), completer=_Completer()
    )
    repl.print("mobman REPL: help lists the commands; Ctrl-D leaves")
    while True:
        try:
            line = session.prompt("mobman> ")
        except (EOFError, KeyboardInterrupt):
            return 0
        if not repl.execute(line):
            return 0


@app.command("repl")
def repl_command(
    robot: Annotated[
        str | None, typer.Option(help="The robot's name (default: the swarm's, or robuter_ulm).")
    ] = None,
    profile: ProfileOption = "local",
    connect: Annotated[
        list[str] | None, typer.Option(help=f"Endpoint (default: {DEFAULT_CONNECT}).")
    ] = None,
    credentials: CredentialsOption = None,
) -> None:
    """Talk to a running swarm: missions, moves, any message (commands from stdin if piped)."""
    from agents.runtime import SimClock

    clock = SimClock()  # stamps on the robot's clock when there is a simulator, else wall time
    try:
        bus = tool_bus(
            "repl",
            robot,
            "robuter_ulm",
            profile,
            connect,
            credentials,
            now=lambda: clock.now() or time.time_ns(),
            rendezvous=True,
        )
        clock.attach(bus)
    except ERRORS as exc:
        raise fail(exc) from None
    try:
        code = repl_session(bus)
    finally:
        bus.close()
    raise typer.Exit(code)


__all__ = [
    "COMMANDS",
    "Completions",
    "Repl",
    "abort",
    "ask_alive",
    "describe",
    "goto_move",
    "grasp_mission",
    "place_step",
    "repl_command",
    "repl_session",
]
