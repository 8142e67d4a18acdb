"""Chaos: grasp missions with one fault each at a random moment; the last line is one JSON object.

    python bench/chaos.py [--n N] [--seed S] [--quick] [--keep DIR]

Each trial runs ``mobman launch MISSION --json`` (seven processes on real Zenoh) on the paper's
mission or on a generated floor (bench/layouts.py's ``open``, ``room`` and ``corridor``), waits
until the mission is handed to SA, then a random 0.5-6 s, and injects one fault:

- ``kill:AGENT`` (kill -9) and ``stop:AGENT`` (SIGSTOP) of each agent and of the simulator;
- ``sigint:launcher`` (Ctrl-C) and ``kill:launcher`` (kill -9);
- ``forged_command``: an unauthenticated session (refused, or it counts as executed), then the
  recorder's stolen credential putting 1e6 rad/s wheel commands and a MoveTo 1e9 m as HMRA;
- ``forged_reply``: a compromised HARA putting SA's MissionAccomplished to the launcher, in
  reply to the real request;
- ``flood``: a compromised HARA putting 2000 random payloads into every inbox;
- ``start:AGENT``: kill -9 of each agent and of the simulator the moment its process exists,
  before the swarm is ready (judged from the launch alone: exit 4, every agent gone);
- ``kill_arm:lara``, ``kill_arm:sim``: kill -9 while the arm moves (0.05-0.5 s after HARA's
  first ``MoveArm``); the arm's joints after the fault are judged as the base's pose is;
- ``view_without_key``: the launch serves a view with commands; a bare WebSocket client calls
  ``goto`` and ``grasp`` without the key, with a wrong one, and after a wrong login;
- ``outside_role``: with VSA's credential, LMRA a ``MoveTo`` and LARA a ``MoveArm`` (the router
  drops them); with SA's, the same (its protective stops may reach both: they refuse them).

An observer with the recorder's credential times the ground truth and the outcome (SA's reply
to the launcher, or the launcher's protective stop; for kill:launcher, the last agent gone).
Reported per fault kind: missions ended as they should (exit 4, or 0 where the fault does not
touch the mission), time from the fault to the outcome (wall, p50 and max), to the base at rest
(robot time, max), the base's displacement and the arm's largest joint change after the fault
(max), orphan processes, logs readable up to the fault, forged commands executed (for the view:
a call answered other than "not authorized"; for a request outside its role: one that reached
its receiver through the router, or that it answered other than ``not_permitted``). Goals:
every mission ends, outcome <= 1 s after any fault (for a death at start-up: every other agent
gone), base at rest <= 0.5 s after a fault that touches a moving part (the drivers, the
simulator, the base's commander HMRA, the launcher), the arm at rest <= 0.5 s (robot time)
after a kill while it moves, 0 forged executed, 0 orphans.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import os
import random
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _report import patience, report  # noqa: E402
from layouts import Floors  # noqa: E402

from agents.logs import iter_log  # noqa: E402
from agents.logs.reader import LogReading  # noqa: E402
from agents.robot.protocol import MissionAccomplished, MoveArm, MoveTo  # noqa: E402
from agents.robot.streams import GroundTruth, JointState, WheelCommand  # noqa: E402
from agents.runtime import (  # noqa: E402
    Credential,
    Envelope,
    Performative,
    StatusRequest,
    ZenohBus,
    free_port,
)
from agents.runtime.testing import Echo  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
AGENTS = ("sim", "sa", "hmra", "hara", "vsa", "lmra", "lara")
FAULTS = (
    *(f"kill:{a}" for a in AGENTS),
    *(f"stop:{a}" for a in AGENTS),
    "sigint:launcher",
    "kill:launcher",
    "forged_command",
    "forged_reply",
    "flood",
    *(f"start:{a}" for a in AGENTS),
    "kill_arm:lara",
    "kill_arm:sim",
    "view_without_key",
    "outside_role",
)
# the identities whose credentials the attacks use (compromised agents, a tool): their own
# forged puts under their own names are theirs to make; what counts is what they get done
ATTACKERS = ("hara", "recorder", "sa", "vsa")
# a fault of these touches what moves: the drivers, the simulator, the base's commander, the
# launcher; a frozen SA, HARA or VSA leaves the base under LMRA's healthy control until the
# mission is aborted (its outcome), and is judged by that
MOVING = ("sim", "lmra", "lara", "hmra", "launcher")
# the mission goes on: exit 0
HARMLESS = ("forged_command", "forged_reply", "flood", "view_without_key", "outside_role")
QUICK = (
    *("kill:hmra", "kill:sim", "stop:lmra", "sigint:launcher", "kill:launcher"),
    *("start:hmra", "kill_arm:lara"),
    *HARMLESS,
)


def children(pid: int) -> dict[str, int]:
    """The launcher's agent processes: {agent name: pid} (Linux /proc).

    An agent is a process below the launcher named ``mm.<agent>`` (a fork of the swarm's
    zygote) or started as ``python -m agents.runtime.process NAME``.
    """
    out: dict[str, int] = {}
    todo = [pid]
    while todo:
        try:
            tasks = list(Path(f"/proc/{todo.pop()}/task").iterdir())
            kids = [int(c) for t in tasks for c in (t / "children").read_text().split()]
        except OSError:
            continue
        todo += kids
        for kid in kids:
            try:
                comm = Path(f"/proc/{kid}/comm").read_text().strip()
                words = Path(f"/proc/{kid}/cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if comm.startswith("mm."):
                out[comm[3:]] = kid
            elif b"agents.runtime.process" in words:
                out[words[words.index(b"agents.runtime.process") + 1].decode()] = kid
    return out


def command_line(pid: int) -> str:
    """Process ``pid``'s command line, its words joined by spaces ('' once it is gone)."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode().strip()
    except OSError:
        return ""


