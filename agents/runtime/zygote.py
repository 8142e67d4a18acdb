"""A fork server: one process imports what a swarm's agents need, once; each agent is its fork.

Seven Python processes that each import NumPy, Pinocchio, pydantic, Zenoh, SciPy and OpenCV
spent 7-10 CPU-s on two cores before the first agent was up (4-5 s of wall time at every launch,
at every mission test). :class:`Zygote` starts a server (:func:`main`, ``KIND...``), which
imports the agent kinds' modules and waits; each agent is then ``os.fork()`` of it, with the
imports already done (copy-on-write: the pages are shared too), and runs
:func:`agents.runtime.process.main` as a launched child would. It is CPython's ``forkserver``
start method, for our agents.

What a fork must not inherit is taken care of: the server starts no thread and opens no Zenoh
session before it forks (both would be unusable in the child), BLAS runs one thread (a pool's
threads do not survive a fork), and the child resets the signals, reseeds ``random``, names
itself (``/proc/PID/comm`` is ``mm.<agent>``) and sends its output to the agent's log. The
server ends when its standard input does (the launcher's process is gone, killed or not), and
each agent dies with the server (``PR_SET_PDEATHSIG``). One server serves every swarm of a
process (:func:`shared_zygote`).
The server tells the launcher each agent's pid and exit (code, or minus the signal); a
:class:`Forked` answers as ``subprocess.Popen`` would.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import random
import select
import signal
import subprocess
import sys
import threading
import traceback
from pathlib import Path
from queue import SimpleQueue
from typing import Any

from agents.errors import AgentError

THREAD_LIMITS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
SERVE = "import sys; from agents.runtime.zygote import main; sys.exit(main(sys.argv[1:]))"


class ForkServerError(AgentError):
    """The fork server did not start, or died."""


class Forked:
    """An agent forked by the server: the part of ``subprocess.Popen`` the launcher uses."""

    def __init__(self, pid: int, zygote: Zygote) -> None:
        self.pid, self._zygote = pid, zygote
        self.returncode: int | None = None
        self._exited = threading.Event()

    def _exit(self, code: int) -> None:
        self.returncode = code
        self._exited.set()

    def poll(self) -> int | None:
        """The exit code (minus the signal that ended it), None while it runs."""
        if self.returncode is None and self._zygote.gone and not _exists(self.pid):
            self._exit(-signal.SIGTERM)  # the server died first: it took its agents along
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        """Block until it has exited; ``subprocess.TimeoutExpired`` after ``timeout`` [s]."""
        step = 0.05
        waited = 0.0
        while self.poll() is None:
            if timeout is not None and waited >= timeout:
                raise subprocess.TimeoutExpired(f"agent pid {self.pid}", timeout)
            self._exited.wait(step if timeout is None else min(step, timeout - waited))
            waited += step
        assert self.returncode is not None
        return self.returncode

    def send_signal(self, sig: int) -> None:
        """Send ``sig`` (nothing if it has exited)."""
        if self.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, sig)

    def terminate(self) -> None:
        """SIGTERM."""
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        """SIGKILL."""
        self.send_signal(signal.SIGKILL)


def _exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Zygote:
    """The launcher's side of the fork server."""

    def __init__(self, kinds: list[str], env: dict[str, str], marker: str = "") -> None:
        """Configure: the agent ``kinds`` to import, the agents' environment, and a ``marker``.

        The marker (a swarm file's path) goes on the server's command line, which its forks
        share: a process of the swarm can be told by it.
        """
        self.kinds, self.env, self.marker = kinds, {**env, **THREAD_LIMITS}, marker
        self.gone = False
        self._process: subprocess.Popen[str] | None = None
        self._pids: SimpleQueue[dict[str, Any]] = SimpleQueue()
        self._forks: dict[int, Forked] = {}
        self._exits: dict[int, int] = {}  # exits heard before the fork was registered
        self._lock = threading.Lock()
        self._forking = threading.Lock()

    def start(self, timeout: float = 60.0) -> Zygote:
        """Start the server and wait until it has imported everything (ForkServerError)."""
        # -c, not -m: the package imports this module, and runpy would warn of it on stderr
        command = [sys.executable, "-c", SERVE, *self.kinds]
        if self.marker:
            command += ["--marker", self.marker]
        self._process = subprocess.Popen(
            command,
            env=self.env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        threading.Thread(target=self._read, name="zygote", daemon=True).start()
        try:
            ready = self._pids.get(timeout=timeout)
        except Exception:  # noqa: BLE001 - queue.Empty: it did not say it was ready
            ready = {}
        if ready.get("ready") is not True:
            self.close()
            raise ForkServerError(f"the fork server did not start: {ready.get('error', ready)}")
        return self

    @property
    def pid(self) -> int | None:
        """The server's pid."""
        return None if self._process is None else self._process.pid

    def fork(self, argv: list[str], log: Path | None) -> Forked:
        """A new agent: ``python -m agents.runtime.process ARGV`` as a fork; output to ``log``."""
        process = self._process
        if process is None or process.stdin is None or self.gone:
            raise ForkServerError("the fork server is not running")
        request = {"argv": argv, "log": None if log is None else str(log)}
        try:
            with self._forking:  # one request and its answer at a time
                process.stdin.write(json.dumps(request) + "\n")
                process.stdin.flush()
                reply = self._pids.get(timeout=30.0)
        except Exception as exc:  # noqa: BLE001 - a broken pipe, or no answer
            raise ForkServerError(f"the fork server did not fork {argv[:1]}: {exc!r}") from None
        if "pid" not in reply:
            raise ForkServerError(f"the fork server did not fork {argv[:1]}: {reply}")
        forked = Forked(int(reply["pid"]), self)
        with self._lock:
            self._forks[forked.pid] = forked
            if forked.pid in self._exits:
                forked._exit(self._exits.pop(forked.pid))
        return forked

    def _read(self) -> None:
        """The server's lines: ready, pids, exits (on a thread of its own)."""
        assert self._process is not None and self._process.stdout is not None
        for line in self._process.stdout:
            try:
                said = json.loads(line)
            except ValueError:
                continue
            if "exit" in said:
                pid, code = int(said["exit"]), int(said["code"])
                with self._lock:
                    forked = self._forks.get(pid)
                    if forked is None:
                        self._exits[pid] = code
                if forked is not None:
                    forked._exit(code)
            else:
                self._pids.put(said)
        self.gone = True
        self._pids.put({"error": "the fork server exited"})

    def close(self, timeout: float = 2.0) -> None:
        """Let the server go (its agents, if any are left, die with it)."""
        process = self._process
        if process is None:
            return
        with contextlib.suppress(OSError):
            if process.stdin is not None:
                process.stdin.close()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        self.gone = True


_shared: dict[tuple[tuple[str, str], ...], Zygote] = {}
_shared_lock = threading.Lock()


def shared_zygote(kinds: list[str], env: dict[str, str], marker: str = "") -> Zygote:
    """This process's zygote for agents of this environment: started once, reused by every swarm.

    It imports every registered kind and ``kinds``; a kind it did not import, its fork imports
    on its own. Started again if it has died; it ends with this process.
    """
    key = tuple(sorted(env.items()))
    with _shared_lock:
        zygote = _shared.get(key)
        if zygote is None or zygote.gone:
            from .registry import kinds as registered

            every = sorted(set(registered()) | set(kinds))
            zygote = _shared[key] = Zygote(every, env, marker).start()
            atexit.register(zygote.close)
        return zygote


# -- the server ------------------------------------------------------------------------------


def _child(argv: list[str], log: str | None, channel: tuple[int, int]) -> None:
    """In the fork: become the agent (this never returns)."""
    code = 1
    try:
        for fd in channel:
            os.close(fd)
        signal.set_wakeup_fd(-1)
        for sig in (signal.SIGCHLD, signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_DFL)
        out = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644) if log else None
        null = os.open(os.devnull, os.O_RDWR)
        os.dup2(null, 0)
        os.dup2(out if out is not None else null, 1)
        os.dup2(out if out is not None else null, 2)
        random.seed()
        from .process import main, name_process

        name_process(argv[0])
        code = main(argv)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # noqa: BLE001 - the agent's own error, into its log
        traceback.print_exc()
    finally:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


