"""``mobman view``: a live Foxglove view of a running swarm, and missions sent from it.

A foxglove-sdk WebSocket server (open ``ws://HOST:PORT`` in Foxglove) shows the robot's keys
as Foxglove's own messages (:class:`agents.mission.view.RobotView`). It runs in a process of
its own: what arrives goes into a bounded queue that drops its oldest entry when the
translator falls behind, so a viewer never slows an agent. The server's services inject into
the swarm exactly as the REPL does (the same messages, validated the same way; each lands in
the log like any other message):

- ``grasp`` ``{"object": "cube"}`` or ``{"position": [x, y, z], "euler": {"seq": "ZXZ",
  "deg": [a, b, c]}, "size": 0.04}`` [m, deg]: a mission for SA; answers with its outcome;
- ``pick`` ``{"object": "cube"}``: a task for SA, grasp it and hold it;
- ``place`` ``{"on": "table_b"}`` or ``{"position": [x, y, z], "yaw": 90}`` [m, deg]: put down
  what the hand holds (without ``yaw``, the turn is the robot's);
- ``sequence`` ``{"steps": [{"type": "pick_place", "object": "cube", "place": {"on":
  "bin"}}, ...]}``: the steps of a mission file's sequence, as one task;
- ``goto`` ``{"x": 1.0, "y": 0.5, "theta": 90}`` [m, m, deg]: a task for SA, the base to a
  pose on a planned path, the arm folded;
- ``abort`` ``{}``: SA drops the mission, the base brakes, the arm holds;
- ``status`` ``{}``: the agents alive, their state and activity.

The services exist only with ``--commands``; each call then needs the view's key
(:mod:`agents.tools.view_access`), and off loopback the server needs TLS
(``--tls-certificate``, ``--tls-key``). A refused call answers with the error. The
description of the robot and its world comes from ``--scene`` (the launcher writes
``runs/<run>/scene.json``), ``--swarm`` (a swarm file) or ``--log`` (a log's metadata); by
default, from the run whose keyring the launcher advertised.
"""

from __future__ import annotations

import collections
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from agents.errors import AgentError, ReplError, UsageError
from kinematics.errors import KinematicsError

from ._common import (
    DEFAULT_CONNECT,
    ERRORS,
    ConnectOption,
    CredentialsOption,
    ProfileOption,
    app,
    console,
    fail,
    is_loopback,
    tool_bus,
)
from .view_access import PARAMETER, ViewGate, ViewKey

if TYPE_CHECKING:
    from agents.mission.view import RobotView, SceneDescription
    from agents.runtime import Bus, Directory, Swarm

DEFAULT_PORT = 8765  # Foxglove's own default
QUEUE = 4096  # messages waiting for the translator; the oldest go first when it is full
MISSION_TIMEOUT = 600.0  # [s, wall] a grasp's outcome


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class EulerRequest(_Request):
    """Euler angles [deg] about a named sequence."""

    seq: str = "ZYX"
    deg: tuple[float, float, float] = (0.0, 0.0, 0.0)


class GraspRequest(_Request):
    """``grasp``: an object of the scene by name, or a target pose [m, deg]."""

    object: str = Field(default="", max_length=64)
    position: tuple[float, float, float] | None = None
    euler: EulerRequest | None = None
    size: float | None = Field(default=None, gt=0)


class GotoRequest(_Request):
    """``goto``: the base to (x, y) [m] facing ``theta`` [deg]."""

    x: float
    y: float
    theta: float = 0.0


class PickRequest(_Request):
    """``pick``: an object by name."""

    object: str = Field(min_length=1, max_length=64)


class PlaceRequest(_Request):
    """``place``: ``on`` a named top, or at ``position`` [m] turned by ``yaw`` [deg]."""

    on: str | None = Field(default=None, min_length=1, max_length=64)
    position: tuple[float, float, float] | None = None
    yaw: float | None = None


class SequenceRequest(_Request):
    """``sequence``: steps as a mission file's sequence has them."""

    steps: list[dict[str, Any]] = Field(min_length=1, max_length=50)


class EmptyRequest(_Request):
    """``abort``, ``status``: no fields."""