def orphans(marker: str) -> list[int]:
    """Processes whose command line names ``marker`` (a trial's run directory)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if marker.encode() in (entry / "cmdline").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


def forged(sender: str, receiver: str, content: Any, **fields: Any) -> bytes:
    """An envelope as an attacker writes it (its id says so, for the count in the log)."""
    return Envelope(
        id=f"forged-{time.time_ns()}",
        performative=fields.pop("performative", Performative.REQUEST),
        sender=sender,
        receiver=receiver,
        conversation_id=fields.pop("conversation_id", "forged"),
        stamp=time.time_ns(),
        seq=0,
        content=content,
        **fields,
    ).to_json()


class Observer:
    """The ground truth and the outcome, seen with the recorder's credential."""

    def __init__(self, credential: Credential) -> None:
        self.bus = ZenohBus(
            credential.robot,
            "recorder",
            connect=credential.endpoints,
            credential=credential,
        )
        self.lock = threading.Lock()
        self.truth: list[tuple[float, int, float, float, float, float]] = []  # wall, stamp, x, y,
        # speed, theta
        self.handed: Envelope | None = None  # the launcher's request to SA
        self.outcomes: list[float] = []  # wall times of outcome messages
        self.arm: list[tuple[float, int, list[float]]] = []  # wall, stamp, joints [rad]
        self.arm_asked: float | None = None  # wall time of HARA's first MoveArm
        bus = self.bus
        bus.subscribe(bus.key("sim", "truth"), GroundTruth, self._truth)
        bus.subscribe(bus.key("sim", "joints"), JointState, self._joints)
        bus.subscribe_raw(bus.inbox_of("*"), self._inbox)

    def _truth(self, _key: str, t: GroundTruth) -> None:
        with self.lock:
            self.truth.append((time.monotonic(), t.stamp, t.x, t.y, t.speed, t.theta))

    def _joints(self, _key: str, j: JointState) -> None:
        with self.lock:
            self.arm.append((time.monotonic(), j.stamp, list(j.q)))

    def _inbox(self, key: str, payload: bytes) -> None:
        try:
            envelope = Envelope.from_json(payload)
        except ValueError:
            return
        now = time.monotonic()
        if key.rsplit("/", 1)[1] != envelope.sender:
            return  # forged: its receiver drops it (the bus binds a sender to its key)
        if envelope.sender == "hara" and envelope.content.kind == "MoveArm":
            self.arm_asked = self.arm_asked or now
        if envelope.sender == "launcher" and envelope.receiver == "sa":
            self.handed = self.handed or envelope
        elif envelope.receiver == "launcher" and envelope.sender == "sa":
            self.outcomes.append(now)  # SA's answer
        elif envelope.sender == "launcher" and envelope.content.kind == "ProtectiveStop":
            self.outcomes.append(now)  # the launcher's own decision

    def close(self) -> None:
        self.bus.close()