def serve(kinds: list[str]) -> int:
    """The server: import, say ready, fork on each request, report exits, until stdin closes."""
    from .process import no_transparent_hugepages
    from .registry import agent_class

    # no PR_SET_PDEATHSIG here: it follows the thread that started the server, which may end
    # long before its process; the end of stdin (the launcher's process gone) ends the server
    no_transparent_hugepages()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C is the launcher's to handle
    errors = []
    for kind in kinds:
        try:
            agent_class(kind)  # imports its module, and what that imports
        except Exception as exc:  # noqa: BLE001 - the agent's fork will say it in its log
            errors.append(f"{kind}: {exc!r}")
    # SciPy's k-d tree, imported lazily by the arm's workspace (kinematics.workspace): 0.3 CPU-s
    # in each of SA, HMRA and HARA when each fork imported it for itself
    import scipy.spatial  # noqa: F401

    from . import bus  # noqa: F401 - Zenoh, pydantic-core: every agent needs them

    out = sys.stdout
    wake_read, wake_write = os.pipe()
    os.set_blocking(wake_write, False)
    signal.set_wakeup_fd(wake_write)
    signal.signal(signal.SIGCHLD, lambda *_: None)  # wakes select through the wakeup fd
    print(json.dumps({"ready": True, "skipped": errors}), file=out, flush=True)
    requests = sys.stdin
    while True:
        readable, _, _ = select.select([requests, wake_read], [], [])
        if wake_read in readable:
            with contextlib.suppress(BlockingIOError):
                os.read(wake_read, 512)
            _reap(out)
        if requests in readable:
            line = requests.readline()
            if not line:
                return 0
            request = json.loads(line)
            pid = os.fork()
            if pid == 0:
                _child(list(request["argv"]), request.get("log"), (wake_read, wake_write))
            print(json.dumps({"pid": pid}), file=out, flush=True)
            _reap(out)


def _reap(out: Any) -> None:
    """Tell the launcher of every fork that has exited."""
    while True:
        try:
            pid, status = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            return
        code = os.waitstatus_to_exitcode(status)
        print(json.dumps({"exit": pid, "code": code}), file=out, flush=True)


def main(argv: list[str]) -> int:
    """The server's command line: ``KIND... [--marker TEXT]``."""
    kinds = argv[: argv.index("--marker")] if "--marker" in argv else argv
    return serve(kinds)
