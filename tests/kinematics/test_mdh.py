import math

import numpy as np
import pinocchio as pin
import pytest

from kinematics import IKResult, InvalidInputError, JointLimitError, MDHArm, euler_to_matrix
from kinematics.frames import homogeneous, pose_error

# Table 1 of Hentout et al. in SI, typed in again here, independent of the config loader:
# (alpha [deg], d [m], theta (None: joint), a [m])
TABLE = [
    (0, 0.290, None, 0),
    (90, 0.10849, None, 0),
    (-90, 0.113, 0.0, 0.402),
    (90, 0, None, 0),
    (90, 0.389, None, 0),
    (-90, 0, None, 0),
    (90, 0.220, None, 0),
]


def numpy_fk(q: np.ndarray) -> np.ndarray:
    """Plain product of the MDH matrices of eq. (2)."""
    out, i = np.eye(4), 0
    for alpha_deg, d, theta, a in TABLE:
        if theta is None:
            theta, i = q[i], i + 1
        al = math.radians(alpha_deg)
        ca, sa, ct, st = math.cos(al), math.sin(al), math.cos(theta), math.sin(theta)
        out = out @ np.array(
            [
                [ct, -st, 0, a],
                [ca * st, ca * ct, -sa, -d * sa],
                [sa * st, sa * ct, ca, d * ca],
                [0, 0, 0, 1],
            ]
        )
    return out


