from pathlib import Path

import numpy as np
import pytest

from kinematics import MDHArm, MobileManipulator

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "configs" / "robuter_ulm.yaml"


@pytest.fixture(scope="session")
def arm() -> MDHArm:
    return MDHArm.from_config(ROBOT)


@pytest.fixture(scope="session")
def robot() -> MobileManipulator:
    return MobileManipulator.from_config(ROBOT)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)
