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
    def covering(
        cls, bounds: tuple[float, float, float, float], resolution: float, margin: float = 0.2
    ) -> GridSpec:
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

    def contains(self, cells: np.ndarray) -> np.ndarray:
        """Whether each (…, 2) integer (row, col) lies on the grid."""
        cells = np.asarray(cells)
        return (
            (cells[..., 0] >= 0)
            & (cells[..., 0] < self.shape[0])
            & (cells[..., 1] >= 0)
            & (cells[..., 1] < self.shape[1])
        )

    def window(self, r0: int, r1: int, c0: int, c1: int) -> GridSpec:
        """The grid of cells ``[r0:r1, c0:c1]`` of this one (clipped to it, as a slice is)."""
        r1, c1 = min(r1, self.shape[0]), min(c1, self.shape[1])
        origin = (self.origin[0] + c0 * self.resolution, self.origin[1] + r0 * self.resolution)
        return GridSpec(origin, self.resolution, (r1 - r0, c1 - c0))

    def cell_centres(self) -> np.ndarray:
        """(rows, cols, 2) world xy of every cell centre."""
        r, c = np.mgrid[0 : self.shape[0], 0 : self.shape[1]]
        return np.stack(
            [
                self.origin[0] + (c + 0.5) * self.resolution,
                self.origin[1] + (r + 0.5) * self.resolution,
            ],
            axis=-1,
        )

    def rasterize(self, polygons: list[Polygon], outline: bool = True) -> np.ndarray:
        """Cells whose centre lies inside any polygon, plus the cells the outline
        touches when ``outline`` (a conservative cover of the polygons)."""
        img = Image.new("1", (self.shape[1], self.shape[0]), 0)
        draw = ImageDraw.Draw(img)

        def pixels(ring) -> list[tuple[float, float]]:
            return [tuple(p) for p in (np.asarray(ring.coords) - self.origin) / self.resolution - 0.5]

        for geom in polygons:
            for poly in getattr(geom, "geoms", [geom]):  # MultiPolygons too
                if poly.is_empty:
                    continue
                draw.polygon(pixels(poly.exterior), fill=1, outline=1 if outline else None)
                for hole in poly.interiors:
                    draw.polygon(pixels(hole), fill=0, outline=1 if outline else None)
        return np.asarray(img, dtype=bool)


def free_space(inside: np.ndarray, obstacles: np.ndarray, spec: GridSpec, radius: float) -> np.ndarray:
    """Cells where a disc of ``radius`` centred there stays inside and off obstacles.

    Distances are between cell centres, so a true boundary may lie up to a
    half-diagonal closer than the nearest blocked centre: one cell of margin
    keeps "free" conservative.
    """
    blocked = obstacles | ~inside
    clearance = ndimage.distance_transform_edt(~blocked) * spec.resolution
    return clearance > radius + spec.resolution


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


_STEPS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
_NO_PREDECESSOR = -9999  # scipy.sparse.csgraph's marker


def _shift(d: int, n: int) -> tuple[slice, slice]:
    """Source and destination slices pairing index i with i + d inside [0, n)."""
    return slice(max(0, -d), n - max(0, d)), slice(max(0, d), n - max(0, -d))


def _grid_graph(free: np.ndarray, spec: GridSpec):
    """The 8-connected graph of ``free`` cells (edge weights in metres), as a CSR matrix."""
    from scipy.sparse import coo_matrix

    rows, cols = free.shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, w = [], [], []
    for dr, dc in _STEPS:
        (sr, tr), (sc, tc) = _shift(dr, rows), _shift(dc, cols)
        both = free[sr, sc] & free[tr, tc]
        src.append(idx[sr, sc][both])
        dst.append(idx[tr, tc][both])
        w.append(np.full(int(both.sum()), np.hypot(dr, dc) * spec.resolution))
    n = rows * cols
    return coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)).tocsr()