class ViewServices:
    """The services of a live view: grasp, pick, place, sequence, goto, abort, status.

    They send what the REPL sends.

    Each call passes ``gate`` first (the view's key).
    """

    def __init__(
        self, bus: Bus, scene: SceneDescription, directory: Directory, gate: ViewGate
    ) -> None:
        self.bus, self.scene, self.directory, self.gate = bus, scene, directory, gate
        self.calls = 0
        self.refused = 0

    def handlers(self) -> dict[str, tuple[type[_Request], Any]]:
        """Service name -> (request model, handler)."""
        return {
            "grasp": (GraspRequest, self.grasp),
            "pick": (PickRequest, self.pick),
            "place": (PlaceRequest, self.place),
            "sequence": (SequenceRequest, self.sequence),
            "goto": (GotoRequest, self.goto),
            "abort": (EmptyRequest, self.abort),
            "status": (EmptyRequest, self.status),
        }

    def call(self, name: str, payload: bytes, client_id: int = 0) -> bytes:
        """Admit, validate ``payload`` (JSON) for service ``name``, run it; the JSON answer.

        Raises:
            ReplError: the call is not authorized, or the request is invalid or refused (the
                client sees the message).
        """
        self.calls += 1
        payload = self.gate.admit(name, client_id, payload)
        model, handler = self.handlers()[name]
        try:
            request = model.model_validate_json(payload or b"{}")
            answer = handler(request)
        except (ValidationError, AgentError, KinematicsError) as exc:
            from .repl import describe

            self.refused += 1
            raise ReplError(f"{name}: {describe(exc)}") from None
        return json.dumps(answer).encode()

    def _ask(self, agent: str, content: Any, timeout: float) -> dict[str, Any]:
        from .repl import ask_alive

        reply = ask_alive(self.bus, self.directory, agent, content, timeout)
        if reply.refused:
            raise ReplError(f"{agent}: {reply.content.kind}: {reply.content.explanation()}")
        return {"agent": agent, "kind": reply.content.kind, **reply.content.model_dump(mode="json")}

    def grasp(self, request: GraspRequest) -> dict[str, Any]:
        """A grasp mission for SA; the outcome."""
        from kinematics import euler_to_matrix

        from .repl import grasp_mission

        spec = next((o for o in self.scene.world.objects if o.name == request.object), None)
        if request.object and spec is None and request.position is None:
            known = ", ".join(o.name for o in self.scene.world.objects) or "none"
            raise ReplError(f"no object {request.object!r} in the scene; known: {known}")
        position = request.position or (spec.position if spec is not None else None)
        if position is None:
            raise ReplError("grasp needs an object of the scene or a position [x, y, z]")
        if request.euler is not None:
            rotation = euler_to_matrix(request.euler.seq, request.euler.deg, degrees=True)
        else:  # the mission's own grasp of this object, else the world's axes
            rotation = self.scene.grasp_rotation(request.object)
        size = request.size or (spec.size[0] if spec is not None else 0.04)
        mission = grasp_mission(position, rotation, request.object, size)
        return self._ask("sa", mission, MISSION_TIMEOUT)

    def pick(self, request: PickRequest) -> dict[str, Any]:
        """A task for SA: grasp the object and hold it; the outcome."""
        from agents.robot.protocol import PickStep, TaskMission

        return self._task(TaskMission(steps=[PickStep(object=request.object)]))

    def place(self, request: PlaceRequest) -> dict[str, Any]:
        """A task for SA: put down what the hand holds; the outcome."""
        from agents.robot.protocol import TaskMission

        from .repl import place_step

        if (request.on is None) == (request.position is None):
            raise ReplError("place needs on (a named top) or position [x, y, z], one of them")
        if request.on is not None:
            args = ["on", request.on]
        else:
            assert request.position is not None
            turn = [] if request.yaw is None else [str(request.yaw)]
            args = ["at", *(repr(v) for v in request.position), *turn]
        return self._task(TaskMission(steps=[place_step(args)]))

    def sequence(self, request: SequenceRequest) -> dict[str, Any]:
        """A task for SA of the steps given (a mission file's sequence); the outcome."""
        from agents.mission.file import SequenceFile, task_of

        steps = SequenceFile.model_validate({"steps": request.steps}).steps
        return self._task(task_of(steps))

    def goto(self, request: GotoRequest) -> dict[str, Any]:
        """A task for SA: the base to the pose, on a planned path; the outcome."""
        import math

        from agents.robot.protocol import GotoStep, TaskMission

        step = GotoStep(x=request.x, y=request.y, theta=math.radians(request.theta))
        return self._task(TaskMission(steps=[step]))

    def _task(self, task: Any) -> dict[str, Any]:
        return self._ask("sa", task, MISSION_TIMEOUT * len(task.steps))

    def abort(self, _request: EmptyRequest) -> dict[str, Any]:
        """SA drops the mission; LMRA brakes, LARA holds."""
        from .repl import abort

        return {"told": abort(self.bus, self.directory.alive(), "the view")}

    def status(self, _request: EmptyRequest) -> dict[str, Any]:
        """Who is alive, their state and activity."""
        agents = {}
        for name in sorted(self.directory.alive()):
            member = self.directory.member(name)
            state = "" if member is None or member.state is None else str(member.state)
            agents[name] = {"state": state, "activity": member.activity if member else ""}
        return {"agents": agents}


