"""Goal candidates: the voxels of a queried class as object hypotheses, each with a goal pose.

Voxels labelled with the class are grouped into connected components (voxels
within ``link`` voxels of each other are connected: a chair's legs and seat are
one object even where a voxel between them was never seen); components one above the other,
the lower mostly under the upper (a table's top and its pedestal, parted by the unseen
shadow under the top), are one object (``merge_stacked``); a component of a class whose
objects stand side by side (``GROUPED``: chairs) that is wider than one object is split into
objects by k-means on its footprint (``split_grouped``). Components smaller
than ``min_voxels`` or less sure than ``min_confidence`` (by size and class: ``ConfidenceBar``) are
dropped as noise, and so are those with no reachable goal (each with its reason,
``DROP_REASONS``). Each hypothesis's footprint (its voxels projected onto the navigation
map) gets a goal pose: the reachable, known-free cell within ``approach`` of the footprint
that is nearest to it (ties go to the cell nearer the robot), facing the hypothesis's
centre; failing that, a cell up to ``FARTHER`` farther (chairs tucked under tables), then one reached
across unknown space, then the fallback margins'. Of these rungs, the first with a cell in sight
of the footprint (``in_sight``: no occupied cell between) gives the goal; a goal behind a wall
cannot see its object, and a stop there is no view point. Only where no rung has such a cell
does the first rung with any cell give it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from nav.navmap import KNOWN_MARGIN, OCCUPIED, NavMap, fallback_margins
from perception.sparse_conv import SparseIndex
from sim.classes import CLASS_NAMES

#: how much farther than ``approach`` a goal may be when nothing nearer is reachable: 0.3 m
#: keeps it within the 1.0 m of a view point
FARTHER = 0.3
#: cells round a hypothesis's footprint that are its own, not blockers of a line of sight to
#: it (``in_sight``): its voxels and the nav map's hits on its surface differ by a cell or two
OWN_CELLS = 2
#: why a cluster of the queried class gave no candidate
DROP_REASONS = ("too_small", "low_confidence", "no_reachable_goal")
#: classes whose objects stand side by side (chairs round a table, touching or a few cm apart,
#: so one component at any link): the largest horizontal extent one object's voxels span
#: (m, along their principal axes). A cluster that spans more is split (``split_grouped``).
#: What one knows of the class, not of any scene: a chair is at most about 0.6 x 0.6 m, 0.8 m
#: across.
GROUPED = {"chair": 0.8}
#: the share of the smaller of two same-class components' voxel columns that must lie under
#: (or over) the other's for the two, apart in height, to be one object (``merge_stacked``)
STACKED_OVERLAP = 0.5
#: classes set in walls, whose objects are flat and upright: the most one object spans along its
#: wall and across it (m, between voxel centres). A doorway's frame is its two jambs and a
#: lintel; through the open doorway the jambs are 0.85-1.0 m apart, farther than any cluster
#: link, and the lintel, above the camera's view from close by, is often not seen. A frame is
#: at most 1.12 m wide (``sim.scenes.config``'s doorway widths plus its jambs), which a 5 cm
#: voxel grid and a noisy depth boundary widen to 1.45 m; it is as deep as the wall plus 4 cm
#: (0.35 m with the same slack). Two doors in one wall plane are at least 0.64 m apart over
#: generated scenes 0-299, so two whole frames together span at least 2.6 m and are never
#: merged. What one knows of the class, as ``GROUPED``.
IN_WALL = {"door": (1.45, 0.35)}


@dataclass(frozen=True)
class ConfidenceBar:
    """The mean class probability a cluster needs to give a candidate: ``small`` below
    ``large_size`` voxels, ``large`` from it on (``large_size`` None: ``small`` for every size).
    A big cluster's mean is diluted by its boundary voxels, which it shares with neighbouring
    objects, while a small cluster is most often a fragment of the wrong class; so a big one
    may be held to a lower bar. ``classes``: (class, bar) pairs for classes held to a bar of
    their own (one without ``classes``), since what "small" and "unsure" mean depends on the
    class: a whole chair or toilet is as big as a fragment of a bed, and a rare class with few
    look-alikes needs less certainty than a common one. All are chosen on validation
    (``envs.tuning``)."""

    small: float
    large: float | None = None
    large_size: int | None = None
    classes: tuple[tuple[str, ConfidenceBar], ...] = ()

    def __post_init__(self) -> None:
        for name, v in (("small", self.small), ("large", self.large)):
            number = not isinstance(v, bool) and isinstance(v, int | float)
            if v is not None and not (number and 0.0 <= v <= 1.0):
                raise ValueError(f"min_confidence {name} must be in [0, 1], got {v!r}")
        if (self.large is None) != (self.large_size is None):
            raise ValueError("min_confidence: give large and large_size together, or neither")
        if self.large_size is not None and (isinstance(self.large_size, bool) or self.large_size < 1):
            raise ValueError(f"min_confidence large_size must be a voxel count >= 1, got {self.large_size!r}")
        names = [cls for cls, _ in self.classes]
        if len(set(names)) != len(names) or names != sorted(names):
            raise ValueError(f"min_confidence classes: each class once, in name order, got {names}")
        for cls, bar in self.classes:
            class_id(cls)  # names the unknown class
            if not isinstance(bar, ConfidenceBar) or bar.classes:
                raise ValueError(f"min_confidence classes: {cls}'s bar must have no classes of its own")

    def for_class(self, cls: str) -> ConfidenceBar:
        """The bar clusters of ``cls`` are held to: its own where ``classes`` gives one."""
        own = dict(self.classes).get(cls)
        if own is not None:
            return own
        return ConfidenceBar(self.small, self.large, self.large_size) if self.classes else self

    def __call__(self, size: int, cls: str | None = None) -> float:
        """The bar for a cluster of ``size`` voxels (of class ``cls``, where classes differ)."""
        # called per cluster, and per candidate and bar in the chooser's replay: look the class
        # up in place rather than build its bar (``for_class``) each time
        bar = next((own for name, own in self.classes if name == cls), self)
        return bar.large if bar.large_size is not None and size >= bar.large_size else bar.small

    def as_json(self) -> float | dict:
        """A number for a flat bar, else ``{small, large, large_size}`` (and ``classes``: each
        class's own bar, in the same form)."""
        if self.large_size is None and not self.classes:
            return self.small
        out = {"small": self.small, "large": self.large, "large_size": self.large_size}
        if self.classes:
            out["classes"] = {cls: bar.as_json() for cls, bar in self.classes}
        return out


def confidence_bar(value) -> ConfidenceBar:
    """A ``ConfidenceBar`` from itself, a number (one bar for every size) or its JSON dict."""
    if isinstance(value, ConfidenceBar):
        return value
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"small", "large", "large_size", "classes"})
        if unknown or "small" not in value:
            keys = "{small, large, large_size[, classes]}"
            raise ValueError(f"min_confidence: a number or {keys}, got {value!r}")
        classes = value.get("classes") or {}
        if not isinstance(classes, dict):
            raise ValueError(f"min_confidence classes: a class -> bar mapping, got {classes!r}")
        own = tuple((cls, confidence_bar(bar)) for cls, bar in sorted(classes.items()))
        return ConfidenceBar(value["small"], value.get("large"), value.get("large_size"), own)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"min_confidence must be a number in [0, 1], got {value!r}")
    return ConfidenceBar(float(value))