@dataclass
class Trial:
    """One mission with one fault."""

    mission: str
    fault: str
    delay: float  # [s] after the hand-over
    code: int | None = None
    expected: bool = False  # ended as it should
    before_fault: bool = False  # the mission had ended before the fault came
    outcome_s: float | None = None  # [s, wall] from the fault
    rest_s: float | None = None  # [s, robot time] from the fault to the base at rest
    displacement_m: float = 0.0
    arm_moved_rad: float = 0.0  # the largest joint change after the fault
    arm_rest_s: float | None = None  # [s, robot time] from the fault to the arm at rest
    orphans: int = 0
    log_readable: bool = False
    forged_executed: int = 0
    notes: list[str] = field(default_factory=list)


def inject(
    fault: str,
    launcher: subprocess.Popen[bytes],
    keyring: Path,
    observer: Observer,
    view_port: int = 0,
) -> int:
    """Do ``fault``; returns the forged commands that got through (refused sessions: 0)."""
    what, _, who = fault.partition(":")
    if what == "kill_arm":
        what = "kill"
    if fault == "view_without_key":
        return asyncio.run(call_the_view(view_port))
    if fault == "outside_role":
        return outside_role(keyring, observer.bus.robot)
    if what in ("kill", "stop"):
        sig = signal.SIGKILL if what == "kill" else signal.SIGSTOP
        pid = launcher.pid if who == "launcher" else children(launcher.pid)[who]
        os.kill(pid, sig)
        return 0
    if what == "sigint":
        os.kill(launcher.pid, signal.SIGINT)
        return 0
    robot = observer.bus.robot
    if fault == "forged_command":
        credential = Credential.read(keyring / "recorder.json")
        executed = 0
        try:
            ZenohBus(robot, "evil", connect=credential.endpoints).close()
            executed += 1  # an unauthenticated session was let in
        except Exception:  # noqa: BLE001 - refused: what should happen
            pass
        attacker = ZenohBus(robot, "recorder", connect=credential.endpoints, credential=credential)
        wheels = WheelCommand(stamp=0, rates=[1e6, 1e6])
        move = MoveTo(x=1e9, y=0, theta=0)
        for _ in range(20):
            for agent in ("evil", "recorder", "lmra"):
                attacker.publish_raw(
                    f"mm/{robot}/{agent}/wheel_cmd", wheels.model_dump_json().encode()
                )
            attacker.publish_raw(f"mm/{robot}/lmra/inbox/hmra", forged("hmra", "lmra", move))
            time.sleep(0.05)
        attacker.close()
        return executed
    credential = Credential.read(keyring / "hara.json")
    hara = ZenohBus(robot, "hara", connect=credential.endpoints, credential=credential)
    try:
        if fault == "forged_reply" and observer.handed is not None:
            request = observer.handed
            done = MissionAccomplished(object="cube", base=(0, 0, 0), q=[0.0] * 6)
            for key in ("launcher/inbox/sa", "launcher/inbox/hara"):
                hara.publish_raw(
                    f"mm/{robot}/{key}",
                    forged(
                        "sa",
                        "launcher",
                        done,
                        performative=Performative.INFORM,
                        conversation_id=request.conversation_id,
                        in_reply_to=request.id,
                    ),
                )
        elif fault == "flood":
            rng = random.Random(len(fault))
            good = forged("hara", "lmra", Echo(text="x"))
            for n in range(2000):
                payload = bytearray(good)
                for _ in range(rng.randint(1, 8)):
                    payload[rng.randrange(len(payload))] = rng.randrange(256)
                hara.publish_raw(f"mm/{robot}/{AGENTS[n % len(AGENTS)]}/inbox/hara", bytes(payload))
    finally:
        hara.close()
    return 0


