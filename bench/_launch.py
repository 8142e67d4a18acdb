"""``mobman launch MISSION --json`` from a benchmark: the exit code and the summary it printed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from _report import patience

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Launched:
    """A finished launch: exit code, its JSON summary ({} if none), stderr, wall time [s]."""

    code: int
    summary: dict[str, Any]
    stderr: str
    wall: float  # [s] the summary's mission wall time, else the whole command's

    @property
    def outcome(self) -> str:
        """The summary's outcome, or "no report"."""
        return str(self.summary.get("outcome", "no report"))

    @property
    def reason(self) -> str:
        """The summary's reason, or the end of stderr."""
        return str(self.summary.get("reason", self.stderr[-300:]))


def launch(mission: Path, run_dir: Path, timeout: float) -> Launched:
    """Run the mission file in its own swarm (real processes, real Zenoh) into ``run_dir``.

    ``timeout`` [s] on a machine of the usual speed (stretched by :func:`patience`).
    """
    began = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "launch", str(mission), "--json"]
        + ["--run-dir", str(run_dir)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(timeout),
        env=dict(os.environ, COLUMNS="200"),
    )
    lines = done.stdout.strip().splitlines()
    summary = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else {}
    wall = float(summary.get("duration_s", {}).get("wall", time.perf_counter() - began))
    return Launched(done.returncode, summary, done.stderr, wall)
