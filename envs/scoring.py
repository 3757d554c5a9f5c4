"""Scoring against ground truth (the task's answer key; the robot never sees it).

Goal regions are Habitat's view points: the free cells (for the robot's radius less
``FREE_SPACE_SLACK``) within ``SUCCESS_DISTANCE`` (1.0 m) of an instance's outline that see
the instance along a straight line at camera height on the ground-truth map.
``SceneGoals.region`` is the one definition: missions, the env's success and reward and the
episode generator's ``view_points`` all call it.

A goal candidate corresponds to instance i when its cluster is made of i (at least
``CLUSTER_SHARE`` of its voxel centres lie in i's ground-truth box grown by
``EXTENT_MARGIN``) and its stop lies in i's goal region. Its ``verdict``:

- ``no_stop``: the robot never stopped for it (no reachable goal);
- ``wrong_object``: its cluster is not made of an instance of the queried class;
- ``duplicate``: its cluster's instance was claimed by an earlier valid candidate;
- ``stop_outside``: its cluster's instance is right, its stop is outside that instance's region;
- ``valid``: it corresponds to an instance, which it claims.

grounding_precision = valid / generated; grounding_recall = instances claimed / instances.
The paper's literal stop rule (a stop in any region of the class counts) is kept beside it
as ``stop_precision`` / ``stop_recall``. Success and SPL follow Habitat: every queried class
present in the scene is one episode, scored on its first candidate (see ``query_success``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from shapely.geometry import Polygon

from sim.scenes.navigability import visible_cells

SUCCESS_DISTANCE = 1.0
#: a stop counts as in free space if a base of a radius this much smaller fits there: the physics never lets
#: the base overlap furniture, so a base that brushed a table edge still stopped beside it
FREE_SPACE_SLACK = 0.08
#: a cluster is made of an instance when at least this share of its voxels lies in the
#: instance's box: a majority, so a cluster is made of one instance at most, and a fragment
#: that is mostly another object (a table's edge labelled chair next to a chair) is not one
CLUSTER_SHARE = 0.5
#: the ground-truth box is grown by 1.5 voxels (5 cm): a voxel whose centre lies just outside
#: a surface still holds points of it
EXTENT_MARGIN = 0.075
#: spacing (m) of the points on an instance's outline that lines of sight are cast to
SIGHT_SPACING = 0.1
VERDICTS = ("valid", "wrong_object", "duplicate", "stop_outside", "no_stop")


@dataclass(frozen=True)
class Instance:
    """A ground-truth object: id, class name, floor outline and height range (its 3D box)."""

    instance_id: int
    cls: str
    footprint: Polygon
    z_range: tuple[float, float] = (0.0, np.inf)

    def share_inside(self, points: np.ndarray, margin: float = EXTENT_MARGIN) -> float:
        """The share of ``points`` (N, 3) that lies in the box grown by ``margin``."""
        from shapely import contains_xy

        if len(points) == 0:
            return 0.0
        points = np.asarray(points, float)
        inside = contains_xy(self.footprint.buffer(margin), points[:, 0], points[:, 1])
        inside &= (points[:, 2] >= self.z_range[0] - margin) & (points[:, 2] <= self.z_range[1] + margin)
        return float(inside.mean())


def scene_instances(scene, classes: list[str]) -> list[Instance]:
    """The scene's instances of the queried classes, with their outlines and height ranges."""
    return [
        Instance(o.instance_id, o.category, o.outline(), tuple(map(float, o.z_range)))
        for c in classes
        for o in scene.objects_of(c)
    ]


def cluster_instance(points: np.ndarray, instances: list[Instance]) -> int | None:
    """The instance a cluster (voxel centres (N, 3)) is made of, or None: the one holding the
    largest share of the voxels, if that share is at least ``CLUSTER_SHARE``."""
    best, share = None, 0.0
    for inst in instances:
        s = inst.share_inside(points)
        if s > share:
            best, share = inst.instance_id, s
    return best if share >= CLUSTER_SHARE else None


def _outline_points(outline: Polygon, spacing: float = SIGHT_SPACING) -> np.ndarray:
    """Points on an outline (slightly inside it, so a ray ends on the object's own cells)."""
    ring = outline.buffer(-0.01).exterior if outline.area > 0.001 else outline.exterior
    n = max(4, int(np.ceil(ring.length / spacing)))
    return np.array([ring.interpolate(i / n, normalized=True).coords[0] for i in range(n)])


