"""The delta as a closed-loop Pinocchio model: three open legs, loop closures as constraints.

Joints: ``platform`` (3-D translation from the base, so the platform stays parallel to it),
and per leg i a revolute ``motor_i`` about the base circle's tangent at f u_i, then a
spherical ``elbow_i`` carrying the forearm (length re along its local x). Each loop is closed
by a 3-D point constraint (``RigidConstraintModel``, CONTACT_3D) between the forearm's end
and the platform point e u_i. The forearm's spin about its own axis is a free null motion.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .errors import KinematicsError
from .frames import check_vector

if TYPE_CHECKING:
    from .delta import DeltaKinematics


class DeltaClosedLoop:
    """Pinocchio model of a :class:`~kinematics.delta.DeltaKinematics`, with a Newton FK.

    Attributes:
        model: the ``pinocchio.Model`` (legs as open chains); ``constraints``: the three
            ``RigidConstraintModel`` loop closures; ``motor_q``: indices of the motor angles
            in q; ``platform_q``: indices of the platform position in q.
    """

    def __init__(self, delta: DeltaKinematics) -> None:
        """Build the model from the delta's geometry."""
        g = delta.geometry
        self.delta = delta
        model = pin.Model()
        model.name = "sea_delta"
        platform = model.addJoint(0, pin.JointModelTranslation(), pin.SE3.Identity(), "platform")
        model.addJointFrame(platform, 0)
        self._legs = []
        for i, u in enumerate(delta.u):
            tangent = np.array([-u[1], u[0], 0.0])
            leg_rotation = np.column_stack([u, tangent, [0.0, 0.0, 1.0]])  # x radial, y tangent
            motor = model.addJoint(
                0, pin.JointModelRY(), pin.SE3(leg_rotation, g.f * u), f"motor_{i + 1}"
            )
            model.addJointFrame(motor, 0)
            elbow = model.addJoint(
                motor,
                pin.JointModelSpherical(),
                pin.SE3(np.eye(3), np.array([g.rf, 0, 0])),
                f"elbow_{i + 1}",
            )
            model.addJointFrame(elbow, 0)
            self._legs.append((motor, elbow, g.e * u))
        model.lowerPositionLimit[:3] = -10.0
        model.upperPositionLimit[:3] = 10.0
        self.model = model
        self.data = model.createData()
        local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        rod_end = pin.SE3(np.eye(3), np.array([g.re, 0.0, 0.0]))
        self.constraints = [
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                elbow,
                rod_end,
                platform,
                pin.SE3(np.eye(3), point),
                local,
            )
            for _, elbow, point in self._legs
        ]
        self._constraint_data = [c.createData() for c in self.constraints]
        self.motor_q = np.array([model.joints[m].idx_q for m, _, _ in self._legs])
        self.motor_v = np.array([model.joints[m].idx_v for m, _, _ in self._legs])
        self.platform_q = np.arange(model.joints[platform].idx_q, model.joints[platform].idx_q + 3)
        self.passive_v = np.setdiff1d(np.arange(model.nv), self.motor_v)

    def closure_error(self, q: np.ndarray) -> np.ndarray:
        """(9,) forearm ends minus platform points in the base frame [m] (zero when closed)."""
        pin.forwardKinematics(self.model, self.data, q)
        return np.concatenate(
            [
                (self.data.oMi[c.joint1_id] * c.joint1_placement).translation
                - (self.data.oMi[c.joint2_id] * c.joint2_placement).translation
                for c in self.constraints
            ]
        )

    def constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        """d(closure_error)/dv (9, nv) from ``pinocchio.getConstraintsJacobian``."""
        pin.computeJointJacobians(self.model, self.data, q)
        for constraint, data in zip(self.constraints, self._constraint_data, strict=True):
            constraint.calc(self.model, self.data, data)  # else oMc1, oMc2 are stale
        return pin.getConstraintsJacobian(
            self.model, self.data, self.constraints, self._constraint_data
        )

    def seed(self, theta: np.ndarray) -> np.ndarray:
        """A configuration with the motors at ``theta``, passive joints near the physical branch.

        The platform below the three sphere centres, the forearms aimed at it.
        """
        g, delta = self.delta.geometry, self.delta
        centres = delta.sphere_centres(theta)
        middle = centres.mean(axis=0)
        spread = float(np.mean(np.sum((centres - middle) ** 2, axis=1)))
        platform = middle - np.array([0.0, 0.0, math.sqrt(max(g.re**2 - spread, 0.25 * g.re**2))])
        q = pin.neutral(self.model)
        q[self.platform_q] = platform
        q[self.motor_q] = theta
        pin.forwardKinematics(self.model, self.data, q)
        for motor, elbow, point in self._legs:
            joint = self.model.joints[elbow]
            elbow_pose = self.data.oMi[motor] * self.model.jointPlacements[elbow]
            direction = elbow_pose.rotation.T @ (platform + point - elbow_pose.translation)
            turn = pin.Quaternion.FromTwoVectors(np.array([1.0, 0.0, 0.0]), direction)
            q[joint.idx_q : joint.idx_q + 4] = turn.coeffs()
        return q

    def solve(
        self,
        theta: object,
        q0: np.ndarray | None = None,
        tol: float = 1e-13,
        max_iterations: int = 50,
    ) -> np.ndarray:
        """Close the loops with the motors held at ``theta`` (3,); returns q.

        Gauss-Newton on the passive joints, least-norm steps (the forearm spins are a null
        space), from :meth:`seed` or ``q0``.

        Raises:
            KinematicsError: if the loops do not close within ``max_iterations``.
        """
        theta = check_vector("theta", theta, 3)
        q = self.seed(theta) if q0 is None else np.array(q0, dtype=float)
        q[self.motor_q] = theta
        step = np.zeros(self.model.nv)
        for _ in range(max_iterations):
            error = self.closure_error(q)
            if error @ error < tol**2:
                return q
            jac = self.constraint_jacobian(q)[:, self.passive_v]
            step[self.passive_v] = -np.linalg.lstsq(jac, error, rcond=None)[0]
            q = pin.integrate(self.model, q, step)
        raise KinematicsError(
            f"closed-loop FK did not converge for theta = {theta.tolist()} rad "
            f"(residual {np.linalg.norm(self.closure_error(q)):.3g} m)"
        )

    def fk(self, theta: object, q0: np.ndarray | None = None) -> np.ndarray:
        """Platform position (3,) [m] by Newton on the closed-loop model."""
        return self.solve(theta, q0)[self.platform_q].copy()

    def jacobian(self, theta: object) -> np.ndarray:
        """dp/dtheta (3, 3) from the constraint Jacobian: J_a dtheta + J_p dq_p = 0."""
        q = self.solve(theta)
        jac = self.constraint_jacobian(q)
        passive = -np.linalg.lstsq(jac[:, self.passive_v], jac[:, self.motor_v], rcond=None)[0]
        rows = [int(np.flatnonzero(self.passive_v == v)[0]) for v in self.platform_q]
        return passive[rows]
