"""The runtime with real processes and real Zenoh: conversations, bad input, liveness, launcher."""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from agents.errors import NoReply
from agents.robot.streams import OdometryReading
from agents.runtime import Performative, Ping, StatusRequest
from agents.runtime.directory import Directory
from agents.runtime.swarm import Swarm, load_swarm
from agents.runtime.testing import Echo, Relay, Slow
from tests.procs import ROOT, hub, make_certificates, sh, spawn, stop, write_swarm
from tests.slowdown import patience


def wait_alive(directory: Directory, names, timeout=10.0):
    timeout = patience(timeout)
    assert directory.wait_for(names, timeout), (
        f"not alive within {timeout} s: {names} (alive: {directory.alive()})"
    )


def test_two_agents_converse_across_processes(tmp_path):
    spec = write_swarm(tmp_path / "s.yaml", "conv", {"relay": "echo", "echo": "echo"})
    with hub("conv", spec=spec) as (bus, endpoint):
        directory = Directory(bus).start()
        procs = [spawn(spec, name, endpoint) for name in ("relay", "echo")]
        try:
            wait_alive(directory, {"relay", "echo"})
            # the tester asks relay; relay (one process) asks echo (another) and tells it a note
            reply = bus.ask(
                "relay",
                Relay(target="echo", text="over the wire", note=True),
                timeout=patience(3.0),
            )
            assert reply.performative == Performative.INFORM and reply.content == Echo(
                text="over the wire"
            )
            status = bus.ask("echo", StatusRequest(), timeout=patience(3.0)).content
            assert status.counters["notes"] == 1 and status.counters["received"] >= 2
            assert (
                bus.ask("echo", Echo(text="x", value=2.5), timeout=patience(3.0)).content.value
                == 2.5
            )
        finally:
            for p in procs:
                assert stop(p) == 0


def test_request_without_answer_fails_at_its_deadline(tmp_path):
    spec = write_swarm(tmp_path / "s.yaml", "late", {"echo": "echo"})
    with hub("late", spec=spec) as (bus, endpoint):
        directory = Directory(bus).start()
        proc = spawn(spec, "echo", endpoint)
        try:
            wait_alive(directory, {"echo"})
            start = time.monotonic()
            future = bus.ask_async("echo", Slow(delay=-1), timeout=0.4)  # the handler never answers
            reply = future.result(3.0)  # the agent's supervision answers at reply_by
            elapsed = time.monotonic() - start
            assert reply.performative == Performative.FAILURE and reply.content.error == "deadline"
            assert 0.35 <= elapsed <= 1.0, elapsed
            with pytest.raises(NoReply):
                bus.ask(
                    "nobody", Ping(), timeout=0.3
                )  # no such agent: the requester's own deadline
        finally:
            stop(proc)


def fuzz_payloads(rng: random.Random, good: bytes, count: int) -> list[bytes]:
    text = good.decode()
    makers = [
        lambda: bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64))),  # noise
        lambda: good[: rng.randint(0, len(good) - 1)],  # cut short: invalid JSON
        lambda: text.replace('"Echo"', '"NoSuchKind"').encode(),  # unknown kind
        lambda: text.replace('"value":1.0', '"value":NaN').encode(),  # NaN
        lambda: text.replace('"value":1.0', '"value":Infinity').encode(),
        lambda: text.replace(
            '"receiver":"target"', '"receiver":"someone"'
        ).encode(),  # wrong receiver
        lambda: text.replace('"seq":0', '"seq":"zero"').encode(),
        lambda: text.replace('"sender":"repl"', '"sender":"mm/*"').encode(),  # wildcard sender
        lambda: json.dumps([rng.random() for _ in range(5)]).encode(),
        lambda: (
            b'{"sender": "repl", "id": "x", "content": {"kind": "Echo", "text": '
            + b"[" * 200
            + b"}}"
        ),
    ]
    return [rng.choice(makers)() for _ in range(count)]