class LiveView:
    """A Foxglove WebSocket server fed by a robot's keys, through a queue that drops.

    ``received``, ``dropped`` (the oldest, when the translator fell behind), ``translated``
    and ``rejected`` count what went through.
    """

    def __init__(
        self,
        bus: Bus,
        translator: RobotView,
        services: ViewServices | None,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        tls: tuple[bytes, bytes] | None = None,
    ) -> None:
        """``tls``: the server's PEM certificate and PKCS#8 key (then only ``wss://``)."""
        self.bus, self.translator, self.services = bus, translator, services
        self.host, self.port, self.tls = host, port, tls
        self.received = self.dropped = self.translated = self.rejected = 0
        self._queue: collections.deque[tuple[str, bytes]] = collections.deque(maxlen=QUEUE)
        self._ready = threading.Condition()
        self._stop = threading.Event()
        self._channels: dict[str, Any] = {}
        self._server: Any = None
        self._thread: threading.Thread | None = None
        self._handles: list[Any] = []

    def start(self) -> LiveView:
        """Start the server (``port`` 0: any free port), the translator, the subscription."""
        import foxglove
        from foxglove import Context, MessageSchema, Schema, Service, ServiceSchema
        from foxglove.websocket import Capability, ServerListener

        self._context = Context()
        services = []
        for name, (model, _) in (self.services.handlers() if self.services else {}).items():
            schema = Schema(
                name=model.__name__,
                encoding="jsonschema",
                data=json.dumps(model.model_json_schema()).encode(),
            )
            request = MessageSchema(encoding="json", schema=schema)
            services.append(
                Service(
                    name,
                    schema=ServiceSchema(name, request=request),
                    handler=self._service_handler(name),
                )
            )
        gate = self.services.gate if self.services else None
        capabilities = [Capability.Services] if services else []
        self._server = foxglove.start_server(
            name=f"mobman {self.translator.scene.robot}",
            host=self.host,
            port=self.port,
            capabilities=capabilities + ([Capability.Parameters] if gate else []),
            server_listener=cast("ServerListener", gate),  # its two parameter callbacks
            supported_encodings=["json"],
            services=services,
            context=self._context,
            tls_cert=None if self.tls is None else self.tls[0],
            tls_key=None if self.tls is None else self.tls[1],
        )
        self.port = self._server.port
        self._thread = threading.Thread(target=self._work, name="view", daemon=True)
        self._thread.start()
        self._handles = [self.bus.subscribe_raw(k, self._receive) for k in self.translator.keys()]
        return self

    def _service_handler(self, name: str) -> Any:
        assert self.services is not None
        services = self.services
        return lambda request: services.call(name, request.payload, request.client_id)

    def _receive(self, key: str, payload: bytes) -> None:
        with self._ready:
            self.received += 1
            if len(self._queue) == QUEUE:
                self.dropped += 1  # the deque lets its oldest entry go
            self._queue.append((key, payload))
            self._ready.notify()

    def _work(self) -> None:
        from foxglove import Channel

        from agents.logs.foxglove import FOXGLOVE_ENCODING

        while not self._stop.is_set():
            with self._ready:
                while not self._queue and not self._stop.is_set():
                    self._ready.wait(0.2)
                if self._stop.is_set():
                    return
                key, payload = self._queue.popleft()
            try:
                messages = self.translator.of(key, payload)
            except Exception:  # noqa: BLE001 - a bad input (or a bug) must not end the view
                self.rejected += 1
                continue
            for topic, message, stamp in messages:
                channel = self._channels.get(topic)
                if channel is None:
                    channel = Channel(
                        topic,
                        schema=message.get_schema(),
                        message_encoding=FOXGLOVE_ENCODING,
                        context=self._context,
                    )
                    self._channels[topic] = channel
                channel.log(message.encode(), log_time=stamp)
                self.translated += 1

    def stop(self) -> None:
        """Unsubscribe, stop the translator and the server."""
        for handle in self._handles:
            handle.close()
        self._stop.set()
        with self._ready:
            self._ready.notify_all()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._server is not None:
            self._server.stop()


