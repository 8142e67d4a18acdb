"""Frames: SE(2) base poses, SE(3) homogeneous helpers, Euler angles with a named sequence.

Poses are named ``aMb`` (pose of frame b in frame a), as in Pinocchio. Frames of the
mobile manipulator: ``world`` [R_A], ``base`` [R_B], ``arm_base`` [R_M], ``ee`` [R_E].

Euler sequences follow the convention of ``scipy.spatial.transform.Rotation``: three
letters from ``XYZ`` with no two neighbours equal; upper case is *intrinsic* (rotations
about the moving axes, R = R_a(A) R_b(B) R_c(C)), lower case is *extrinsic* (about the
fixed axes, R = R_c(C) R_b(B) R_a(A)). The RobuTER/ULM paper's poses are intrinsic ZXZ.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .errors import InvalidInputError

_EULER = re.compile(r"^(?:[XYZ]{3}|[xyz]{3})$")


def check_vector(name: str, value: object, size: int) -> np.ndarray:
    """``value`` as a finite float array of shape (size,), or InvalidInputError naming ``name``."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, f"expected {size} numbers, got {value!r}") from None
    if array.shape != (size,):
        raise InvalidInputError(name, f"expected shape ({size},), got {array.shape}")
    if not np.isfinite(array).all():
        bad = [i for i in range(size) if not math.isfinite(array[i])]
        raise InvalidInputError(name, f"entries {bad} are not finite: {array.tolist()}")
    return array


MAX_TRANSLATION = 1e6  # [m] of a transform: beyond, floats lose the millimetre (and mean a typo)


def check_homogeneous(name: str, value: object, tol: float = 1e-6) -> np.ndarray:
    """``value`` as a (4, 4) rigid transform (orthonormal rotation, last row 0 0 0 1)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(name, "expected a (4, 4) homogeneous matrix") from None
    if array.shape != (4, 4):
        raise InvalidInputError(name, f"expected shape (4, 4), got {array.shape}")
    if not np.isfinite(array).all():
        raise InvalidInputError(name, "has non-finite entries")
    if np.abs(array[:3, 3]).max() > MAX_TRANSLATION:
        far = float(np.abs(array[:3, 3]).max())
        raise InvalidInputError(name, f"a translation of {far:.3g} m (at most {MAX_TRANSLATION:g})")
    if np.abs(array[3] - (0.0, 0.0, 0.0, 1.0)).max() > tol:
        raise InvalidInputError(name, f"last row must be [0 0 0 1], got {array[3].tolist()}")
    rot = array[:3, :3]
    if np.abs(rot.T @ rot - np.eye(3)).max() > tol or np.linalg.det(rot) < 0:
        raise InvalidInputError(name, "rotation block is not a proper rotation matrix")
    return array


def homogeneous(
    rotation: np.ndarray | None = None, translation: ArrayLike = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """(4, 4) transform from a (3, 3) rotation and a (3,) translation [m]."""
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def inverse(aMb: np.ndarray) -> np.ndarray:
    """BMa from aMb, for rigid transforms: (R, p)^-1 = (R^T, -R^T p)."""
    out = np.eye(4)
    rot_t = aMb[:3, :3].T
    out[:3, :3] = rot_t
    out[:3, 3] = -rot_t @ aMb[:3, 3]
    return out


def inverse_batch(aMb: np.ndarray) -> np.ndarray:
    """BMa (N, 4, 4) of rigid transforms aMb (N, 4, 4)."""
    out = np.zeros_like(aMb)
    rot_t = np.transpose(aMb[:, :3, :3], (0, 2, 1))
    out[:, :3, :3] = rot_t
    out[:, :3, 3] = -(rot_t @ aMb[:, :3, 3:4])[:, :, 0]
    out[:, 3, 3] = 1.0
    return out


def to_se3(aMb: np.ndarray) -> pin.SE3:
    """A pinocchio.SE3 from a (4, 4) transform."""
    return pin.SE3(np.ascontiguousarray(aMb[:3, :3]), np.ascontiguousarray(aMb[:3, 3]))


def pose_error(aMb: np.ndarray, aMc: np.ndarray) -> tuple[float, float]:
    """Distance between two poses: (position error [m], rotation angle between them [rad])."""
    position = float(np.linalg.norm(aMb[:3, 3] - aMc[:3, 3]))
    cos = (np.trace(aMb[:3, :3].T @ aMc[:3, :3]) - 1.0) / 2.0
    return position, float(math.acos(min(1.0, max(-1.0, cos))))


def rot_z(angle: float) -> np.ndarray:
    """(3, 3) rotation about z by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(rpy: object) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) from (roll, pitch, yaw) [rad] (the URDF convention)."""
    return np.asarray(pin.rpy.rpyToMatrix(check_vector("rpy", rpy, 3)))


def matrix_to_rpy(rotation: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of a rotation matrix, inverse of :func:`rpy_to_matrix`."""
    return np.asarray(pin.rpy.matrixToRpy(np.asarray(rotation, dtype=float)))


