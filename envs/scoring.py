"""Scoring a mission against ground truth (the task; the robot never sees this).

A candidate is valid if its stopping pose lies in the valid goal region of a
ground-truth instance of the queried class: navigable space (for the robot's
radius less ``FREE_SPACE_SLACK``) within ``success_distance`` (1.0 m, the Habitat ObjectNav rule) of the
instance's footprint. Grounding precision = valid / generated candidates;
grounding recall = instances covered by a valid candidate / instances (the
paper's Table IV). Success and SPL (Habitat: SPL = S * L / max(L, P), L the
geodesic shortest path on the ground-truth map to the nearest valid region) are
scored for the first candidate of each query.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Point, Polygon

SUCCESS_DISTANCE = 1.0
#: a stop counts as in free space if a base this much slimmer fits there: the physics never lets
#: the base overlap furniture, so a base that brushed a table edge still stopped beside it
FREE_SPACE_SLACK = 0.08


@dataclass
class Instance:
    """A ground-truth object: id, class name, footprint."""

    instance_id: int
    cls: str
    footprint: Polygon


@dataclass
class Stop:
    """Where the robot stopped for one candidate of class ``cls`` (None: it never got going)."""

    cls: str
    xy: tuple[float, float] | None


@dataclass
class ClassScore:
    gt: int = 0
    generated: int = 0
    valid: int = 0
    covered: int = 0
    matched: list = field(default_factory=list)  # per stop: instance id or None


def scene_instances(scene, classes: list[str]) -> list[Instance]:
    """The scene's instances of the queried classes, with their floor outlines."""
    return [Instance(o.instance_id, o.category, o.outline()) for c in classes for o in scene.objects_of(c)]


def match_stop(
    xy: tuple[float, float] | None,
    instances: list[Instance],
    navigable=None,
    success_distance: float = SUCCESS_DISTANCE,
) -> int | None:
    """The instance whose valid goal region holds ``xy`` (the nearest if several), else None.
    ``navigable(x, y) -> bool`` tests the ground-truth free space (None: everywhere)."""
    if xy is None or (navigable is not None and not navigable(*xy)):
        return None
    p = Point(xy)
    best, best_d = None, np.inf
    for inst in instances:
        d = inst.footprint.distance(p)
        if d <= success_distance and d < best_d:
            best, best_d = inst.instance_id, d
    return best


def grounding(stops: list[Stop], instances: list[Instance], classes: list[str], navigable=None) -> dict:
    """Per class and in total: gt, generated, valid, covered; precision and recall."""
    per = {c: ClassScore(gt=sum(i.cls == c for i in instances)) for c in classes}
    for s in stops:
        if s.cls not in per:
            raise ValueError(f"stop for class {s.cls!r}, which was not queried ({', '.join(classes)})")
        score = per[s.cls]
        score.generated += 1
        m = match_stop(s.xy, [i for i in instances if i.cls == s.cls], navigable)
        score.matched.append(m)
        score.valid += m is not None
    for score in per.values():
        score.covered = len({m for m in score.matched if m is not None})
    gen = sum(s.generated for s in per.values())
    gt = sum(s.gt for s in per.values())
    return {
        "grounding_precision": sum(s.valid for s in per.values()) / gen if gen else None,
        "grounding_recall": sum(s.covered for s in per.values()) / gt if gt else None,
        "per_class": {
            c: {"gt": s.gt, "generated": s.generated, "valid": s.valid, "covered": s.covered}
            for c, s in per.items()
        },
        "matched": {c: s.matched for c, s in per.items()},
    }


def spl(success: bool, shortest: float, driven: float) -> float:
    """Habitat's success weighted by path length for one episode."""
    if not success:
        return 0.0
    if shortest <= 0:
        return 1.0
    return float(shortest / max(shortest, driven))


def goal_field(spec, free: np.ndarray, footprints: list[Polygon]) -> tuple[np.ndarray, np.ndarray]:
    """(goal region mask, geodesic distance (m) from every cell to it over ``free``)."""
    from sim.scenes.navigability import geodesic_to

    region = goal_region_mask(spec, free, footprints)
    return region, geodesic_to(free, spec, region)


def goal_region_mask(spec, free: np.ndarray, footprints: list[Polygon], distance: float = SUCCESS_DISTANCE):
    """Cells of ``free`` whose centre lies within ``distance`` of any footprint."""
    from shapely import contains_xy

    centres = spec.cell_centres()
    mask = np.zeros(free.shape, bool)
    for fp in footprints:
        mask |= contains_xy(fp.buffer(distance), centres[..., 0], centres[..., 1])
    return mask & free
