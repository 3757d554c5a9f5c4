"""The robot's own 2D navigation map: free / occupied / unknown, from its depth frames.

Never from ground truth (that map is for scoring only). Per frame:

* occupied: depth hits inside the height band the base can hit (just above the
  floor up to its height plus a margin);
* free: along each image column, the floor up to the first in-band hit (or to
  the farthest floor hit when the column has none), within ``max_range``. The
  camera is level (``sim.world.BASE_TO_CAMERA``), so a column is one azimuth,
  and a ray that reaches the floor beyond a table in the same column does not
  free the cells under the table top;
* the footprint of every pose the base has occupied is free.

Occupied is sticky (scenes are static). ``traversable`` inflates obstacles by the
robot radius; unknown cells count as free or occupied, as configured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from sim.scenes.navigability import GridSpec, geodesic

FREE, OCCUPIED, UNKNOWN = 0, 1, 2


def _bounds(mask: np.ndarray, pad: int) -> tuple[slice, slice]:
    """The rows and columns of ``mask``'s true cells' bounding box, grown by ``pad`` cells and
    clipped to the grid (``mask`` must hold a true cell)."""
    rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    h, w = mask.shape
    return (
        slice(max(int(rows[0]) - pad, 0), min(int(rows[-1]) + pad + 1, h)),
        slice(max(int(cols[0]) - pad, 0), min(int(cols[-1]) + pad + 1, w)),
    )


def capped_distance(blocked: np.ndarray, cap: int) -> np.ndarray:
    """Per cell, the distance (cells) from its centre to the nearest blocked cell's, exactly as
    ``ndimage.distance_transform_edt(~blocked)`` gives it wherever that is at most ``cap``;
    elsewhere it may be ``cap + 1`` instead, never more than the true distance. Transforming
    only the windows that can hold such distances was 5-10x faster than the whole 600x600 map,
    which most plans and every inflation used to transform:

    * off the free cells' bounding box every cell is blocked (0), and for a cell in the box the
      nearest blocked cell lies in the box or on the ring round it (clamping any blocked cell
      onto that ring moves it no farther), so the box and its ring are transformed alone;
    * in there, a cell more than ``cap`` cells (in rows or columns) from the blocked cells'
      bounding box is more than ``cap`` from every blocked cell: ``cap + 1``, a lower bound."""
    out = np.zeros(blocked.shape)
    free = ~blocked
    if not free.any():
        return out
    box = _bounds(free, 1)
    sub = blocked[box]
    if not sub.any():  # nothing blocked anywhere: every distance exceeds the cap
        out[box] = cap + 1.0
        return out
    inner = _bounds(sub, cap)
    dist = np.full(sub.shape, cap + 1.0)
    dist[inner] = ndimage.distance_transform_edt(~sub[inner])
    out[box] = dist
    return out


@dataclass(frozen=True)
class NavMapConfig:
    """resolution: cell size (m). extent: side of the square map centred on the start (m).
    floor_margin: hits below this height are floor. robot_radius, robot_height: the base.
    safety_margin: obstacles are inflated by the radius plus this (the follower cuts corners).
    max_range: depth beyond this is not used (m). column_step, row_step: pixel subsampling."""

    resolution: float = 0.05
    extent: float = 30.0
    floor_margin: float = 0.05
    robot_radius: float = 0.18
    robot_height: float = 1.0
    safety_margin: float = 0.08
    max_range: float = 5.0
    column_step: int = 4
    row_step: int = 4

    def __post_init__(self) -> None:
        if self.resolution <= 0 or self.extent <= self.resolution:
            raise ValueError(f"need 0 < resolution < extent, got {self.resolution}, {self.extent}")
        if self.robot_radius <= 0 or self.max_range <= 0:
            raise ValueError("robot_radius and max_range must be positive")


#: the last fallback margin, on known free space only. Occupied cells are whole 5 cm cells
#: measured centre to centre, so a gap can look up to a cell narrower than it is: a 0.50 m gap
#: between a cabinet and a chair (fresh scene 10205) had no cell centre clear by the thin
#: margin, and a quarter of the floor was never seen. Unknown space stays blocked at this
#: margin (through it, gaps in half-seen walls open). Chosen on validation 1000-1023 against 0
#: (README): at 0, clearances of 0.18 m (3 and 2 cells off) pass too, and the oracle drove
#: into gaps the base could not leave. Cell-centre distances on the 5 cm grid are 0.05 sqrt(n),
#: so this admits 0.20 m and up, as the 0.02 that validation ran (0.18 + 0.02 < 0.2 in
#: floating point) did, without depending on the rounding.
KNOWN_MARGIN = 0.015


def fallback_margins(tight_margin: float | None) -> list[tuple[float, bool]]:
    """The fallbacks past a gap that the map's own inflation closes, in the order tried:
    (safety margin, unknown_is_free): ``tight_margin`` through unknown space, then
    ``KNOWN_MARGIN`` on known free space; none when ``tight_margin`` is None (off)."""
    return [] if tight_margin is None else [(tight_margin, True), (KNOWN_MARGIN, False)]


class NavMap:
    """A square occupancy grid centred on ``centre`` (world xy); ``grid[row, col]`` with rows
    along +y, as ``sim.scenes.navigability.GridSpec``."""

    def __init__(self, centre: tuple[float, float], config: NavMapConfig | None = None, floor_z: float = 0.0):
        self.config = c = config or NavMapConfig()
        n = int(np.ceil(c.extent / c.resolution))
        # cell edges on multiples of the resolution, as the semantic map's voxel edges: a
        # voxel centre is then a cell centre, never on an edge that rounding sends either way
        origin = tuple(
            float(np.floor((v - n * c.resolution / 2) / c.resolution) * c.resolution) for v in centre
        )
        self.spec = GridSpec(origin, c.resolution, (n, n))
        self._grid = np.full((n, n), UNKNOWN, np.uint8)
        self.floor_z = floor_z
        self._traversable: dict[tuple[bool, float], np.ndarray] = {}
        self._rays_key: tuple | None = None
        self._rays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def grid(self) -> np.ndarray:
        """(rows, cols) FREE / OCCUPIED / UNKNOWN, read-only (write with ``set_cells``)."""
        view = self._grid.view()
        view.flags.writeable = False
        return view

    # ------------------------------------------------------------------ updates
    def set_cells(self, mask: np.ndarray, value: int) -> None:
        """Set the cells of a boolean mask to FREE, OCCUPIED or UNKNOWN (hand-built maps)."""
        if value not in (FREE, OCCUPIED, UNKNOWN):
            raise ValueError(f"value must be FREE (0), OCCUPIED (1) or UNKNOWN (2), got {value}")
        self._grid[np.asarray(mask, bool)] = value
        self._traversable.clear()

    @property
    def pixel_stride(self) -> int:
        """The coarsest stride of frames ``integrate`` can take: it reads no other pixels."""
        return math.gcd(self.config.row_step, self.config.column_step)

    def integrate(self, depth: np.ndarray, K: np.ndarray, pose: np.ndarray, stride: int = 1) -> None:
        """Add one depth frame (H, W) m with intrinsics K and camera-to-world pose; or, with
        ``stride``, only every stride-th row and column of such a frame (``Sensor.observe_depth``
        with a stride), which must divide ``row_step`` and ``column_step``."""
        self.mark_frame(self.frame_points(depth, K, pose, stride))

    def frame_points(
        self, depth: np.ndarray, K: np.ndarray, pose: np.ndarray, stride: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """What ``integrate`` marks for a frame: the world xy (N, 2) it frees and the xy (M, 2)
        it marks occupied. They depend on the config and the floor height only, never on the
        grid, so a frame for several maps of one config (a mission's nav map and its ``looked``
        map) is lifted once and marked on each (``mark_frame``)."""
        c = self.config
        if stride < 1 or c.row_step % stride or c.column_step % stride:
            raise ValueError(
                f"stride {stride} must divide row_step {c.row_step} and column_step {c.column_step}"
            )
        a, b, ray = self._pixel_rays(depth.shape, K, stride)
        d = depth[:: c.row_step // stride, :: c.column_step // stride].astype(np.float64)
        cam = np.stack([a * d, b * d, d], -1)
        world = (cam.reshape(-1, 3) @ pose[:3, :3].T + pose[:3, 3]).reshape(cam.shape)
        origin = pose[:3, 3]
        dx, dy = world[..., 0] - origin[0], world[..., 1] - origin[1]
        rng = np.sqrt(dx * dx + dy * dy)  # np.linalg.norm's arithmetic, without its copies
        height = world[..., 2] - self.floor_z
        valid = (d > 0) & (rng <= c.max_range)
        floor = valid & (height < c.floor_margin)
        band = valid & (height >= c.floor_margin) & (height <= c.robot_height + c.floor_margin)
        # per column: free up to the nearest in-band hit, else to the farthest floor hit
        obstacle = np.where(band, rng, np.inf).min(0)
        floor_far = np.where(floor, rng, 0.0).max(0)
        reach = np.where(np.isfinite(obstacle), obstacle - c.resolution, floor_far)
        # the column's azimuth: its ray at the principal row
        direction = (ray @ pose[:3, :3].T)[:, :2]
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-9)
        # the points along each column's azimuth up to its reach, and only those (a column's
        # whole range, then a mask, was most of this function's time): the steps within reach
        # are a prefix of the ascending steps, so each column's are its first ``count`` steps,
        # laid out column by column as ``np.nonzero`` of the mask would give them, by
        # ``np.repeat`` rather than fancy indexing (half the time)
        steps = np.arange(0.0, c.max_range, c.resolution / 2)
        count = (steps[None, :] <= reach[:, None]).sum(1)
        step = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        free = origin[:2] + np.repeat(direction, count, axis=0) * steps[step, None]
        # the band's points by flat index: the same rows as a boolean mask's gather, faster
        return free, np.take(world.reshape(-1, 3), np.flatnonzero(band), axis=0)[:, :2]

    def mark_frame(self, points: tuple[np.ndarray, np.ndarray]) -> None:
        """Mark a frame's ``frame_points`` (of a map with this config and floor height): the
        free ones, then the occupied ones."""
        free, occupied = points
        self._mark(free, FREE)
        self._mark(occupied, OCCUPIED)

    def _pixel_rays(
        self, shape: tuple[int, int], K: np.ndarray, stride: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The subsampled pixels' (u - cx) / fx and (v - cy) / fy, and each column's ray at the
        principal row, in the full frame's pixels (a strided frame's pixel j is the full one's
        stride j): the same for every frame of a camera, so computed once."""
        c = self.config
        key = (shape, c.row_step, c.column_step, stride, K.tobytes())
        if self._rays_key != key:
            h, w = shape
            v, u = np.mgrid[0 : h : c.row_step // stride, 0 : w : c.column_step // stride].astype(np.float64)
            v, u = v * stride, u * stride
            a, b = (u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1]
            ray = np.stack([(u[0] - K[0, 2]) / K[0, 0], np.zeros_like(u[0]), np.ones_like(u[0])], -1)
            self._rays_key, self._rays = key, (a, b, ray)
        return self._rays

    def mark_occupied(self, xy: np.ndarray) -> None:
        """Obstacles felt rather than seen (a bump): the cells of these world points (N, 2)."""
        self._mark(np.asarray(xy, dtype=np.float64).reshape(-1, 2), OCCUPIED)

    def mark_footprint(self, x: float, y: float) -> None:
        """The base stood at (x, y): its footprint is free."""
        # only the window round the disc: the whole grid's centres on every control step were
        # a seventh of a mission's time (same cells, same arithmetic as ``cell_centres``)
        r, spec = self.config.robot_radius, self.spec
        (r0, c0), (r1, c1) = spec.to_cell(np.array([[x - r, y - r], [x + r, y + r]]))
        r0, c0 = max(r0, 0), max(c0, 0)
        r1, c1 = min(r1 + 1, spec.shape[0]), min(c1 + 1, spec.shape[1])
        if r0 >= r1 or c0 >= c1:
            return
        cx = spec.origin[0] + (np.arange(c0, c1) + 0.5) * spec.resolution
        cy = spec.origin[1] + (np.arange(r0, r1) + 0.5) * spec.resolution
        disc = np.hypot(cx[None, :] - x, cy[:, None] - y) <= r
        window = self._grid[r0:r1, c0:c1]
        window[disc & (window != OCCUPIED)] = FREE
        self._traversable.clear()

    def _mark(self, xy: np.ndarray, value: int) -> None:
        if len(xy) == 0:
            return
        # ``spec.to_cell`` and ``spec.contains`` inlined (the same arithmetic): their stacking
        # and re-slicing cost as much as the marking; and flat indices into the grid (created
        # C-contiguous, never replaced), one gather and one scatter rather than 2D ones
        spec = self.spec
        h, w = spec.shape
        col = np.floor((xy[:, 0] - spec.origin[0]) / spec.resolution).astype(np.intp)
        r = np.floor((xy[:, 1] - spec.origin[1]) / spec.resolution).astype(np.intp)
        inside = (r >= 0) & (r < h) & (col >= 0) & (col < w)
        r *= w
        r += col
        flat, grid = r[inside], self._grid.reshape(-1)
        if value == FREE:
            flat = flat[grid[flat] != OCCUPIED]  # occupied is sticky
        grid[flat] = value
        self._traversable.clear()

    # ------------------------------------------------------------------ queries
    def traversable(self, unknown_is_free: bool = False, safety_margin: float | None = None) -> np.ndarray:
        """Cells where the base's centre may be: farther than its radius plus the safety margin
        (the config's, or ``safety_margin``) from every occupied cell, and from every unknown
        cell unless ``unknown_is_free``."""
        key = self._key(unknown_is_free, safety_margin)
        if key not in self._traversable:
            self._traversable[key] = self._clear(self._blocked(self._grid, unknown_is_free), key[1])
        return self._traversable[key]

    def _key(self, unknown_is_free: bool, safety_margin: float | None) -> tuple[bool, float]:
        return unknown_is_free, self.config.safety_margin if safety_margin is None else float(safety_margin)

    @staticmethod
    def _blocked(grid: np.ndarray, unknown_is_free: bool) -> np.ndarray:
        return (grid == OCCUPIED) if unknown_is_free else (grid == OCCUPIED) | (grid == UNKNOWN)

    def _distance(self, blocked: np.ndarray) -> np.ndarray:
        """Per cell, the distance (m) from its centre to the nearest blocked cell's; the grid's
        diagonal everywhere when none is blocked (the transform would measure nothing)."""
        if not blocked.any():
            return np.full(blocked.shape, math.hypot(*blocked.shape) * self.config.resolution)
        return ndimage.distance_transform_edt(~blocked) * self.config.resolution

    def _clear(self, blocked: np.ndarray, margin: float) -> np.ndarray:
        """Cells farther than the base's radius plus ``margin`` from every blocked cell (the
        distances of ``_distance``, measured only up to just past that reach: the same cells)."""
        if not blocked.any():  # no cell to measure from: every cell is clear
            return np.ones(blocked.shape, dtype=bool)
        reach = self.config.robot_radius + margin
        cap = int(math.ceil(reach / self.config.resolution)) + 1
        return capped_distance(blocked, cap) * self.config.resolution > reach

    def clearance(self, unknown_is_free: bool = False) -> np.ndarray:
        """Per cell, the distance (m) to the nearest blocked cell (occupied, and unknown unless
        ``unknown_is_free``; ``_distance``): what ``traversable`` compares with the base's
        radius plus a margin."""
        return self._distance(self._blocked(self._grid, unknown_is_free))

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of a world point; ValueError outside the map."""
        r, c = self.spec.to_cell(np.array([x, y]))
        if not (0 <= r < self.spec.shape[0] and 0 <= c < self.spec.shape[1]):
            raise ValueError(f"({x:.2f}, {y:.2f}) lies outside the navigation map")
        return int(r), int(c)

    def is_traversable(self, x: float, y: float, unknown_is_free: bool = False) -> bool:
        """``traversable_at`` for one point."""
        return bool(self.traversable_at(np.array([[x, y]]), unknown_is_free)[0])

    def traversable_at(
        self, xy: np.ndarray, unknown_is_free: bool = False, safety_margin: float | None = None
    ) -> np.ndarray:
        """Whether each world point (N, 2) is traversable (``traversable``); False off the map.
        Where the whole map's answer is not cached, only the window round the points is
        measured (every cell within the base's reach of a point lies in it, so the answers are
        the same): checking a path at every step would otherwise transform the whole grid
        every time the map changed."""
        cells = self.spec.to_cell(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        on = self.spec.contains(cells)
        out = np.zeros(len(cells), dtype=bool)
        if not on.any():
            return out
        r, c = cells[on, 0], cells[on, 1]
        key = self._key(unknown_is_free, safety_margin)
        if key in self._traversable:
            out[on] = self._traversable[key][r, c]
            return out
        n = int(math.ceil((self.config.robot_radius + key[1]) / self.config.resolution)) + 2
        r0, c0 = max(int(r.min()) - n, 0), max(int(c.min()) - n, 0)
        window = self._grid[r0 : int(r.max()) + n + 1, c0 : int(c.max()) + n + 1]
        out[on] = self._clear(self._blocked(window, unknown_is_free), key[1])[r - r0, c - c0]
        return out

    def nearest_traversable(
        self,
        x: float,
        y: float,
        max_distance: float = 0.5,
        unknown_is_free: bool = False,
        safety_margin: float | None = None,
    ) -> tuple[float, float] | None:
        """(x, y) itself if traversable, else the nearest traversable cell centre within
        ``max_distance`` (a base that brushed an obstacle stands inside its inflation), else None."""
        free = self.traversable(unknown_is_free, safety_margin)
        r, c = self.cell(x, y)
        if free[r, c]:
            return (x, y)
        n = int(np.ceil(max_distance / self.config.resolution))
        r0, c0 = max(r - n, 0), max(c - n, 0)
        window = free[r0 : r + n + 1, c0 : c + n + 1]
        rr, cc = np.nonzero(window)
        if len(rr) == 0:
            return None
        d = np.hypot(rr + r0 - r, cc + c0 - c)
        k = int(np.argmin(d))
        if d[k] * self.config.resolution > max_distance:
            return None
        cx, cy = self.spec.cell_centres()[rr[k] + r0, cc[k] + c0]
        return (float(cx), float(cy))

    def reachable(
        self,
        x: float,
        y: float,
        unknown_is_free: bool = False,
        safety_margin: float | None = None,
        four_connected: bool = False,
    ) -> np.ndarray:
        """Traversable cells connected to (x, y), or to the nearest traversable cell if (x, y)
        is inside an obstacle's inflation (8-connectivity, or 4 as the ``grid`` planner's routes
        with ``four_connected``); empty if none is near."""
        free = self.traversable(unknown_is_free, safety_margin)
        near = self.nearest_traversable(x, y, unknown_is_free=unknown_is_free, safety_margin=safety_margin)
        if near is None:
            return np.zeros_like(free)
        labels, _ = ndimage.label(free, structure=None if four_connected else np.ones((3, 3)))
        r, c = self.cell(*near)
        return labels == labels[r, c]

    def geodesic_from(self, x: float, y: float, unknown_is_free: bool = False) -> np.ndarray:
        """Grid geodesic distance (m) from (x, y) over traversable cells (inf: unreachable)."""
        free = self.traversable(unknown_is_free)
        return geodesic(free, self.spec, self.cell(x, y))[0]

    def counts(self) -> dict[str, int]:
        return {
            "free": int((self.grid == FREE).sum()),
            "occupied": int((self.grid == OCCUPIED).sum()),
            "unknown": int((self.grid == UNKNOWN).sum()),
        }

    def image(self) -> np.ndarray:
        """RGB picture: free white, occupied black, unknown grey; +y up."""
        colours = np.array([[255, 255, 255], [30, 30, 30], [150, 150, 150]], np.uint8)
        return colours[self.grid[::-1]]