def quaternion_to_matrix(quaternion: object) -> np.ndarray:
    """Rotation (3, 3) of a quaternion (x, y, z, w), normalised first."""
    q = check_vector("quaternion", quaternion, 4)
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise InvalidInputError("quaternion", "must not be zero")
    x, y, z, w = q / norm
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


def matrix_to_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w), w >= 0, of a rotation (3, 3)."""
    q = np.asarray(pin.Quaternion(np.asarray(rotation, dtype=float)).coeffs()).copy()
    return -q if q[3] < 0 else q


def _check_sequence(seq: str) -> str:
    if not isinstance(seq, str) or not _EULER.match(seq) or seq[0] == seq[1] or seq[1] == seq[2]:
        raise InvalidInputError(
            "seq",
            f"{seq!r} is not an Euler sequence: three axes from XYZ (intrinsic) or xyz "
            "(extrinsic), no two neighbours equal, e.g. 'ZXZ' or 'zyx'",
        )
    return seq


def euler_to_matrix(seq: str, angles: object, degrees: bool = False) -> np.ndarray:
    """(3, 3) rotation from Euler angles in the named sequence (see the module docstring)."""
    angles = check_vector("angles", angles, 3)
    from scipy.spatial.transform import Rotation  # 0.25 s to import: only when used

    return Rotation.from_euler(_check_sequence(seq), angles, degrees=degrees).as_matrix()


def matrix_to_euler(seq: str, rotation: np.ndarray, degrees: bool = False) -> np.ndarray:
    """Euler angles (3,) of a rotation in the named sequence.

    The middle angle lies in [0, pi] for symmetric sequences (ZXZ...) and in [-pi/2, pi/2]
    for asymmetric ones (ZYX...); at a gimbal lock the third angle is set to zero.
    """
    rotation = np.asarray(rotation, dtype=float)
    if rotation.shape != (3, 3):
        raise InvalidInputError("rotation", f"expected shape (3, 3), got {rotation.shape}")
    _check_sequence(seq)
    import warnings

    with warnings.catch_warnings():  # gimbal lock: scipy warns, we document the choice
        warnings.simplefilter("ignore", UserWarning)
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(rotation).as_euler(seq, degrees=degrees)


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True, slots=True)
class Pose2D:
    """A planar pose in SE(2): position (x, y) [m] and heading theta [rad] in [-pi, pi).

    ``a @ b`` composes (pose b expressed in a's frame becomes a pose in a's parent frame).
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    def __post_init__(self) -> None:
        try:
            x, y, theta = float(self.x), float(self.y), float(self.theta)
        except (TypeError, ValueError):
            raise InvalidInputError("pose", f"expected numbers, got {self!r}") from None
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            raise InvalidInputError("pose", f"entries must be finite, got ({x}, {y}, {theta})")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "theta", wrap_angle(theta))

    def __matmul__(self, other: Pose2D) -> Pose2D:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )

    def inverse(self) -> Pose2D:
        """The inverse pose: ``p @ p.inverse()`` is the identity."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, -self.theta)

    def transform_point(self, point: object) -> np.ndarray:
        """A point (2,) or points (N, 2) of this pose's frame, expressed in the parent frame."""
        pts = np.asarray(point, dtype=float)
        c, s = math.cos(self.theta), math.sin(self.theta)
        rot = np.array([[c, -s], [s, c]])
        return pts @ rot.T + (self.x, self.y)

    def matrix(self) -> np.ndarray:
        """(3, 3) homogeneous matrix in SE(2)."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([[c, -s, self.x], [s, c, self.y], [0.0, 0.0, 1.0]])

    def homogeneous(self, z: float = 0.0) -> np.ndarray:
        """(4, 4) SE(3) pose of this planar pose lifted to height ``z`` [m]."""
        return homogeneous(rot_z(self.theta), (self.x, self.y, z))

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> Pose2D:
        """From a (3, 3) SE(2) matrix, or the planar part of a (4, 4) SE(3) transform."""
        m = np.asarray(matrix, dtype=float)
        if m.shape == (3, 3):
            return cls(m[0, 2], m[1, 2], math.atan2(m[1, 0], m[0, 0]))
        if m.shape == (4, 4):
            return cls(m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0]))
        raise InvalidInputError("matrix", f"expected shape (3, 3) or (4, 4), got {m.shape}")

    def distance(self, other: Pose2D) -> float:
        """Euclidean distance between the positions [m]."""
        return math.hypot(other.x - self.x, other.y - self.y)

    def as_tuple(self) -> tuple[float, float, float]:
        """(x, y, theta)."""
        return (self.x, self.y, self.theta)