def geodesic(free: np.ndarray, spec: GridSpec, start_cell: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Shortest 8-connected path lengths (m) over ``free`` from ``start_cell``, and predecessors.

    Returns the distance grid (inf where unreachable) and the predecessor grid
    of flat cell indices (for ``path_to``). scipy's Dijkstra does the work.
    """
    from scipy.sparse.csgraph import dijkstra

    rows, cols = free.shape
    start = int(start_cell[0] * cols + start_cell[1])
    dist, pred = dijkstra(_grid_graph(free, spec), indices=start, return_predecessors=True)
    return dist.reshape(rows, cols), pred.reshape(rows, cols)


def geodesic_to(free: np.ndarray, spec: GridSpec, targets: np.ndarray) -> np.ndarray:
    """Shortest 8-connected path length (m) over ``free`` from every cell to the nearest cell of
    ``targets`` (inf where none is reachable), by one multi-source Dijkstra."""
    from scipy.sparse.csgraph import dijkstra

    sources = np.flatnonzero(targets & free)
    if len(sources) == 0:
        return np.full(free.shape, np.inf)
    return dijkstra(_grid_graph(free, spec), indices=sources, min_only=True).reshape(free.shape)


def visible_cells(
    candidates: np.ndarray, blockers: np.ndarray, spec, targets: np.ndarray, step: float | None = None
) -> np.ndarray:
    """Which ``candidates`` cells (bool grid) see any of ``targets`` (M, 2 world xy) along a
    straight line that crosses no ``blockers`` cell (bool grid).

    Rays are marched at a quarter cell. Hand-written because no library here casts grid rays
    in bulk; targets are tried nearest first and a cell that sees one is not tried again."""
    step = spec.resolution / 4 if step is None else step
    cells = np.argwhere(candidates)
    xy = spec.cell_centres()[cells[:, 0], cells[:, 1]]
    seen = np.zeros(len(cells), bool)
    if len(targets) == 0 or len(cells) == 0:
        return np.zeros(candidates.shape, bool)
    rows, cols = spec.shape
    flat_blockers = np.ascontiguousarray(blockers).reshape(rows * cols)  # blockers are on spec
    d_all = np.hypot(xy[:, None, 0] - targets[None, :, 0], xy[:, None, 1] - targets[None, :, 1])
    order = np.argsort(d_all, axis=1)
    for k in range(len(targets)):
        todo = np.flatnonzero(~seen)
        if len(todo) == 0:
            break
        t = targets[order[todo, k]]
        a = xy[todo]
        length = np.hypot(*(t - a).T)
        n = int(np.ceil(length.max() / step)) + 1
        f = np.linspace(0.0, 1.0, n)
        px = a[:, None, 0] + (t[:, None, 0] - a[:, None, 0]) * f[None]
        py = a[:, None, 1] + (t[:, None, 1] - a[:, None, 1]) * f[None]
        # ``spec.to_cell`` and ``spec.contains`` inlined (the same arithmetic), and the blockers
        # read at flat indices (0 off the grid, where a ray is blocked anyway): stacking the
        # points and gathering the on-grid ones cost more than the marching
        c = np.floor((px - spec.origin[0]) / spec.resolution).astype(int)
        r = np.floor((py - spec.origin[1]) / spec.resolution).astype(int)
        on = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
        hit = ~on
        hit |= flat_blockers[np.where(on, r * cols + c, 0)]
        seen[todo[~hit.any(1)]] = True
    out = np.zeros(candidates.shape, bool)
    out[cells[seen, 0], cells[seen, 1]] = True
    return out


def path_to(pred: np.ndarray, goal_cell: tuple[int, int]) -> list[tuple[int, int]]:
    """Cells from the Dijkstra source to ``goal_cell`` (only the goal when unreachable: check ``dist``)."""
    cols = pred.shape[1]
    cell = int(goal_cell[0] * cols + goal_cell[1])
    out = [cell]
    while pred.flat[cell] != _NO_PREDECESSOR:
        cell = int(pred.flat[cell])
        out.append(cell)
    out.reverse()
    return [(c // cols, c % cols) for c in out]