@dataclass
class GoalCandidate:
    """One object hypothesis of class ``cls`` and where to stop for it; ``dropped`` names the
    reason (``DROP_REASONS``) when it is not a candidate."""

    cls: str
    voxels: np.ndarray  # indices into the semantic map's voxels
    centre: np.ndarray  # (3,) mean voxel centre, world
    size: int  # voxels
    confidence: float  # mean probability of the class over the voxels
    goal: tuple[float, float, float] | None  # x, y, yaw; None when no reachable cell is near
    dropped: str | None = None

    @property
    def reachable(self) -> bool:
        return self.goal is not None


def class_id(name: str) -> int:
    """ScanNet class index of a class name; ValueError naming the known ones otherwise."""
    if name not in CLASS_NAMES:
        raise ValueError(f"unknown class {name!r}; known: {', '.join(CLASS_NAMES)}")
    return CLASS_NAMES.index(name)


def cluster_voxels(coords: np.ndarray, link: int = 2) -> np.ndarray:
    """Component label per voxel (N,), voxels within ``link`` voxels (Chebyshev) connected."""
    if len(coords) == 0:
        return np.zeros(0, np.int64)
    index = SparseIndex(coords)
    src, dst = [], []
    # offset -o links the same voxels as o, and the components are the undirected graph's:
    # the offsets before (0, 0, 0) find every link, in half the lookups
    offsets = list(itertools.product(range(-link, link + 1), repeat=3))
    for offset in offsets[: len(offsets) // 2]:
        j = index.lookup(coords + np.asarray(offset))
        hit = np.flatnonzero(j >= 0)
        src.append(hit)
        dst.append(j[hit])
    n = len(coords)
    src, dst = np.concatenate(src), np.concatenate(dst)
    graph = coo_matrix((np.ones(len(src)), (src, dst)), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def merge_stacked(coords: np.ndarray, comp: np.ndarray, overlap: float = STACKED_OVERLAP) -> np.ndarray:
    """Component labels (N,) with stacked components merged. Two components are stacked when
    their height ranges do not meet (one lies wholly above the other) and at least ``overlap``
    of the smaller's (x, y) voxel columns are also columns of the other: a table top seen from
    above and its pedestal seen from the side, which the unseen space under the top parts by
    more than the cluster link. Side-by-side objects share height, so they are never merged
    here (touching chairs stay apart for ``split_grouped``). ``coords`` (N, 3) integer voxels."""
    if len(comp) == 0:
        return comp
    comp = np.unique(comp, return_inverse=True)[1].ravel()
    n = int(comp.max()) + 1
    z_lo = np.full(n, np.iinfo(np.int64).max)
    z_hi = np.full(n, np.iinfo(np.int64).min)
    np.minimum.at(z_lo, comp, coords[:, 2])
    np.maximum.at(z_hi, comp, coords[:, 2])
    columns = np.unique(np.stack([coords[:, 0], coords[:, 1], comp], 1), axis=0)  # (x, y, comp)
    n_columns = np.bincount(columns[:, 2], minlength=n)
    # pairs of components sharing a column: the rows of one column are adjacent once sorted
    src, dst = [], []
    for shift in range(1, int(np.unique(columns[:, :2], axis=0, return_counts=True)[1].max())):
        same = (columns[shift:, 0] == columns[:-shift, 0]) & (columns[shift:, 1] == columns[:-shift, 1])
        src.append(columns[:-shift, 2][same])
        dst.append(columns[shift:, 2][same])
    if not src:
        return comp
    pairs = np.stack([np.concatenate(src), np.concatenate(dst)], 1)
    pairs, shared = np.unique(pairs, axis=0, return_counts=True)  # shared: columns per pair
    a, b = pairs[:, 0], pairs[:, 1]
    apart = (z_lo[a] > z_hi[b]) | (z_lo[b] > z_hi[a])
    under = shared >= overlap * np.minimum(n_columns[a], n_columns[b])
    keep = apart & under
    graph = coo_matrix((np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(n, n))
    return connected_components(graph, directed=False)[1][comp]


def merge_in_wall(xyz: np.ndarray, comp: np.ndarray, span: float, depth: float) -> np.ndarray:
    """Component labels (N,) with components of one flat object in a wall merged: two are one
    object when their height ranges meet and, for one horizontal axis as the wall's normal,
    both together lie within ``depth`` across the wall and within ``span`` along it (a door
    frame's jambs, ``IN_WALL``). Merges chain (a jamb, the lintel, the other jamb), but every
    merge is checked on the merged boxes, so a chain never grows wider than one object.
    ``xyz`` (N, 3) voxel centres in metres."""
    if len(comp) == 0:
        return comp
    comp = np.unique(comp, return_inverse=True)[1].ravel()
    n = int(comp.max()) + 1
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    np.minimum.at(lo, comp, xyz)
    np.maximum.at(hi, comp, xyz)
    parent = np.arange(n)
    # few components of one class per map (doors: under 20), so all pairs are cheap; greedy
    # largest-first so the widest boxes, the likeliest whole frames, absorb their fragments
    order = np.argsort(-np.bincount(comp, minlength=n), kind="stable")
    for i, j in itertools.combinations(order, 2):
        a, b = parent[i], parent[j]
        if a == b or lo[a, 2] > hi[b, 2] or lo[b, 2] > hi[a, 2]:
            continue
        u_lo, u_hi = np.minimum(lo[a], lo[b]), np.maximum(hi[a], hi[b])
        extent = u_hi[:2] - u_lo[:2]
        if (extent[0] <= depth and extent[1] <= span) or (extent[1] <= depth and extent[0] <= span):
            parent[parent == b] = a
            lo[a], hi[a] = u_lo, u_hi
    return np.unique(parent[comp], return_inverse=True)[1].ravel()


def split_grouped(xy: np.ndarray, extent: float) -> np.ndarray:
    """Part label per point (N,) of one cluster's horizontal voxel centres ``xy`` (N, 2): a
    cluster that spans more than ``extent`` along its principal axes is cut in two by k-means
    (seeded, so a mission repeats), and so is each part, until every part spans at most
    ``extent``. Bisection rather than one k-means with k guessed from the footprint: a chair
    seen from one side leaves a fraction of its footprint, so areas undercount."""
    from scipy.cluster.vq import kmeans2

    part = np.zeros(len(xy), np.int64)
    todo, done = [np.arange(len(xy))], 0
    while todo:
        members = todo.pop()
        p = xy[members] - xy[members].mean(0)
        span = np.ptp(p @ np.linalg.svd(p, full_matrices=False)[2].T, 0).max() if len(p) > 2 else 0.0
        if span <= extent:
            part[members] = done
            done += 1
            continue
        halves = kmeans2(p.astype(np.float64), 2, minit="++", seed=0)[1]
        if halves.min() == halves.max():  # no cut found (coincident points): one part
            part[members] = done
            done += 1
            continue
        todo += [members[halves == 0], members[halves == 1]]
    return part


def in_sight(cells: np.ndarray, navmap: NavMap, footprint: np.ndarray) -> np.ndarray:
    """The ``cells`` (bool grid) from which a straight line reaches ``footprint``'s outline
    (bool grid) across no cell the nav map holds as occupied, apart from the footprint's own
    (grown by ``OWN_CELLS``). The robot's map has no heights, so a low table between counts as
    a blocker too: a goal in sight is preferred, never required (``goal_candidates``)."""
    from sim.scenes.navigability import visible_cells

    out = np.zeros(navmap.spec.shape, bool)
    if not cells.any() or not footprint.any():
        return out
    # a line between two cells never leaves their bounding box: cast on that window only
    rows, cols = np.nonzero(cells | footprint)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    window = np.s_[r0:r1, c0:c1]
    sub = navmap.spec.window(r0, r1, c0, c1)
    own = footprint[window]
    blockers = (navmap.grid[window] == OCCUPIED) & ~ndimage.binary_dilation(own, iterations=OWN_CELLS)
    targets = sub.cell_centres()[own & ~ndimage.binary_erosion(own)]
    out[window] = visible_cells(cells[window], blockers, sub, targets)
    return out


def _first_in_sight(rungs, navmap: NavMap, footprint: np.ndarray) -> np.ndarray:
    """The cells in sight (``in_sight``) of the first rung that has any; failing that, the
    first rung with any cell at all (all False where none has one)."""
    first = None
    for ok in rungs:
        if not ok.any():
            continue
        seen = in_sight(ok, navmap, footprint)
        if seen.any():
            return seen
        if first is None:
            first = ok
    return first if first is not None else np.zeros(navmap.spec.shape, bool)


def _reachable_from(
    navmap: NavMap, robot_xy: tuple[float, float], tight_margin: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """The cells a goal may take, on known floor and across unknown space: those the map's own
    inflation joins to the robot.

    Where that inflation closes round the robot (it drove into a pocket on a thin margin, as by
    the end of a sofa against a wall), the known floor is the inflated map's floor that known
    free space at ``KNOWN_MARGIN`` joins it to: the fallbacks drive it out that way. Without it
    the known rungs were empty, and across unknown space, through a wall the pocket hid, the
    goals went outside the apartment (fresh scene 11002). Across unknown space it is then the
    floor joined to that known floor."""
    reachable = navmap.reachable(*robot_xy)
    if reachable.any() or tight_margin is None:
        # where known free space does not reach an object, a goal across unknown (never seen,
        # never hit) space is the next best: the robot maps it on the way
        return reachable, navmap.reachable(*robot_xy, unknown_is_free=True)
    reachable = navmap.traversable() & navmap.reachable(*robot_xy, safety_margin=KNOWN_MARGIN)
    labels = ndimage.label(navmap.traversable(unknown_is_free=True), structure=np.ones((3, 3)))[0]
    joined = np.unique(labels[reachable])
    return reachable, np.isin(labels, joined[joined > 0])


class _Approach:
    """Goal poses from which to look at objects, for a robot at ``robot_xy`` on ``navmap`` as it
    is now (the module docstring's rungs); the reachable regions are computed once, for every
    object asked about."""

    def __init__(self, navmap: NavMap, robot_xy, approach: float, tight_margin: float | None):
        self.navmap, self.robot_xy = navmap, robot_xy
        self.approach, self.tight_margin = approach, tight_margin
        try:
            self.reachable, self.reachable_unknown = _reachable_from(navmap, robot_xy, tight_margin)
        except ValueError:
            self.reachable = self.reachable_unknown = np.zeros(navmap.spec.shape, bool)
        self.fallbacks = {}  # fallback_margins' rung -> its reachable cells, computed when first needed
        self.cell_xy = navmap.spec.cell_centres()
        self._robot_distance = None  # ``robot_distance``, computed for the first object asked about

    def robot_distance(self) -> np.ndarray:
        """Each cell centre's distance (m) to the robot (the same for every object asked about)."""
        if self._robot_distance is None:
            (x, y), cell_xy = self.robot_xy, self.cell_xy
            self._robot_distance = np.hypot(cell_xy[..., 0] - x, cell_xy[..., 1] - y)
        return self._robot_distance

    def rungs(self, dist):
        """The cells each rung offers, ``dist`` (m) from the footprint."""
        yield self.reachable & (dist <= self.approach)
        # crowded objects (a chair at a desk): accept a farther goal
        yield self.reachable & (dist <= self.approach + FARTHER)
        yield self.reachable_unknown & (dist <= self.approach + FARTHER)
        for rung in fallback_margins(self.tight_margin):  # behind a gap the margin closes
            if rung not in self.fallbacks:
                margin, unknown = rung
                self.fallbacks[rung] = self.navmap.reachable(
                    *self.robot_xy, unknown_is_free=unknown, safety_margin=margin
                )
            yield self.fallbacks[rung] & (dist <= self.approach + FARTHER)

    def __call__(self, points: np.ndarray) -> tuple[float, float, float] | None:
        """The goal (x, y, yaw) for the object whose voxel centres are ``points`` (N, 3), facing
        their mean; None when no rung has a cell."""
        spec = self.navmap.spec
        footprint = np.zeros(spec.shape, bool)
        cells = spec.to_cell(points[:, :2])
        inside = spec.contains(cells)
        footprint[cells[inside, 0], cells[inside, 1]] = True
        if not footprint.any():
            return None
        # the distance to the footprint on the window round it that every rung lies in (all
        # the footprint is in there, so the same distances): the whole map's transform per
        # object was most of this function's time; infinite beyond, which no rung takes
        pad = int(math.ceil((self.approach + FARTHER) / spec.resolution)) + 1
        rows, cols = cells[inside, 0], cells[inside, 1]
        window = np.s_[
            max(int(rows.min()) - pad, 0) : int(rows.max()) + pad + 1,
            max(int(cols.min()) - pad, 0) : int(cols.max()) + pad + 1,
        ]
        dist = np.full(spec.shape, np.inf)
        dist[window] = ndimage.distance_transform_edt(~footprint[window]) * spec.resolution
        ok = _first_in_sight(self.rungs(dist), self.navmap, footprint)
        if not ok.any():
            return None
        cell_xy = self.cell_xy
        score = np.where(ok, dist + 0.05 * self.robot_distance(), np.inf)
        r, col = np.unravel_index(int(np.argmin(score)), score.shape)
        x, y = cell_xy[r, col]
        centre = points.mean(0)
        return (float(x), float(y), math.atan2(centre[1] - y, centre[0] - x))


def approach_goal(
    navmap: NavMap,
    points: np.ndarray,
    robot_xy: tuple[float, float],
    approach: float = 0.7,
    tight_margin: float | None = None,
) -> tuple[float, float, float] | None:
    """The goal pose (x, y, yaw) ``goal_candidates`` gives an object whose voxel centres are
    ``points`` (N, 3), for a robot at ``robot_xy`` on ``navmap`` as it is now; None when no cell
    is reachable. For choosing a cluster's goal again after the map or the robot has moved."""
    return _Approach(navmap, robot_xy, approach, tight_margin)(np.asarray(points, float))


def goal_candidates(
    semantic_map,
    navmap: NavMap,
    cls: str,
    robot_xy: tuple[float, float],
    labels: np.ndarray | None = None,
    probabilities: np.ndarray | None = None,
    min_voxels: int = 40,
    min_confidence: float | ConfidenceBar = 0.0,
    approach: float = 0.7,
    link: int = 2,
    with_dropped: bool = False,
    tight_margin: float | None = None,
) -> list[GoalCandidate]:
    """Object hypotheses of ``cls`` in the map, most confident first.

    labels, probabilities: per-voxel labels (N,) and class probabilities (N, C) to use
    (default: the map's lifted ones; pass refined ones to use the 3D network).
    robot_xy: where the robot is: goals must be reachable from there on the nav map.
    min_voxels, min_confidence: clusters smaller, or whose mean probability of ``cls`` is
    lower (a number, or a ``ConfidenceBar`` by cluster size), are noise and give no
    candidate; so are clusters with no reachable goal.
    with_dropped: also return those clusters, after the candidates, each with its ``dropped``
    reason (and no goal).
    tight_margin: when no goal is reachable on the map's own inflation, one reachable on the
    map inflated by the base's radius plus this only, then on known free space inflated by the
    radius plus ``KNOWN_MARGIN`` (``nav.navmap.fallback_margins``; None: never).
    """
    k = class_id(cls)
    if approach <= 0:
        raise ValueError(f"approach must be positive, got {approach}")
    bar = confidence_bar(min_confidence)
    if len(semantic_map) == 0:
        raise ValueError("the semantic map is empty: map the scene before asking for goals")
    labels = semantic_map.labels() if labels is None else np.asarray(labels)
    probs = semantic_map.probabilities() if probabilities is None else np.asarray(probabilities)
    if len(labels) != len(semantic_map) or len(probs) != len(semantic_map):
        raise ValueError(f"labels / probabilities must have one row per voxel ({len(semantic_map)})")
    idx = np.flatnonzero(labels == k)
    if len(idx) == 0:
        return []
    from perception.semantic_map import unpack

    coords = unpack(semantic_map.keys[idx])
    comp = merge_stacked(coords, cluster_voxels(coords, link))
    centres = semantic_map.centres()
    if cls in IN_WALL:  # a door frame's jambs, parted by its open doorway: one door
        comp = merge_in_wall(centres[idx], comp, *IN_WALL[cls])
    if cls in GROUPED:  # one component per group of touching chairs: split it into chairs
        parts = np.zeros_like(comp)
        for c in np.unique(comp):
            at = comp == c
            parts[at] = split_grouped(centres[idx[at], :2], GROUPED[cls])
        comp = np.unique(np.stack([comp, parts], 1), axis=0, return_inverse=True)[1].ravel()
    approach_to = _Approach(navmap, robot_xy, approach, tight_margin)
    out, dropped = [], []
    for c in np.unique(comp):
        members = idx[comp == c]
        confidence = float(probs[members, k].mean())
        centre = centres[members].mean(0)
        reason = "too_small" if len(members) < min_voxels else None
        reason = reason or ("low_confidence" if confidence < bar(len(members), cls) else None)
        if reason:
            dropped.append(GoalCandidate(cls, members, centre, len(members), confidence, None, reason))
            continue
        goal = approach_to(centres[members])
        candidate = GoalCandidate(cls, members, centre, len(members), confidence, goal)
        if goal is None:
            candidate.dropped = "no_reachable_goal"
            dropped.append(candidate)
        else:
            out.append(candidate)
    out.sort(key=lambda g: -g.confidence)
    return out + sorted(dropped, key=lambda g: -g.size) if with_dropped else out
