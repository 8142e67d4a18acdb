"""The fork server: agents forked from one process that imported them, as real processes."""

import os
import signal
import time
from pathlib import Path

import pytest

from agents.runtime import Agent
from agents.runtime.swarm import Swarm, load_swarm
from agents.runtime.zygote import THREAD_LIMITS
from tests.procs import write_swarm
from tests.slowdown import patience


class Failing(Agent):
    """An agent kind whose setup raises (``kind: tests.runtime.test_zygote:Failing``)."""

    def on_setup(self) -> None:
        raise RuntimeError("no hardware here")


def comm(pid: int) -> str:
    return Path(f"/proc/{pid}/comm").read_text().strip()


def parent(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def gone(pid: int, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.02)
    return False


@pytest.mark.skipif(not Path("/proc/self/comm").exists(), reason="Linux /proc")
def test_forked_agents_live_are_named_and_report_their_exits(tmp_path):
    path = write_swarm(tmp_path / "s.yaml", "forks", {"a": "idle", "b": "idle", "c": "echo"})
    swarm = Swarm(load_swarm(path), path, log_dir=tmp_path)
    try:
        summary = swarm.start(timeout=patience(20))
        assert summary.alive_after is not None, summary
        assert swarm.zygote is not None and swarm.zygote.pid is not None
        zygote = swarm.zygote.pid
        assert len(os.listdir(f"/proc/{zygote}/task")) == 1  # no thread that a fork would lose
        environ = Path(f"/proc/{zygote}/environ").read_bytes().split(b"\0")
        assert all(f"{k}={v}".encode() in environ for k, v in THREAD_LIMITS.items())
        pids = {name: process.pid for name, process in swarm.processes.items()}
        assert {name: comm(pid) for name, pid in pids.items()} == {
            "a": "mm.a",
            "b": "mm.b",
            "c": "mm.c",
        }
        assert all(parent(pid) == zygote for pid in pids.values())  # forks of the zygote
        os.kill(pids["a"], signal.SIGKILL)
        assert swarm.processes["a"].wait(patience(5)) == -signal.SIGKILL
        assert swarm.processes["b"].poll() is None
    finally:
        summary = swarm.stop()
    assert summary.exit_codes == {"a": -signal.SIGKILL, "b": 0, "c": 0}
    assert not summary.killed
    assert (tmp_path / "b.log").exists()
    again = Swarm(load_swarm(path), path)  # the process's zygote serves its next swarm
    try:
        assert again.start(timeout=patience(20)).alive_after is not None
        assert again.zygote is not None and again.zygote.pid == zygote
        assert all(parent(process.pid) == zygote for process in again.processes.values())
    finally:
        assert set(again.stop().exit_codes.values()) == {0}


def test_an_agent_that_raises_in_setup_exits_1_with_its_error_in_its_log(tmp_path):
    kind = "tests.runtime.test_zygote:Failing"
    path = write_swarm(tmp_path / "s.yaml", "raises", {"bad": kind, "good": "idle"})
    swarm = Swarm(load_swarm(path), path, log_dir=tmp_path)
    try:
        swarm.start(timeout=patience(5))
        assert swarm.processes["bad"].wait(patience(10)) == 1
        assert swarm.processes["good"].poll() is None
    finally:
        swarm.stop()
    said = (tmp_path / "bad.log").read_text()
    assert "RuntimeError: no hardware here" in said, said


def test_killing_the_zygote_takes_its_agents_along(tmp_path):
    path = write_swarm(tmp_path / "s.yaml", "orphans", {"a": "idle", "b": "idle"})
    swarm = Swarm(load_swarm(path), path)
    try:
        assert swarm.start(timeout=patience(20)).alive_after is not None
        assert swarm.zygote is not None and swarm.zygote.pid is not None
        pids = [process.pid for process in swarm.processes.values()]
        os.kill(swarm.zygote.pid, signal.SIGKILL)
        assert all(gone(pid, 5.0) for pid in pids), "an agent outlived its zygote"
        assert all(process.poll() is not None for process in swarm.processes.values())
    finally:
        swarm.stop()


def test_without_fork_each_agent_is_its_own_python(tmp_path, monkeypatch):
    monkeypatch.setenv("MOBMAN_FORK", "0")
    path = write_swarm(tmp_path / "s.yaml", "spawned", {"a": "idle"})
    swarm = Swarm(load_swarm(path), path)
    try:
        assert swarm.start(timeout=patience(20)).alive_after is not None
        assert swarm.zygote is None
    finally:
        assert swarm.stop().exit_codes == {"a": 0}
