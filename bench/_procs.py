"""CPU of a command's whole process tree, from /proc, over a window the command's output marks.

For benchmarks that compare two checkouts in one run: the figures come from outside the
processes, the same way for code that reports its own CPU and for code that does not.
"""

from __future__ import annotations

import os
import subprocess
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

TICK = os.sysconf("SC_CLK_TCK")
AGENT = "agents.runtime.process"  # a swarm's child: python -m agents.runtime.process NAME ...


def _stat(pid: int) -> tuple[int, float] | None:
    """(parent pid, CPU seconds so far) of ``pid``, None if gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return int(fields[1]), (int(fields[11]) + int(fields[12])) / TICK


def _name(pid: int, root: int) -> str:
    """``launcher`` for the root, the agent's name for a swarm's agent, else the program."""
    if pid == root:
        return "launcher"
    try:
        with open(f"/proc/{pid}/comm", encoding="utf-8") as comm:
            name = comm.read().strip()
        with open(f"/proc/{pid}/cmdline", "rb") as line:
            argv = line.read().decode(errors="replace").split("\0")
    except OSError:
        return "?"
    if name.startswith("mm."):  # an agent forked by the swarm's zygote
        return name[3:]
    if any("agents.runtime.zygote" in word for word in argv):
        return "zygote"
    if AGENT in argv and argv.index(AGENT) + 1 < len(argv):
        return argv[argv.index(AGENT) + 1]
    return os.path.basename(argv[0]) if argv and argv[0] else "?"


def tree(root: int) -> list[int]:
    """``root`` and every process below it."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (stat := _stat(int(entry))) is not None:
            children.setdefault(stat[0], []).append(int(entry))
    found, todo = [], [root]
    while todo:
        pid = todo.pop()
        found.append(pid)
        todo += children.get(pid, [])
    return found


@dataclass
class Sampler:
    """Samples the CPU of every process of a tree every ``period`` [s]; marks windows."""

    root: int
    period: float = 0.1
    names: dict[int, str] = field(default_factory=dict)
    cpu: dict[int, float] = field(default_factory=dict)  # pid -> CPU seconds at the last sample
    marks: dict[str, dict[int, float]] = field(default_factory=dict)  # mark -> cpu then
    _stop: threading.Event = field(default_factory=threading.Event)

    def sample(self) -> None:
        """Read every process of the tree once."""
        for pid in tree(self.root):
            stat = _stat(pid)
            if stat is None:
                continue
            if pid not in self.names:
                self.names[pid] = _name(pid, self.root)
            self.cpu[pid] = stat[1]

    def mark(self, name: str) -> None:
        """Note the CPU of every process now (a window's start or end)."""
        self.sample()
        self.marks[name] = dict(self.cpu)

    def start(self) -> Sampler:
        """Sample in the background until :meth:`stop`."""

        def run() -> None:
            while not self._stop.wait(self.period):
                self.sample()

        threading.Thread(target=run, daemon=True).start()
        return self

    def stop(self) -> None:
        """Stop sampling."""
        self._stop.set()

    def between(self, begin: str, end: str) -> dict[str, float]:
        """CPU seconds of each process (by name) from mark ``begin`` to mark ``end``."""
        a, b = self.marks[begin], self.marks[end]
        used: dict[str, float] = {}
        for pid, seconds in b.items():
            name = self.names.get(pid, "?")
            used[name] = used.get(name, 0.0) + seconds - a.get(pid, 0.0)
        return {name: round(seconds, 3) for name, seconds in used.items() if seconds > 0}


def run_marked(
    command: list[str],
    marks: dict[str, Callable[[str], bool]],
    cwd: str | None = None,
    stop_after: float | None = None,
    settle: float = 0.0,
) -> tuple[Sampler, list[str]]:
    """Run ``command``; mark ``name`` at the first output line where ``marks[name](line)``.

    ``stop_after`` [s]: that long after the last mark, mark ``stopped`` and SIGINT the
    command; ``settle`` [s] after the last mark (before the stop), mark ``settled``. Returns
    the sampler (with marks ``begin`` and ``end`` of the whole run too) and the output lines.
    """
    process = subprocess.Popen(
        command,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        bufsize=1,
        env=dict(os.environ, COLUMNS="200"),
    )
    sampler = Sampler(process.pid).start()
    sampler.mark("begin")
    lines: list[str] = []
    waiting = dict(marks)
    timers: list[threading.Timer] = []
    assert process.stdout is not None
    for line in process.stdout:
        lines.append(line.rstrip("\n"))
        for name, test in list(waiting.items()):
            if test(line):
                sampler.mark(name)
                del waiting[name]
                if not waiting and stop_after is not None:

                    def stop() -> None:
                        sampler.mark("stopped")
                        process.send_signal(2)  # SIGINT, as Ctrl-C

                    timers.append(threading.Timer(settle, sampler.mark, ("settled",)))
                    timers.append(threading.Timer(stop_after, stop))
                    for timer in timers:
                        timer.start()
    process.wait()
    for timer in timers:
        timer.cancel()
    sampler.stop()
    sampler.marks["end"] = dict(sampler.cpu)
    return sampler, lines


__all__ = ["Sampler", "run_marked", "tree"]