class ViewProcess:
    """``mobman view`` as a child of a launcher or a replay: started, awaited, stopped."""

    def __init__(self, arguments: list[str], port: int, host: str = "127.0.0.1") -> None:
        """``arguments``: what the view reads (``--scene``, ``--connect``, ...)."""
        self.command = [
            sys.executable, "-m", "agents.tools.cli", "view",
            "--port", str(port), "--host", host, *arguments,
        ]  # fmt: skip
        self.process: subprocess.Popen[str] | None = None
        self.url = ""
        self.key = ""  # the view's key, when it serves commands (it prints it first)
        self.lines: list[str] = []

    def start(self, timeout: float = 30.0) -> str:
        """Start it and wait until it serves; its URL.

        Raises:
            SwarmStartError: it exited or did not serve within ``timeout`` [s].
        """
        from agents.errors import SwarmStartError

        self.process = subprocess.Popen(
            self.command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        ready = threading.Event()

        def read() -> None:
            assert self.process is not None and self.process.stdout is not None
            for line in self.process.stdout:
                self.lines.append(line.rstrip())
                if line.startswith("view key: "):
                    self.key = line.split()[2]
                elif line.startswith(("view: ws://", "view: wss://")) and not ready.is_set():
                    self.url = line.split()[1]
                    ready.set()

        threading.Thread(target=read, name="view-output", daemon=True).start()
        if not ready.wait(timeout):
            self.stop()
            said = " | ".join(self.lines[-3:]) or "nothing"
            raise SwarmStartError(f"the view did not start within {timeout} s: {said}")
        return self.url

    def stop(self, timeout: float = 3.0) -> None:
        """SIGTERM, then SIGKILL after ``timeout`` [s]."""
        if self.process is None or self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def view_of_swarm(swarm: Swarm, scene: Path, port: int, commands: bool = False) -> ViewProcess:
    """The view process of a launched swarm: its router, its keyring's ``view`` credential.

    ``commands``: serve the services, behind a key kept in ``view.key`` beside ``scene``.
    """
    arguments = ["--scene", str(scene), "--robot", swarm.spec.robot]
    if commands:
        arguments += ["--commands", "--key-file", str(scene.parent / "view.key")]
    arguments += [a for endpoint in swarm.endpoint for a in ("--connect", endpoint)]
    if swarm.keyring is not None:
        arguments += ["--credentials", str(swarm.keyring.credential_path("view"))]
    return ViewProcess(arguments, port)


def layout(robot: str = "sea_delta_amr") -> str:
    """The Foxglove layout of docs/foxglove_layout.json (JSON): 3D, camera, HRI plot, logs.

    The plot reads ``robot``'s HRI stream (``mm/<robot>/lara/hri``, raw JSON).
    """
    import foxglove.layouts as fl

    hri = f'"mm/{robot}/lara/hri"'
    series = [
        fl.PlotSeries(value=f"{hri}.displacement[0]", label="displacement x [m]"),
        fl.PlotSeries(value=f"{hri}.displacement[1]", label="displacement y [m]"),
        fl.PlotSeries(value=f"{hri}.twist[0]", label="twist vx [m/s]"),
        fl.PlotSeries(value=f"{hri}.twist[1]", label="twist vy [m/s]"),
        fl.PlotSeries(value=f"{hri}.twist[2]", label="twist wz [rad/s]"),
    ]
    camera = fl.ImageModeConfig(image_topic="/camera", calibration_topic="/camera_info")
    right = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(content=fl.ImagePanel(config=fl.ImageConfig(image_mode=camera))),
            fl.SplitItem(content=fl.PlotPanel(config=fl.PlotConfig(paths=series))),
        ],
    )
    bottom = fl.SplitContainer(
        direction="row",
        items=[
            fl.SplitItem(content=fl.LogPanel(config=fl.LogConfig(topic_to_render="/mission"))),
            fl.SplitItem(
                content=fl.RawMessagesPanel(
                    config=fl.RawMessagesConfig(topic_path=f'"mm/{robot}/lara/hri"')
                )
            ),
            fl.SplitItem(
                content=fl.SplitContainer(
                    direction="column",
                    items=[
                        # set mobman.key here once per connection (a view with --commands)
                        fl.SplitItem(content=fl.ParametersPanel(title="the view's key")),
                        fl.SplitItem(
                            content=fl.ServiceCallPanel(
                                config=fl.ServiceCallConfig(
                                    service_name="grasp", request_payload='{"object": "cube"}'
                                )
                            )
                        ),
                    ],
                )
            ),
        ],
    )
    top = fl.SplitContainer(
        direction="row",
        items=[
            fl.SplitItem(
                proportion=2,
                content=fl.ThreeDeePanel(
                    config=fl.ThreeDeeConfig(follow_tf="base", fixed_frame="world")
                ),
            ),
            fl.SplitItem(proportion=1, content=right),
        ],
    )
    content = fl.SplitContainer(
        direction="column",
        items=[fl.SplitItem(proportion=2, content=top), fl.SplitItem(proportion=1, content=bottom)],
    )
    return fl.Layout(content=content).to_json()


