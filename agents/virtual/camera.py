"""The virtual camera: a pinhole model that renders the floor and the objects (boxes) in colour.

Camera frame (OpenCV): z forward along the optical axis, x right, y down. A world point p is
seen at (u, v) = (fx X/Z + cx, fy Y/Z + cy) with (X, Y, Z) = cameraMworld p.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from agents.control.vision import BOX_CORNERS, PinholeCamera
from agents.robot.world import ObjectSpec
from kinematics.frames import inverse

_FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]


NOISE_FRAMES = 8  # independent noise fields drawn at start; each frame adds one at random


@dataclass
class CameraRenderer:
    """Renders RGB images (H, W, 3) uint8 of a world seen by a :class:`PinholeCamera`.

    Cheap enough to run at the camera's rate on a loaded machine: the floor is one polygon
    (the pixels whose ray points down form a half-plane of the image), the boxes are filled
    far to near, and the sensor noise comes from a few noise fields drawn at start and added
    with saturation.
    """

    camera: PinholeCamera = field(default_factory=PinholeCamera.default)
    floor_color: tuple[int, int, int] = (110, 110, 110)
    wall_color: tuple[int, int, int] = (170, 175, 180)
    noise: float = 2.0  # [grey levels] standard deviation
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        cam = self.camera
        shape = (cam.height, cam.width, 3)
        self._noise: list[tuple[np.ndarray, np.ndarray]] = []  # (added, taken away) uint8
        for _ in range(NOISE_FRAMES if self.noise > 0 else 0):
            field_ = np.rint(self._rng.normal(0.0, self.noise, shape)).clip(-255, 255)
            self._noise.append(
                (field_.clip(0, None).astype(np.uint8), (-field_).clip(0, None).astype(np.uint8))
            )

    def floor_polygon(self, worldMcamera: np.ndarray) -> np.ndarray:  # noqa: N803
        """Image corners (K, 2) [px] of the region whose rays meet the floor (K = 0: none).

        A pixel's ray (u - cx)/fx, (v - cy)/fy, 1 points down where the world z of its
        direction, linear in (u, v), is negative: the image rectangle cut by a line.
        """
        cam = self.camera
        a, b, c = worldMcamera[2, :3]
        alpha, beta = a / cam.fx, b / cam.fy
        gamma = c - alpha * cam.cx - beta * cam.cy

        def down(point: tuple[float, float]) -> float:  # < 0: the ray through it points down
            return alpha * point[0] + beta * point[1] + gamma

        w, h = float(cam.width), float(cam.height)
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        polygon: list[tuple[float, float]] = []
        for i, p in enumerate(corners):  # Sutherland-Hodgman against one half-plane
            q = corners[(i + 1) % 4]
            dp, dq = down(p), down(q)
            if dp < 0:
                polygon.append(p)
            if (dp < 0) != (dq < 0):
                t = dp / (dp - dq)
                polygon.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        return np.array(polygon, dtype=float).reshape(-1, 2)

    def render(
        self,
        worldMcamera: np.ndarray,
        objects: list[ObjectSpec],  # noqa: N803
        poses: dict[str, np.ndarray] | None = None,
    ) -> np.ndarray:
        """One frame; ``poses`` overrides objects' poses (e.g. one held by the gripper)."""
        cam = self.camera
        image = np.empty((cam.height, cam.width, 3), dtype=np.uint8)
        image[:] = self.wall_color
        floor = self.floor_polygon(worldMcamera)
        if len(floor) >= 3:
            cv2.fillConvexPoly(image, np.round(floor * 16).astype(np.int32), self.floor_color, 8, 4)
        cameraMworld = inverse(worldMcamera)  # noqa: N806
        faces = []
        for spec in objects:
            pose = (poses or {}).get(spec.name, spec.pose())
            corners = (pose[:3, :3] @ (BOX_CORNERS * spec.size).T).T + pose[:3, 3]  # (8, 3) world
            in_camera = (cameraMworld @ np.c_[corners, np.ones(8)].T)[:3].T
            if (in_camera[:, 2] <= 0.01).any():
                continue  # (partly) behind the camera: not drawn
            pixels = cam.project(worldMcamera, corners)
            for index, face in enumerate(_FACES):
                depth = float(in_camera[list(face), 2].mean())
                shade = 0.75 + 0.25 * (index % 3) / 2  # faces a little apart in brightness
                faces.append((depth, pixels[list(face)], tuple(int(c * shade) for c in spec.color)))
        for _, polygon, color in sorted(faces, key=lambda item: -item[0]):  # far to near
            cv2.fillConvexPoly(
                image, np.round(polygon * 16).astype(np.int32), color, cv2.LINE_AA, shift=4
            )
        if not self._noise:
            return image
        added, taken = self._noise[int(self._rng.integers(len(self._noise)))]
        return np.asarray(cv2.subtract(cv2.add(image, added), taken), dtype=np.uint8)
