"""Frontier-based exploration (Yamauchi 1997) on the robot's own nav map.

A frontier is a free cell next to unknown space; 8-connected frontier cells form
a frontier region, and regions smaller than ``min_cells`` are ignored (gaps
between observed floor cells, not openings). The next goal is the nearest
region (grid geodesic over space the base may enter, unknown counted as free) at
its reachable cell nearest to its centroid (a region whose middle lies beside
furniture is still entered from its reachable side). A region the base cannot
enter at all (a pocket behind a bed, narrower than the inflated base) is looked
into once, from the reachable cell nearest to its centroid within ``look_radius``,
unless the robot has already looked around from within that radius. The
robot drives there with the same planner as everywhere, looks around, and repeats
until no region is left or the budget is spent.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from nav.navmap import FREE, UNKNOWN, NavMap
from sim.scenes.navigability import geodesic


def frontier_regions(navmap: NavMap, min_cells: int = 8) -> list[np.ndarray]:
    """(K, 2) (row, col) cells of each frontier region of at least ``min_cells`` cells."""
    grid = navmap.grid
    near_unknown = ndimage.binary_dilation(grid == UNKNOWN, structure=np.ones((3, 3)))
    frontier = (grid == FREE) & near_unknown
    labels, n = ndimage.label(frontier, structure=np.ones((3, 3)))
    return [r for r in _label_cells(labels, n) if len(r) >= min_cells]


def _label_cells(labels: np.ndarray, n: int) -> list[np.ndarray]:
    """The cells of each label 1..n of ``ndimage.label``, each as ``np.argwhere(labels == k)``
    gives them (row-major, the same layout), from one pass over the grid rather than one per
    label."""
    cells = ndimage.value_indices(labels, ignore_value=0)
    return [np.transpose(cells[k]) for k in range(1, n + 1)]


def unlooked_regions(
    navmap: NavMap, looked: NavMap, min_cells: int = 8, min_area: float = 1.0
) -> list[np.ndarray]:
    """(K, 2) cells of each frontier region of ``looked`` (a nav map of the look-arounds' frames
    alone, on ``navmap``'s grid) that borders floor which ``navmap`` holds as free but no look
    took in, in patches of at least ``min_area`` m^2. The nav map also takes the depth sensed
    while driving, which clears its frontiers, so a room driven through is never looked at
    (fresh scene 10702: a living room, and its door); these regions lead back there."""
    if looked.spec != navmap.spec:
        raise ValueError("looked must be on navmap's grid")
    unseen = (navmap.grid == FREE) & (looked.grid == UNKNOWN)
    labels, n = ndimage.label(unseen, structure=np.ones((3, 3)))
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    big = np.flatnonzero(sizes * navmap.spec.resolution**2 >= min_area)
    patches = np.isin(labels, big[big > 0])
    edge = (looked.grid == FREE) & ndimage.binary_dilation(patches, structure=np.ones((3, 3)))
    labels, n = ndimage.label(edge, structure=np.ones((3, 3)))
    return [r for r in _label_cells(labels, n) if len(r) >= min_cells]


def next_frontier(
    navmap: NavMap,
    robot_xy: tuple[float, float],
    visited: list[tuple[float, float]] = (),
    min_cells: int = 8,
    visited_radius: float = 0.75,
    margin: int = 10,
    look_radius: float = 2.5,
    safety_margin: float | None = None,
    unknown_is_free: bool = True,
    regions: list[np.ndarray] | None = None,
) -> tuple[float, float] | None:
    """World xy of the next frontier goal, or None when every reachable frontier is explored.
    Frontier cells within ``visited_radius`` of an earlier goal are skipped: looking from there
    did not uncover them (floor hidden under furniture, or too close to a level camera).
    ``safety_margin``: reachability on the map inflated by this margin instead of its own;
    ``unknown_is_free``: whether the base may reach a frontier across unknown space;
    ``regions``: the frontier regions to choose from (default: ``frontier_regions(navmap,
    min_cells)``), e.g. ``unlooked_regions``; reachability is always ``navmap``'s."""
    if regions is None:
        regions = frontier_regions(navmap, min_cells)
    if not regions:
        return None
    free = navmap.traversable(unknown_is_free=unknown_is_free, safety_margin=safety_margin)
    start = navmap.nearest_traversable(
        *robot_xy, unknown_is_free=unknown_is_free, safety_margin=safety_margin
    )
    if start is None:
        return None
    # geodesics on the known part of the map only (plus a margin): the rest is unknown anyway
    known = np.argwhere(navmap.grid != UNKNOWN)
    (r0, c0), (r1, c1) = np.maximum(known.min(0) - margin, 0), known.max(0) + margin + 1
    window = free[r0:r1, c0:c1]
    spec = navmap.spec
    sub = spec.window(r0, r1, c0, c1)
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
        else:  # no way in: look into it once, from the nearest reachable cell near it
            cx, cy = centres[int(round(centroid[0])), int(round(centroid[1]))]
            if any(np.hypot(vx - cx, vy - cy) <= look_radius for vx, vy in visited):
                continue
            gap = np.hypot(window_xy[..., 0] - cx, window_xy[..., 1] - cy)
            near = lookout & (gap <= look_radius)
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


def across_gap(
    navmap: NavMap,
    robot_xy: tuple[float, float],
    tight_margin: float,
    visited: list[tuple[float, float]] = (),
    min_cells: int = 40,
    frontier_radius: float = 1.0,
) -> tuple[float, float] | None:
    """World xy of the next place to explore across a gap that even ``tight_margin`` closes, or
    None: the nearest cell, through known free space at ``nav.navmap.KNOWN_MARGIN``, of known
    floor that the base cannot reach at ``tight_margin`` but could go on exploring from (it is
    traversable there), in a region of at least ``min_cells`` such cells that lies within
    ``frontier_radius`` of a frontier and holds none of the ``visited`` places. Occupied cells
    are whole cells, so the map can make a gap look up to a cell narrower than it is; the
    frontiers beyond such a gap are reached by no other search (their cells border unknown
    space, which blocks at this margin, so ``next_frontier`` cannot ask for them)."""
    from nav.navmap import KNOWN_MARGIN

    start = navmap.nearest_traversable(*robot_xy, unknown_is_free=False, safety_margin=KNOWN_MARGIN)
    if start is None:
        return None
    # 4-connected: the grid planner that crosses the gap steps between edge-sharing cells
    known = navmap.reachable(*start, unknown_is_free=False, safety_margin=KNOWN_MARGIN, four_connected=True)
    thin = navmap.reachable(*robot_xy, unknown_is_free=True, safety_margin=tight_margin)
    far = known & ~thin & navmap.traversable(unknown_is_free=False, safety_margin=tight_margin)
    regions = frontier_regions(navmap)
    if not far.any() or not regions:
        return None
    frontier = np.zeros(far.shape, bool)
    for cells in regions:
        frontier[cells[:, 0], cells[:, 1]] = True
    spec = navmap.spec
    near = ndimage.distance_transform_edt(~frontier) * spec.resolution <= frontier_radius
    labels, n = ndimage.label(far, structure=np.ones((3, 3)))
    been = spec.to_cell(np.asarray(visited, dtype=np.float64).reshape(-1, 2))
    been = {int(labels[r, c]) for r, c in been if spec.contains(np.array([r, c])) and labels[r, c]}
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    ahead = np.bincount(labels[near].ravel(), minlength=n + 1)
    keep = [k for k in range(1, n + 1) if sizes[k] >= min_cells and ahead[k] and k not in been]
    if not keep:
        return None
    targets = np.isin(labels, keep)
    # the geodesic on the window of the known region only
    rows, cols = np.nonzero(known)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    sub = spec.window(r0, r1, c0, c1)
    sr, sc = navmap.cell(*start)
    dist = geodesic(known[r0:r1, c0:c1], sub, (sr - r0, sc - c0))[0]
    dist = np.where(targets[r0:r1, c0:c1], dist, np.inf)
    if not np.isfinite(dist).any():
        return None
    r, c = np.unravel_index(int(np.argmin(dist)), dist.shape)
    x, y = spec.cell_centres()[r + r0, c + c0]
    return float(x), float(y)
