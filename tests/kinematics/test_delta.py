import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinematics import DeltaKinematics, InvalidInputError, UnreachableError
from kinematics.delta import printed_eq1_ik
from tests.conftest import ROOT

CONFIG = ROOT / "configs" / "sea_delta_amr.yaml"
DELTA = DeltaKinematics.from_config(CONFIG)
angle = st.floats(float(DELTA.lower[0]), float(DELTA.upper[0]), allow_nan=False)
thetas = st.tuples(angle, angle, angle).map(np.array)


def reachable(theta: np.ndarray) -> bool:
    try:
        DELTA.fk(theta)
    except UnreachableError:
        return False
    return True


def test_config_geometry_in_si():
    g = DELTA.geometry
    assert (g.f, g.e, g.rf, g.re) == pytest.approx((0.100, 0.035, 0.120, 0.300))
    assert np.allclose(np.degrees(g.leg_angles), [-90, 30, 150])
    assert DELTA.stiffness == 56.0
    assert np.allclose(DELTA.u[0], [0, -1, 0])  # leg 1 on -y, eq. (2)


def test_neutral_pose_is_symmetric():
    p = DELTA.fk(np.radians([30, 30, 30]))
    assert abs(p[0]) < 1e-15 and abs(p[1]) < 1e-15 and -0.35 < p[2] < -0.25


@settings(max_examples=400)
@given(thetas)
def test_ik_of_fk_is_identity(theta):
    if not reachable(theta):
        return
    assert np.abs(DELTA.ik(DELTA.fk(theta)) - theta).max() <= 1e-9


@settings(max_examples=400)
@given(st.floats(-0.15, 0.15), st.floats(-0.15, 0.15), st.floats(-0.42, -0.15))
def test_fk_of_ik_is_identity(x, y, z):
    p = np.array([x, y, z])
    try:
        theta = DELTA.ik(p)
    except UnreachableError:
        return
    assert np.abs(DELTA.fk(theta) - p).max() <= 1e-9


def test_batch_matches_single_and_forearms_have_length_re(rng):
    theta = rng.uniform(DELTA.lower, DELTA.upper, size=(500, 3))
    p = DELTA.fk_batch(theta)
    assert np.abs(np.array([DELTA.fk(t) for t in theta]) - p).max() <= 1e-12
    forearms = np.linalg.norm(
        p[:, None, :] + DELTA.geometry.e * DELTA.u - DELTA.elbows(theta), axis=2
    )
    assert np.abs(forearms - DELTA.geometry.re).max() <= 1e-9
    assert np.abs(DELTA.ik_batch(p) - theta).max() <= 1e-9
    assert np.abs(np.array([DELTA.ik(q) for q in p]) - DELTA.ik_batch(p)).max() <= 1e-12
    assert (p[:, 2] < 0).all()  # the lower, physical solution


def test_closed_loop_pinocchio_fk_agrees(rng):
    loop = DELTA.closed_loop
    assert loop.model.nq == 3 + 3 * 5 and len(loop.constraints) == 3
    for theta in rng.uniform(DELTA.lower, DELTA.upper, size=(500, 3)):
        assert np.abs(loop.fk(theta) - DELTA.fk(theta)).max() <= 1e-9


def test_outside_the_workspace_raises_with_the_leg():
    with pytest.raises(UnreachableError, match=r"leg \d cannot reach it"):
        DELTA.ik([0.0, 0.0, -0.9])
    with pytest.raises(UnreachableError, match="leg 1"):
        DELTA.ik([0.0, 0.3, -0.2])  # far out along +y: leg 1 (on -y) cannot follow
    with pytest.raises(UnreachableError, match="outside its limits"):
        DELTA.ik(DELTA.fk(np.radians([88, 30, 30])))  # leg 1 beyond its 85 deg limit
    with pytest.raises(UnreachableError, match="cannot reach a common point"):
        DeltaKinematics.from_lengths(0.1, 0.035, 0.12, 0.1).fk([-1.2, 1.2, 1.2])
    with pytest.raises(UnreachableError):
        DELTA.ik_batch([[0, 0, -0.3], [0, 0, -0.9]])


