#!/usr/bin/env python3
"""Set up mobman's own virtual environment on first use, then run a job in it.

    python3 dev.py demo     the main job (the RobuTER/ULM arm on the paper's poses)
    python3 dev.py test     the test suite (pytest), arguments passed on
    python3 dev.py lint     ruff and mypy
    python3 dev.py mobman   the mobman command itself, arguments passed on

Needs nothing but python3: the environment lives in .venv/ and is reinstalled
whenever pyproject.toml changes.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".mobman-installed"


def _fingerprint() -> str:
    return hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()


def ensure_env() -> None:
    """Create .venv and install the project (editable, with dev extras) if needed."""
    if STAMP.exists() and STAMP.read_text() == _fingerprint():
        return
    if not (BIN / "python").exists():
        print("dev.py: creating the virtual environment in .venv/", flush=True)
        venv.EnvBuilder(with_pip=True, clear=True).create(VENV)
    print("dev.py: installing mobman and its dependencies", flush=True)
    pip = [str(BIN / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "install", "--upgrade", "pip"], check=True)
    subprocess.run([*pip, "install", "-e", f"{ROOT}[dev]"], check=True)
    STAMP.write_text(_fingerprint())


def _run(*cmd: str) -> int:
    return subprocess.run(list(cmd), cwd=ROOT).returncode


DEMO = [
    # The paper's grasp mission (Hentout et al., Section V.B, Fig. 6): the virtual robot and the
    # six agents, one process each; every message of Fig. 6 as it happens, then the outcome.
    ["launch", "missions/grasp_object.yaml"],
]


def main(argv: list[str]) -> int:
    """Dispatch one job."""
    if not argv or argv[0] not in {"demo", "test", "lint", "mobman"}:
        print(__doc__)
        return 2
    ensure_env()
    job, rest = argv[0], argv[1:]
    py = str(BIN / "python")
    if job == "test":
        return _run(py, "-m", "pytest", *rest)
    if job == "lint":
        return _run(py, "-m", "ruff", "check", ".") or _run(py, "-m", "mypy")
    mobman = str(BIN / "mobman")
    if job == "mobman":
        return _run(mobman, *rest)
    for args in DEMO:
        print("$ mobman " + " ".join(args), flush=True)
        if code := _run(mobman, *args):
            return code
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
