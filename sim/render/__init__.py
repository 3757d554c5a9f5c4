"""Offscreen renderers: MuJoCo (default, the physics model) and pyrender (the trimesh scene).

Both implement ``Renderer``: given a camera pose they return HR RGB and metric
depth, or per-pixel instance ids. They are internal to ``sim``: the public path
to images is ``sim.sensors.Sensor``, which never hands out HR RGB.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from sim.camera import CameraConfig

BACKENDS = ("mujoco", "pyrender")


class Renderer(Protocol):
    camera: CameraConfig

    def render(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """HR RGB uint8 (H, W, 3) and z-depth float32 (H, W) metres, 0 where nothing is hit."""
        ...

    def render_depth(self, pose: np.ndarray) -> np.ndarray:
        """z-depth only, float32 (H, W) metres."""
        ...

    def render_instances(self, pose: np.ndarray) -> np.ndarray:
        """Scene instance id per pixel, int32 (H, W), 0 where nothing is hit."""
        ...

    def close(self) -> None: ...