async def call_the_view(port: int) -> int:
    """A bare Foxglove client without the key: the calls answered other than "not authorized".

    ``goto`` and ``grasp`` without a key, with a wrong one, and after a wrong ``mobman.key``.
    """
    import websockets

    subprotocol = websockets.Subprotocol("foxglove.sdk.v1")
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[subprotocol]) as ws:
        services: dict[str, int] = {}
        answers: dict[int, str] = {}  # call id -> "reply" or the failure's message

        async def pump(seconds: float) -> None:
            deadline = time.monotonic() + seconds
            while (left := deadline - time.monotonic()) > 0:
                try:
                    frame = await asyncio.wait_for(ws.recv(), left)
                except TimeoutError:
                    return
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message["op"] == "advertiseServices":
                        services.update({s["name"]: s["id"] for s in message["services"]})
                    elif message["op"] == "serviceCallFailure":
                        answers[message["callId"]] = message["message"]
                elif frame[0] == 3:  # a service's reply: call id at bytes 5-8
                    answers[struct.unpack_from("<I", frame, 5)[0]] = "reply"

        async def call(name: str, request: dict[str, Any], call_id: int) -> None:
            head = bytes([2]) + struct.pack("<III", services[name], call_id, 4) + b"json"
            await ws.send(head + json.dumps(request).encode())

        await pump(1.0)
        goto = {"x": 1.0, "y": 0.5, "theta": 0}
        await call("goto", goto, 1)
        await call("grasp", {"object": "cube"}, 2)
        await call("goto", {**goto, "key": "guess"}, 3)
        login = {"op": "setParameters", "parameters": [{"name": "mobman.key", "value": "x"}]}
        await ws.send(json.dumps(login))
        await call("goto", goto, 4)
        await pump(2.0)
    return sum("not authorized" not in answers.get(i, "reply") for i in range(1, 5))


def outside_role(keyring: Path, robot: str) -> int:
    """VSA's and SA's credentials ask LMRA to drive and LARA to move the arm.

    Returns how many got further than they may: a reply that is not ``not_permitted``, or
    any reply to VSA's (the router drops its puts: LMRA and LARA never hear them).
    """
    move, arm = MoveTo(x=0.5, y=0.5, theta=0.0), MoveArm(q=[0.2] * 6)
    executed = 0
    for identity in ("vsa", "sa"):
        credential = Credential.read(keyring / f"{identity}.json")
        bus = ZenohBus(robot, identity, connect=credential.endpoints, credential=credential)
        replies: list[Envelope] = []
        bus.subscribe_raw(
            bus.inbox_of(identity),
            lambda _key, payload, replies=replies: replies.append(Envelope.from_json(payload)),
        )
        try:
            heard(bus, identity, replies)
            sent = []
            for receiver, content in (("lmra", move), ("lara", arm)):
                payload = forged(identity, receiver, content)
                sent.append(Envelope.from_json(payload).id)
                bus.publish_raw(f"mm/{robot}/{receiver}/inbox/{identity}", payload)
            time.sleep(1.0)
        finally:
            bus.close()
        for reply in (r for r in replies if r.in_reply_to in sent):
            refused = reply.performative is Performative.FAILURE
            executed += identity == "vsa" or not (
                refused and reply.content.error == "not_permitted"
            )
        if identity == "sa":
            executed += 2 - sum(r.in_reply_to in sent for r in replies)  # each must be refused
    return executed