def test_agent_survives_fuzzed_inboxes_and_still_answers(tmp_path):
    count = 10_000
    spec = write_swarm(tmp_path / "s.yaml", "fuzz", {"target": "echo", "second": "echo"})
    with hub("fuzz", "repl", spec=spec) as (bus, endpoint):  # an operator fuzzes
        failures = []
        bus.open_inbox(lambda envelope: failures.append(envelope))
        directory = Directory(bus).start()
        procs = [spawn(spec, name, endpoint) for name in ("target", "second")]
        try:
            wait_alive(directory, {"target", "second"})
            good = bus.send("target", Echo(text="ok", value=1.0)).to_json()
            rng = random.Random(1)
            for name in ("target", "second"):
                for payload in fuzz_payloads(
                    rng, good.replace(b'"target"', f'"{name}"'.encode()), count
                ):
                    bus._put(f"mm/fuzz/{name}/inbox/repl", payload)
            for name in ("target", "second"):
                reply = bus.ask(name, Echo(text="still here", value=3.0), timeout=patience(10.0))
                assert reply.content == Echo(text="still here", value=3.0)
                counters = bus.ask(name, StatusRequest(), timeout=patience(5.0)).content.counters
                assert counters["rejected"] >= 0.85 * count, (
                    counters
                )  # the rest decoded as valid Echo
                assert counters["callback_errors"] == 0
            assert all(p.poll() is None for p in procs)
            assert len(failures) > 1000 and all(
                f.performative == Performative.FAILURE for f in failures
            )
        finally:
            for p in procs:
                stop(p)


@pytest.mark.long(29)
def test_kill_9_is_seen_within_100_ms_and_a_restart_rejoins(tmp_path):
    spec = write_swarm(tmp_path / "s.yaml", "kill", {"victim": "idle"})
    delays = []
    with hub("kill", spec=spec) as (bus, endpoint):
        directory = Directory(bus).start()
        lost_at = {}
        directory.on_leave(lambda name, reason: lost_at.setdefault("t", (time.monotonic(), reason)))
        for _ in range(20):
            proc = spawn(spec, "victim", endpoint)
            wait_alive(directory, {"victim"})  # a restart rejoins under the same name
            lost_at.clear()
            killed = time.monotonic()
            os.kill(proc.pid, signal.SIGKILL)
            assert directory.wait_for({"victim"}, 2.0, alive=False)
            proc.wait()
            delays.append(lost_at["t"][0] - killed)
            assert lost_at["t"][1] == "token gone"
    assert np.percentile(delays, 99) <= 0.100, delays


def test_a_frozen_agent_is_lost_within_1_5_s(tmp_path):
    spec = write_swarm(tmp_path / "s.yaml", "frozen", {"sleepy": "idle"})
    with hub("frozen", spec=spec) as (bus, endpoint):
        directory = Directory(bus).start()
        reasons = []
        directory.on_leave(lambda name, reason: reasons.append(reason))
        proc = spawn(spec, "sleepy", endpoint)
        try:
            wait_alive(directory, {"sleepy"})
            deadline = time.monotonic() + patience(
                10
            )  # frozen while running: it has beaten (before
            while directory.member("sleepy").state is None and time.monotonic() < deadline:
                time.sleep(0.01)  # its first beat, a setting-up agent has 2 s)
            os.kill(proc.pid, signal.SIGSTOP)
            stopped = time.monotonic()
            assert directory.wait_for({"sleepy"}, 1.5, alive=False), (
                "still alive 1.5 s after SIGSTOP"
            )
            assert time.monotonic() - stopped <= 1.5 and reasons[-1].startswith("silent for")
            os.kill(proc.pid, signal.SIGCONT)
            wait_alive(directory, {"sleepy"}, 3.0)  # it thaws and beats again
        finally:
            os.kill(proc.pid, signal.SIGCONT)
            stop(proc)


