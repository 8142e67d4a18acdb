import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinematics import InvalidInputError, Pose2D, euler_to_matrix, matrix_to_euler
from kinematics.frames import (
    check_homogeneous,
    homogeneous,
    inverse,
    matrix_to_rpy,
    pose_error,
    rpy_to_matrix,
    wrap_angle,
)

coord = st.floats(-50, 50, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
poses = st.builds(Pose2D, coord, coord, st.floats(-20, 20, allow_nan=False))
SEQUENCES = [a + b + c for a, b, c in itertools.product("XYZ", repeat=3) if a != b and b != c]
SEQUENCES += [s.lower() for s in SEQUENCES]


def close(a: Pose2D, b: Pose2D, tol: float = 1e-9) -> bool:
    return (
        abs(a.x - b.x) < tol and abs(a.y - b.y) < tol and abs(wrap_angle(a.theta - b.theta)) < tol
    )


@given(poses)
def test_se2_inverse(p):
    assert close(p @ p.inverse(), Pose2D())
    assert close(p.inverse() @ p, Pose2D())


@given(poses, poses, poses)
def test_se2_associative_and_matches_matrices(a, b, c):
    assert close((a @ b) @ c, a @ (b @ c), 1e-8)
    assert np.allclose((a @ b).matrix(), a.matrix() @ b.matrix(), atol=1e-9)
    assert close(Pose2D.from_matrix(a.homogeneous(0.3)), a)


@given(poses, st.tuples(coord, coord))
def test_se2_transform_point(p, point):
    back = p.inverse().transform_point(p.transform_point(point))
    assert np.allclose(back, point, atol=1e-8)


@settings(max_examples=300, deadline=None)  # the first example imports scipy
@given(st.sampled_from(SEQUENCES), angle, st.floats(0.05, math.pi / 2 - 0.05), angle)
def test_euler_round_trip(seq, a, b, c):
    # middle angle kept away from the gimbal lock of both kinds of sequence
    b = b + math.pi / 2 if seq[0].upper() == seq[2].upper() and b > 1.0 else b
    rotation = euler_to_matrix(seq, [a, b, c])
    assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    again = euler_to_matrix(seq, matrix_to_euler(seq, rotation))
    assert np.allclose(again, rotation, atol=1e-9)


def test_euler_convention_intrinsic_and_extrinsic():
    rz, rx = euler_to_matrix("ZXZ", [0.3, 0, 0]), euler_to_matrix("ZXZ", [0, 0.4, 0])
    assert np.allclose(euler_to_matrix("ZXZ", [0.3, 0.4, 0]), rz @ rx)  # intrinsic: moving axes
    assert np.allclose(euler_to_matrix("zxz", [0.3, 0.4, 0]), rx @ rz)  # extrinsic: fixed axes
    assert np.allclose(
        euler_to_matrix("ZYX", [1, 2, 3], degrees=True),
        euler_to_matrix("xyz", [3, 2, 1], degrees=True),
    )


@given(angle, st.floats(-1.5, 1.5), angle)
def test_rpy_round_trip(r, p, y):
    rotation = rpy_to_matrix([r, p, y])
    assert np.allclose(rpy_to_matrix(matrix_to_rpy(rotation)), rotation, atol=1e-9)


@given(angle, angle, angle, coord, coord, coord)
def test_se3_inverse(a, b, c, x, y, z):
    aMb = homogeneous(euler_to_matrix("ZYX", [a, b, c]), (x, y, z))
    assert np.allclose(aMb @ inverse(aMb), np.eye(4), atol=1e-9)
    assert pose_error(aMb, aMb) == (0.0, 0.0) or max(pose_error(aMb, aMb)) < 1e-7


@pytest.mark.parametrize("seq", ["ZZX", "XYW", "ZX", "zXz", 3])
def test_bad_sequence(seq):
    with pytest.raises(InvalidInputError, match="not an Euler sequence"):
        euler_to_matrix(seq, [0, 0, 0])


def test_bad_inputs():
    with pytest.raises(InvalidInputError, match="pose"):
        Pose2D(math.nan, 0, 0)
    with pytest.raises(InvalidInputError, match=r"angles: expected shape \(3,\)"):
        euler_to_matrix("ZXZ", [1, 2])
    with pytest.raises(InvalidInputError, match="not a proper rotation"):
        check_homogeneous("T", np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="last row"):
        check_homogeneous("T", np.ones((4, 4)))


def test_quaternions_round_trip_and_match_scipy():
    from scipy.spatial.transform import Rotation

    from kinematics.frames import matrix_to_quaternion, quaternion_to_matrix

    for seed in range(20):
        rotation = Rotation.random(random_state=seed)
        q = matrix_to_quaternion(rotation.as_matrix())
        assert q[3] >= 0
        assert np.allclose(quaternion_to_matrix(q), rotation.as_matrix(), atol=1e-12)
        assert np.allclose(quaternion_to_matrix(2.0 * q), rotation.as_matrix(), atol=1e-12)
    with pytest.raises(InvalidInputError, match="quaternion"):
        quaternion_to_matrix([0, 0, 0, 0])