class SceneGoals:
    """A scene's answer key for navigation: its grids, its instances' goal regions (view
    points) and the geodesic distance to them. Computed on demand, cached."""

    def __init__(self, scene, camera_height: float | None = None, distance: float = SUCCESS_DISTANCE):
        """camera_height: where lines of sight are cast (default: ``sim.world.RobotConfig``'s
        camera)."""
        if camera_height is None:
            from sim.world import RobotConfig

            camera_height = RobotConfig().camera_height
        self.scene, self.camera_height, self.distance = scene, camera_height, distance
        self.spec, self.free = scene.navigable()  # where the base's centre may be (starts)
        self.stop_free = scene.navigable(clearance=-FREE_SPACE_SLACK)[1]  # where a stop counts
        self._regions: dict[int, np.ndarray] = {}
        self._fields: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._start_distances: dict[str, np.ndarray] = {}  # episode sampling reads these per reset
        self._region_centres: dict[str, np.ndarray] = {}

    @cached_property
    def centres(self) -> np.ndarray:
        """(rows, cols, 2) world xy of every cell centre of ``spec``."""
        return self.spec.cell_centres()

    @cached_property
    def free_components(self) -> np.ndarray:
        """Connected components of ``free`` (labels 1..n, 0 elsewhere): where a base set down
        on a cell can drive to, for placing starts and measuring coverage."""
        from scipy import ndimage

        return ndimage.label(self.free)[0]

    @cached_property
    def start_cells(self) -> np.ndarray:
        """(N, 2) (row, col) of the cells a start may be drawn from (``free``)."""
        return np.argwhere(self.free)

    @cached_property
    def _blockers(self) -> tuple[np.ndarray, dict[int, np.ndarray]]:
        """Cells that block a line of sight at camera height (outside the floor: walls; objects
        whose height range holds the camera's), and each blocking object's own cells."""
        spec = self.spec
        walls = ~spec.rasterize([self.scene.interior_polygon()], outline=False)
        h = self.camera_height
        own = {
            o.instance_id: spec.rasterize([o.outline()])
            for o in self.scene.objects
            if o.mount != "structure" and o.z_range[0] <= h <= o.z_range[1]
        }
        objects = np.zeros(spec.shape, bool)
        for m in own.values():
            objects |= m
        return walls | objects, own

    def region(self, instance_id: int) -> np.ndarray:
        """The goal region (view points) of one instance: stop-free cells within ``distance``
        of its outline that see it at camera height (the instance itself blocks nothing)."""
        if instance_id not in self._regions:
            from shapely import contains_xy

            o = self.scene.object(instance_id)
            outline = o.outline()
            centres = self.centres
            near = self.stop_free & contains_xy(
                outline.buffer(self.distance), centres[..., 0], centres[..., 1]
            )
            blockers, own = self._blockers
            if instance_id in own:
                blockers = blockers & ~own[instance_id]
            blockers = blockers & ~self.spec.rasterize([outline])  # rays end on the object
            self._regions[instance_id] = visible_cells(near, blockers, self.spec, _outline_points(outline))
        return self._regions[instance_id]

    def field(self, cls: str) -> tuple[np.ndarray, np.ndarray]:
        """(goal region of every instance of ``cls``, geodesic distance (m) from every cell to
        it over the stop-free cells; inf where unreachable)."""
        if cls not in self._fields:
            from sim.scenes.navigability import geodesic_to

            region = np.zeros(self.spec.shape, bool)
            for o in self.scene.objects_of(cls):
                region |= self.region(o.instance_id)
            self._fields[cls] = region, geodesic_to(self.stop_free, self.spec, region)
        return self._fields[cls]

    def start_distances(self, cls: str) -> np.ndarray:
        """Geodesic distance (m) to ``cls`` from each of ``start_cells``, in their order."""
        if cls not in self._start_distances:
            rows, cols = self.start_cells.T
            self._start_distances[cls] = self.field(cls)[1][rows, cols]
        return self._start_distances[cls]

    def region_centres(self, cls: str) -> np.ndarray:
        """(N, 2) world xy of the cells of the goal region of ``cls``."""
        if cls not in self._region_centres:
            self._region_centres[cls] = self.centres[self.field(cls)[0]]
        return self._region_centres[cls]

    def cell(self, xy) -> tuple[int, int] | None:
        """The grid cell of a world point, None off the grid."""
        rc = self.spec.to_cell(np.asarray(xy, float)[:2])
        return (int(rc[0]), int(rc[1])) if self.spec.contains(rc) else None

    def in_region(self, xy, instance_id: int) -> bool:
        """Whether a stop at ``xy`` lies in the instance's goal region."""
        c = self.cell(xy)
        return c is not None and bool(self.region(instance_id)[c])

    @cached_property
    def _stop_cells(self) -> tuple[np.ndarray, np.ndarray]:
        return np.nonzero(self.stop_free)

    def distance_to(self, cls: str, xy) -> float:
        """Geodesic distance (m) from ``xy`` to the nearest goal region of ``cls``; from the
        nearest stop-free cell when ``xy`` is off them (a robot's own map is not ground truth)."""
        dist = self.field(cls)[1]
        c = self.cell(xy)
        if c is None or not self.stop_free[c]:
            rr, cc = self._stop_cells
            rc = self.spec.to_cell(np.asarray(xy, float)[:2])
            k = int(np.argmin((rr - rc[0]) ** 2 + (cc - rc[1]) ** 2))
            c = (int(rr[k]), int(cc[k]))
        return float(dist[c])


