"""A death while the swarm starts ends the launch at once: exit 4, one line, no orphans.

Real processes: ``mobman launch`` (and ``mobman swarm``) as a child of the test, its agents
forked by its zygote, the victim killed the moment its process exists.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from agents.logs import LogReading, iter_log
from tests.conftest import ROOT
from tests.procs import descendants
from tests.slowdown import patience

GRASP_SWARM = ["sim", "sa", "hmra", "hara", "vsa", "lmra", "lara"]
RAISES = """\
robot: trial
agents:
  - {name: alpha, kind: echo}
  - {name: beta, kind: "tests.runtime.raising_agent:SetupFails"}
  - {name: gamma, kind: echo}
"""


def start_and_kill(command: list[str], victim: str, timeout: float = 60.0) -> dict:
    """Run ``command``; SIGKILL process ``mm.<victim>`` as soon as it exists (``victim`` None:
    no kill). Returns the exit code, its output, the seconds from the kill (or the start)
    until no agent was left and until it exited, and every descendant still alive after."""
    process = subprocess.Popen(
        command,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, COLUMNS="80", PYTHONPATH=str(ROOT)),  # 80: one line all the same
    )
    seen: dict[int, str] = {}
    begun = time.monotonic()
    killed = None if victim else begun
    deadline = begun + patience(timeout)
    agents_gone = None
    while process.poll() is None and time.monotonic() < deadline:
        now = descendants(process.pid)
        seen.update(now)
        if killed is None:
            for pid, comm in now.items():
                if comm == f"mm.{victim}":
                    os.kill(pid, signal.SIGKILL)
                    killed = time.monotonic()
                    break
        elif victim and agents_gone is None and not any(c.startswith("mm.") for c in now.values()):
            agents_gone = time.monotonic() - killed
        time.sleep(0.005)
    if process.poll() is None:  # a hang: end it, then fail below
        process.kill()
    out, err = process.communicate(timeout=patience(30))
    exited = time.monotonic() - (killed if killed is not None else begun)
    left = list(seen)
    settle = time.monotonic() + patience(2.0)  # the zygote ends on its stdin's end: soon after
    while left and time.monotonic() < settle:
        left = [pid for pid in left if os.path.exists(f"/proc/{pid}")]
        time.sleep(0.01)
    return {
        "code": process.returncode,
        "out": out,
        "err": err,
        "killed": killed is not None,
        "agents_gone": agents_gone,
        "exited": exited,
        "left": [f"{pid} {seen[pid]}" for pid in left],
    }


def line_with(text: str, words: str) -> str:
    """The one line of ``text`` that holds ``words``, or ""."""
    return next((line for line in text.splitlines() if words in line), "")


@pytest.mark.parametrize("victim", GRASP_SWARM)
def test_a_kill_during_start_up_ends_the_launch_at_once(tmp_path, victim):
    run_dir = tmp_path / "run"
    command = [sys.executable, "-m", "agents.tools.cli", "launch", "missions/grasp_near.yaml"]
    got = start_and_kill([*command, "--run-dir", str(run_dir)], victim)
    said = f"{victim} exited during start-up (killed by SIGKILL)"
    print(f"{victim}: agents gone {got['agents_gone']} s, exit {got['exited']:.3f} s after")
    assert got["killed"], f"mm.{victim} never started"
    assert got["code"] == 4, got["err"][-2000:]
    assert line_with(got["err"] + got["out"], said).startswith("failed: " + said)
    assert "Traceback" not in got["err"] + got["out"]
    assert got["left"] == []  # no orphans: not an agent, not the zygote
    assert got["agents_gone"] is not None and got["agents_gone"] <= patience(1.0)
    assert got["exited"] <= patience(5.0)
    reading = LogReading()
    for _ in iter_log(run_dir / "grasp_near.mcap", reading):
        pass
    assert not reading.truncated and reading.metadata  # finished and readable, if short


def test_an_agent_that_raises_in_its_setup_ends_the_swarm_naming_its_error(tmp_path):
    spec = tmp_path / "swarm.yaml"
    spec.write_text(RAISES)
    command = [sys.executable, "-m", "agents.tools.cli", "swarm", str(spec)]
    got = start_and_kill([*command, "--log-dir", str(tmp_path / "logs")], victim="")
    said = "beta exited during start-up (exit code 1): RuntimeError: no gripper on /dev/ttyUSB0"
    assert got["code"] == 4, got["out"][-2000:]
    assert line_with(got["out"], "beta exited") == said
    assert "Traceback" not in got["out"] + got["err"]
    assert got["left"] == []
    assert got["exited"] <= patience(10.0)  # its start and its end, no start timeout
    assert "Traceback" in (tmp_path / "logs" / "beta.log").read_text()  # the whole story kept
