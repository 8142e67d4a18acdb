import os
from pathlib import Path

import numpy as np
import pytest

from kinematics import MDHArm, MobileManipulator
from tests.slowdown import SLOWDOWN

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "configs" / "robuter_ulm.yaml"
MISSIONS = ROOT / "missions"


@pytest.hookimpl(trylast=True)
def pytest_configure(config: pytest.Config) -> None:
    """pytest-timeout's limit bounds a hang: it grows with the machine's slowdown."""
    if getattr(config, "_env_timeout", None):
        config._env_timeout *= SLOWDOWN  # type: ignore[attr-defined]


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto``: a worker a core, at most eight (each test may start a swarm of eight)."""
    return max(1, min(os.cpu_count() or 1, 8))


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The longest first (``long(seconds)``), so that the workers end together."""

    def seconds(item: pytest.Item) -> float:
        mark = item.get_closest_marker("long")
        return float(mark.args[0]) if mark is not None else 0.0

    items.sort(key=seconds, reverse=True)  # stable: the rest keep their order


def pytest_report_header(config: pytest.Config) -> str:
    return f"time limits x{SLOWDOWN:.2f} (this machine against the reference, tests/slowdown.py)"


@pytest.fixture(scope="session")
def arm() -> MDHArm:
    return MDHArm.from_config(ROBOT)


@pytest.fixture(scope="session")
def robot() -> MobileManipulator:
    return MobileManipulator.from_config(ROBOT)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)
