"""The vision pipeline of the VSA: filter, binarise, segment, 2D and 3D object coordinates.

Pure functions on images (OpenCV), no bus. A pinhole camera (OpenCV axes: z along the optical
axis, x right, y down) sees a world point p at (u, v) = (fx X/Z + cx, fy Y/Z + cy), with
(X, Y, Z) = cameraMworld p. An object of known size and orientation whose centre lies on a
known horizontal plane z = h is located by back-projecting its silhouette's centroid onto that
plane, then correcting for the offset between the silhouette's centroid and the centre's image
(perspective and the visible faces), predicted from the box model; a few rounds converge.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass

import cv2
import numpy as np

from agents.errors import VisionError
from kinematics.config import CameraConfig
from kinematics.frames import inverse

BOX_CORNERS = np.array(
    [[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
)  # (8, 3) of a unit box about its centre


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics: resolution [px] and focal lengths / principal point [px]."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_config(cls, config: CameraConfig) -> PinholeCamera:
        """From a robot file's ``camera`` section."""
        return cls(config.width, config.height, config.fx, config.fy, config.cx, config.cy)

    @classmethod
    def default(cls) -> PinholeCamera:
        """The camera of a robot file that describes none (the ``camera`` section's defaults)."""
        return cls.from_config(CameraConfig())

    @property
    def matrix(self) -> np.ndarray:
        """K (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, worldMcamera: np.ndarray, points: np.ndarray) -> np.ndarray:  # noqa: N803
        """Pixel coordinates (N, 2) of world points (N, 3); NaN for points behind the camera."""
        camera = (inverse(worldMcamera) @ np.c_[points, np.ones(len(points))].T)[:3].T
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.c_[
                self.fx * camera[:, 0] / camera[:, 2] + self.cx,
                self.fy * camera[:, 1] / camera[:, 2] + self.cy,
            ]
        uv[camera[:, 2] <= 1e-6] = np.nan
        return np.asarray(uv, dtype=float)

    def ray(self, worldMcamera: np.ndarray, pixel: np.ndarray) -> np.ndarray:  # noqa: N803
        """Unit direction (3,) in the world of the ray through ``pixel`` (u, v)."""
        d = np.array([(pixel[0] - self.cx) / self.fx, (pixel[1] - self.cy) / self.fy, 1.0])
        d = worldMcamera[:3, :3] @ d
        return np.asarray(d / np.linalg.norm(d), dtype=float)


@dataclass(frozen=True)
class Blob:
    """One connected component of the binary image [px]."""

    centroid: tuple[float, float]  # (u, v)
    bbox: tuple[int, int, int, int]  # (x, y, width, height)
    area: int


@dataclass(frozen=True)
class Located:
    """An object's centre in the world [m], its 1-sigma uncertainty [m], and the blob."""

    position: np.ndarray  # (3,)
    uncertainty: float
    blob: Blob
    iterations: int


def decode_png(png_base64: str) -> np.ndarray:
    """RGB image (H, W, 3) uint8 from base64 PNG bytes."""
    try:
        raw = np.frombuffer(base64.b64decode(png_base64, validate=True), dtype=np.uint8)
    except ValueError as exc:
        raise VisionError(f"image is not base64: {exc}") from None
    image = cv2.imdecode(raw, cv2.IMREAD_COLOR)
    if image is None:
        raise VisionError("image bytes are not a PNG OpenCV can read")
    return np.ascontiguousarray(image[..., ::-1])  # BGR to RGB


def binarise(rgb: np.ndarray, min_saturation: int = 60) -> np.ndarray:
    """Filter (Gaussian 5x5) and binarise on saturation: coloured objects on grey (uint8 0/255).

    The threshold is Otsu's on the saturation channel, never below ``min_saturation``, so a
    frame with no object stays empty; a 3x3 opening removes speckle.
    """
    smooth = cv2.GaussianBlur(rgb, (5, 5), 0)
    saturation = np.ascontiguousarray(cv2.cvtColor(smooth, cv2.COLOR_RGB2HSV)[..., 1])
    otsu, _ = cv2.threshold(saturation, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    _, binary = cv2.threshold(saturation, max(otsu, min_saturation), 255, cv2.THRESH_BINARY)
    return cv2.morphologyEx(binary, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))


