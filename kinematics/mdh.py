"""Serial arms described by a Modified Denavit-Hartenberg table, built as a Pinocchio model.

Modified DH (Khalil-Kleinfinger, as in Hentout et al. eq. 2): frame k in frame k-1 is

    k-1Tk = RotX(alpha_k) TransX(a_k) RotZ(theta_k) TransZ(d_k)

          = | cos t        -sin t         0       a      |
            | cos al sin t  cos al cos t  -sin al  -d sin al |
            | sin al sin t  sin al cos t   cos al   d cos al |
            | 0             0              0        1      |

RotZ and TransZ commute, so an actuated row is the joint placement RotX(alpha) TransX(a)
TransZ(d) followed by a revolute-z joint; a fixed row (constant theta) is folded into the
placement of the next joint and kept as a frame of its own.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from .config import ANGLE_SCALE, LENGTH_SCALE, MDHTable, MobileManipulatorConfig, load_yaml
from .errors import InvalidInputError, JointLimitError
from .frames import check_homogeneous, matrix_to_rpy, to_se3

_F64 = np.dtype(np.float64)
Reference = Literal["local_world_aligned", "local", "world"]
_REFERENCE = {
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    "local": pin.ReferenceFrame.LOCAL,
    "world": pin.ReferenceFrame.WORLD,
}


def mdh_transform(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """k-1Tk (4, 4) of one MDH row (eq. 2 of Hentout et al.), in plain numpy."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [ca * st, ca * ct, -sa, -d * sa],
            [sa * st, sa * ct, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True, slots=True)
