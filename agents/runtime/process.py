"""One agent in this process: the body of ``mobman agent NAME`` and of a swarm's children.

``python -m agents.runtime.process NAME SPEC [--connect ENDPOINT ...] [--credentials FILE]``
is what a :class:`~agents.runtime.swarm.Swarm` starts, without the command line's dependencies.
On Linux a launched child asks the kernel to end it when the launcher dies (no orphans) and runs
without transparent huge pages (see :func:`no_transparent_hugepages`).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

from .bus import ZenohBus
from .clock import SimClock, WallClock
from .registry import agent_class
from .security import Credential

if TYPE_CHECKING:
    from .swarm import SwarmSpec

LAUNCHED = "MOBMAN_LAUNCHED"  # set in a child's environment by the launcher


def on_signals(callback: Callable[[], object]) -> None:
    """Call ``callback()`` on a thread of its own on each SIGINT and SIGTERM (main thread only).

    The handler only writes a byte to a pipe. Python runs a handler on the main thread between
    two bytecodes, and that may be inside a lock: a callback run there that takes the same lock
    (``Event.set``, ``Queue.put``) hangs the process for good. That happened when an agent got
    a burst of SIGTERMs: one each time it was reparented as its launcher's threads died.
    """
    read, write = os.pipe()
    os.set_blocking(write, False)

    def relay() -> None:
        while os.read(read, 64):
            callback()

    def handler(*_: object) -> None:
        with contextlib.suppress(BlockingIOError):  # full: a wake-up is pending anyway
            os.write(write, b"!")

    threading.Thread(target=relay, name="signals", daemon=True).start()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)


def _prctl(option: int, arg: int | ctypes.c_char_p) -> None:
    """Linux ``prctl(option, arg)`` for this process; nothing where there is no libc.so.6."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(option, arg, 0, 0, 0)


def name_process(name: str) -> None:
    """Linux: call this process ``mm.<name>`` in ``/proc/PID/comm`` (ps, top; 15 bytes)."""
    _prctl(15, ctypes.c_char_p(f"mm.{name}"[:15].encode()))  # PR_SET_NAME


def die_with_parent() -> None:
    """Linux: SIGTERM this process when its parent dies (no orphans)."""
    _prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def no_transparent_hugepages() -> None:
    """Linux: no transparent huge pages for this process.

    NumPy asks for huge pages on arrays of 4 MiB or more (the navigation grids), and the
    kernel's khugepaged then takes the process's memory lock to collapse pages. Seen here: a
    killed agent waited up to 1.4 s in ``__khugepaged_exit`` before it could exit, and its
    sockets, so its liveliness token, outlived it by as long (docs/runtime.md, Directory).
    """
    _prctl(41, 1)  # PR_SET_THP_DISABLE


def run_agent(
    spec: SwarmSpec,
    name: str,
    connect: list[str] | None = None,
    credential: Credential | None = None,
) -> int:
    """Configure, set up and run agent ``name`` of ``spec`` until a signal; shut it down.

    ``credential``: the identity ``name`` authenticates as (a secured swarm's rendezvous
    refuses a session without one).
    """
    no_transparent_hugepages()
    if os.environ.get(LAUNCHED) == "1":
        die_with_parent()
    entry = spec.agent(name)
    clock = WallClock() if spec.clock == "wall" else SimClock(lockstep=spec.clock == "lockstep")
    agent = agent_class(entry.kind)(name, spec.robot, entry.settings, clock)
    agent.permissions = agent.permissions.within(spec.roster())
    if agent.clock_owner and spec.clock == "lockstep":
        agent.lockstep_followers = [a.name for a in spec.agents if a.name != name]
    endpoints = connect if connect is not None else (spec.connect or None)
    bus = ZenohBus(
        spec.robot,
        name,
        profile=spec.profile,
        connect=endpoints,
        now=clock.now,
        credential=credential,
    )
    if isinstance(clock, SimClock):
        clock.attach(bus)
    on_signals(agent.stop)
    try:
        agent.setup(bus)
        agent.run()
    finally:
        agent.shutdown()
    return 0


def main(argv: list[str]) -> int:
    """``python -m agents.runtime.process NAME SPEC [--connect E ...] [--credentials F]``."""
    from .swarm import load_swarm

    if len(argv) < 2:
        print(
            "usage: python -m agents.runtime.process NAME SPEC [--connect E ...] [--credentials F]"
        )
        return 2
    name, spec_path, rest = argv[0], argv[1], argv[2:]
    pairs = [(rest[i], rest[i + 1]) for i in range(0, len(rest) - 1, 2)]
    connect = [value for option, value in pairs if option == "--connect"]
    files = [value for option, value in pairs if option == "--credentials"]
    credential = Credential.read(files[-1]) if files else None
    return run_agent(load_swarm(spec_path), name, connect or None, credential)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
