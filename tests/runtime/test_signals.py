"""Signals: a burst of SIGTERMs to a busy process stops it; its handler never deadlocks it."""

import signal
import subprocess
import sys
import time

from tests.procs import ROOT
from tests.slowdown import patience

BUSY = """
import queue, sys, threading, time
from agents.runtime.process import on_signals

stop = threading.Event()
inbox = queue.Queue()

def request_stop():  # what Agent.stop does: set its event, wake its queue
    stop.set()
    inbox.put(None)

on_signals(request_stop)
print("ready", flush=True)
until = time.monotonic() + 1.5
while not (stop.is_set() and time.monotonic() > until):  # the agent's loop: locks held often
    inbox.put(1)
    inbox.get()
    threading.Event().set()
print("stopped", flush=True)
"""


def test_a_burst_of_sigterms_to_a_busy_process_stops_it():
    """Regression: the handler ran ``Event.set`` on the main thread, inside the same lock it
    had interrupted; a second SIGTERM (the launcher's death, then its swarm's stop) hung an
    agent for good (bench/chaos.py, kill:launcher: 1 orphan in 12)."""
    for _ in range(3):
        busy = subprocess.Popen(
            [sys.executable, "-c", BUSY], cwd=ROOT, stdout=subprocess.PIPE, text=True
        )
        try:
            assert busy.stdout is not None and busy.stdout.readline() == "ready\n"
            end = time.monotonic() + 0.5
            while time.monotonic() < end and busy.poll() is None:
                busy.send_signal(signal.SIGTERM)
                time.sleep(0.0005)
            out, _ = busy.communicate(timeout=patience(10))
        finally:
            busy.kill()
        assert busy.returncode == 0 and out == "stopped\n"