class MDHParameters:
    """One MDH row in SI units: alpha, theta [rad]; a, d [m]; limits [rad] for joints."""

    alpha: float
    a: float
    d: float
    theta: float = 0.0  # constant angle of a fixed row; offset of an actuated one
    joint: str | None = None  # joint name; None for a fixed row
    lower: float = -math.pi
    upper: float = math.pi

    def placement(self) -> pin.SE3:
        """RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
        return to_se3(mdh_transform(self.alpha, self.a, self.theta, self.d))


def mdh_rows_from_table(table: MDHTable) -> list[MDHParameters]:
    """Convert a validated MDH table (file units) to SI rows."""
    ls, ang = LENGTH_SCALE[table.length_unit], ANGLE_SCALE[table.angle_unit]
    rows = []
    for row in table.rows:
        alpha, a, d = row.alpha * ang, row.a * ls, row.d * ls
        if isinstance(row.theta, str):
            assert row.q_min is not None and row.q_max is not None  # checked by the schema
            rows.append(
                MDHParameters(
                    alpha, a, d, joint=row.theta, lower=row.q_min * ang, upper=row.q_max * ang
                )
            )
        else:
            rows.append(MDHParameters(alpha, a, d, theta=row.theta * ang))
    return rows


@dataclass(frozen=True, slots=True)
class IKResult:
    """Outcome of an inverse kinematics solve.

    ``success`` is True only if the final pose of ``q`` is within both tolerances of the
    target; the errors are measured on the returned ``q``, never estimated.
    """

    q: np.ndarray  # (n,) [rad], always within the joint limits
    success: bool
    position_error: float  # [m]
    orientation_error: float  # [rad]
    iterations: int  # over all restarts
    restarts: int = 0


class MDHArm:
    """A serial arm of revolute joints from an MDH table, on a ``pinocchio.Model``.

    Frames of the model: ``arm_base`` (R_M, the universe), ``link<i>`` for each joint, one
    ``row<k>`` frame per fixed row, and ``ee`` (R_E). All angles [rad], lengths [m].
    """

    EE = "ee"

    def __init__(
        self,
        rows: Sequence[MDHParameters],
        max_velocity: Sequence[float] | None = None,
        tool: np.ndarray | None = None,
        seed_count: int = 32,
    ) -> None:
        """Build the model.

        Args:
            rows: MDH rows in order, SI units; at least one actuated.
            max_velocity: joint speed limits [rad/s], one per actuated row.
            tool: (4, 4) pose of the end effector in the last row's frame (default identity).
            seed_count: restart seeds kept for IK (deterministic).
        """
        self.rows = tuple(rows)
        self.model = pin.Model()
        self.model.name = "mdh_arm"
        parent_joint, parent_frame = 0, 0
        self.model.addFrame(pin.Frame("arm_base", 0, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        pending = pin.SE3.Identity()  # fixed rows waiting to be folded into the next joint
        lower: list[float] = []
        upper: list[float] = []
        names: list[str] = []
        for k, row in enumerate(self.rows, start=1):
            if row.joint is None:
                pending = pending * row.placement()
                parent_frame = self.model.addFrame(
                    pin.Frame(
                        f"row{k}", parent_joint, parent_frame, pending, pin.FrameType.FIXED_JOINT
                    )
                )
                continue
            placement = pending * row.placement()
            pending = pin.SE3.Identity()
            parent_joint = self.model.addJoint(
                parent_joint, pin.JointModelRZ(), placement, row.joint
            )
            joint_frame = self.model.addJointFrame(parent_joint, parent_frame)
            parent_frame = self.model.addBodyFrame(
                f"link{len(names) + 1}", parent_joint, pin.SE3.Identity(), joint_frame
            )
            if not (
                math.isfinite(row.lower) and math.isfinite(row.upper) and row.lower <= row.upper
            ):
                raise InvalidInputError(
                    f"rows[{k - 1}]", f"joint {row.joint}: limits [{row.lower}, {row.upper}]"
                )
            lower.append(row.lower)
            upper.append(row.upper)
            names.append(row.joint)
        if not names:
            raise InvalidInputError("rows", "an arm needs at least one actuated row")
        if row.joint is None:
            raise InvalidInputError(
                "rows", "the last row must be actuated; give a tool pose instead"
            )
        self.tool = np.eye(4) if tool is None else check_homogeneous("tool", tool)
        self._ee = self.model.addFrame(
            pin.Frame(
                self.EE, parent_joint, parent_frame, to_se3(self.tool), pin.FrameType.OP_FRAME
            )
        )
        self.joint_names: tuple[str, ...] = tuple(names)
        self.nq = self.model.nq
        self._shape = (self.nq,)
        self.model.lowerPositionLimit = np.array(lower)
        self.model.upperPositionLimit = np.array(upper)
        if max_velocity is not None:
            velocity = np.asarray(max_velocity, dtype=float)
            if velocity.shape != (self.nq,) or not (velocity > 0).all():
                raise InvalidInputError("max_velocity", f"expected {self.nq} positive values")
            self.model.velocityLimit = velocity
        self.data = self.model.createData()
        self.lower: np.ndarray = np.array(lower)  # (n,) [rad]
        self.upper: np.ndarray = np.array(upper)  # (n,) [rad]
        self.max_velocity: np.ndarray = np.array(self.model.velocityLimit)  # (n,) [rad/s]
        rng = np.random.default_rng(20090502)  # fixed: IK restarts are deterministic
        span = self.upper - self.lower
        inner = rng.uniform(0.05, 0.95, size=(seed_count, self.nq))
        self._seeds = np.vstack([0.5 * (self.lower + self.upper), self.lower + inner * span])

    @property
    def seeds(self) -> np.ndarray:
        """(S, n) [rad] the fixed restart seeds of :meth:`ik`, mid-range first."""
        return self._seeds

    @classmethod
    def from_config(cls, path: str | Path) -> MDHArm:
        """The arm of a mobile-manipulator config file (e.g. ``configs/robuter_ulm.yaml``)."""
        config = load_yaml(path, MobileManipulatorConfig)
        return cls.from_schema(config)

    @classmethod
    def from_schema(cls, config: MobileManipulatorConfig) -> MDHArm:
        """The arm of a validated config."""
        velocity = config.arm.max_velocity
        return cls(
            mdh_rows_from_table(config.arm.mdh),
            None
            if velocity is None
            else [v * ANGLE_SCALE[velocity.angle_unit] for v in velocity.values],
        )

    # -- checks ------------------------------------------------------------------------------

    def _q(self, q: object, name: str = "q") -> np.ndarray:
        """``q`` as a finite (n,) float64 array, or InvalidInputError saying what is wrong."""
        if isinstance(q, np.ndarray) and q.dtype is _F64 and q.shape == self._shape:
            if math.isfinite(q.dot(q)):
                return q
        try:
            array = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(name, f"expected {self.nq} joint angles, got {q!r}") from None
        if array.shape != self._shape:
            raise InvalidInputError(name, f"expected shape ({self.nq},), got {array.shape}")
        bad = [self.joint_names[i] for i in range(self.nq) if not math.isfinite(array[i])]
        if bad:
            raise InvalidInputError(name, f"joints {bad} are not finite: {array.tolist()}")
        return array

    def within_limits(self, q: object, tol: float = 0.0) -> bool:
        """True if every joint of ``q`` lies in [lower - tol, upper + tol]."""
        q = self._q(q)
        return bool(((q >= self.lower - tol) & (q <= self.upper + tol)).all())

    def check_limits(self, q: object) -> np.ndarray:
        """``q`` if within limits, else JointLimitError naming the first joint outside."""
        q = self._q(q)
        for i in np.flatnonzero((q < self.lower) | (q > self.upper)):
            raise JointLimitError(self.joint_names[i], q[i], self.lower[i], self.upper[i])
        return q

    # -- kinematics --------------------------------------------------------------------------

    def fk(self, q: object) -> np.ndarray:
        """ArmMee (4, 4): pose of the end effector in the arm frame R_M for joints ``q`` [rad]."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return pin.updateFramePlacement(self.model, self.data, self._ee).homogeneous

    def link_poses(self, q: object) -> list[np.ndarray]:
        """ArmMlink_k (4, 4) of every joint's frame R_k, k = 1..n (for 3D views)."""
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return [self.data.oMi[i].homogeneous.copy() for i in range(1, self.model.njoints)]

    def frame_pose(self, q: object, frame: str) -> np.ndarray:
        """ArmMframe (4, 4) of any named frame of the model."""
        from .errors import UnknownFrameError

        if not self.model.existFrame(frame):
            raise UnknownFrameError(frame, [f.name for f in self.model.frames])
        pin.forwardKinematics(self.model, self.data, self._q(q))
        return pin.updateFramePlacement(
            self.model, self.data, self.model.getFrameId(frame)
        ).homogeneous

    def fk_batch(self, Q: object) -> np.ndarray:  # noqa: N803 (Q: a batch of q)
        """ArmMee for each row of ``Q`` (N, n): (N, 4, 4)."""
        Q = np.asarray(Q, dtype=float)  # noqa: N806
        if Q.ndim != 2 or Q.shape[1] != self.nq:
            raise InvalidInputError("Q", f"expected shape (N, {self.nq}), got {Q.shape}")
        if not np.isfinite(Q).all():
            rows = np.flatnonzero(~np.isfinite(Q).all(axis=1))
            raise InvalidInputError("Q", f"rows {rows[:10].tolist()} have non-finite entries")
        out = np.empty((len(Q), 4, 4))
        model, data, ee = self.model, self.data, self._ee
        for i, q in enumerate(Q):
            pin.forwardKinematics(model, data, q)
            out[i] = pin.updateFramePlacement(model, data, ee).homogeneous
        return out

    def jacobian(self, q: object, reference: Reference = "local_world_aligned") -> np.ndarray:
        """Geometric Jacobian (6, n) of the end effector, rows (v, omega).

        ``local_world_aligned`` (default): linear velocity of the end-effector origin and
        angular velocity, both in the axes of R_M, so ``J[:3] = d p_ee / dq``.
        ``local``: the same twist in the end-effector axes R_E. ``world``: the spatial twist
        in R_M (linear part at the origin of R_M).
        """
        if reference not in _REFERENCE:
            raise InvalidInputError("reference", f"{reference!r}; use one of {list(_REFERENCE)}")
        return pin.computeFrameJacobian(
            self.model, self.data, self._q(q), self._ee, _REFERENCE[reference]
        )

    def limit_margin(self, q: object) -> float:
        """Smallest distance of any joint to its nearer limit, as a fraction of its range."""
        q = self._q(q)
        return float((np.minimum(q - self.lower, self.upper - q) / (self.upper - self.lower)).min())

    def pose_errors(self, q: np.ndarray, armMtarget: pin.SE3) -> tuple[float, float]:  # noqa: N803
        """(position [m], orientation [rad]) distance between fk(q) and the target."""
        pin.forwardKinematics(self.model, self.data, q)
        current = pin.updateFramePlacement(self.model, self.data, self._ee)
        position = float(np.linalg.norm(current.translation - armMtarget.translation))
        angle = float(np.linalg.norm(pin.log3(current.rotation.T @ armMtarget.rotation)))
        return position, angle

    def ik(
        self,
        armMee_target: object,  # noqa: N803
        q0: object | None = None,
        *,
        position_tolerance: float = 1e-5,
        orientation_tolerance: float = 1e-4,
        max_iterations: int = 60,
        restarts: int = 20,
    ) -> IKResult:
        """Joint angles that place the end effector at ``armMee_target`` (4, 4) in R_M.

        Levenberg-Marquardt damped least squares on the SE(3) log error in the end-effector
        frame, e = log6(armMee(q)^-1 armMee_target), with the damping of Sugihara (2011),
        lambda = e^T e / 2 + 1e-9, so steps are Gauss-Newton near the solution and short far
        from it:

            dq = (J^T J + lambda I)^-1 J^T e,   q <- clip(q + dq, lower, upper)

        It starts at ``q0`` (or mid-range), and on failure restarts from a fixed sequence
        of seeds, so the same call always gives the same answer.

        Returns:
            The first solution within both tolerances, else the best attempt with
            ``success=False``.
        """
        target = to_se3(check_homogeneous("armMee_target", armMee_target))
        if not (position_tolerance > 0 and orientation_tolerance > 0):
            raise InvalidInputError("tolerance", "position and orientation tolerances must be > 0")
        seeds: list[np.ndarray] = (
            [] if q0 is None else [np.clip(self._q(q0, "q0"), self.lower, self.upper)]
        )
        seeds.extend(self._seeds[: restarts + 1 - len(seeds)])
        total, best = 0, None
        for attempt, seed in enumerate(seeds):
            q, iterations = self._solve(
                target, seed, max_iterations, position_tolerance, orientation_tolerance
            )
            # let the process's other threads run: numpy's solve drops and retakes the GIL
            # too briefly for a waiting thread to get it, so a search on a worker thread
            # would starve the agent's loop and heartbeat (measured: gaps up to 0.26 s)
            time.sleep(0)
            total += iterations
            position, orientation = self.pose_errors(q, target)
            ok = position <= position_tolerance and orientation <= orientation_tolerance
            score = position + orientation
            if best is None or score < best[0]:
                best = (score, q, position, orientation)
            if ok:
                return IKResult(q, True, position, orientation, total, attempt)
        assert best is not None
        _, q, position, orientation = best
        return IKResult(q, False, position, orientation, total, len(seeds) - 1)

    def ik_seeds(
        self,
        armMee_target: object,  # noqa: N803
        seeds: object,
        *,
        position_tolerance: float = 1e-5,
        orientation_tolerance: float = 1e-4,
        max_iterations: int = 60,
    ) -> list[IKResult]:
        """One descent of :meth:`ik` from each row of ``seeds`` (S, n), all in one sweep.

        The descents run side by side, their linear solves stacked into one call per
        iteration, which costs a fraction of S calls of ``ik(target, seed, restarts=0)``;
        each descent stops as that one would (converged, stalled or out of iterations).

        Returns:
            One result per seed, in order; ``success`` where both tolerances hold.
        """
        target = to_se3(check_homogeneous("armMee_target", armMee_target))
        if not (position_tolerance > 0 and orientation_tolerance > 0):
            raise InvalidInputError("tolerance", "position and orientation tolerances must be > 0")
        starts = np.asarray(seeds, dtype=float).reshape(-1, self.nq)
        if not np.isfinite(starts).all():
            raise InvalidInputError("seeds", "seeds must be finite")
        Q, iterations = self._solve_many(  # noqa: N806
            target,
            np.clip(starts, self.lower, self.upper),
            max_iterations,
            position_tolerance,
            orientation_tolerance,
        )
        out: list[IKResult] = []
        for q, count in zip(Q, iterations, strict=True):
            position, orientation = self.pose_errors(q, target)
            ok = position <= position_tolerance and orientation <= orientation_tolerance
            out.append(IKResult(q, ok, position, orientation, int(count)))
        return out

    def _solve_many(
        self,
        target: pin.SE3,
        Q: np.ndarray,
        max_iterations: int,
        tol_p: float,
        tol_o: float,  # noqa: N803
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_solve` from every row of ``Q`` (S, n) at once; returns (Q, iterations (S,))."""
        model, data, ee = self.model, self.data, self._ee
        lower, upper, eye = self.lower, self.upper, np.eye(self.nq)
        local = pin.ReferenceFrame.LOCAL
        Q = Q.copy()  # noqa: N806
        count = len(Q)
        tol_p2, tol_o2 = (0.25 * tol_p) ** 2, (0.25 * tol_o) ** 2
        previous = np.full(count, math.inf)
        iterations = np.full(count, max_iterations)
        active = np.arange(count)
        errors, jacobians = np.empty((count, 6)), np.empty((count, 6, self.nq))
        for iteration in range(1, max_iterations + 1):
            if not len(active):
                break
            for k in active:
                pin.computeJointJacobians(model, data, Q[k])
                placed = pin.updateFramePlacement(model, data, ee)
                errors[k] = pin.log6(placed.actInv(target)).vector
                jacobians[k] = pin.getFrameJacobian(model, data, ee, local)
            error = errors[active]  # (A, 6)
            ep, eo = (error[:, :3] ** 2).sum(axis=1), (error[:, 3:] ** 2).sum(axis=1)
            energy = 0.5 * (ep + eo)
            converged = (ep < tol_p2) & (eo < tol_o2)
            stalled = ~converged & (energy > 0.999 * previous[active]) & (iteration > 20)
            iterations[active[converged]] = iteration - 1
            iterations[active[stalled]] = iteration
            going = ~(converged | stalled)
            active, error, energy = active[going], error[going], energy[going]
            if not len(active):
                break
            previous[active] = energy
            q, jac = Q[active], jacobians[active]  # (A, n), (A, 6, n)
            damping = (energy + 1e-9)[:, None, None] * eye
            jt = jac.transpose(0, 2, 1)
            step = np.linalg.solve(jt @ jac + damping, (jt @ error[:, :, None]))[:, :, 0]
            blocked = ((q <= lower) & (step < 0)) | ((q >= upper) & (step > 0))
            rows = blocked.any(axis=1)
            if rows.any():  # joints pinned at a limit: solve again without them
                pinned = jac[rows] * ~blocked[rows][:, None, :]
                pt = pinned.transpose(0, 2, 1)
                step[rows] = np.linalg.solve(
                    pt @ pinned + damping[rows], pt @ error[rows][:, :, None]
                )[:, :, 0]
            Q[active] = np.clip(q + step, lower, upper)
        time.sleep(0)  # let the process's other threads run (see :meth:`ik`)
        return Q, iterations

    def _solve(
        self, target: pin.SE3, q: np.ndarray, max_iterations: int, tol_p: float, tol_o: float
    ) -> tuple[np.ndarray, int]:
        """One damped least-squares descent from ``q``; returns (q, iterations)."""
        model, data, ee = self.model, self.data, self._ee
        lower, upper, eye = self.lower, self.upper, np.eye(self.nq)
        local = pin.ReferenceFrame.LOCAL
        q = q.copy()
        # Stop a little inside the tolerances so the independent check agrees.
        tol_p2, tol_o2 = (0.25 * tol_p) ** 2, (0.25 * tol_o) ** 2
        previous = math.inf
        for iteration in range(1, max_iterations + 1):
            # computeFrameJacobian would leave data.oMi stale: compute joints, then the frame
            pin.computeJointJacobians(model, data, q)
            error = pin.log6(pin.updateFramePlacement(model, data, ee).actInv(target)).vector
            ep, eo = error[:3] @ error[:3], error[3:] @ error[3:]
            if ep < tol_p2 and eo < tol_o2:
                return q, iteration - 1
            energy = 0.5 * (ep + eo)
            if energy > 0.999 * previous and iteration > 20:
                return q, iteration  # stalled (limits or out of reach): let a restart try
            previous = energy
            jac = pin.getFrameJacobian(model, data, ee, local)  # (6, n)
            damping = (energy + 1e-9) * eye
            step = np.linalg.solve(jac.T @ jac + damping, jac.T @ error)
            blocked = ((q <= lower) & (step < 0)) | ((q >= upper) & (step > 0))
            if blocked.any():  # joints pinned at a limit: solve again without them
                jac = jac * ~blocked
                step = np.linalg.solve(jac.T @ jac + damping, jac.T @ error)
            q = np.clip(q + step, lower, upper)
        return q, max_iterations

    # -- export ------------------------------------------------------------------------------

    def to_urdf(
        self, name: str = "mdh_arm", collisions: Mapping[str, Sequence[str]] | None = None
    ) -> str:
        """A URDF of this arm, each joint's origin its row's MDH placement.

        One revolute joint per actuated row, one fixed joint per fixed row and for the end
        effector. ``pinocchio.buildModelFromXML`` loads it back with the same FK and limits.
        ``collisions``: ``<collision>`` elements (XML text) per link name (``arm_base``,
        ``link1``, ..., ``ee``).
        """
        extra = collisions or {}

        def link(link_name: str) -> list[str]:
            if not extra.get(link_name):
                return [f'  <link name="{link_name}"/>']
            return [f'  <link name="{link_name}">', *extra[link_name], "  </link>"]

        def joint(
            kind: str, joint_name: str, parent: str, child: str, placement: pin.SE3
        ) -> list[str]:
            xyz = " ".join(f"{v:.17g}" for v in placement.translation)
            rpy = " ".join(f"{v:.17g}" for v in matrix_to_rpy(placement.rotation))
            return [
                *link(child),
                f'  <joint name="{joint_name}" type="{kind}">',
                f'    <parent link="{parent}"/>',
                f'    <child link="{child}"/>',
                f'    <origin xyz="{xyz}" rpy="{rpy}"/>',
            ]

        lines = [
            '<?xml version="1.0"?>',
            f"<robot name={quoteattr(name)}>",
            *link("arm_base"),
        ]
        parent, i = "arm_base", 0
        for k, row in enumerate(self.rows, start=1):
            if row.joint is None:
                lines += [
                    *joint("fixed", f"row{k}_fixed", parent, f"row{k}", row.placement()),
                    "  </joint>",
                ]
                parent = f"row{k}"
                continue
            lines += joint("revolute", row.joint, parent, f"link{i + 1}", row.placement())
            lines += [
                '    <axis xyz="0 0 1"/>',
                f'    <limit lower="{self.lower[i]:.17g}" upper="{self.upper[i]:.17g}" '
                f'effort="100" velocity="{self.max_velocity[i]:.17g}"/>',
                "  </joint>",
            ]
            parent, i = f"link{i + 1}", i + 1
        lines += [
            *joint("fixed", "ee_fixed", parent, self.EE, to_se3(self.tool)),
            "  </joint>",
            "</robot>",
        ]
        return "\n".join(lines) + "\n"
