"""Swarms: a swarm file's schema, and starting its agents one process each.

A swarm spec (YAML, pydantic-validated) names the robot, the Zenoh profile and the agents
(name, kind, settings). :class:`Swarm` starts each agent as ``python -m agents.runtime.process
NAME SPEC`` in its own process, with the launcher's own router session as the rendezvous the
agents connect to (each with its own credential from the swarm's
:class:`~agents.runtime.security.Keyring`; the router refuses any other session and enforces
the swarm's access rules), watches them through a :class:`~agents.runtime.directory.Directory`, and
stops everything within ``stop_timeout`` (SIGTERM, then SIGKILL), leaving no orphans: each
child also asks the kernel to end it if the launcher dies (:mod:`agents.runtime.process`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from agents.errors import InvalidValueError, SwarmFileError, UnknownNameError
from kinematics.config import load_yaml
from kinematics.errors import ConfigError

from .bus import ZenohBus, open_router
from .clock import Clock, WallClock
from .directory import Directory
from .keys import check_name
from .permissions import PermissionTable
from .process import LAUNCHED, on_signals
from .registry import agent_class
from .security import Credential, Keyring, advertise, withdraw
from .timing import cpu_seconds
from .zygote import Forked, ForkServerError, Zygote, shared_zygote

FORK = "MOBMAN_FORK"  # "0": every agent its own python, not a fork of the swarm's zygote
logger = logging.getLogger("mobman.swarm")


class AgentSpec(BaseModel):
    """One agent of a swarm."""

    model_config = ConfigDict(extra="forbid")
    name: str
    kind: str
    settings: dict[str, Any] = Field(default_factory=dict)

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        return check_name(value)

    @model_validator(mode="after")
    def _settings(self) -> AgentSpec:
        """The kind exists and its settings validate (so a bad file fails before any start)."""
        try:
            cls = agent_class(self.kind)
        except UnknownNameError as exc:
            raise InvalidValueError(str(exc)) from None
        try:
            cls.Settings.model_validate(self.settings)
        except ValidationError as exc:
            first = exc.errors(include_url=False)[0]
            where = ".".join(str(part) for part in first["loc"])
            raise InvalidValueError(f"settings.{where}: {first['msg']}") from None
        return self


class SwarmSpec(BaseModel):
    """A swarm file: robot, transport, clock, agents."""

    model_config = ConfigDict(extra="forbid")
    robot: str = "robot"
    profile: str = "local"
    connect: list[str] = Field(
        default_factory=list, description="endpoints (default: the launcher)"
    )
    clock: Literal["wall", "sim", "lockstep"] = "wall"  # lockstep: the simulator waits
    secure: bool = Field(
        default=True,
        description="authenticate every session and enforce the access rules (docs/security.md)",
    )
    agents: list[AgentSpec] = Field(min_length=1)

    @field_validator("robot")
    @classmethod
    def _robot(cls, value: str) -> str:
        return check_name(value, "robot name")

    @field_validator("agents")
    @classmethod
    def _unique(cls, agents: list[AgentSpec]) -> list[AgentSpec]:
        names = [a.name for a in agents]
        if len(set(names)) != len(names):
            raise InvalidValueError(f"agent names repeat: {names}")
        return agents

    def clock_owners(self) -> dict[str, bool]:
        """{agent name: its kind owns the clock}: the identities of the swarm's agents."""
        return {a.name: bool(agent_class(a.kind).clock_owner) for a in self.agents}

    def roster(self) -> dict[str, str]:
        """{agent name: its kind} (the class's ``kind``: a ``module:Class`` path resolved)."""
        return {a.name: agent_class(a.kind).kind for a in self.agents}

    def permissions(self) -> PermissionTable:
        """Who may send which content kind to which agent of this swarm (permissions.py)."""
        grants = {a.name: agent_class(a.kind).grants() for a in self.agents}
        return PermissionTable.of(grants, self.roster())

    def agent(self, name: str) -> AgentSpec:
        """The spec of ``name``; UnknownNameError lists the known ones."""
        for spec in self.agents:
            if spec.name == name:
                return spec
        raise UnknownNameError("agent", name, [a.name for a in self.agents], " in the swarm")


def load_swarm(path: str | Path) -> SwarmSpec:
    """Read and validate a swarm file.

    Raises:
        SwarmFileError: naming the file, the line and the field.
    """
    try:
        return load_yaml(path, SwarmSpec)
    except ConfigError as exc:
        raise SwarmFileError.from_config(exc) from None


