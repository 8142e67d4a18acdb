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


@dataclass
class CameraRenderer:
    """Renders RGB images (H, W, 3) uint8 of a world seen by a :class:`PinholeCamera`."""

    camera: PinholeCamera = field(default_factory=PinholeCamera.default)
    floor_color: tuple[int, int, int] = (110, 110, 110)
    wall_color: tuple[int, int, int] = (170, 175, 180)
    noise: float = 2.0  # [grey levels] standard deviation
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        cam = self.camera
        u, v = np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5)
        self._rays = np.stack(
            [(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u)], axis=-1
        )

    def render(
        self,
        worldMcamera: np.ndarray,
        objects: list[ObjectSpec],  # noqa: N803
        poses: dict[str, np.ndarray] | None = None,
    ) -> np.ndarray:
        """One frame; ``poses`` overrides objects' poses (e.g. one held by the gripper)."""
        cam = self.camera
        rays_world = self._rays @ worldMcamera[:3, :3].T  # (H, W, 3) directions in the world
        floor = rays_world[..., 2] < -1e-9  # rays going down meet the floor (z = 0) ahead
        image = np.empty((cam.height, cam.width, 3), dtype=np.uint8)
        image[:] = self.wall_color
        image[floor] = self.floor_color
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
        if self.noise > 0:
            noisy = image.astype(np.int16) + self._rng.normal(0, self.noise, image.shape).astype(
                np.int16
            )
            image = np.clip(noisy, 0, 255).astype(np.uint8)
        return image
