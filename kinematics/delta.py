"""The revolute-input delta manipulator with series-elastic joints (Sutthi et al., seeds/000_...).

Convention (see docs/derivations.md): f and e are *radii*, from the centre of the base to a
motor axis and from the centre of the platform to a forearm joint; leg i lies along the unit
vector u_i = (cos phi_i, sin phi_i, 0), phi = (-90, 30, 150) deg, so leg 1 lies on -y as in
eq. (2). The upper arm (length rf) turns about the tangent of the base circle; theta_i = 0 is
horizontal and outward, positive turns it down. The elbow of leg i is

    E_i = (f + rf cos theta_i) u_i - rf sin theta_i z

and each forearm (length re) joins E_i to the platform joint p + e u_i, so p lies on the
sphere of radius re about J'_i = E_i - e u_i (eqs. 2-5). Lengths [m], angles [rad].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .config import ANGLE_SCALE, LENGTH_SCALE, DeltaConfig, SEADeltaAMRConfig, load_yaml
from .errors import InvalidInputError, UnreachableError
from .frames import check_vector

if TYPE_CHECKING:
    from .delta_model import DeltaClosedLoop

LIMIT_TOL = 1e-12  # [rad] rounding allowance when checking IK results against the limits
LEG_ANGLES = (-math.pi / 2, math.pi / 6, 5 * math.pi / 6)  # phi_i [rad]


def _batch(name: str, value: object) -> np.ndarray:
    """``value`` as a finite (N, 3) float array."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, "expected an (N, 3) array of numbers") from None
    if array.ndim != 2 or array.shape[1] != 3:
        raise InvalidInputError(name, f"expected shape (N, 3), got {array.shape}")
    if not np.isfinite(array).all():
        rows = np.flatnonzero(~np.isfinite(array).all(axis=1))
        raise InvalidInputError(name, f"rows {rows[:10].tolist()} have non-finite entries")
    return array


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class DeltaGeometry:
    """Delta dimensions [m] and leg angles [rad]."""

    f: float  # base radius: centre to motor axis
    e: float  # platform radius: centre to forearm joint
    rf: float  # upper arm
    re: float  # forearm
    leg_angles: tuple[float, float, float] = LEG_ANGLES

    def __post_init__(self) -> None:
        for name in ("f", "e", "rf", "re"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidInputError(name, f"must be a finite length > 0, got {value}")
        if self.re <= self.rf * 0.5:
            raise InvalidInputError(
                "re", f"forearm {self.re} m too short for upper arm {self.rf} m"
            )


def _sphere_centre(
    g: DeltaGeometry, u: Sequence[float], theta: float
) -> tuple[float, float, float]:
    """J'_i = (f - e + rf cos theta) u_i - rf sin theta z for one leg (eqs. 2-4)."""
    radial = g.f - g.e + g.rf * math.cos(theta)
    return (radial * u[0], radial * u[1], -g.rf * math.sin(theta))


class DeltaKinematics:
    """Analytic kinematics of a 3-RUU delta: FK by three-sphere intersection, closed-form IK.

    Attributes:
        geometry: the dimensions; lower, upper: (3,) joint limits [rad];
        stiffness: SEA spring stiffness per joint [N m/rad].
    """

    def __init__(
        self,
        geometry: DeltaGeometry,
        lower: Sequence[float] = (-math.pi / 2, -math.pi / 2, -math.pi / 2),
        upper: Sequence[float] = (math.pi / 2, math.pi / 2, math.pi / 2),
        stiffness: float = 10.0,
    ) -> None:
        """Set up the legs.

        Args:
            geometry: lengths [m] and leg angles [rad].
            lower: joint lower limits (3,) [rad], checked by :meth:`ik`, :meth:`within_limits`.
            upper: joint upper limits (3,) [rad].
            stiffness: SEA spring stiffness [N m/rad], used by :meth:`sea_force`.
        """
        self.geometry = geometry
        self.lower = check_vector("lower", lower, 3)
        self.upper = check_vector("upper", upper, 3)
        if (self.lower > self.upper).any():
            raise InvalidInputError("limits", f"lower {self.lower} > upper {self.upper}")
        if not (math.isfinite(stiffness) and stiffness > 0):
            raise InvalidInputError("stiffness", f"must be > 0 [N m/rad], got {stiffness}")
        self.stiffness = float(stiffness)
        phi = np.asarray(geometry.leg_angles, dtype=float)
        self.u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)  # (3 legs, 3)
        self._u = [tuple(row) for row in self.u.tolist()]
        self._closed_loop: object | None = None

    @classmethod
    def from_lengths(
        cls, f: float, e: float, rf: float, re: float, **kwargs: object
    ) -> DeltaKinematics:
        """From the four lengths [m] (radii f, e), default legs and limits."""
        return cls(DeltaGeometry(f, e, rf, re), **kwargs)  # type: ignore[arg-type]

    @classmethod
    def from_config(cls, path: str | Path) -> DeltaKinematics:
        """From a config file such as ``configs/sea_delta_amr.yaml``."""
        config = load_yaml(path, SEADeltaAMRConfig)
        return cls.from_schema(config.delta, config.sea.stiffness)

    @classmethod
    def from_schema(cls, delta: DeltaConfig, stiffness: float) -> DeltaKinematics:
        """From a validated delta section."""
        ls, ang = LENGTH_SCALE[delta.length_unit], ANGLE_SCALE[delta.angle_unit]
        geometry = DeltaGeometry(
            delta.f * ls,
            delta.e * ls,
            delta.rf * ls,
            delta.re * ls,
            tuple(a * ang for a in delta.leg_angles),  # type: ignore[arg-type]
        )
        return cls(geometry, [delta.theta_min * ang] * 3, [delta.theta_max * ang] * 3, stiffness)

    # -- geometry of the legs ----------------------------------------------------------------

    def elbows(self, theta: np.ndarray) -> np.ndarray:
        """Elbow positions E_i (..., 3, 3) for joint angles theta (..., 3)."""
        g = self.geometry
        radial = (g.f + g.rf * np.cos(theta))[..., None] * self.u
        radial[..., 2] = -g.rf * np.sin(theta)
        return radial

    def sphere_centres(self, theta: np.ndarray) -> np.ndarray:
        """J'_i = E_i - e u_i (..., 3, 3): p lies at distance re from each (eqs. 2-4)."""
        return self.elbows(theta) - self.geometry.e * self.u

    # -- forward kinematics ------------------------------------------------------------------

    def fk_batch(self, Theta: object) -> np.ndarray:  # noqa: N803
        """Platform positions (N, 3) [m] for joint angles (N, 3) [rad], vectorised.

        The lower of the two points where the three spheres of radius re about J'_i meet
        (eqs. 5-6): the circumcentre of the centres plus the height along the normal.

        Raises:
            UnreachableError: where the spheres do not meet (the legs cannot close).
        """
        theta = _batch("theta", Theta)
        c = self.sphere_centres(theta)  # (N, 3, 3)
        a, b = c[:, 0] - c[:, 2], c[:, 1] - c[:, 2]
        axb = np.cross(a, b)
        n2 = np.einsum("ij,ij->i", axb, axb)
        aa, bb = np.einsum("ij,ij->i", a, a), np.einsum("ij,ij->i", b, b)
        # circumcentre of the triangle of centres, and its circumradius R
        offset = np.cross(aa[:, None] * b - bb[:, None] * a, axb) / (2.0 * n2[:, None])
        h2 = self.geometry.re**2 - np.einsum("ij,ij->i", offset, offset)
        if (bad := np.flatnonzero((h2 < 0) | (n2 < 1e-24))).size:
            i = int(bad[0])
            raise UnreachableError(
                f"theta = {theta[i].tolist()} rad: the forearms (re = {self.geometry.re} m) "
                f"cannot reach a common point ({bad.size} of {len(theta)} configurations)"
            )
        normal = axb / np.sqrt(n2)[:, None]
        normal *= np.where(normal[:, 2:3] > 0, -1.0, 1.0)  # point down: the lower solution
        return c[:, 2] + offset + np.sqrt(h2)[:, None] * normal

    def fk(self, theta: object) -> np.ndarray:
        """Platform position p (3,) [m] for joint angles theta (3,) [rad].

        The same construction as :meth:`fk_batch` in scalar arithmetic, for control loops.
        """
        return np.array(self.fk_floats(check_vector("theta", theta, 3).tolist()))

    def fk_floats(self, theta: Sequence[float]) -> tuple[float, float, float]:
        """:meth:`fk` on plain floats, unchecked: for loops that step at 500 Hz."""
        t1, t2, t3 = theta
        g, (u1, u2, u3) = self.geometry, self._u
        c1, c2, c3 = (_sphere_centre(g, u, angle) for u, angle in ((u1, t1), (u2, t2), (u3, t3)))
        a = (c1[0] - c3[0], c1[1] - c3[1], c1[2] - c3[2])
        b = (c2[0] - c3[0], c2[1] - c3[1], c2[2] - c3[2])
        axb = _cross(a, b)
        n2 = _dot(axb, axb)
        aa, bb = _dot(a, a), _dot(b, b)
        w = (aa * b[0] - bb * a[0], aa * b[1] - bb * a[1], aa * b[2] - bb * a[2])
        offset = [v / (2.0 * n2) if n2 > 0 else math.nan for v in _cross(w, axb)]
        h2 = g.re**2 - _dot(offset, offset)
        if not (h2 >= 0 and n2 >= 1e-24):
            raise UnreachableError(
                f"theta = {[t1, t2, t3]} rad: the forearms (re = {g.re} m) cannot reach a "
                "common point"
            )
        scale = math.sqrt(h2 / n2) * (-1.0 if axb[2] > 0 else 1.0)  # down: the lower solution
        return (
            c3[0] + offset[0] + scale * axb[0],
            c3[1] + offset[1] + scale * axb[1],
            c3[2] + offset[2] + scale * axb[2],
        )

    # -- inverse kinematics ------------------------------------------------------------------

    def ik_batch(self, P: object, check_limits: bool = True) -> np.ndarray:  # noqa: N803
        """Joint angles (N, 3) for platform positions (N, 3), elbows out.

        In leg i's plane (radial r, tangential t, vertical z of p + e u_i - f u_i) the forearm
        closes when r cos theta - z sin theta = K, K = (r^2 + t^2 + z^2 + rf^2 - re^2) / (2 rf);
        with rho = hypot(r, z), beta = atan2(z, r): theta = -acos(K / rho) - beta (elbow out;
        +acos is the elbow-in branch).

        Raises:
            UnreachableError: naming the first failing leg, where |K| > rho (out of reach)
                or, with ``check_limits``, where theta leaves the joint limits.
        """
        p = _batch("p", P)
        g = self.geometry
        rel = p[:, None, :] + (g.e - g.f) * self.u  # (N, 3 legs, 3): from motor axis to joint
        r = np.einsum("nij,ij->ni", rel, self.u)
        t = rel[..., 0] * -self.u[:, 1] + rel[..., 1] * self.u[:, 0]
        z = rel[..., 2]
        k = (r**2 + t**2 + z**2 + g.rf**2 - g.re**2) / (2.0 * g.rf)
        rho = np.hypot(r, z)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = k / rho
        theta = -np.arccos(np.clip(ratio, -1.0, 1.0)) - np.arctan2(z, r)  # elbows out
        theta = (theta + math.pi) % (2 * math.pi) - math.pi
        out = ~(np.abs(ratio) <= 1.0)
        if out.any():
            n, leg = map(int, np.argwhere(out)[0])
            raise UnreachableError(
                f"p = {p[n].tolist()} m is out of the workspace: leg {leg + 1} cannot reach it "
                f"({int(out.any(axis=1).sum())} of {len(p)} points)"
            )
        if check_limits:
            outside = (theta < self.lower - LIMIT_TOL) | (theta > self.upper + LIMIT_TOL)
            if outside.any():
                n, leg = map(int, np.argwhere(outside)[0])
                raise UnreachableError(
                    f"p = {p[n].tolist()} m needs leg {leg + 1} at {theta[n, leg]:.6g} rad, "
                    f"outside its limits [{self.lower[leg]:.6g}, {self.upper[leg]:.6g}] rad"
                )
        return theta

    def ik(self, p: object, check_limits: bool = True) -> np.ndarray:
        """Joint angles theta (3,) [rad] placing the platform at p (3,) [m].

        The closed form of :meth:`ik_batch` in scalar arithmetic, for control loops.
        """
        x, y, z = check_vector("p", p, 3).tolist()
        g = self.geometry
        out = np.empty(3)
        for leg, (ux, uy, _) in enumerate(self._u):
            rx, ry = x + (g.e - g.f) * ux, y + (g.e - g.f) * uy
            r, t = rx * ux + ry * uy, -rx * uy + ry * ux
            k = (r * r + t * t + z * z + g.rf**2 - g.re**2) / (2.0 * g.rf)
            rho = math.hypot(r, z)
            if not abs(k) <= rho:
                raise UnreachableError(
                    f"p = {[x, y, z]} m is out of the workspace: leg {leg + 1} cannot reach it"
                )
            angle = -math.acos(k / rho) - math.atan2(z, r)
            out[leg] = (angle + math.pi) % (2 * math.pi) - math.pi
            if (
                check_limits
                and not self.lower[leg] - LIMIT_TOL <= out[leg] <= self.upper[leg] + LIMIT_TOL
            ):
                raise UnreachableError(
                    f"p = {[x, y, z]} m needs leg {leg + 1} at {out[leg]:.6g} rad, outside its "
                    f"limits [{self.lower[leg]:.6g}, {self.upper[leg]:.6g}] rad"
                )
        return out

    def within_limits(self, theta: object) -> bool:
        """True if every joint angle lies in [lower, upper]."""
        theta = check_vector("theta", theta, 3)
        return bool(((theta >= self.lower) & (theta <= self.upper)).all())

    # -- differential kinematics and the SEA ---------------------------------------------------

    def jacobian(self, theta: object) -> np.ndarray:
        """J (3, 3) with dp = J dtheta at joint angles theta (3,).

        Differentiating |p + e u_i - E_i|^2 = re^2: D_i . dp = D_i . dE_i/dtheta_i dtheta_i,
        D_i the forearm vector, so J = A^-1 B with A rows D_i, B = diag(D_i . dE_i/dtheta_i).
        """
        theta = check_vector("theta", theta, 3)
        return np.array(self.jacobian_floats(theta.tolist()))

    def jacobian_floats(self, theta: Sequence[float]) -> list[list[float]]:
        """:meth:`jacobian` on plain floats (rows), unchecked: for loops that step at 500 Hz."""
        px, py, pz = self.fk_floats(theta)
        g = self.geometry
        rows, b = [], []
        for (ux, uy, _), angle in zip(self._u, theta, strict=True):
            reach, sin, cos = g.f + g.rf * math.cos(angle), math.sin(angle), math.cos(angle)
            d = (px + (g.e - reach) * ux, py + (g.e - reach) * uy, pz + g.rf * sin)  # D_i
            rows.append(d)
            b.append(-g.rf * sin * (d[0] * ux + d[1] * uy) - g.rf * cos * d[2])  # D_i . dE_i
        d0, d1, d2 = rows
        det = _dot(d0, _cross(d1, d2))
        if abs(det) < 1e-12 * g.re**3:
            raise UnreachableError(f"theta = {list(theta)} rad is singular: forearms coplanar")
        # A^-1 has the columns d1 x d2, d2 x d0, d0 x d1 over det (A's rows d0, d1, d2)
        columns = (_cross(d1, d2), _cross(d2, d0), _cross(d0, d1))
        return [[columns[i][k] * b[i] / det for i in range(3)] for k in range(3)]

    def displacement(self, theta_yoke: object, theta_proximal: object) -> np.ndarray:
        """The paper's position change fk(proximal) - fk(yoke) (3,) [m]."""
        return self.fk(theta_proximal) - self.fk(theta_yoke)

    def sea_force(self, theta_yoke: object, theta_proximal: object) -> np.ndarray:
        """End-effector force F (3,) [N] of the spring torques tau = k (yoke - proximal).

        F = J^-T tau at the proximal configuration (virtual work: tau . dtheta = F . dp):
        the force the springs exert on the platform, pulling it back toward fk(yoke). A
        person holding the platform still pushes with -F.
        """
        yoke = check_vector("theta_yoke", theta_yoke, 3)
        proximal = check_vector("theta_proximal", theta_proximal, 3)
        tau = self.stiffness * (yoke - proximal)
        return np.linalg.solve(self.jacobian(proximal).T, tau)

    def handle_stiffness(self, theta: object) -> np.ndarray:
        """Cartesian stiffness K (3, 3) [N/m] of the handle at joint angles theta (3,).

        K = J^-T k J^-1 (the springs seen at the platform, a small push dF moves it K^-1 dF).
        At a pose on the delta's axis its x-y block is isotropic (three-fold symmetry).
        """
        inverse = np.linalg.inv(self.jacobian(theta))
        return self.stiffness * inverse.T @ inverse

    def spring_energy(self, theta_yoke: object, theta_proximal: object) -> float:
        """U = k/2 |theta_yoke - theta_proximal|^2 [J]."""
        d = check_vector("theta_yoke", theta_yoke, 3) - check_vector(
            "theta_proximal", theta_proximal, 3
        )
        return 0.5 * self.stiffness * float(d @ d)

    @property
    def closed_loop(self) -> DeltaClosedLoop:
        """The same delta as a closed-loop Pinocchio model (built on first use)."""
        if self._closed_loop is None:
            from .delta_model import DeltaClosedLoop

            self._closed_loop = DeltaClosedLoop(self)
        return self._closed_loop  # type: ignore[return-value]

    @property
    def model(self) -> object:
        """The ``pinocchio.Model`` of :attr:`closed_loop` (legs as open chains + constraints)."""
        return self.closed_loop.model


def printed_eq1_ik(geometry: DeltaGeometry, p: np.ndarray) -> np.ndarray:
    """Eq. (1) exactly as printed, for the record (it is wrong; see docs/derivations.md).

    Read literally, with (x_i, y_i, z_i) the platform position turned into leg i's frame
    (motor axis on +x, z up, as in eqs. 2-4): theta_i = acos((-(re^2 - z_i^2) + rf^2 +
    (x_i + e - f)^2 + y_i^2) / (2 rf sqrt((x_i + e - f)^2 + y_i^2))) - atan(y_i / (x_i + e - f)).
    """
    out = np.empty(3)
    for i, phi in enumerate(geometry.leg_angles):
        c, s = math.cos(phi), math.sin(phi)
        x, y, z = c * p[0] + s * p[1], -s * p[0] + c * p[1], p[2]
        xr = x + geometry.e - geometry.f
        num = -(geometry.re**2 - z**2) + geometry.rf**2 + xr**2 + y**2
        out[i] = math.acos(
            max(-1.0, min(1.0, num / (2 * geometry.rf * math.hypot(xr, y))))
        ) - math.atan(y / xr)
    return out