def free_port() -> int:
    """A TCP port on loopback that nothing listens on right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class StartDeath:
    """An agent whose process exited while the swarm started: its exit and its last error."""

    agent: str
    code: int  # its exit code, or minus the signal that ended it
    error: str = ""  # the last line of its log, if it exited on an error of its own

    def __str__(self) -> str:
        if self.code < 0:
            try:
                how = f"killed by {signal.Signals(-self.code).name}"
            except ValueError:
                how = f"killed by signal {-self.code}"
        else:
            how = f"exit code {self.code}"
        return f"{self.agent} exited during start-up ({how})" + (
            f": {self.error}" if self.error else ""
        )


@dataclass
class LaunchSummary:
    """What happened to a swarm."""

    agents: list[str]
    alive_after: float | None = None  # [s] from the first start until all alive
    ready_after: float | None = None  # [s] from the first start until all heard their inputs
    waiting: dict[str, list[str]] = field(default_factory=dict)  # agent: inputs not heard
    stopped_after: float | None = None  # [s] from the stop request until all exited
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    killed: list[str] = field(default_factory=list)  # needed SIGKILL
    lost: list[tuple[str, str]] = field(default_factory=list)  # (agent, reason) while running
    died: StartDeath | None = None  # the first agent whose process exited before all were ready

    def waiting_text(self) -> str:
        """The missing inputs in a line: ``sa (mm/robot/lmra/odom); vsa (...)``."""
        return "; ".join(f"{name} ({', '.join(keys)})" for name, keys in self.waiting.items())


class Swarm:
    """A running swarm (use as a context manager, or call :meth:`start` and :meth:`stop`)."""

    def __init__(
        self,
        spec: SwarmSpec,
        spec_path: Path,
        *,
        stop_timeout: float = 2.0,
        log_dir: Path | None = None,
        clock: Clock | None = None,
        endpoint: str | None = None,
        patience: float = Directory.PATIENCE,
        credentials: Path | None = None,
        fork: bool | None = None,
    ) -> None:
        """Args: spec and the file it came from (the children read it); stop_timeout [s].

        ``clock`` stamps the launcher's own messages (default: wall time); ``endpoint`` the
        launcher listens on, for the agents and for others (a REPL); default: a free port;
        ``patience``: the seconds of silence after which the directory calls one lost;
        ``credentials``: the keyring's directory (default: ``log_dir/credentials``, or a
        temporary one); with ``spec.connect``, the keyring the router there was given;
        ``fork``: the agents are forks of a :class:`~agents.runtime.zygote.Zygote` (default:
        yes, unless ``MOBMAN_FORK=0``), else each its own ``python``.
        """
        self.spec, self.spec_path, self.stop_timeout = spec, spec_path, stop_timeout
        self.log_dir = log_dir
        self.processes: dict[str, subprocess.Popen[bytes] | Forked] = {}
        # fork the agents from one process that imported their modules once (Linux, macOS)
        self.fork = fork if fork is not None else os.environ.get(FORK, "1") != "0"
        self.fork = self.fork and hasattr(os, "fork")
        self.zygote: Zygote | None = None
        self.summary = LaunchSummary([a.name for a in spec.agents])
        self.endpoint = spec.connect or [endpoint or f"tcp/127.0.0.1:{free_port()}"]
        self._hub: Any = None
        self.bus: ZenohBus | None = None
        self.directory: Directory | None = None
        self._stopped = threading.Event()
        self._now = (clock or WallClock()).now
        self.patience = patience
        self.on_bus: list[Callable[[ZenohBus], None]] = []  # run before the agents start
        self.credentials = credentials
        self.keyring: Keyring | None = None
        self._scratch: str | None = None  # a temporary keyring directory, removed at stop
        self._pointers: list[Path] = []  # where this user's tools find the keyring
        self.before_close: list[Callable[[], None]] = []  # run once they have all exited

    def start(self, timeout: float = 10.0) -> LaunchSummary:
        """Start every agent; wait until all are alive, then until all are ready.

        Each wait gives up after ``timeout`` [s] without progress (one more agent alive, or an
        input heard): a slow machine takes longer, a hung agent fails it. Ready: each has heard
        every stream it follows; ``summary.waiting`` names the inputs still missing.
        """
        if not self.spec.connect:
            keyring = self._issue_keyring() if self.spec.secure else None
            self._hub = open_router(self.endpoint, keyring=keyring)
            if keyring is not None:  # now that it listens: where this user's tools find it
                self._pointers = advertise(keyring, self.endpoint)
            self.bus = ZenohBus(self.spec.robot, "launcher", session=self._hub, now=self._now)
        else:
            self.bus = ZenohBus(
                self.spec.robot,
                "launcher",
                profile=self.spec.profile,
                connect=self.endpoint,
                now=self._now,
                credential=self._credential("launcher"),
            )
        for hook in self.on_bus:
            hook(self.bus)
        self.directory = Directory(self.bus, self.patience).start()
        self.directory.on_leave(
            lambda name, reason: (
                None if self._stopped.is_set() else self.summary.lost.append((name, reason))
            )
        )
        started = time.monotonic()
        env = dict(os.environ, PYTHONUNBUFFERED="1", **{LAUNCHED: "1"})
        if self.fork:
            kinds = sorted({entry.kind for entry in self.spec.agents})
            try:
                self.zygote = shared_zygote(kinds, env, marker=str(self.spec_path))
            except ForkServerError as exc:  # each agent its own python, as without fork
                logger.warning("%s; starting each agent on its own", exc)
        for entry in self.spec.agents:
            argv = [entry.name, str(self.spec_path)]
            for endpoint in self.endpoint:
                argv += ["--connect", endpoint]
            if self.keyring is not None:
                argv += ["--credentials", str(self.keyring.credential_path(entry.name))]
            log_path = None if self.log_dir is None else self.log_dir / f"{entry.name}.log"
            if self.zygote is not None:
                self.processes[entry.name] = self.zygote.fork(argv, log_path)
                continue
            log = (
                contextlib.nullcontext(subprocess.DEVNULL)
                if log_path is None
                else open(log_path, "wb")  # the child keeps its own copy
            )
            with log as out:
                self.processes[entry.name] = subprocess.Popen(
                    [sys.executable, "-m", "agents.runtime.process", *argv],
                    env=env,
                    stdout=out,
                    stderr=subprocess.STDOUT,
                )
        dead = self._any_exited
        if self.directory.wait_for(self.summary.agents, timeout, patient=True, give_up=dead):
            self.summary.alive_after = time.monotonic() - started
            agents = self.summary.agents
            self.summary.waiting = self.directory.wait_until_ready(
                agents, timeout, patient=True, give_up=dead
            )
            if not self.summary.waiting:
                self.summary.ready_after = time.monotonic() - started
        self.summary.died = self._start_death()
        return self.summary

    def _first_exit(self) -> tuple[str, int] | None:
        """(agent, exit code) of the first agent found whose process has exited."""
        for name, process in self.processes.items():
            if (code := process.poll()) is not None:
                return name, code
        return None

    def _any_exited(self) -> bool:
        """Whether an agent's process has exited (while the swarm starts: a death)."""
        return self._first_exit() is not None

    def _start_death(self) -> StartDeath | None:
        """The first agent found exited, with the last line of its log if it raised."""
        if (exited := self._first_exit()) is None:
            return None
        name, code = exited
        error = ""
        if code > 0 and self.log_dir is not None:
            with contextlib.suppress(OSError):
                text = (self.log_dir / f"{name}.log").read_text(errors="replace")
                error = next((line for line in reversed(text.splitlines()) if line), "")
        return StartDeath(name, code, error[:300])

    def _issue_keyring(self) -> Keyring:
        """New credentials for this swarm's identities, ``0600``, where the tools find them."""
        directory = self.credentials
        if directory is None and self.log_dir is not None:
            directory = self.log_dir / "credentials"
        if directory is None:
            self._scratch = tempfile.mkdtemp(prefix="mobman-keyring-")
            directory = Path(self._scratch)
        self.keyring = Keyring.issue(
            directory,
            self.spec.robot,
            self.spec.clock_owners(),
            self.endpoint,
            launcher_pid=os.getpid(),
            inboxes=self.spec.permissions().inboxes(),
        )
        return self.keyring

    def _credential(self, identity: str) -> Credential | None:
        """``identity``'s credential in the given keyring directory (joining a router)."""
        if self.credentials is None or not self.spec.secure:
            return None
        self.keyring = Keyring(self.credentials, self.spec.robot, {})
        return self.keyring.credential(identity)

    def cpu_seconds(self) -> dict[str, float]:
        """CPU time [s] used so far by each agent's process that runs, and by ``launcher``.

        The launcher is this process: its router, recorder and whatever else it hosts.
        """
        used = {"launcher": cpu_seconds()}
        for name, process in self.processes.items():
            if process.poll() is None:
                used[name] = cpu_seconds(process.pid)
        return {name: seconds for name, seconds in used.items() if seconds is not None}

    def alive(self) -> set[str]:
        """The agents the directory sees alive."""
        return set() if self.directory is None else self.directory.alive()

    def wait(self) -> None:
        """Block until :meth:`stop` is called or every agent process has exited."""
        while not self._stopped.is_set() and any(p.poll() is None for p in self.processes.values()):
            self._stopped.wait(0.1)

    def stop(self) -> LaunchSummary:
        """SIGTERM every agent, SIGKILL what is left after ``stop_timeout``, reap all."""
        self._stopped.set()
        begun = time.monotonic()
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
        deadline = begun + self.stop_timeout
        for name, process in self.processes.items():
            try:
                process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
                self.summary.killed.append(name)
            self.summary.exit_codes[name] = process.returncode
        self.summary.stopped_after = time.monotonic() - begun
        self.zygote = None  # the process's: it serves the next swarm too
        for hook in self.before_close:
            hook()
        self.before_close.clear()
        if self.directory is not None:
            self.directory.close()
        if self.bus is not None:
            self.bus.close()
        if self._hub is not None:
            self._hub.close()
            self._hub = None
        withdraw(self._pointers)
        if self._scratch is not None:
            shutil.rmtree(self._scratch, ignore_errors=True)
            self._scratch = None
        return self.summary

    def forward_signals(self) -> None:
        """Stop the swarm on SIGINT/SIGTERM to this process (main thread only)."""
        on_signals(self._stopped.set)

    def __enter__(self) -> Swarm:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


__all__ = [
    "AgentSpec",
    "LaunchSummary",
    "StartDeath",
    "Swarm",
    "SwarmSpec",
    "free_port",
    "load_swarm",
]