def scene_of(
    scene: Path | None,
    swarm: Path | None,
    log: Path | None,
    endpoint: str,
    credentials: Path | None,
) -> SceneDescription:
    """The robot and world a view shows: from a scene file, a swarm file, a log, or the run.

    Raises:
        UsageError: none given and no launcher on ``endpoint`` advertised its run.
    """
    from agents.logs import log_metadata
    from agents.mission.view import SceneDescription
    from agents.runtime import advertised_keyring, load_swarm

    if log is not None:
        return SceneDescription.from_metadata(log_metadata(log), str(log))
    if swarm is not None:
        return SceneDescription.of_swarm(load_swarm(swarm))
    if scene is None:
        keyring = credentials if credentials is not None else advertised_keyring(endpoint)
        if keyring is not None:
            run = keyring.parent if keyring.is_dir() else keyring.parent.parent
            scene = run / "scene.json"
    if scene is None or not scene.is_file():
        raise UsageError(
            "what the view shows: --scene runs/<run>/scene.json, --swarm SWARM or --log LOG "
            f"(no launcher on {endpoint} advertised its run)"
        )
    from agents.mission.view import load_scene

    return load_scene(scene)


@app.command("view")
def view_command(
    port: Annotated[int, typer.Option(help="The WebSocket port (0: any free one).")] = DEFAULT_PORT,
    host: Annotated[str, typer.Option(help="Where the server listens.")] = "127.0.0.1",
    scene: Annotated[
        Path | None, typer.Option(help="The run's scene.json (written by mobman launch).")
    ] = None,
    swarm: Annotated[Path | None, typer.Option(help="A swarm file: its robot and world.")] = None,
    log: Annotated[Path | None, typer.Option(help="A log: the scene it recorded.")] = None,
    robot: Annotated[
        str | None, typer.Option(help="The robot's name (default: the scene's).")
    ] = None,
    profile: ProfileOption = "local",
    connect: ConnectOption = None,
    credentials: CredentialsOption = None,
    write_layout: Annotated[
        Path | None, typer.Option(help="Write the Foxglove layout (docs/foxglove.md) and exit.")
    ] = None,
    commands: Annotated[
        bool,
        typer.Option(
            "--commands", help="Serve grasp, pick, place, sequence, goto, abort, status: a key."
        ),
    ] = False,
    key_file: Annotated[
        Path | None, typer.Option(help="Where the key goes, 0600 (default: the runtime dir).")
    ] = None,
    tls_certificate: Annotated[
        Path | None, typer.Option(help="PEM certificate (then wss:// only; needed off loopback).")
    ] = None,
    tls_key: Annotated[Path | None, typer.Option(help="The certificate's PKCS#8 PEM key.")] = None,
) -> None:
    """Serve a live Foxglove view of a running swarm (open ws://HOST:PORT in Foxglove).

    Read-only unless --commands; then every service call needs the key the view prints once
    (set the parameter mobman.key to it, or give "key" in the request). Off loopback it
    needs --tls-certificate and --tls-key.
    """
    if write_layout is not None:
        text = json.dumps(json.loads(layout()), indent=1) + "\n"
        write_layout.write_text(text, encoding="utf-8")
        console.print(f"wrote the Foxglove layout to {write_layout}", highlight=False)
        return
    from agents.mission.view import RobotView
    from agents.runtime import Directory, SimClock, on_signals
    from agents.runtime.security import runtime_dir

    endpoint = (connect or [DEFAULT_CONNECT])[0]
    clock = SimClock()  # the services' requests on the robot's clock, as the REPL's
    try:
        tls = view_tls(host, tls_certificate, tls_key)
        if commands and log is not None:
            raise UsageError("a view of a log has no commands: leave out --commands")
        description = scene_of(scene, swarm, log, endpoint, credentials)
        description = description.model_copy(update={"robot": robot or description.robot})
        translator = RobotView(description, pace=time.monotonic_ns)  # rates on wall time
        bus = tool_bus(
            "view",
            description.robot,
            description.robot,
            profile,
            connect,
            credentials,
            now=lambda: clock.now() or time.time_ns(),
            rendezvous=True,
            # dropped by Zenoh before any callback: what the view draws no faster, and the
            # 2 kHz clock (the services' stamps need no finer than 50 ms)
            downsample={**translator.input_rates(), f"mm/{description.robot}/clock": 20.0},
        )
        clock.attach(bus)
    except ERRORS as exc:
        raise fail(exc) from None
    directory = Directory(bus).start()
    key = gate = services = None
    if commands:
        key = ViewKey(key_file or runtime_dir() / f"view-{os.getpid()}.key")
        gate = ViewGate(key)
        services = ViewServices(bus, description, directory, gate)
    view = LiveView(bus, translator, services, host, port, tls)
    try:
        view.start()
    except RuntimeError as exc:  # foxglove-sdk's own: the port is taken, a bad certificate
        bus.close()
        if key is not None:
            key.remove()
        raise fail(UsageError(f"cannot serve the view on {host}:{port}: {exc}")) from None
    stop = threading.Event()
    on_signals(stop.set)
    if key is not None:  # once, to whoever started it; the launcher passes it on
        print(
            f"view key: {key.secret} (in {key.path}, 0600; Foxglove: set the parameter "
            f"{PARAMETER} to it)",
            flush=True,
        )
    # the launcher and the tests wait for this line
    scheme = "ws" if tls is None else "wss"
    print(f"view: {scheme}://{host}:{view.port} ({description.robot})", flush=True)
    try:
        while not stop.wait(0.2):
            pass
    finally:
        view.stop()
        directory.close()
        bus.close()
        if key is not None:
            key.remove()
    console.print(
        f"view: {view.received} received, {view.translated} Foxglove messages, "
        f"{view.dropped} dropped, {view.rejected} rejected, {time.process_time():.2f} s CPU"
        + (f", {services.calls} service calls" if services else "")
        + (f" ({gate.refused} refused without the key)" if gate else ""),
        highlight=False,
    )
    sys.exit(0)


def view_tls(
    host: str, certificate: Path | None, private_key: Path | None
) -> tuple[bytes, bytes] | None:
    """The PEM certificate and key a view serves ``wss://`` with, read; None for ``ws://``.

    Raises:
        UsageError: off loopback without both (the robot's camera and poses are not sent
            in the clear, nor commands taken so), or only one of them given.
    """
    if (certificate is None) != (private_key is None):
        raise UsageError("TLS needs both --tls-certificate and --tls-key")
    if certificate is None or private_key is None:
        if not is_loopback(f"tcp/{host}:0"):
            raise UsageError(
                f"refusing to serve the view on {host} without TLS: give --tls-certificate "
                "and --tls-key, or serve on 127.0.0.1 (docs/security.md)"
            )
        return None
    try:
        return certificate.read_bytes(), private_key.read_bytes()
    except OSError as exc:
        raise UsageError(f"cannot read the view's TLS files: {exc}") from None


__all__ = [
    "GraspRequest",
    "LiveView",
    "layout",
    "ViewProcess",
    "ViewServices",
    "view_command",
    "view_of_swarm",
]
