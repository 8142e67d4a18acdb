"""Helpers for tests with real agent processes and real Zenoh sessions."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import yaml

from agents.runtime.bus import ZenohBus, open_router
from agents.runtime.security import Keyring, advertise, withdraw
from agents.runtime.swarm import free_port, load_swarm
from tests.slowdown import patience

ROOT = Path(__file__).resolve().parents[1]


def launch(mission: Path, run_dir: Path, *args: str, timeout: float = 240) -> tuple[int, dict, str]:
    """``mobman launch MISSION --json``: exit code, the JSON summary, the progress text."""
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "launch",
            str(mission),
            "--json",
            "--run-dir",
            str(run_dir),
            *args,
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(timeout),
        env=dict(os.environ, COLUMNS="200"),
    )
    lines = done.stdout.strip().splitlines()
    report = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {}
    assert report.get("collisions", 0) == 0, f"the base hit an obstacle: {report['collisions']}"
    assert report.get("arm_collisions", 0) == 0, f"the arm touched: {done.stderr[-2000:]}"
    assert report.get("arm_out_driving", 0) == 0, "the base drove with the arm out of its footprint"
    assert report.get("drops", 0) == 0, "an object let go fell to rest"
    return done.returncode, report, done.stderr


def write_swarm(path: Path, robot: str, agents: dict[str, str], **extra: object) -> Path:
    """A swarm file with ``agents`` {name: kind}."""
    spec = {"robot": robot, "agents": [{"name": n, "kind": k} for n, k in agents.items()], **extra}
    path.write_text(yaml.safe_dump(spec))
    return path


@contextmanager
def hub(
    robot: str, name: str = "launcher", spec: Path | None = None
) -> Iterator[tuple[ZenohBus, str]]:
    """A rendezvous router in this process, and a bus on it (as the launcher's, by default).

    With ``spec`` (a swarm file), the router is secured with a keyring for its agents, which it
    advertises so that ``mobman agent`` on its endpoint finds its credential; without, it is an
    open router (for logs).
    """
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    keyring, pointers = None, []
    scratch = tempfile.mkdtemp(prefix="mobman-test-keyring-")
    if spec is not None:
        swarm = load_swarm(spec)
        keyring = Keyring.issue(
            Path(scratch),
            robot,
            swarm.clock_owners(),
            [endpoint],
            launcher_pid=None,
            inboxes=swarm.permissions().inboxes(),
        )
        pointers = advertise(keyring, [endpoint])
    session = open_router([endpoint], keyring=keyring)
    bus = ZenohBus(robot, name, session=session)
    try:
        yield bus, endpoint
    finally:
        bus.close()
        session.close()
        withdraw(pointers)
        shutil.rmtree(scratch, ignore_errors=True)


def spawn(
    spec: Path,
    name: str,
    endpoint: str,
    *prefix: str,
    profile: str | None = None,
    credentials: Path | None = None,
) -> subprocess.Popen[bytes]:
    """Start ``mobman agent NAME`` as a child process (dies with this one)."""
    command = [
        *prefix,
        sys.executable,
        "-m",
        "agents.tools.cli",
        "agent",
        name,
        "--config",
        str(spec),
        "--connect",
        endpoint,
    ]
    if profile is not None:
        command += ["--profile", profile]
    if credentials is not None:
        command += ["--credentials", str(credentials)]
    env = dict(os.environ, MOBMAN_LAUNCHED="1", PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT
    )


def stop(process: subprocess.Popen[bytes], timeout: float = 3.0) -> int:
    """SIGTERM, then SIGKILL; the exit code."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode


def kill_while_driving(run, victim: str, speed: float, timeout: float = 60.0):  # noqa: ANN001, ANN201
    """Run ``run`` (a MissionRun) on a thread, SIGKILL ``victim`` once the base's true speed is
    above ``speed`` [m/s]; returns (report, robot time of the kill [ns], wall time of it)."""
    import os
    import signal

    def kill() -> None:
        os.kill(run.swarm.processes[victim].pid, signal.SIGKILL)

    return fault_while_driving(run, kill, speed, timeout)


def fault_while_driving(run, fault, speed: float, timeout: float = 60.0):  # noqa: ANN001, ANN201
    """Run ``run`` on a thread, call ``fault()`` once the base's true speed is above ``speed``
    [m/s]; returns (report, robot time of the fault [ns], wall time of it)."""
    import threading
    import time

    result: dict = {}
    thread = threading.Thread(target=lambda: result.setdefault("report", run.run()), daemon=True)
    thread.start()
    deadline = time.monotonic() + patience(timeout)
    while time.monotonic() < deadline:
        speeds = run.truth.speeds
        if speeds and speeds[-1][1] > speed:
            break
        if not thread.is_alive():
            report = result.get("report")
            raise AssertionError(
                "the mission ended before the base got going: "
                + (f"{report.outcome}: {report.reason}" if report else "no report")
            )
        time.sleep(0.01)
    else:
        top = max((s for _, s in run.truth.speeds), default=None)
        raise AssertionError(f"the base never got going (fastest true speed {top} m/s)")
    assert run.swarm is not None
    killed_sim, killed_wall = run.clock.now(), time.monotonic()
    fault()
    thread.join(patience(timeout))
    assert result["report"].collisions == 0, "the base hit an obstacle"
    return result["report"], killed_sim, killed_wall


def at_rest_after(run, killed: int) -> float:  # noqa: ANN001
    """Robot time [s] from ``killed`` [ns] until the base never moves again (1 mm, 0.06 deg).

    Not the first reading at zero speed: a base turning in place has none.
    """
    import math

    with run.truth.lock:
        poses = [p for p in run.truth.poses if p[0] >= killed]
    last = poses[-1]
    rest = last
    for pose in reversed(poses):
        turned = abs(math.remainder(pose[3] - last[3], math.tau))
        if math.hypot(pose[1] - last[1], pose[2] - last[2]) > 1e-3 or turned > 1e-3:
            break
        rest = pose
    return (rest[0] - killed) * 1e-9


def descendants(root: int) -> dict[int, str]:
    """{pid: /proc comm} of every process below ``root`` now."""
    children: dict[int, list[int]] = {}
    names: dict[int, str] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="utf-8", errors="replace") as stat:
                text = stat.read()
        except OSError:
            continue
        pid, parent = int(entry), int(text.rsplit(")", 1)[1].split()[1])
        children.setdefault(parent, []).append(pid)
        names[pid] = text[text.index("(") + 1 : text.rindex(")")]
    found: dict[int, str] = {}
    todo = list(children.get(root, []))
    while todo:
        pid = todo.pop()
        found[pid] = names.get(pid, "?")
        todo += children.get(pid, [])
    return found


def sh(*command: str) -> None:
    subprocess.run(command, check=True, capture_output=True)


def make_certificates(directory: Path, *addresses: str) -> tuple[Path, Path, Path]:
    """A CA, and a router certificate for these IP addresses signed by it (openssl)."""
    ca, ca_key = directory / "ca.pem", directory / "ca.key"
    cert, key, csr = directory / "router.pem", directory / "router.key", directory / "router.csr"
    ext = directory / "ext.cnf"
    ext.write_text("subjectAltName=" + ",".join(f"IP:{a}" for a in addresses) + "\n")
    sh(
        "openssl",
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        str(ca_key),
        "-out",
        str(ca),
        "-days",
        "1",
        "-subj",
        "/CN=mobman test CA",
    )
    sh(
        "openssl",
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        str(key),
        "-out",
        str(csr),
        "-subj",
        "/CN=router",
    )
    sh(
        "openssl",
        "x509",
        "-req",
        "-in",
        str(csr),
        "-CA",
        str(ca),
        "-CAkey",
        str(ca_key),
        "-CAcreateserial",
        "-out",
        str(cert),
        "-days",
        "1",
        "-extfile",
        str(ext),
    )
    return ca, cert, key