def leftovers(marker: str, names=()) -> list[str]:
    """Processes left of a swarm: whose command line names ``marker``, or its agents by name.

    An agent forked by a zygote is called ``mm.<agent>`` and has the command line of the
    zygote; this process's own zygote serves its next swarm too (it is not a leftover).
    """
    found = []
    wanted = {f"mm.{name}"[:15] for name in names}
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    words = f.read()
                with open(f"/proc/{pid}/comm") as f:
                    comm = f.read().strip()
                with open(f"/proc/{pid}/stat") as f:
                    parent = int(f.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            ours = b"agents.runtime.zygote" in words and parent == os.getpid()
            if (marker.encode() in words and not ours) or comm in wanted:
                found.append(pid)
    return found


@pytest.mark.long(22)
def test_launcher_starts_six_and_stops_them_twenty_times(tmp_path):
    spec_path = write_swarm(tmp_path / "six.yaml", "six", {f"a{i}": "idle" for i in range(6)})
    spec = load_swarm(spec_path)
    alive_after, stopped_after = [], []
    for _ in range(20):
        swarm = Swarm(spec, spec_path)
        summary = swarm.start(timeout=patience(10.0))
        assert summary.alive_after is not None, f"alive: {swarm.alive()}"
        summary = swarm.stop()
        alive_after.append(summary.alive_after)
        stopped_after.append(summary.stopped_after)
        assert summary.killed == [] and set(summary.exit_codes.values()) == {0}
        assert leftovers(str(spec_path), spec.clock_owners()) == []
    # 19 of 20 cycles within 3 s: one outlier is allowed on a loaded 2-core machine (the others
    # ran at about 1.1 s here), none beyond 6 s
    assert sorted(alive_after)[-2] <= 3.0 and max(alive_after) <= 6.0, alive_after
    assert max(stopped_after) <= 2.0, stopped_after


def test_ctrl_c_stops_a_swarm_command_within_2_s(tmp_path):
    spec = write_swarm(tmp_path / "cc.yaml", "ctrlc", {f"b{i}": "idle" for i in range(6)})
    proc = subprocess.Popen(
        [sys.executable, "-m", "agents.tools.cli", "swarm", str(spec), "--json"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert "alive after" in line, line
        interrupted = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=patience(10))
        stopped = time.monotonic() - interrupted
        left = leftovers(str(spec))
    finally:  # a failed test leaves no swarm behind
        for pid in leftovers(str(spec)):
            os.kill(int(pid), signal.SIGKILL)
    assert stopped <= 2.5  # 2 s for the agents, the rest is the launcher
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["stopped_after"] <= 2.0 and summary["killed"] == [] and proc.returncode == 0
    assert left == []


def can_make_namespaces() -> str | None:
    if shutil.which("ip") is None:
        return "the ip command (iproute2) is not installed"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = subprocess.run(["ip", "netns", "add", "mmprobe"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"ip netns add failed: {probe.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", "mmprobe"], capture_output=True)
    return None


NEAR = """
import time
from agents.runtime import Credential
from agents.runtime.bus import ZenohBus
from agents.runtime.testing import Echo
credential = Credential.read("{credential}")
bus = ZenohBus("netns", "repl", profile="client", connect=["{endpoint}"], credential=credential)
deadline = time.monotonic() + {patience}
while True:
    try:
        print(bus.ask("far", Echo(text="across"), timeout=1.0).content.text)
        break
    except Exception:
        if time.monotonic() > deadline:
            raise
bus.close()
"""


def test_agents_in_two_network_namespaces_talk_through_the_router(tmp_path):
    reason = can_make_namespaces()
    if reason is not None:
        pytest.skip(f"cannot make network namespaces here: {reason}")
    tag = f"mm{os.getpid() % 10000}"
    spaces = [
        (f"{tag}a", f"{tag}av", f"{tag}ah", "10.231.1"),
        (f"{tag}b", f"{tag}bv", f"{tag}bh", "10.231.2"),
    ]
    router = None
    agent = None
    try:
        for ns, inner, outer, net in spaces:
            sh("ip", "netns", "add", ns)
            sh("ip", "link", "add", outer, "type", "veth", "peer", "name", inner)
            sh("ip", "link", "set", inner, "netns", ns)
            sh("ip", "addr", "add", f"{net}.1/24", "dev", outer)
            sh("ip", "link", "set", outer, "up")
            sh("ip", "netns", "exec", ns, "ip", "addr", "add", f"{net}.2/24", "dev", inner)
            sh("ip", "netns", "exec", ns, "ip", "link", "set", inner, "up")
            sh("ip", "netns", "exec", ns, "ip", "link", "set", "lo", "up")
        port = 17447
        spec = write_swarm(tmp_path / "ns.yaml", "netns", {"far": "echo"}, profile="client")
        ca, cert, key = make_certificates(tmp_path, "10.231.1.1", "10.231.2.1")
        router_command = [sys.executable, "-m", "agents.tools.cli", "router", "--config", str(spec)]
        refused = subprocess.run(
            [*router_command, "--listen", f"tcp/10.231.1.1:{port}"],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        assert refused.returncode == 2 and "without TLS" in refused.stdout
        keyring = tmp_path / "keyring"
        router = subprocess.Popen(
            [
                *router_command,
                "--credentials",
                str(keyring),
                "--listen",
                f"tls/10.231.1.1:{port}",
                "--listen",
                f"tls/10.231.2.1:{port}",
                "--tls-certificate",
                str(cert),
                "--tls-key",
                str(key),
                "--tls-root-ca",
                str(ca),
            ],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        assert "credentials (0600)" in router.stdout.readline()
        assert oct((keyring / "far.json").stat().st_mode & 0o777) == "0o600"
        agent = spawn(
            spec,
            "far",
            f"tls/10.231.1.1:{port}",
            "ip",
            "netns",
            "exec",
            spaces[0][0],
            profile="client",
            credentials=keyring / "far.json",
        )
        script = tmp_path / "near.py"
        script.write_text(
            NEAR.format(
                endpoint=f"tls/10.231.2.1:{port}",
                credential=keyring / "repl.json",
                patience=patience(20),
            )
        )
        client = subprocess.run(
            ["ip", "netns", "exec", spaces[1][0], sys.executable, str(script)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=patience(60),
            env=dict(os.environ, PYTHONPATH=str(ROOT)),
        )
        assert client.returncode == 0, client.stderr
        assert client.stdout.strip().splitlines()[-1] == "across"
    finally:
        for process in (agent, router):
            if process is not None:
                stop(process)
        for ns, _, outer, _ in spaces:
            subprocess.run(["ip", "link", "del", outer], capture_output=True)
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def test_latest_value_on_zenoh_keeps_only_the_newest_command():
    from agents.runtime import Heartbeat
    from agents.runtime.bus import ZenohBus

    with hub("ring", "producer") as (producer, endpoint):
        consumer = ZenohBus("ring", "consumer", connect=[endpoint])
        try:
            latest = consumer.latest("mm/ring/producer/cmd", Heartbeat)
            time.sleep(0.5)  # let the subscription reach the producer
            for beat in range(200):
                producer.publish(
                    "mm/ring/producer/cmd", Heartbeat(agent="producer", state="running", beat=beat)
                )
            deadline = time.monotonic() + patience(3)
            seen = []
            while time.monotonic() < deadline and (not seen or seen[-1] != 199):
                value = latest.get()
                if value is not None and (not seen or value.beat != seen[-1]):
                    seen.append(value.beat)
                time.sleep(0.05)
            assert seen[-1] == 199 and len(seen) <= 3, seen  # a slow reader skips to the newest
        finally:
            consumer.close()


def test_a_bad_swarm_file_names_the_agent_and_the_setting(tmp_path):
    from agents.errors import SwarmFileError

    path = tmp_path / "bad.yaml"
    entry = "{name: lmra, kind: lmra, settings: {robot_config: x.yaml, watchdog: -1}}"
    path.write_text(f"robot: r\nagents:\n  - {entry}\n")
    with pytest.raises(
        SwarmFileError,
        match=r"bad.yaml:3: agents\[0\]: settings.watchdog: Input should be greater than 0",
    ):
        load_swarm(path)
    path.write_text("robot: r\nagents:\n  - {name: a, kind: nosuch}\n")
    with pytest.raises(SwarmFileError, match="unknown agent kind 'nosuch'; known: echo, hara"):
        load_swarm(path)


def test_the_launcher_waits_until_each_agent_has_heard_the_streams_it_follows(tmp_path):
    """Alive is not ready: SA follows LMRA's odometry; with no LMRA the summary names it."""
    robot_config = ROOT / "configs" / "robuter_ulm.yaml"
    spec_path = tmp_path / "lonely.yaml"
    spec_path.write_text(
        yaml.safe_dump(
            {
                "robot": "lonely",
                "agents": [
                    {"name": "sa", "kind": "sa", "settings": {"robot_config": str(robot_config)}},
                    {"name": "alice", "kind": "echo"},
                ],
            }
        )
    )
    swarm = Swarm(load_swarm(spec_path), spec_path)
    try:
        summary = swarm.start(timeout=patience(4.0))  # 4 s without progress: it gives up
        assert summary.alive_after is not None, f"alive: {swarm.alive()}"
        assert summary.ready_after is None
        assert summary.waiting == {"sa": ["mm/lonely/lmra/odom"]}, summary.waiting
        assert summary.waiting_text() == "sa (mm/lonely/lmra/odom)"
        bus, directory = swarm.bus, swarm.directory
        assert bus is not None and directory is not None
        odometry = bus.key("lmra", "odom")
        bus.publish_raw(odometry, b'{"kind": "OdometryReading", "stamp": 0, "x": 0, "y": 0}')
        assert directory.wait_until_ready(["sa"], 0.5) != {}  # no heading: not a reading
        bus.publish(odometry, OdometryReading(stamp=1, x=0.0, y=0.0, theta=0.0))
        assert directory.wait_until_ready(["sa", "alice"], 5.0) == {}
    finally:
        swarm.stop()
