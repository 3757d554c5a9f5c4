"""Frontier-based exploration (Yamauchi 1997) on the robot's own nav map.

A frontier is a free cell next to unknown space; 8-connected frontier cells form
a frontier region, and regions smaller than ``min_cells`` are ignored (gaps
between observed floor cells, not openings). The next goal is the nearest
region (grid geodesic over space the base may enter, unknown counted as free) at
its reachable cell nearest to its centroid (a region whose middle lies beside
furniture is still entered from its reachable side). A region the base cannot
enter at all (a pocket behind a bed, narrower than the inflated base) is looked
into once, from the reachable cell nearest to its centroid within ``look_radius`` that
sees it (no occupied cell of the map between them), unless the robot has already looked
around from a viewpoint within that radius that sees it: a viewpoint behind a wall has
not looked into the room on its other side. The
robot drives there with the same planner as everywhere, looks around, and repeats
until no region is left or the budget is spent.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from nav.navmap import FREE, OCCUPIED, UNKNOWN, NavMap
from sim.scenes.navigability import GridSpec, geodesic


def frontier_regions(navmap: NavMap, min_cells: int = 8) -> list[np.ndarray]:
    """(K, 2) (row, col) cells of each frontier region of at least ``min_cells`` cells."""
    grid = navmap.grid
    near_unknown = ndimage.binary_dilation(grid == UNKNOWN, structure=np.ones((3, 3)))
    frontier = (grid == FREE) & near_unknown
    labels, n = ndimage.label(frontier, structure=np.ones((3, 3)))
    regions = [np.argwhere(labels == k) for k in range(1, n + 1)]
    return [r for r in regions if len(r) >= min_cells]


def sees(navmap: NavMap, xy: np.ndarray, target: tuple[float, float], clearance: float = 0.15) -> np.ndarray:
    """Whether each world point (N, 2) has a line of sight to ``target`` on the nav map: no
    occupied cell on the segment, sampled every half cell, up to ``clearance`` short of the
    target (a frontier's centroid may lie beside the furniture that hides it)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    spec = navmap.spec
    delta = np.asarray(target, dtype=np.float64) - xy
    length = np.hypot(delta[:, 0], delta[:, 1])
    n = max(2, int(np.ceil((length.max(initial=0.0) - clearance) / (spec.resolution / 2))) + 1)
    reach = np.clip(1.0 - clearance / np.maximum(length, 1e-9), 0.0, 1.0)
    t = np.linspace(0.0, 1.0, n)[None, :] * reach[:, None]
    pts = xy[:, None, :] + t[..., None] * delta[:, None, :]
    cells = spec.to_cell(pts)
    on = spec.contains(cells)
    blocked = np.zeros(on.shape, bool)
    blocked[on] = navmap.grid[cells[on][:, 0], cells[on][:, 1]] == OCCUPIED
    return ~blocked.any(1)


def next_frontier(
    navmap: NavMap,
    robot_xy: tuple[float, float],
    visited: list[tuple[float, float]] = (),
    min_cells: int = 8,
    visited_radius: float = 0.75,
    margin: int = 10,
    look_radius: float = 2.5,
    safety_margin: float | None = None,
    look_needs_sight: bool = True,
) -> tuple[float, float] | None:
    """World xy of the next frontier goal, or None when every reachable frontier is explored.
    Frontier cells within ``visited_radius`` of an earlier goal are skipped: looking from there
    did not uncover them (floor hidden under furniture, or too close to a level camera).
    ``safety_margin``: reachability on the map inflated by this margin instead of its own.
    ``look_needs_sight`` False: the rule before sight was checked, where any viewpoint within
    ``look_radius`` of a pocket had looked into it and any reachable cell there may look."""
    regions = frontier_regions(navmap, min_cells)
    if not regions:
        return None
    free = navmap.traversable(unknown_is_free=True, safety_margin=safety_margin)
    start = navmap.nearest_traversable(*robot_xy, unknown_is_free=True, safety_margin=safety_margin)
    if start is None:
        return None
    # geodesics on the known part of the map only (plus a margin): the rest is unknown anyway
    known = np.argwhere(navmap.grid != UNKNOWN)
    (r0, c0), (r1, c1) = np.maximum(known.min(0) - margin, 0), known.max(0) + margin + 1
    window = free[r0:r1, c0:c1]
    spec = navmap.spec
    sub = GridSpec(
        (spec.origin[0] + c0 * spec.resolution, spec.origin[1] + r0 * spec.resolution),
        spec.resolution,
        window.shape,
    )
    sr, sc = navmap.cell(*start)
    dist = geodesic(window, sub, (sr - r0, sc - c0))[0]
    best, best_d = None, np.inf
    centres = spec.cell_centres()
    window_xy = centres[r0:r1, c0:c1]
    lookout = np.isfinite(dist)  # reachable cells not yet looked around from
    for vx, vy in visited:
        lookout &= np.hypot(window_xy[..., 0] - vx, window_xy[..., 1] - vy) > visited_radius
    for cells in regions:
        ok = free[cells[:, 0], cells[:, 1]]
        xy = centres[cells[:, 0], cells[:, 1]]
        for vx, vy in visited:
            ok &= np.hypot(xy[:, 0] - vx, xy[:, 1] - vy) > visited_radius
        cells = cells[ok]
        if len(cells) == 0:
            continue
        centroid = cells.mean(0)
        inside = (cells[:, 0] >= r0) & (cells[:, 0] < r1) & (cells[:, 1] >= c0) & (cells[:, 1] < c1)
        d = np.full(len(cells), np.inf)
        d[inside] = dist[cells[inside, 0] - r0, cells[inside, 1] - c0]
        reachable = np.isfinite(d)
        if reachable.any():
            cells, d = cells[reachable], d[reachable]
            k = int(np.argmin(np.linalg.norm(cells - centroid, axis=1)))
            target, target_d = cells[k], d[k]
        else:  # no way in: look into it once, from the nearest reachable cell that sees it
            cx, cy = centres[int(round(centroid[0])), int(round(centroid[1]))]
            seen_from = [(vx, vy) for vx, vy in visited if np.hypot(vx - cx, vy - cy) <= look_radius]
            if seen_from and (not look_needs_sight or sees(navmap, np.array(seen_from), (cx, cy)).any()):
                continue
            gap = np.hypot(window_xy[..., 0] - cx, window_xy[..., 1] - cy)
            near = lookout & (gap <= look_radius)
            if near.any() and look_needs_sight:
                near[near] = sees(navmap, window_xy[near], (cx, cy))
            if not near.any():
                continue
            k = np.unravel_index(int(np.argmin(np.where(near, gap, np.inf))), gap.shape)
            target, target_d = np.array([k[0] + r0, k[1] + c0]), dist[k]
        if target_d < best_d:
            best, best_d = target, target_d
    if best is None or not np.isfinite(best_d):
        return None
    x, y = centres[best[0], best[1]]
    return float(x), float(y)
