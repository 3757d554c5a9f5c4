"""Pinhole camera model shared by the renderers and the sensor (OpenCV convention).

Pixel (u, v) has its centre at integer coordinates, u right and v down; the
camera looks along +z with y down. A pose is a 4x4 camera-to-world matrix.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim.config import require

#: ScanNet's depth intrinsics, the default for the 640x480 depth image
SCANNET_FX = SCANNET_FY = 577.870605
SCANNET_CX, SCANNET_CY = 319.5, 239.5


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics and clipping range of the 640x480 depth camera.

    width, height: image size in pixels; fx, fy, cx, cy: pinhole intrinsics in pixels.
    near, far: clipping planes of the renderer (m).
    """

    width: int = 640
    height: int = 480
    fx: float = SCANNET_FX
    fy: float = SCANNET_FY
    cx: float = SCANNET_CX
    cy: float = SCANNET_CY
    near: float = 0.05
    far: float = 30.0

    def __post_init__(self) -> None:
        require(
            isinstance(self.width, int) and 16 <= self.width <= 640,
            "width",
            f"must be an integer in [16, 640] (the offscreen buffer), got {self.width!r}",
        )
        require(
            isinstance(self.height, int) and 12 <= self.height <= 480,
            "height",
            f"must be an integer in [12, 480], got {self.height!r}",
        )
        require(
            self.fx > 0 and self.fy > 0,
            "fx",
            f"focal lengths must be > 0, got {self.fx}, {self.fy}",
        )
        require(
            0 <= self.cx < self.width and 0 <= self.cy < self.height,
            "cx",
            f"principal point ({self.cx}, {self.cy}) must lie in the image",
        )
        require(0 < self.near < self.far, "near", f"need 0 < near < far, got {self.near}, {self.far}")

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> CameraConfig:
        """The same optics rendered at ``width`` x ``height`` (pixel centres kept aligned): an
        agent's lower depth resolution, rendered at that size rather than downsampled."""
        sx, sy = width / self.width, height / self.height
        return replace(
            self,
            width=width,
            height=height,
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
        )

    def strided(self, step: int) -> CameraConfig:
        """The camera whose pixel (v, u) is this one's pixel (step v, step u): the same rays, at
        every ``step``-th row and column (``ceil(size / step)`` of each), rendered at that size."""
        if isinstance(step, bool) or not isinstance(step, int) or step < 1:
            raise ValueError(f"step must be an integer >= 1, got {step!r}")
        return replace(
            self,
            width=-(-self.width // step),
            height=-(-self.height // step),
            fx=self.fx / step,
            fy=self.fy / step,
            cx=self.cx / step,
            cy=self.cy / step,
        )


def pixel_rays(K: np.ndarray, width: int, height: int) -> np.ndarray:
    """(H, W, 3) camera-frame directions with z = 1 through every pixel centre."""
    v, u = np.mgrid[0:height, 0:width].astype(np.float64)
    return np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1)


def backproject(depth: np.ndarray, K: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points of the valid (depth > 0) pixels and their (row, col) indices."""
    rays = pixel_rays(K, depth.shape[1], depth.shape[0])
    valid = depth > 0
    pts_cam = rays[valid] * depth[valid, None]
    pts = pts_cam @ pose[:3, :3].T + pose[:3, 3]
    return pts, np.argwhere(valid)
