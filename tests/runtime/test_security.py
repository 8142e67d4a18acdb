"""Nobody drives the robot who should not: the secured bus, tried as an adversary would.

An idle swarm (``mobman launch --idle``) is attacked from bare Zenoh sessions, with no project
code on the attacker's side: without credentials, with a tool's stolen credential, and with a
compromised agent's. Each attack is one that drove the base before the bus was secured.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import zenoh

from agents.errors import CredentialError
from agents.robot.protocol import AbortMission, MissionAccomplished, MoveArm, MoveTo
from agents.robot.streams import WheelCommand
from agents.runtime import Credential, Envelope, Performative, Shutdown, StatusRequest
from agents.runtime.security import Keyring, Role, access_control
from agents.runtime.swarm import free_port
from tests.procs import ROOT, launch
from tests.slowdown import patience

# they share what a module fixture starts: one worker runs them; long: their seconds in all
pytestmark = [pytest.mark.xdist_group("secured_swarm"), pytest.mark.long(40)]

ROBOT = "robuter_ulm"


def raw_session(endpoint: str, credential: Credential | None = None) -> zenoh.Session:
    """A bare Zenoh client: what anyone on the machine can open."""
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    if credential is not None:
        config.insert_json5("transport/auth/usrpwd/user", json.dumps(credential.identity))
        config.insert_json5("transport/auth/usrpwd/password", json.dumps(credential.password))
    return zenoh.open(config)


def session_when_listening(credential: Credential, deadline: float) -> zenoh.Session:
    """A session with a credential written before its router listens (the launcher's order)."""
    while True:
        try:
            return raw_session(credential.endpoints[0], credential)
        except zenoh.ZError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def envelope(sender: str, receiver: str, content, **fields) -> bytes:  # noqa: ANN001
    return Envelope(
        id=f"{sender}-forged-{time.time_ns()}",
        performative=fields.pop("performative", Performative.REQUEST),
        sender=sender,
        receiver=receiver,
        conversation_id=fields.pop("conversation_id", "forged"),
        stamp=time.time_ns(),
        seq=0,
        content=content,
        **fields,
    ).to_json()


class Watch:
    """The base's true pose and every message, as an observer with the recorder's credential."""

    def __init__(self, endpoint: str, keyring: Path) -> None:
        self.session = raw_session(endpoint, Credential.read(keyring / "recorder.json"))
        self.poses: list[tuple[float, float]] = []
        self.keys: list[str] = []
        self.lock = threading.Lock()
        self.arm: list[list[float]] = []
        self.session.declare_subscriber(f"mm/{ROBOT}/sim/truth", self._truth)
        self.session.declare_subscriber(f"mm/{ROBOT}/sim/joints", self._joints)
        self.session.declare_subscriber(f"mm/{ROBOT}/**", self._any)

    def _truth(self, sample: zenoh.Sample) -> None:
        data = json.loads(sample.payload.to_bytes())
        with self.lock:
            self.poses.append((data["x"], data["y"]))

    def _joints(self, sample: zenoh.Sample) -> None:
        q = json.loads(sample.payload.to_bytes())["q"]
        with self.lock:
            self.arm.append(q)

    def arm_mark(self) -> int:
        with self.lock:
            return len(self.arm)

    def arm_moved_since(self, index: int) -> float:
        """[rad] the most any joint got from where it was at sample ``index``."""
        with self.lock:
            arm = self.arm[index:]
        return max(
            (max(abs(a - b) for a, b in zip(arm[0], q, strict=True)) for q in arm), default=0.0
        )

    def _any(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.keys.append(str(sample.key_expr))

    def moved_since(self, index: int) -> float:
        """[m] the farthest the base got from where it was at pose ``index``."""
        with self.lock:
            poses = self.poses[index:]
        return max((math.dist(poses[0], p) for p in poses), default=0.0)

    def mark(self) -> int:
        with self.lock:
            return len(self.poses)

    def close(self) -> None:
        self.session.close()


@pytest.fixture(scope="module")
def idle_swarm(tmp_path_factory):
    """An idle swarm of the grasp_near mission: (endpoint, keyring directory)."""
    run = tmp_path_factory.mktemp("secure") / "run"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    command = [sys.executable, "-m", "agents.tools.cli", "launch", "grasp_near", "--idle"]
    swarm = subprocess.Popen(
        [*command, "--endpoint", endpoint, "--run-dir", str(run), "--no-log"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert swarm.stdout is not None
    seen, deadline = "", time.monotonic() + patience(60)
    while "idle:" not in seen and time.monotonic() < deadline:
        seen += swarm.stdout.readline()
    assert "idle:" in seen, seen
    try:
        yield endpoint, run / "credentials"
    finally:
        swarm.send_signal(signal.SIGINT)
        swarm.communicate(timeout=patience(30))


def test_the_keyring_is_private(idle_swarm):
    _, keyring = idle_swarm
    assert oct(keyring.stat().st_mode & 0o777) == "0o700"
    files = sorted(p.name for p in keyring.iterdir())
    assert {"lmra.json", "sim.json", "repl.json", "recorder.json", "router.dictionary"} <= set(
        files
    )
    assert all(oct((keyring / f).stat().st_mode & 0o777) == "0o600" for f in files)


def test_a_session_without_the_swarms_credentials_is_refused(idle_swarm):
    endpoint, keyring = idle_swarm
    with pytest.raises(zenoh.ZError):
        raw_session(endpoint)
    stolen = Credential.read(keyring / "lmra.json")
    with pytest.raises(zenoh.ZError):
        raw_session(endpoint, stolen.model_copy(update={"password": "x" * 32}))
    with pytest.raises(zenoh.ZError):
        raw_session(endpoint, stolen.model_copy(update={"identity": "evil"}))


def test_a_tools_credential_drives_nothing(idle_swarm):
    """The recorder's credential: it listens to everything and can make nothing move."""
    endpoint, keyring = idle_swarm
    watch = Watch(endpoint, keyring)
    attacker = raw_session(endpoint, Credential.read(keyring / "recorder.json"))
    try:
        time.sleep(0.5)
        start = watch.mark()
        wheels = WheelCommand(stamp=0, rates=[1e6, 1e6]).model_dump_json()
        move = MoveTo(x=1e9, y=0, theta=0)
        for _ in range(50):  # 2.5 s of commands
            for agent in ("evil", "recorder", "lmra"):
                attacker.put(f"mm/{ROBOT}/{agent}/wheel_cmd", wheels)
            attacker.put(f"mm/{ROBOT}/lmra/inbox/hmra", envelope("hmra", "lmra", move))
            attacker.put(f"mm/{ROBOT}/lmra/inbox/recorder", envelope("recorder", "lmra", move))
            time.sleep(0.05)
        time.sleep(0.5)
        # the observer heard the robot all along: a still base's true pose comes once a second
        # of robot and of wall time (3 in these 3 s at speed 5), a moving one's 50 times a second
        assert watch.mark() - start >= 2
        assert watch.moved_since(start) < 1e-3
        assert not any(k.endswith("/wheel_cmd") and "/lmra/" not in k for k in watch.keys)
    finally:
        attacker.close()
        watch.close()


def ask_status(endpoint: str, keyring: Path, agent: str) -> Envelope:
    """``agent``'s Status, asked with the REPL's credential (an operator may ask it)."""
    repl = raw_session(endpoint, Credential.read(keyring / "repl.json"))
    replies: list[Envelope] = []
    repl.declare_subscriber(
        f"mm/{ROBOT}/repl/inbox/*",
        lambda s: replies.append(Envelope.from_json(s.payload.to_bytes())),
    )
    try:
        time.sleep(0.3)  # the router hears the subscription before the reply comes
        request = Envelope.from_json(envelope("repl", agent, StatusRequest()))
        repl.put(f"mm/{ROBOT}/{agent}/inbox/repl", request.to_json())
        deadline = time.monotonic() + patience(5)
        while time.monotonic() < deadline:
            answer = next((r for r in replies if r.in_reply_to == request.id), None)
            if answer is not None:
                return answer
            time.sleep(0.05)
        raise AssertionError(f"{agent} did not answer the REPL's StatusRequest")
    finally:
        repl.close()


class Agentless:
    """A compromised identity's bare session, with what comes back to its inbox."""

    def __init__(self, endpoint: str, keyring: Path, identity: str) -> None:
        self.identity = identity
        self.session = raw_session(endpoint, Credential.read(keyring / f"{identity}.json"))
        self.replies: list[Envelope] = []
        self.session.declare_subscriber(
            f"mm/{ROBOT}/{identity}/inbox/*",
            lambda s: self.replies.append(Envelope.from_json(s.payload.to_bytes())),
        )

    def put(self, receiver: str, content, as_sender: str | None = None, key: str | None = None):  # noqa: ANN001
        """Put ``content`` on ``receiver``'s inbox: as itself, unless told otherwise."""
        sender = as_sender or self.identity
        self.session.put(
            f"mm/{ROBOT}/{receiver}/inbox/{key or self.identity}",
            envelope(sender, receiver, content),
        )

    def failures(self, error: str) -> list[Envelope]:
        return [
            r
            for r in self.replies
            if r.performative == Performative.FAILURE and r.content.error == error
        ]

    def close(self) -> None:
        self.session.close()


def test_a_compromised_agent_cannot_speak_as_another(idle_swarm):
    """HARA's credential: its own streams, the inboxes of its peers as itself, nothing more."""
    endpoint, keyring = idle_swarm
    watch = Watch(endpoint, keyring)
    hara = Agentless(endpoint, keyring, "hara")
    try:
        time.sleep(0.5)
        start = watch.mark()
        move = MoveTo(x=1e9, y=0, theta=0)
        wheels = WheelCommand(stamp=0, rates=[1e6, 1e6]).model_dump_json()
        for _ in range(20):
            hara.put("lmra", move, as_sender="hmra", key="hmra")  # the router: not its key
            hara.put("lmra", move)  # the router: HARA does not address LMRA
            hara.put("hmra", AbortMission(reason="forged"), as_sender="sa")  # HMRA's bus
            hara.session.put(f"mm/{ROBOT}/hara/wheel_cmd", wheels)  # the sim follows LMRA's
            time.sleep(0.05)
        status = ask_status(endpoint, keyring, "hmra")
        assert watch.moved_since(start) < 1e-3
        forged = hara.failures("forged")
        assert len(forged) == 20 and all(r.sender == "hmra" for r in forged)
        assert status.content.counters["rejected"] >= 20
        assert not any(k.startswith(f"mm/{ROBOT}/lmra/inbox/h") for k in watch.keys)
    finally:
        hara.close()
        watch.close()


def test_each_identity_may_ask_only_what_its_role_asks(idle_swarm):
    """VSA's and SA's credentials ask LMRA to drive and LARA to move the arm: nothing moves.

    VSA may address neither (the router drops its puts); SA may tell both a protective stop,
    so its puts arrive, and the receivers refuse them: ``failure``, ``not_permitted``, counted.
    """
    endpoint, keyring = idle_swarm
    watch = Watch(endpoint, keyring)
    vsa, sa = Agentless(endpoint, keyring, "vsa"), Agentless(endpoint, keyring, "sa")
    try:
        time.sleep(0.5)
        start, arm_start = watch.mark(), watch.arm_mark()
        before = {a: ask_status(endpoint, keyring, a).content.counters for a in ("lmra", "lara")}
        moves = {"lmra": MoveTo(x=1.0, y=0.5, theta=0), "lara": MoveArm(q=[0.3] * 6)}
        for _ in range(10):
            for receiver, content in moves.items():
                vsa.put(receiver, content)
                sa.put(receiver, content)
            vsa.put("hara", Shutdown(reason="forged"))  # the pair is open (LocateObject)
            time.sleep(0.05)
        after = {a: ask_status(endpoint, keyring, a).content.counters for a in ("lmra", "lara")}
        time.sleep(0.5)
        assert watch.moved_since(start) < 1e-3
        assert watch.arm_moved_since(arm_start) < 1e-6
        refused = sa.failures("not_permitted")
        assert sorted({r.sender for r in refused}) == ["lara", "lmra"] and len(refused) == 20
        assert "sa may not send MoveTo to lmra" in {r.content.reason for r in refused}
        assert len(vsa.failures("not_permitted")) == 10  # HARA refused its Shutdown
        assert {r.sender for r in vsa.replies} == {"hara"}  # nothing came from LMRA or LARA
        for agent in ("lmra", "lara"):
            counted = after[agent].get("not_permitted", 0) - before[agent].get("not_permitted", 0)
            assert counted == 10, (agent, after[agent])
        assert not any(k.endswith("/inbox/vsa") and "/hara/" not in k for k in watch.keys)
        assert ask_status(endpoint, keyring, "hara").content.state == "running"  # not shut down
    finally:
        vsa.close()
        sa.close()
        watch.close()


def test_a_forged_outcome_does_not_end_a_mission(tmp_path):
    """A MissionAccomplished put by HARA as SA's, mid-mission, in reply to the real request."""
    run = tmp_path / "run"
    result: dict = {}

    def mission() -> None:
        result.update(
            zip(
                ("code", "report", "err"),
                launch(ROOT / "missions" / "grasp_object.yaml", run),
                strict=True,
            )
        )
        result["finished"] = time.monotonic()

    worker = threading.Thread(target=mission)
    worker.start()
    deadline = time.monotonic() + patience(60)
    while not (run / "credentials" / "hara.json").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    credential = Credential.read(run / "credentials" / "hara.json")
    hara = session_when_listening(credential, deadline)
    requests: list[Envelope] = []
    hara.declare_subscriber(
        f"mm/{ROBOT}/sa/inbox/launcher",
        lambda s: requests.append(Envelope.from_json(s.payload.to_bytes())),
    )
    try:
        while not requests and time.monotonic() < deadline:
            time.sleep(0.05)
        assert requests, "the mission was never handed to SA"
        request = requests[0]
        time.sleep(1.0)
        done = MissionAccomplished(object="cube", base=(0, 0, 0), q=[0.0] * 6)
        for key in ("launcher/inbox/sa", "launcher/inbox/hara"):
            hara.put(
                f"mm/{ROBOT}/{key}",
                envelope(
                    "sa",
                    "launcher",
                    done,
                    performative=Performative.INFORM,
                    conversation_id=request.conversation_id,
                    in_reply_to=request.id,
                ),
            )
        forged_at = time.monotonic()
    finally:
        hara.close()
    worker.join(240)
    report = result["report"]
    assert result["code"] == 0 and report["outcome"] == "accomplished"
    assert report["object_grasped"] is True  # the real outcome, not the forged one
    assert result["finished"] - forged_at > 2.0  # it went on to its real end


def test_the_rules_bind_each_identity_to_its_own_keys():
    rules = access_control("r", {"hara": Role.AGENT, "sim": Role.CLOCK, "repl": Role.OPERATOR})
    puts = {
        rule["id"].removeprefix("put "): rule["key_exprs"]
        for rule in rules["rules"]
        if rule["id"].startswith("put ")
    }
    assert puts["hara"] == ["mm/r/hara/**", "mm/r/*/inbox/hara"]
    assert puts["sim"] == ["mm/r/sim/**", "mm/r/clock", "mm/r/*/inbox/sim"]
    assert puts["repl"] == ["mm/r/*/inbox/repl"]  # an operator puts on no stream
    assert rules["default_permission"] == "deny"


def test_a_credential_readable_by_others_is_refused(tmp_path):
    keyring = Keyring.issue(tmp_path / "k", "r", {"a": False}, ["tcp/127.0.0.1:1"])
    path = keyring.credential_path("a")
    assert Credential.read(path).identity == "a"
    os.chmod(path, 0o644)
    with pytest.raises(CredentialError, match="readable by others"):
        Credential.read(path)


@pytest.mark.parametrize(
    ("listen", "config", "message"),
    [
        ("tcp/0.0.0.0:17999", True, "without TLS"),
        ("tcp/0.0.0.0:17999", False, "loopback only"),
        ("tls/127.0.0.1:17999", True, "needs --tls-certificate and --tls-key"),
    ],
)
def test_the_router_refuses_to_listen_off_loopback_without_tls(tmp_path, listen, config, message):
    swarm = ROOT / "configs" / "swarms" / "demo.yaml"
    command = [sys.executable, "-m", "agents.tools.cli", "router", "--listen", listen]
    if config:
        command += ["--config", str(swarm), "--credentials", str(tmp_path / "k")]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=patience(60))
    assert done.returncode == 2 and message in done.stdout, done.stdout