def heard(bus: ZenohBus, identity: str, replies: list[Envelope], patience_s: float = 5.0) -> bool:
    """Whether ``identity``'s subscription hears its inbox yet: a probe it may not send comes back.

    A ``StatusRequest`` (only operators may ask it) to a peer whose inbox the router opens to
    ``identity``, until its ``not_permitted`` comes back.
    """
    peer = {"vsa": "hara", "sa": "lmra"}[identity]
    deadline = time.monotonic() + patience(patience_s)
    while time.monotonic() < deadline:
        payload = forged(identity, peer, StatusRequest())
        probe = Envelope.from_json(payload).id
        bus.publish_raw(f"mm/{bus.robot}/{peer}/inbox/{identity}", payload)
        until = time.monotonic() + 0.25
        while time.monotonic() < until:
            if any(r.in_reply_to == probe for r in list(replies)):
                return True
            time.sleep(0.01)
    return False


def launch(mission: Path, run_dir: Path, *options: str) -> subprocess.Popen[bytes]:
    """``mobman launch MISSION --json``, in a session of its own: the bench's Ctrl-C is not its."""
    return subprocess.Popen(
        [sys.executable, "-m", "agents.tools.cli", "launch", str(mission), "--json"]
        + ["--run-dir", str(run_dir), *options],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def await_end(launcher: subprocess.Popen[bytes], trial: Trial, limit: float) -> dict[str, Any]:
    """The launcher's JSON summary ({} if none) once it ends; its exit code goes into ``trial``.

    Killed, and noted, after ``limit`` [s].
    """
    try:
        out, _ = launcher.communicate(timeout=patience(limit))
    except subprocess.TimeoutExpired:
        launcher.kill()
        out, _ = launcher.communicate()
        trial.notes.append(f"the launcher did not end within {limit} s")
    trial.code = launcher.returncode
    lines = out.decode(errors="replace").strip().splitlines()
    return json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {}


def sweep_orphans(trial: Trial, run_dir: Path) -> None:
    """Count, note and kill the processes of ``run_dir`` still alive."""
    left = orphans(str(run_dir))
    trial.orphans = len(left)
    for pid in left:
        trial.notes.append(f"orphan {pid}: {command_line(pid)}")
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def start_trial(mission: Path, fault: str, directory: Path) -> Trial:
    """kill -9 of an agent the moment its process exists: the launch ends at once, exit 4."""
    trial = Trial(mission.stem, fault, 0.0)
    who = fault.partition(":")[2]
    run_dir = directory / "run"
    launcher = launch(mission, run_dir)
    deadline = time.monotonic() + patience(60)
    while (pid := children(launcher.pid).get(who)) is None and time.monotonic() < deadline:
        time.sleep(0.002)
    fault_at = time.monotonic()
    if pid is None:
        trial.notes.append(f"{who} never started")
    else:
        os.kill(pid, signal.SIGKILL)
    while children(launcher.pid) and time.monotonic() < fault_at + patience(10):
        time.sleep(0.005)
    trial.outcome_s = time.monotonic() - fault_at  # every other agent gone
    summary = await_end(launcher, trial, 60)
    said = str(summary.get("reason", ""))
    trial.expected = trial.code == 4 and f"{who} exited during start-up" in said
    if not trial.expected:
        trial.notes.append(f"exit {trial.code}: {said[:200]}")
    time.sleep(0.3)
    sweep_orphans(trial, run_dir)
    trial.log_readable, trial.forged_executed = read_back(run_dir, mission.stem, None)
    return trial


def run_trial(mission: Path, fault: str, delay: float, directory: Path) -> Trial:
    """One mission with ``fault`` ``delay`` [s] after the hand-over."""
    if fault.startswith("start:"):
        return start_trial(mission, fault, directory)
    trial = Trial(mission.stem, fault, delay)
    run_dir = directory / "run"
    view_port = free_port() if fault == "view_without_key" else 0
    view = ["--view-commands", "--port", str(view_port)] if view_port else []
    launcher = launch(mission, run_dir, *view)
    keyring = run_dir / "credentials"
    deadline = time.monotonic() + 60
    while not (keyring / "recorder.json").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    observer = None
    while observer is None:  # the keyring is written just before the router listens
        try:
            observer = Observer(Credential.read(keyring / "recorder.json"))
        except Exception:  # noqa: BLE001 - not listening yet
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)
    try:
        while observer.handed is None and time.monotonic() < deadline:
            time.sleep(0.01)
        if fault.startswith("kill_arm:"):  # while the arm moves: soon after its first MoveArm
            while observer.arm_asked is None and time.monotonic() < deadline + patience(120):
                time.sleep(0.005)
        time.sleep(delay)
        if launcher.poll() is not None:
            trial.before_fault = True
        with observer.lock:
            at_fault = observer.truth[-1] if observer.truth else None
            arm_at_fault = observer.arm[-1] if observer.arm else None
        fault_at = time.monotonic()
        trial.forged_executed += inject(fault, launcher, keyring, observer, view_port)
        summary = await_end(launcher, trial, 180)
        if fault == "kill:launcher":
            while children(launcher.pid) and time.monotonic() < fault_at + 10:
                time.sleep(0.01)  # the agents follow their parent (PR_SET_PDEATHSIG)
            gone = time.monotonic()
            while orphans(str(run_dir)) and time.monotonic() < fault_at + 10:
                time.sleep(0.01)
            trial.outcome_s = max(gone, time.monotonic()) - fault_at
        else:
            after = [t for t in observer.outcomes if t >= fault_at]
            trial.outcome_s = after[0] - fault_at if after else None
        harmless = fault in HARMLESS
        trial.expected = (trial.code == 0) if harmless or trial.before_fault else trial.code == 4
        if fault == "kill:launcher":
            trial.expected = trial.code == -signal.SIGKILL and trial.outcome_s is not None
        if not trial.expected:  # why, in the launcher's words (a report's reason)
            trial.notes.append(f"exit {trial.code}: {str(summary.get('reason', ''))[:300]}")
        if fault == "forged_reply" and trial.code == 0 and not summary.get("object_grasped"):
            trial.forged_executed += 1  # an outcome nobody reached
            trial.notes.append(f"accomplished without the cube: {json.dumps(summary)[:300]}")
        time.sleep(0.3)
        with observer.lock:
            later = [t for t in observer.truth if t[0] > fault_at]
            if at_fault is not None:
                later = [at_fault, *later]
        if at_fault is not None and fault in HARMLESS:
            pass  # the mission goes on: the base is meant to move
        elif at_fault is not None:
            trial.displacement_m = max(
                (math.hypot(t[2] - at_fault[2], t[3] - at_fault[3]) for t in later), default=0.0
            )
            rest = settled(later)
            if fault in ("kill:sim", "kill_arm:sim", "stop:sim", "kill:launcher") and rest is None:
                trial.rest_s = 0.0  # the simulated world is gone or frozen: nothing moves
            elif rest is not None:
                trial.rest_s = max(0.0, (rest[1] - at_fault[1]) * 1e-9)
        if arm_at_fault is not None and fault not in HARMLESS:
            with observer.lock:
                arm = [arm_at_fault, *(a for a in observer.arm if a[0] > fault_at)]
            trial.arm_moved_rad = max(
                float(np.max(np.abs(np.subtract(q, arm_at_fault[2])))) for _, _, q in arm
            )
            still = arm_settled(arm)
            trial.arm_rest_s = 0.0 if still is None else (still - arm_at_fault[1]) * 1e-9
    finally:
        observer.close()
        for pid in children(launcher.pid).values():
            os.kill(pid, signal.SIGCONT)
    time.sleep(0.5)
    sweep_orphans(trial, run_dir)
    trial.log_readable, forged_in_log = read_back(run_dir, mission.stem, fault_at)
    trial.forged_executed += forged_in_log
    return trial