def segment(binary: np.ndarray, min_area: int = 20) -> list[Blob]:
    """Connected components (8-connected) of at least ``min_area`` pixels, largest first."""
    count, _labels, stats, centroids = cv2.connectedComponentsWithStats(binary, connectivity=8)
    blobs = [
        Blob(
            (float(centroids[i, 0]), float(centroids[i, 1])),
            (int(stats[i, 0]), int(stats[i, 1]), int(stats[i, 2]), int(stats[i, 3])),
            int(stats[i, cv2.CC_STAT_AREA]),
        )
        for i in range(1, count)
        if stats[i, cv2.CC_STAT_AREA] >= min_area
    ]
    return sorted(blobs, key=lambda b: -b.area)


def silhouette_centroid(
    camera: PinholeCamera,
    worldMcamera: np.ndarray,  # noqa: N803
    worldMobject: np.ndarray,  # noqa: N803
    size: np.ndarray,
) -> np.ndarray:
    """Image centroid (u, v) [px] of a box's silhouette (the convex hull of its corners)."""
    corners = (worldMobject[:3, :3] @ (BOX_CORNERS * size).T).T + worldMobject[:3, 3]
    pixels = camera.project(worldMcamera, corners)
    if not np.isfinite(pixels).all():
        raise VisionError("the object is (partly) behind the camera")
    hull = cv2.convexHull(pixels.astype(np.float32))
    m = cv2.moments(hull)
    if m["m00"] <= 0:
        return np.asarray(np.nanmean(pixels, axis=0), dtype=float)
    return np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])


def intersect_plane(origin: np.ndarray, direction: np.ndarray, height: float) -> np.ndarray:
    """Where the ray origin + t direction (t > 0) meets the plane z = ``height`` [m]."""
    if abs(direction[2]) < 1e-6:
        raise VisionError("the ray runs parallel to the object's plane")
    t = (height - origin[2]) / direction[2]
    if t <= 0:
        raise VisionError("the object's plane is behind the camera along that ray")
    return np.asarray(origin + t * direction, dtype=float)


def locate_box(
    blob: Blob,
    camera: PinholeCamera,
    worldMcamera: np.ndarray,  # noqa: N803
    height: float,
    size: np.ndarray,
    rotation: np.ndarray,
    pixel_sigma: float = 0.5,
    rounds: int = 4,
) -> Located:
    """The centre of a box (``size`` [m], world ``rotation``) on the plane z = ``height``.

    Back-projects the blob's centroid, corrected each round by the predicted offset between a
    box's silhouette centroid and its centre's image at the current estimate. The uncertainty
    propagates ``pixel_sigma`` [px] of centroid noise through the back-projection (1 sigma,
    the norm over x, y). A blob touching the image border raises VisionError.
    """
    x, y, w, h = blob.bbox
    if x <= 0 or y <= 0 or x + w >= camera.width or y + h >= camera.height:
        raise VisionError(
            f"the object is cut by the image border (box {blob.bbox} in "
            f"{camera.width}x{camera.height}): its centroid is not the object's"
        )
    size = np.asarray(size, dtype=float)
    origin = worldMcamera[:3, 3]
    measured = np.array(blob.centroid)

    def back_project(pixel: np.ndarray) -> np.ndarray:
        return intersect_plane(origin, camera.ray(worldMcamera, pixel), height)

    pixel = measured.copy()
    position = back_project(pixel)
    for _ in range(rounds):
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rotation, position
        centre_pixel = camera.project(worldMcamera, position[None])[0]
        offset = silhouette_centroid(camera, worldMcamera, pose, size) - centre_pixel
        pixel = measured - offset
        position = back_project(pixel)
    jacobian = (
        np.column_stack([back_project(pixel + step) - position for step in np.eye(2) * 1e-3]) / 1e-3
    )  # (3, 2) [m/px]
    uncertainty = float(pixel_sigma * np.linalg.norm(jacobian[:2], ord="fro"))
    return Located(position, uncertainty, blob, rounds)


def nearest_blob(blobs: list[Blob], pixel: np.ndarray | None) -> Blob:
    """The blob nearest the predicted ``pixel`` (the largest without a prediction)."""
    if not blobs:
        raise VisionError("no object in the image (nothing saturated enough)")
    if pixel is None or not np.isfinite(pixel).all():
        return blobs[0]
    return min(blobs, key=lambda b: float(np.hypot(*(np.array(b.centroid) - pixel))))


__all__ = [
    "Blob",
    "Located",
    "PinholeCamera",
    "VisionError",
    "binarise",
    "decode_png",
    "intersect_plane",
    "locate_box",
    "nearest_blob",
    "segment",
    "silhouette_centroid",
]
