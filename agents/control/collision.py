"""The collision monitor: the last word on a base's twist, whoever commanded it.

After Nav2's collision_monitor, with two zones around the footprint rectangle, judged from the
range sensors' points in the base frame:

- **stop**: points within ``stop_margin`` [m] of the footprint. The twist keeps no component
  toward any of them: a holonomic base still slides along or backs away, a differential one
  may still turn away or reverse; what would approach is removed (not the whole twist).
- **approach**: the footprint is carried forward along the (remaining) twist for
  ``time_to_collision`` [s]; if a point would come within ``stop_margin`` sooner, at t, the
  twist is scaled by t / time_to_collision, so that contact stays that far ahead. The base
  slows toward an obstacle and comes to rest at the stop margin, and is not slowed moving away.

Pure: no bus, no I/O. :class:`MonitorResult` says what it did and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinematics.geometry import Footprint


@dataclass(frozen=True)
class MonitorResult:
    """The twist to command [m/s, m/s, rad/s], the fraction of speed kept, and why."""

    twist: np.ndarray
    scale: float  # 1: untouched; 0: stopped
    reason: str  # empty when untouched

    @property
    def limited(self) -> bool:
        """The monitor changed the twist."""
        return bool(self.reason)


@dataclass(frozen=True)
class CollisionMonitor:
    """Stop and approach zones around ``footprint`` ((x0, x1), (y0, y1)) [m], base frame."""

    footprint: Footprint
    holonomic: bool
    stop_margin: float = 0.05  # [m]
    time_to_collision: float = 1.0  # [s]
    step: float = 0.05  # [s] of the forward simulation
    enabled: bool = True

    def limit(self, twist: np.ndarray, points: np.ndarray) -> MonitorResult:
        """The twist (3,) made safe against ``points`` (N, 2) [m] in the base frame."""
        twist = np.asarray(twist, dtype=float).copy()
        if not self.enabled or not twist.any() or len(points) == 0:
            return MonitorResult(twist, 1.0, "")
        points = np.asarray(points, dtype=float)
        gap, normal, nearest = self._gaps(points)
        near = gap < self.stop_margin
        reason, scale = "", 1.0
        if near.any():
            before = twist
            twist, reason = self._remove_approach(twist, normal[near], nearest[near], gap[near])
            if reason:
                scale = _norm(twist) / max(_norm(before), 1e-12) if twist.any() else 0.0
        far = points[~near]
        if twist.any() and len(far):
            margins = self._margins(normal[near], gap[near])
            t, side = self._time_to_contact(twist, far, margins)
            if t < self.time_to_collision:
                slow = max(0.0, t / self.time_to_collision)
                twist, kept = self._slowed(twist, slow, side)
                scale *= kept
                reason = reason or f"slowed to {kept:.0%}: an obstacle {t:.2f} s ahead"
        return MonitorResult(twist, min(scale, 1.0), reason)

    def _gaps(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each point's distance [m] to the footprint, the side facing it, the nearest point.

        The side is the outward normal of the edge the point is beyond (+-x or +-y; beyond a
        corner, the edge it is further beyond): a wall ahead faces the front edge all along,
        so that motion along it is not taken for motion toward it. A point inside the
        footprint: distance 0, the side its offset from the centre points to most.
        """
        (x0, x1), (y0, y1) = self.footprint
        nearest = np.column_stack([np.clip(points[:, 0], x0, x1), np.clip(points[:, 1], y0, y1)])
        offset = points - nearest
        gap = np.hypot(offset[:, 0], offset[:, 1])
        inside = gap < 1e-9
        centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        half = np.array([(x1 - x0) / 2, (y1 - y0) / 2])
        offset[inside] = (points[inside] - centre) / half  # which side it is nearest to
        along_x = np.abs(offset[:, 0]) >= np.abs(offset[:, 1])
        normal = np.zeros_like(points)
        normal[along_x, 0] = np.sign(offset[along_x, 0])
        normal[~along_x, 1] = np.sign(offset[~along_x, 1])
        return np.where(inside, 0.0, gap), normal, nearest

    def _remove_approach(
        self, twist: np.ndarray, normals: np.ndarray, nearest: np.ndarray, gaps: np.ndarray
    ) -> tuple[np.ndarray, str]:
        """No component of motion toward a point in the stop zone (exact: the sides are axes).

        A translation toward a side facing a near point is cut to zero along that axis (a
        holonomic base keeps the other axis: it slides along a wall); a rotation that swings
        the footprint's nearest point toward it is stopped.
        """
        vx, vy, wz = (float(v) for v in twist)
        turning = wz * (-nearest[:, 1] * normals[:, 0] + nearest[:, 0] * normals[:, 1])
        if (turning > 1e-9).any():
            wz = 0.0
        if (normals[:, 0] > 0).any():
            vx = min(vx, 0.0)
        if (normals[:, 0] < 0).any():
            vx = max(vx, 0.0)
        if (normals[:, 1] > 0).any():
            vy = min(vy, 0.0)
        if (normals[:, 1] < 0).any():
            vy = max(vy, 0.0)
        out = np.array([vx, vy, wz])
        if np.allclose(out, twist):
            return out, ""
        closest = int(np.argmin(gaps))
        side = _bearing(normals[closest])
        return out, f"stop: an obstacle {float(gaps[closest]):.2f} m {side}"

    def _margins(self, normals: np.ndarray, gaps: np.ndarray) -> tuple[float, ...]:
        """The approach zone's growth [m] past each side (+x, -x, +y, -y).

        The stop margin, or less on a side already that near something: sliding along a wall
        is not approaching it.
        """
        out = []
        for axis, sign in ((0, 1), (0, -1), (1, 1), (1, -1)):
            facing = normals[:, axis] == sign
            near = float(gaps[facing].min()) * 0.9 if facing.any() else self.stop_margin
            out.append(min(self.stop_margin, near))
        return tuple(out)

    def _slowed(self, twist: np.ndarray, slow: float, side: np.ndarray) -> tuple[np.ndarray, float]:
        """The twist slowed by ``slow`` toward ``side``, and the fraction of speed kept.

        ``side``: the footprint's side that would touch; a holonomic base keeps its motion
        along it (a push along a wall slides on), a differential one slows as a whole.
        """
        if not self.holonomic:
            return twist * slow, slow
        toward = float(twist[0] * side[0] + twist[1] * side[1])
        out = twist.copy()
        out[:2] -= (1.0 - slow) * toward * side
        out[2] *= slow
        return out, _norm(out) / max(_norm(twist), 1e-12)

    def _time_to_contact(
        self, twist: np.ndarray, points: np.ndarray, margins: tuple[float, ...]
    ) -> tuple[float, np.ndarray]:
        """[s] until a point comes within the stop margin along ``twist`` (inf: not soon).

        And the footprint's side it comes to (an outward axis).
        """
        none = np.zeros(2)
        reach = _norm(twist[:2]) * self.time_to_collision + self.stop_margin
        (x0, x1), (y0, y1) = self.footprint
        radius = math.hypot(max(abs(x0), abs(x1)), max(abs(y0), abs(y1)))
        close = points[np.hypot(points[:, 0], points[:, 1]) < radius + reach + 0.1]
        if len(close) == 0:
            return math.inf, none
        mx, mnx, my, mny = margins
        t = self.step * np.arange(1, int(math.ceil(self.time_to_collision / self.step)) + 1)
        c, s, dx, dy = (v[:, None] for v in _moved_at(twist, t))  # (K, 1) each
        # the points in the frame of the base moved by each t: R^T (p - d), (K, N)
        qx, qy = close[None, :, 0] - dx, close[None, :, 1] - dy
        px, py = c * qx + s * qy, c * qy - s * qx
        inside = (px > x0 - mnx) & (px < x1 + mx) & (py > y0 - mny) & (py < y1 + my)
        hit = inside.any(axis=1)
        if not hit.any():
            return math.inf, none
        k = int(np.argmax(hit))  # the first step a point is inside
        moved = np.column_stack([px[k, inside[k]], py[k, inside[k]]])
        gaps, normals, _ = self._gaps(moved)
        return float(t[k]) - self.step, normals[int(np.argmin(gaps))]


def _moved_at(
    twist: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """cos, sin of the heading and the displacement (K,) each, after times ``t`` (K,) [s].

    At a constant twist: the exact arc.
    """
    vx, vy, wz = (float(v) for v in twist)
    if abs(wz) < 1e-9:
        return np.ones_like(t), np.zeros_like(t), vx * t, vy * t
    theta = wz * t
    s, c = np.sin(theta), np.cos(theta)
    return c, s, (vx * s - vy * (1 - c)) / wz, (vx * (1 - c) + vy * s) / wz


def _norm(v: np.ndarray) -> float:
    return float(np.hypot(v[0], v[1]))


def _bearing(normal: np.ndarray) -> str:
    """Ahead, behind, left or right (of the base) for a direction in its frame."""
    angle = math.degrees(math.atan2(normal[1], normal[0]))
    if -45 <= angle <= 45:
        return "ahead"
    if 45 < angle < 135:
        return "to the left"
    if -135 < angle < -45:
        return "to the right"
    return "behind"


__all__ = ["CollisionMonitor", "MonitorResult"]