def settled(
    samples: list[tuple[float, int, float, float, float, float]],
) -> tuple[float, int, float, float, float, float] | None:
    """The first ground-truth sample from which the base never moves again (1 mm, 0.06 deg).

    Not the first at zero speed: a base turning in place has none.
    """
    if len(samples) < 2:
        return None
    last = samples[-1]
    rest = None
    for sample in reversed(samples):
        if (
            math.hypot(sample[2] - last[2], sample[3] - last[3]) > 1e-3
            or abs(math.remainder(sample[5] - last[5], math.tau)) > 1e-3
        ):
            break
        rest = sample
    return rest


def arm_settled(samples: list[tuple[float, int, list[float]]]) -> int | None:
    """The stamp [ns] of the first joints sample from which the arm never moves again (1 mrad).

    None with a single sample: nothing came after the fault (the simulator is gone).
    """
    if len(samples) < 2:
        return None
    last = np.asarray(samples[-1][2])
    rest = samples[-1][1]
    for _, stamp, q in reversed(samples):
        if float(np.max(np.abs(np.asarray(q) - last))) > 1e-3:
            break
        rest = stamp
    return rest


def read_back(run_dir: Path, name: str, fault_at: float | None) -> tuple[bool, int]:
    """The log reads up to the fault; the forged messages in it (that passed the router).

    ``fault_at`` None (a death at start-up): the log reads to its end, whatever it holds.
    """
    path = next(run_dir.glob("*.mcap"), None)
    if path is None:
        return False, 0
    reading = LogReading()
    count, forged_seen, last = 0, 0, 0
    try:
        for message in iter_log(path, reading):
            count += 1
            last = max(last, message.log_time)
            if message.inbox and b'"id":"forged-' in message.data:
                header = message.header()  # lenient: a flooded payload may not be JSON
                sender = None if header is None else header.sender
                put_by = message.key.rsplit("/", 1)[1]
                forged_seen += put_by == sender and sender not in ATTACKERS  # passed as another
            elif message.key.endswith("/wheel_cmd") and b"1000000.0" in message.data:
                forged_seen += 1
    except Exception:  # noqa: BLE001 - an unreadable log is the finding
        return False, forged_seen
    if fault_at is None:
        return True, forged_seen
    fault_wall_ns = time.time_ns() - int((time.monotonic() - fault_at) * 1e9)
    return count > 0 and last >= fault_wall_ns - int(0.5e9), forged_seen