def random_q(arm: MDHArm, rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(arm.lower, arm.upper, size=(n, arm.nq))


def test_model_structure(arm):
    assert arm.nq == 6 and arm.joint_names == ("q1", "q2", "q3", "q4", "q5", "q6")
    assert np.allclose(np.degrees(arm.lower), [-95, -24, -2, -50, -73, -91])
    assert np.allclose(np.degrees(arm.upper), [96, 88, 160, 107, 40, 91])
    assert np.array_equal(arm.model.lowerPositionLimit, arm.lower)
    names = [f.name for f in arm.model.frames]
    assert {"arm_base", "row3", "ee", "link1", "link6"} <= set(names)
    assert all(
        isinstance(j, pin.JointModelRZ) or j.shortname() == "JointModelRZ"
        for j in arm.model.joints[1:]
    )


def test_fk_matches_numpy_product(arm, rng):
    Q = random_q(arm, rng, 1000)
    worst = max(np.abs(arm.fk(q) - numpy_fk(q)).max() for q in Q)
    assert worst <= 1e-12
    assert np.allclose(arm.fk_batch(Q), np.array([numpy_fk(q) for q in Q]), atol=1e-12)


def test_fk_at_zero_is_the_table(arm):
    # all joints zero: upper arm along x (a3), then d3 up and forearm + tool down
    assert np.allclose(arm.fk(np.zeros(6))[:3, 3], [0.402, -0.10849, 0.290 + 0.113 - 0.389 - 0.220])


def test_jacobian_matches_finite_differences(arm, rng):
    h = 1e-6
    for q in random_q(arm, rng, 50):
        jac = arm.jacobian(q)
        base = arm.fk(q).copy()
        fd = np.zeros((6, 6))
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            plus, minus = arm.fk(q + dq).copy(), arm.fk(q - dq).copy()
            fd[:3, i] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
            dR = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ base[:3, :3].T  # skew(omega), R_M axes
            fd[3:, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
        assert np.abs(jac - fd).max() <= 1e-6


def test_jacobian_reference_frames(arm, rng):
    q = random_q(arm, rng, 1)[0]
    rotation = arm.fk(q)[:3, :3].copy()
    lwa, local = arm.jacobian(q), arm.jacobian(q, "local")
    assert np.allclose(lwa[:3], rotation @ local[:3]) and np.allclose(lwa[3:], rotation @ local[3:])
    with pytest.raises(InvalidInputError, match="reference"):
        arm.jacobian(q, "body")  # type: ignore[arg-type]


def assert_honest(arm: MDHArm, target: np.ndarray, result: IKResult) -> None:
    assert arm.within_limits(result.q)
    position, orientation = pose_error(numpy_fk(result.q), target)
    if result.success:
        assert position <= 1e-5 and orientation <= 1e-4
    assert math.isclose(position, result.position_error, abs_tol=1e-9)
    assert math.isclose(orientation, result.orientation_error, abs_tol=1e-6)


def test_ik_cold_start_on_reachable_targets(arm, rng):
    targets = arm.fk_batch(random_q(arm, rng, 1000))
    results = [arm.ik(target) for target in targets]
    for target, result in zip(targets, results, strict=True):
        assert_honest(arm, target, result)
    assert sum(r.success for r in results) >= 990


def test_ik_beyond_reach_never_succeeds(arm, rng):
    for _ in range(200):
        direction = rng.normal(size=3)
        position = direction / np.linalg.norm(direction) * rng.uniform(1.45, 3.0)  # reach ~1.32 m
        target = homogeneous(euler_to_matrix("ZYX", rng.uniform(-math.pi, math.pi, 3)), position)
        result = arm.ik(target)
        assert not result.success
        assert_honest(arm, target, result)


def test_ik_is_deterministic_and_uses_warm_start(arm, rng):
    target = arm.fk(random_q(arm, rng, 1)[0]).copy()
    a, b = arm.ik(target), arm.ik(target)
    assert np.array_equal(a.q, b.q) and a.iterations == b.iterations
    warm = arm.ik(target, q0=a.q)
    assert warm.success and warm.iterations <= 1


def test_paper_initial_arm_pose(arm):
    """V.B: (51.63, -10.85, 66.5 cm; -90, -90, -90 deg), Euler sequence ZXZ (intrinsic)."""
    target = homogeneous(
        euler_to_matrix("ZXZ", [-90, -90, -90], degrees=True), [0.5163, -0.1085, 0.665]
    )
    result = arm.ik(target)
    assert result.success and arm.within_limits(result.q)
    assert_honest(arm, target, result)
    # the arm stands with the upper arm up and the forearm forward
    assert np.allclose(np.degrees(result.q), [0, 86.93, -1.72, 0, 4.79, 0], atol=0.1)


def test_paper_grasp_configuration_orientation_is_zxz(arm):
    """V.B step 5: Q = (-53, 9, 30, 30, 14, -10) deg gives the target's z = 25.30 mm and, read
    as intrinsic ZXZ, the target's orientation (-152, -128, -76) deg to within 1 deg."""
    armMee = arm.fk(np.radians([-53, 9, 30, 30, 14, -10]))
    assert math.isclose(armMee[2, 3], 0.02530, abs_tol=1e-5)
    target = euler_to_matrix("ZXZ", [-152, -128, -76], degrees=True)
    assert pose_error(homogeneous(armMee[:3, :3]), homogeneous(target))[1] < math.radians(1)


def test_urdf_round_trip(arm, rng):
    model = pin.buildModelFromXML(arm.to_urdf())
    data = model.createData()
    ee = model.getFrameId("ee")
    assert np.allclose(model.lowerPositionLimit, arm.lower) and np.allclose(
        model.upperPositionLimit, arm.upper
    )
    assert np.allclose(model.velocityLimit, arm.max_velocity)
    assert model.existFrame("row3")
    for q in random_q(arm, rng, 200):
        pin.framesForwardKinematics(model, data, q)
        assert np.abs(data.oMf[ee].homogeneous - arm.fk(q)).max() <= 1e-9


@pytest.mark.parametrize(
    ("q", "match"),
    [
        ([0, 0, 0], r"shape \(6,\)"),
        ([0, 0, math.nan, 0, 0, 0], r"\['q3'\] are not finite"),
        ([0, 0, 0, math.inf, 0, 0], "q4"),
        ("abc", "6 joint angles"),
        (np.zeros((6, 1)), "shape"),
    ],
)
def test_fk_bad_input(arm, q, match):
    with pytest.raises(InvalidInputError, match=match):
        arm.fk(q)


def test_ik_bad_input(arm):
    with pytest.raises(InvalidInputError, match="armMee_target"):
        arm.ik(np.full((4, 4), math.nan))
    with pytest.raises(InvalidInputError, match="armMee_target"):
        arm.ik(np.eye(3))
    with pytest.raises(InvalidInputError, match="q0"):
        arm.ik(np.eye(4), q0=[math.nan] * 6)
    with pytest.raises(InvalidInputError, match="Q"):
        arm.fk_batch(np.zeros((3, 5)))


def test_limits(arm):
    q = (arm.lower + arm.upper) / 2
    assert arm.within_limits(q)
    q[4] = arm.upper[4] + 0.01
    assert not arm.within_limits(q)
    with pytest.raises(JointLimitError, match=r"joint q5 = .* outside its limits"):
        arm.check_limits(q)