@dataclass
class Scored:
    """One candidate as scored: ``instance`` by its stop (the stop rule), ``cluster_instance``
    by its voxels, its verdict (one of ``VERDICTS``), and whether its stop lies in its cluster
    instance's goal region (``in_region``; None without both): a ``duplicate`` is judged
    before the stop, so a replay that drops the earlier claim needs it."""

    instance: int | None
    cluster_instance: int | None
    cluster_bbox: list[float] | None
    verdict: str
    in_region: bool | None = None


@dataclass
class CandidateView:
    """What scoring needs of a candidate: its class, where it stopped (None: never), and its
    cluster's voxel centres (N, 3)."""

    cls: str
    stop: tuple[float, float] | None
    points: np.ndarray


def stop_instance(goals: SceneGoals, xy, instances: list[Instance]) -> int | None:
    """The stop rule: the instance (of those given) whose goal region holds ``xy``, the
    nearest by outline distance if several; None if none."""
    if xy is None:
        return None
    from shapely.geometry import Point

    p = Point(xy[:2])
    hits = [(i.footprint.distance(p), i.instance_id) for i in instances if goals.in_region(xy, i.instance_id)]
    return min(hits)[1] if hits else None


def grounding(candidates: list[CandidateView], goals: SceneGoals, classes: list[str]) -> dict:
    """Verdicts per candidate (in order), and per class and in total: identity-checked and
    stop-rule precision and recall (see the module docstring)."""
    instances = scene_instances(goals.scene, classes)
    counts = ("generated", "valid", "covered", "duplicates", "wrong_object", "stop_valid", "stop_covered")
    per = {c: {"gt": sum(i.cls == c for i in instances)} | dict.fromkeys(counts, 0) for c in classes}
    claimed: set[int] = set()
    stop_hits: dict[str, set[int]] = {c: set() for c in classes}
    scored: list[Scored] = []
    for cand in candidates:
        if cand.cls not in per:
            queried = ", ".join(classes)
            raise ValueError(f"candidate for class {cand.cls!r}, which was not queried ({queried})")
        own = [i for i in instances if i.cls == cand.cls]
        s = per[cand.cls]
        s["generated"] += 1
        by_stop = stop_instance(goals, cand.stop, own)
        by_cluster = cluster_instance(cand.points, own)
        if by_stop is not None:
            s["stop_valid"] += 1
            stop_hits[cand.cls].add(by_stop)
        inside = None if cand.stop is None or by_cluster is None else goals.in_region(cand.stop, by_cluster)
        if cand.stop is None:
            verdict = "no_stop"
        elif by_cluster is None:
            verdict = "wrong_object"
        elif by_cluster in claimed:
            verdict = "duplicate"
        elif not inside:
            verdict = "stop_outside"
        else:
            verdict = "valid"
            claimed.add(by_cluster)
        s["valid"] += verdict == "valid"
        s["duplicates"] += verdict == "duplicate"
        s["wrong_object"] += verdict == "wrong_object"
        pts = np.asarray(cand.points, float).reshape(-1, 3)
        bbox = None if len(pts) == 0 else [round(float(v), 3) for v in (*pts.min(0), *pts.max(0))]
        scored.append(Scored(by_stop, by_cluster, bbox, verdict, inside))
    for c, s in per.items():
        s["covered"] = sum(i.instance_id in claimed for i in instances if i.cls == c)
        s["stop_covered"] = len(stop_hits[c])
    gen = sum(s["generated"] for s in per.values())
    gt = sum(s["gt"] for s in per.values())

    def ratio(key: str, total: int) -> float | None:
        return sum(s[key] for s in per.values()) / total if total else None

    return {
        "grounding_precision": ratio("valid", gen),
        "grounding_recall": ratio("covered", gt),
        "stop_precision": ratio("stop_valid", gen),
        "stop_recall": ratio("stop_covered", gt),
        "per_class": per,
        "scored": scored,
    }


def chance_stop_precision(goals: SceneGoals, cls: str, explored: np.ndarray) -> float | None:
    """What a random stop would score under the stop rule: the share of the explored stop-free
    cells (``explored``, a bool grid on ``goals.spec``) that lie in a goal region of ``cls``."""
    cells = explored & goals.stop_free
    n = int(cells.sum())
    return float((cells & goals.field(cls)[0]).sum() / n) if n else None


def spl(success: bool, shortest: float, driven: float) -> float:
    """Habitat's success weighted by path length for one episode, S l / max(l, p): a query
    that begins in a goal region (l = 0) scores 1 only if the robot stopped without driving,
    and 0 for any drive (before round 23 it scored 1 whatever the drive; in a mission the
    next class's query often begins beside it, 178 of the test range's 490 queries)."""
    if not success:
        return 0.0
    longest = max(shortest, driven)
    return 1.0 if longest <= 0 else float(shortest / longest)


def query_success(goals: SceneGoals, cls: str, stop, status: str | None) -> bool:
    """Habitat's success for one query: the robot reached the goal it chose for the query's
    first candidate (``status`` ``reached``) and stopped in a goal region of the class. No
    candidate, no reachable goal or a failed plan is a failure."""
    if stop is None or status != "reached":
        return False
    c = goals.cell(stop)
    return c is not None and bool(goals.field(cls)[0][c])