def finite_difference_jacobian(theta: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.column_stack(
        [(DELTA.fk(theta + h * e) - DELTA.fk(theta - h * e)) / (2 * h) for e in np.eye(3)]
    )


def test_jacobian_matches_finite_differences_and_pinocchio(rng):
    for theta in rng.uniform(DELTA.lower + 0.1, DELTA.upper - 0.1, size=(100, 3)):
        if not reachable(theta):
            continue
        jac = DELTA.jacobian(theta)
        fd = finite_difference_jacobian(theta)
        assert np.abs(jac - fd).max() <= 1e-6 * np.abs(jac).max()
    for theta in rng.uniform(DELTA.lower + 0.1, DELTA.upper - 0.1, size=(20, 3)):
        assert np.abs(DELTA.closed_loop.jacobian(theta) - DELTA.jacobian(theta)).max() <= 1e-9


def test_sea_force_virtual_work_and_energy_gradient(rng):
    for _ in range(50):
        yoke = rng.uniform(0.2, 0.8, 3)
        proximal = yoke + rng.normal(0, 0.05, 3)
        force = DELTA.sea_force(yoke, proximal)
        tau = DELTA.stiffness * (yoke - proximal)
        dtheta = rng.normal(size=3) * 1e-3
        assert math.isclose(
            tau @ dtheta, force @ (DELTA.jacobian(proximal) @ dtheta), rel_tol=1e-9, abs_tol=1e-15
        )
        # F = -dU/dp, U(p) = k/2 |yoke - ik(p)|^2, by central differences on p
        p, h = DELTA.fk(proximal), 1e-6
        grad = [
            (
                DELTA.spring_energy(yoke, DELTA.ik(p + h * e))
                - DELTA.spring_energy(yoke, DELTA.ik(p - h * e))
            )
            / (2 * h)
            for e in np.eye(3)
        ]
        assert np.allclose(force, -np.array(grad), rtol=1e-5, atol=1e-6)
    theta = np.radians([30, 30, 30])
    assert np.array_equal(DELTA.sea_force(theta, theta), np.zeros(3))
    assert np.array_equal(DELTA.displacement(theta, theta), np.zeros(3))


def test_handle_stiffness_is_the_springs_force_gradient_and_isotropic_sideways_at_rest(rng):
    for _ in range(20):
        yoke = rng.uniform(0.3, 0.7, 3)
        stiffness = DELTA.handle_stiffness(yoke)
        p, h = DELTA.fk(yoke), 1e-6  # F(p) = sea_force(yoke, ik(p)): K = -dF/dp at p = fk(yoke)
        gradient = np.column_stack(
            [
                (
                    DELTA.sea_force(yoke, DELTA.ik(p + h * e))
                    - DELTA.sea_force(yoke, DELTA.ik(p - h * e))
                )
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        assert np.allclose(stiffness, -gradient, rtol=1e-5, atol=1e-3)
    rest = DELTA.handle_stiffness(np.radians([30, 30, 30]))
    assert math.isclose(rest[0, 0], rest[1, 1], rel_tol=1e-12) and abs(rest[0, 1]) < 1e-9


def test_pressing_down_gives_an_upward_spring_force():
    yoke = np.radians([30, 30, 30])
    proximal = yoke + np.radians(2)  # all three arms pushed down by the hand
    assert DELTA.displacement(yoke, proximal)[2] < 0
    force = DELTA.sea_force(yoke, proximal)
    assert force[2] > 0 and abs(force[0]) < 1e-9 and abs(force[1]) < 1e-9


def test_printed_equation_1_does_not_invert_fk(rng):
    """Eq. (1) read literally: the neutral pose comes out at 0 deg instead of 30 deg, and
    random configurations come back degrees off."""
    theta = np.radians([30, 30, 30])
    assert np.abs(printed_eq1_ik(DELTA.geometry, DELTA.fk(theta)) - theta).max() > math.radians(20)
    errors = [
        np.abs(printed_eq1_ik(DELTA.geometry, DELTA.fk(t)) - t).max()
        for t in rng.uniform(DELTA.lower, DELTA.upper, size=(100, 3))
    ]
    assert min(errors) > math.radians(1)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: DELTA.fk([0, 0]), r"theta: expected shape \(3,\)"),
        (lambda: DELTA.fk([0, math.nan, 0]), "not finite"),
        (lambda: DELTA.ik([0, 0, math.inf]), "not finite"),
        (lambda: DELTA.fk_batch(np.zeros((4, 2))), r"\(N, 3\)"),
        (lambda: DELTA.ik_batch([[0, 0, math.nan]]), "non-finite"),
        (lambda: DELTA.sea_force([0, 0, 0], "abc"), "theta_proximal"),
        (lambda: DeltaKinematics.from_lengths(0.1, -0.03, 0.1, 0.25), "e: must be a finite length"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(InvalidInputError, match=match):
        call()
