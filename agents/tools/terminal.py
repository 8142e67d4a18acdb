"""Keys read from the terminal while a command runs (a replay's pause, step and quit)."""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable


class ReplayKeys:
    """Space pauses and resumes, ``n`` steps one message, ``q`` quits (cbreak mode).

    :meth:`start` puts the terminal in cbreak mode and reads on a thread of its own;
    :meth:`restore` gives the terminal back as it was.
    """

    def __init__(
        self, paused: threading.Event, step: threading.Event, stop: threading.Event
    ) -> None:
        """The events the keys set: ``paused`` (toggled), ``step``, ``stop``."""
        self.paused, self.step, self.stop = paused, step, stop
        self._restore: Callable[[], None] | None = None

    def start(self) -> ReplayKeys:
        """Read keys from standard input (a terminal) until ``stop``."""
        import termios
        import tty

        fd = sys.stdin.fileno()
        saved = termios.tcgetattr(fd)
        tty.setcbreak(fd)
        self._restore = lambda: termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        threading.Thread(target=self._read, name="replay-keys", daemon=True).start()
        return self

    def _read(self) -> None:
        while not self.stop.is_set():
            key = sys.stdin.read(1)
            if key == " ":
                if self.paused.is_set():
                    self.paused.clear()
                else:
                    self.paused.set()
            elif key == "n":
                self.step.set()
            elif key in ("q", ""):
                self.stop.set()

    def restore(self) -> None:
        """Give the terminal its mode back."""
        if self._restore is not None:
            self._restore()
            self._restore = None


__all__ = ["ReplayKeys"]