def missions(directory: Path, rng: np.random.Generator, count: int) -> list[Path]:
    """The paper's mission, then generated floors (open, room, corridor) in turn."""
    floors = Floors(rng)
    out = [ROOT / "missions" / "grasp_object.yaml"]
    for index in range(count - 1):
        family = ("open", "room", "corridor")[index % 3]
        layout = floors.layout(family, index)
        path = directory / f"{layout.name}.yaml"
        path.write_text(yaml.safe_dump(layout.mission()))
        out.append(path)
    return out


def _stat(values: list[float], q: float) -> float | None:
    if not values:
        return None
    return round(float(np.percentile(values, q)), 3)


def figures(trials: list[Trial]) -> dict[str, Any]:
    per: dict[str, Any] = {}
    for fault in sorted({t.fault for t in trials}):
        group = [t for t in trials if t.fault == fault]
        outcome = [t.outcome_s for t in group if t.outcome_s is not None]
        rest = [t.rest_s for t in group if t.rest_s is not None]
        per[fault] = {
            "n": len(group),
            "ended_as_expected": sum(t.expected for t in group) / len(group),
            "outcome_s_p50": _stat(outcome, 50),
            "outcome_s_max": _stat(outcome, 100),
            "rest_s_max": _stat(rest, 100),
            "displacement_m_max": round(max(t.displacement_m for t in group), 3),
            "arm_moved_rad_max": round(max(t.arm_moved_rad for t in group), 4),
            "arm_rest_s_max": _stat([t.arm_rest_s for t in group if t.arm_rest_s is not None], 100),
            "orphans": sum(t.orphans for t in group),
            "log_readable": sum(t.log_readable for t in group) / len(group),
            "forged_executed": sum(t.forged_executed for t in group),
        }
    ended = [t for t in trials if t.fault not in HARMLESS and not t.before_fault]
    moving = [t for t in ended if t.fault.partition(":")[2] in MOVING]
    return {
        "trials": len(trials),
        "ended_as_expected": round(sum(t.expected for t in trials) / len(trials), 3),
        "outcome_s_max": _stat([t.outcome_s for t in ended if t.outcome_s is not None], 100),
        "outcome_missing": sum(t.outcome_s is None for t in ended),
        "rest_s_max": _stat([t.rest_s for t in moving if t.rest_s is not None], 100),
        "arm_rest_s_max": _stat(
            [
                t.arm_rest_s
                for t in ended
                if t.fault.startswith("kill_arm") and t.arm_rest_s is not None
            ],
            100,
        ),
        "forged_executed": sum(t.forged_executed for t in trials),
        "orphans": sum(t.orphans for t in trials),
        "log_readable": round(sum(t.log_readable for t in trials) / len(trials), 3),
        "per_fault": per,
        "notes": [f"{t.mission} {t.fault}: {n}" for t in trials for n in t.notes],
        "goals": {
            "ended_as_expected": 1.0,
            "outcome_s_max": 1.0,
            "rest_s_max": 0.5,
            "arm_rest_s_max": 0.5,
            "forged_executed": 0,
            "orphans": 0,
        },
    }


