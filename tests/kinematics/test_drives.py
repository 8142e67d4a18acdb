import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinematics import (
    DifferentialDrive,
    InvalidInputError,
    MecanumDrive,
    OmniDrive,
    SEADeltaAMRConfig,
    drive_from_config,
    load_yaml,
)
from kinematics.config import MobileManipulatorConfig
from tests.conftest import ROBOT, ROOT

DRIVES = [
    DifferentialDrive(0.12, 0.29),
    MecanumDrive(0.0635, 0.22, 0.20),
    OmniDrive(0.05, 0.22),
    OmniDrive(0.05, 0.3, n=4),
]
speed = st.floats(-2.0, 2.0, allow_nan=False)


@pytest.mark.parametrize("drive", DRIVES, ids=lambda d: type(d).__name__ + str(d.n_wheels))
@given(vx=speed, vy=speed, wz=speed)
def test_forward_of_inverse_is_identity(drive, vx, vy, wz):
    vy = vy if drive.holonomic else 0.0
    assert np.allclose(drive.forward(drive.inverse([vx, vy, wz])), [vx, vy, wz], atol=1e-12)


@pytest.mark.parametrize("drive", DRIVES, ids=lambda d: type(d).__name__ + str(d.n_wheels))
def test_inverse_of_forward_is_identity_on_consistent_rates(drive, rng):
    rates = drive.inverse([0.3, 0.0 if not drive.holonomic else -0.2, 0.7])
    assert np.allclose(drive.inverse(drive.forward(rates)), rates, atol=1e-12)


def test_differential_drive_textbook_cases():
    drive = DifferentialDrive(0.1, 0.25)
    assert drive.forward([2.0, 2.0]) == (0.2, 0.0, 0.0)  # straight: v = r w
    twist = drive.forward([-1.0, 1.0])  # spin in place, anticlockwise
    assert twist.vx == 0.0 and math.isclose(twist.wz, 0.1 / 0.25)
    assert np.allclose(drive.inverse([0.0, 0.0, 1.0]), [-2.5, 2.5])
    with pytest.raises(InvalidInputError, match="cannot move sideways"):
        drive.inverse([0.1, 0.05, 0.0])


def test_mecanum_strafe_and_spin():
    drive = MecanumDrive(0.05, 0.2, 0.15)
    assert np.allclose(
        drive.inverse([0.0, 0.1, 0.0]), np.array([-1, 1, 1, -1]) * 2.0
    )  # strafe left
    assert np.allclose(drive.inverse([0.0, 0.0, 1.0]), np.array([-1, 1, -1, 1]) * 0.35 / 0.05)
    assert drive.forward([1, 1, 1, 1]) == (0.05, 0.0, 0.0)


def test_omni_wheel_zero_drives_along_y():
    drive = OmniDrive(0.05, 0.2)
    rates = drive.inverse([0.0, 0.1, 0.0])
    assert math.isclose(rates[0], 2.0)  # wheel 0 on +x rolls tangentially, along +y
    with pytest.raises(InvalidInputError, match="at least 3 wheels"):
        OmniDrive(0.05, 0.2, n=2)


def test_drives_from_the_shipped_configs():
    robuter = drive_from_config(load_yaml(ROBOT, MobileManipulatorConfig).base)
    assert isinstance(robuter, DifferentialDrive) and robuter.half_track == 0.29
    amr = drive_from_config(
        load_yaml(ROOT / "configs" / "sea_delta_amr.yaml", SEADeltaAMRConfig).base
    )
    assert isinstance(amr, MecanumDrive) and amr.n_wheels == 4


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: DRIVES[1].forward([1, 2, 3]), r"wheel_rates: expected shape \(4,\)"),
        (lambda: DRIVES[0].inverse([math.nan, 0, 0]), "not finite"),
        (lambda: DifferentialDrive(0.0, 0.3), "wheel_radius"),
        (lambda: MecanumDrive(0.05, math.inf, 0.2), "half_length"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(InvalidInputError, match=match):
        call()
