import re
from pathlib import Path

import pytest

from kinematics import ConfigError, MobileManipulatorConfig, load_yaml
from tests.conftest import ROBOT

GOOD = ROBOT.read_text()


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return path


def line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_shipped_config_loads_as_printed():
    config = load_yaml(ROBOT, MobileManipulatorConfig)
    rows = config.arm.mdh.rows
    assert len(rows) == 7 and [r.k for r in rows] == list(range(1, 8))
    assert rows[2].theta == 0 and rows[2].a == 402 and rows[2].d == 113 and not rows[2].actuated
    assert [r.theta for r in rows if r.actuated] == ["q1", "q2", "q3", "q4", "q5", "q6"]
    assert (rows[1].d, rows[6].d) == (108.49, 220)
    assert config.mount.xyz == (3, 0, 52) and config.base.height == 0.12


@pytest.mark.parametrize(
    ("old", "new", "field", "words"),
    [
        (
            "{k: 4, alpha: 90,  d: 0,      theta: q3, a: 0,",
            "{k: 4, alpha: 90,  d: 0,      theta: q3,",
            "arm.mdh.rows[3].a",
            "missing",
        ),
        (
            "{k: 5, alpha: 90,  d: 389,",
            "{k: 5, alpha: ninety,  d: 389,",
            "arm.mdh.rows[4].alpha",
            "number",
        ),
        (
            "q_min: -50, q_max: 107",
            "q_min: 107, q_max: -50",
            "arm.mdh.rows[4]",
            "greater than q_max",
        ),
        (
            "length_unit: mm\n    angle_unit: deg",
            "length_unit: inch\n    angle_unit: deg",
            "arm.mdh.length_unit",
            "'m', 'cm' or 'mm'",
        ),
        ("  xyz: [3, 0, 52]", "  xyz: [3, 0]", "mount.xyz[2]", "missing"),
        (  # the base's drive type names the variant, as for any tagged section
            "  half_track: 0.29",
            "  half_track: -0.29",
            "base.differential.half_track",
            "greater than 0",
        ),
        ("  stroke: 80 ", "  stroke: 80\n  colour: red\n  #", "gripper.colour", "unknown field"),
        (
            "{k: 3, alpha: -90, d: 113,    theta: 0,  a: 402}",
            "{k: 3, alpha: -90, d: 113,    theta: 0,  a: 402, q_min: 0, q_max: 1}",
            "arm.mdh.rows[2]",
            "takes no joint limits",
        ),
    ],
)
def test_bad_file_names_file_line_field(tmp_path, old, new, field, words):
    assert old in GOOD
    text = GOOD.replace(old, new, 1)
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_yaml(path, MobileManipulatorConfig)
    err = info.value
    assert err.path == str(path) and err.field == field
    assert words in str(err)
    assert str(err).startswith(f"{path}:{err.line}: {field}: ")
    assert (
        err.line is not None
        and abs(err.line - line_of(text, new.splitlines()[0].strip()[:20])) <= 1
    )


def test_yaml_syntax_error_has_line(tmp_path):
    path = write(tmp_path, "name: x\narm: [1, 2\n")
    with pytest.raises(ConfigError, match=re.escape(str(path)) + r":\d+: invalid YAML"):
        load_yaml(path, MobileManipulatorConfig)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the file"):
        load_yaml(tmp_path / "nope.yaml", MobileManipulatorConfig)


def test_nan_rejected(tmp_path):
    path = write(tmp_path, GOOD.replace("height: 0.12", "height: .nan"))
    with pytest.raises(ConfigError, match=r"base\.differential\.height"):
        load_yaml(path, MobileManipulatorConfig)


AMR = ROBOT.parent / "sea_delta_amr.yaml"
AMR_TEXT = AMR.read_text()


def test_shipped_amr_config_loads():
    from kinematics import SEADeltaAMRConfig

    config = load_yaml(AMR, SEADeltaAMRConfig)
    assert config.delta.f == 100 and config.delta.length_unit == "mm"
    assert config.base.type == "mecanum" and config.sea.encoder_counts_yoke == 16384
    assert config.hri.max_speed == 0.25 and config.hri.force_limit == 140


def test_omni_variant_loads(tmp_path):
    from kinematics import OmniDrive, SEADeltaAMRConfig, drive_from_config

    block = AMR_TEXT[
        AMR_TEXT.index("base:\n  type: mecanum") : AMR_TEXT.index("# Pose of the delta")
    ]
    omni = (
        "base: {type: omni, length_unit: m, wheel_radius: 0.05, base_radius: 0.22, n_wheels: 3}\n\n"
    )
    path = write(tmp_path, AMR_TEXT.replace(block, omni))
    drive = drive_from_config(load_yaml(path, SEADeltaAMRConfig).base)
    assert isinstance(drive, OmniDrive) and drive.n == 3


@pytest.mark.parametrize(
    ("old", "new", "field", "words"),
    [
        ("  theta_min: -40", "  theta_min: 90", "delta", "greater than theta_max"),
        ("  type: mecanum", "  type: tracked", "base", "does not match any of the expected tags"),
        ("  stiffness: 56.0 ", "  stiffness: stiff ", "sea.stiffness", "valid number"),
        ("  rf: 120 ", "  rf: 120 \n  rg: 3 ", "delta.rg", "unknown field"),
        ("  half_width: 0.20 ", "  #", "base.mecanum.half_width", "missing"),
        ("  max_speed: 0.25", "  max_speed: -0.25", "hri.max_speed", "greater than 0"),
    ],
)
def test_bad_amr_file_names_the_field(tmp_path, old, new, field, words):
    from kinematics import SEADeltaAMRConfig

    assert old in AMR_TEXT, old
    path = write(tmp_path, AMR_TEXT.replace(old, new, 1))
    with pytest.raises(ConfigError) as info:
        load_yaml(path, SEADeltaAMRConfig)
    assert info.value.field == field and words in str(info.value) and info.value.line is not None
