"""Sampled reachable workspace of an arm: height range and radial reach per height band."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .frames import inverse_batch
from .mdh import MDHArm

ROTATION_WEIGHT = 0.2  # [m] per unit of rotation-matrix entry in the pose distance


def _features(poses: np.ndarray) -> np.ndarray:
    """(N, 9) pose features of (N, 4, 4) poses: position, weighted x and z axes."""
    return np.hstack(
        [poses[:, :3, 3], ROTATION_WEIGHT * poses[:, :3, 0], ROTATION_WEIGHT * poses[:, :3, 2]]
    )


@dataclass(frozen=True)
class ArmWorkspace:
    """Reach of the end effector in the arm frame R_M, from FK of sampled joint vectors.

    Attributes:
        points: (N, 3) sampled end-effector positions [m].
        z_edges: (B + 1,) edges of the height bands [m].
        radial_min, radial_max: (B,) horizontal distance from the z axis of R_M reached in
            each band [m]; NaN where no sample fell.
    """

    points: np.ndarray
    z_edges: np.ndarray
    radial_min: np.ndarray
    radial_max: np.ndarray
    q: np.ndarray  # (N, n) the sampled joint vectors [rad]
    poses: np.ndarray  # (N, 4, 4) their armMee
    inverse_poses: np.ndarray  # (N, 4, 4) eeMarm
    tree: Any  # scipy cKDTree over pose features (position [m], ROTATION_WEIGHT * rotation entries)

    @classmethod
    def sample(
        cls, arm: MDHArm, samples: int = 40000, band: float = 0.05, seed: int = 0
    ) -> ArmWorkspace:
        """Sample ``samples`` joint vectors uniformly within the limits (deterministic)."""
        rng = np.random.default_rng(seed)
        q = rng.uniform(arm.lower, arm.upper, size=(samples, arm.nq))
        poses = arm.fk_batch(q)
        points = poses[:, :3, 3]
        z0, z1 = points[:, 2].min(), points[:, 2].max()
        edges = np.arange(z0, z1 + band, band)
        index = np.clip(np.digitize(points[:, 2], edges) - 1, 0, len(edges) - 2)
        radial = np.hypot(points[:, 0], points[:, 1])
        rmin = np.full(len(edges) - 1, np.nan)
        rmax = np.full(len(edges) - 1, np.nan)
        for b in np.unique(index):
            rmin[b], rmax[b] = radial[index == b].min(), radial[index == b].max()
        return cls(
            points, edges, rmin, rmax, q, poses, inverse_batch(poses), _tree(_features(poses))
        )

    @property
    def z_range(self) -> tuple[float, float]:
        """Lowest and highest sampled end-effector height in R_M [m]."""
        return float(self.z_edges[0]), float(self.z_edges[-1])

    @property
    def reach(self) -> float:
        """Largest sampled distance of the end effector from the origin of R_M [m]."""
        return float(np.linalg.norm(self.points, axis=1).max())

    def radial_range(self, z: float, margin: float = 0.05) -> tuple[float, float] | None:
        """Horizontal reach (min, max) [m] at height ``z`` in R_M, or None if out of reach.

        Taken over the neighbouring bands and widened by ``margin`` [m]; None if ``z`` is
        out of the vertical reach by more than ``margin``.
        """
        lo, hi = self.z_range
        if not lo - margin <= z <= hi + margin:
            return None
        b = int(np.clip(np.searchsorted(self.z_edges, z) - 1, 0, len(self.radial_min) - 1))
        window = slice(max(0, b - 1), b + 2)
        rmin, rmax = self.radial_min[window], self.radial_max[window]
        if np.isnan(rmin).all():
            return None
        return max(0.0, float(np.nanmin(rmin)) - margin), float(np.nanmax(rmax)) + margin

    def nearest_batch(self, armMtargets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # noqa: N803
        """:meth:`nearest` for (N, 4, 4) targets: seeds (N, n) and distances (N,)."""
        distance, index = self.tree.query(_features(armMtargets), eps=0.5)  # within 1.5x
        return self.q[index], np.asarray(distance)


def _tree(features: np.ndarray) -> Any:
    """A k-d tree (scipy, imported here: it costs 0.2 s at start-up)."""
    from scipy.spatial import cKDTree

    return cKDTree(features)