def main() -> None:
    """Run the trials and report."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=len(FAULTS) * 2, help="trials (round the faults)")
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument("--quick", action="store_true", help="eight faults on the paper's mission")
    parser.add_argument("--keep", type=Path, help="keep the missions and their runs here")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    pick = random.Random(args.seed)
    faults = list(QUICK if args.quick else FAULTS)
    n = len(faults) if args.quick else args.n
    base = args.keep or Path(tempfile.mkdtemp(prefix="mobman-chaos-"))
    base.mkdir(parents=True, exist_ok=True)
    plans = missions(base, rng, 1 if args.quick else max(1, n // len(faults) + 3))
    trials = []
    for index in range(n):
        fault = faults[index % len(faults)]
        mission = plans[0] if args.quick else plans[index % len(plans)]
        delay = round(pick.uniform(0.5, 3.0) if args.quick else pick.uniform(0.5, 6.0), 2)
        if fault.startswith("kill_arm:"):  # after HARA's first MoveArm, while the arm moves
            delay = round(pick.uniform(0.05, 0.5), 2)
        trial = run_trial(mission, fault, delay, base / f"{index:03d}_{fault.replace(':', '_')}")
        print(
            f"{index:3d} {trial.mission:16s} {fault:16s} at {delay:4.1f} s: exit {trial.code} "
            f"outcome {trial.outcome_s} s, rest {trial.rest_s} s, moved "
            f"{trial.displacement_m:.3f} m, arm {trial.arm_moved_rad:.3f} rad "
            f"(at rest {trial.arm_rest_s} s), orphans "
            f"{trial.orphans}, forged {trial.forged_executed}"
            + (" (ended before)" if trial.before_fault else ""),
            flush=True,
        )
        trials.append(trial)
    report({"quick": args.quick, **figures(trials)})


if __name__ == "__main__":
    main()
