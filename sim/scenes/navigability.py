"""Ground-truth navigability of a scene on a 2D grid.

Used to validate generated scenes (every room and object reachable by a robot of
the configured radius) and, later, for scoring (geodesic distances). This is
the ground truth: a robot's own navigation map is built from its sensors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw
from scipy import ndimage
from shapely.geometry import Polygon

#: obstacles that reach below this height block the base (it is taller than any gap)
ROBOT_HEIGHT = 1.0


@dataclass(frozen=True)
class GridSpec:
    """A 2D grid over the floor: cell (row, col) has its centre at
    ``origin + ((col + 0.5) * resolution, (row + 0.5) * resolution)``."""

    origin: tuple[float, float]
    resolution: float
    shape: tuple[int, int]

    @classmethod
    def covering(cls, bounds: tuple[float, float, float, float], resolution: float, margin: float = 0.2) -> GridSpec:
        x0, y0, x1, y1 = bounds
        x0, y0 = x0 - margin, y0 - margin
        cols = int(np.ceil((x1 + margin - x0) / resolution))
        rows = int(np.ceil((y1 + margin - y0) / resolution))
        return cls((float(x0), float(y0)), float(resolution), (rows, cols))

    def to_cell(self, xy: np.ndarray) -> np.ndarray:
        """(…, 2) world xy -> (…, 2) integer (row, col), unclipped."""
        xy = np.asarray(xy, dtype=np.float64)
        c = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(int)
        r = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(int)
        return np.stack([r, c], axis=-1)

    def cell_centres(self) -> np.ndarray:
        """(rows, cols, 2) world xy of every cell centre."""
        r, c = np.mgrid[0 : self.shape[0], 0 : self.shape[1]]
        return np.stack([self.origin[0] + (c + 0.5) * self.resolution,
                         self.origin[1] + (r + 0.5) * self.resolution], axis=-1)

    def rasterize(self, polygons: list[Polygon]) -> np.ndarray:
        """Cells whose centre lies inside any polygon (plus boundary cells)."""
        img = Image.new("1", (self.shape[1], self.shape[0]), 0)
        draw = ImageDraw.Draw(img)
        for poly in polygons:
            if poly.is_empty:
                continue
            xy = (np.asarray(poly.exterior.coords) - self.origin) / self.resolution - 0.5
            draw.polygon([tuple(p) for p in xy], fill=1, outline=1)
        return np.asarray(img, dtype=bool)


def free_space(inside: np.ndarray, obstacles: np.ndarray, spec: GridSpec, radius: float) -> np.ndarray:
    """Cells where a disc of ``radius`` centred there stays inside and off obstacles."""
    blocked = obstacles | ~inside
    clearance = ndimage.distance_transform_edt(~blocked) * spec.resolution
    return clearance > radius


def largest_component(free: np.ndarray) -> np.ndarray:
    """The largest 8-connected component of a boolean grid."""
    labels, n = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return np.zeros_like(free)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(np.argmax(sizes))


def distance_to(mask: np.ndarray, spec: GridSpec) -> np.ndarray:
    """Euclidean distance (m) from every cell to the nearest cell of ``mask``."""
    if not mask.any():
        return np.full(mask.shape, np.inf)
    return ndimage.distance_transform_edt(~mask) * spec.resolution
