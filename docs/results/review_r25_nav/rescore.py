"""Independent re-scoring of privnav mission records (review round 25, navigation).

Shares no code with privnav's scoring: nothing of envs.* or nav.* is imported. The only
privnav code used is the scene generator (sim.scenes.scene_for_seed), i.e. the world itself:
rooms, doorways, objects with their category, pose, size and height range.

Rules implemented, from DESIGN.md "Scoring" and README "Scoring":
  * cluster identity: the cluster's voxel centres ((index + 0.5) * voxel_size, decoded from
    `cluster_voxels`) -> the share inside each queried-class instance's ground-truth box
    (oriented box: footprint rectangle rotated by yaw x height range), grown by 1.5 voxels;
    the instance with the largest share, if >= 0.5; else none (wrong object).
  * goal region of instance i: grid cells (0.05 m, the scene's grid: origin = outer wall
    faces - 0.2 m) whose centre is free for a base of radius 0.10 m (inside the walkable
    floor = room interiors + doorways, >= 0.10 m from the floor's edge and from every piece
    of furniture that reaches below 1.0 m), within 1.0 m of i's outline (circle if round),
    and that see i along a straight horizontal line at camera height 0.88 m: a line from the
    cell centre to some point on i's outline (sampled every 2 cm) whose part outside i does
    not cross a wall (outside the walkable floor) nor the outline of another object whose
    height range holds 0.88 m.
  * a candidate is valid when its cluster is an instance of the queried class, no earlier
    candidate (record order) claimed that instance (duplicate is judged before the stop),
    and its stop's cell is in that instance's goal region.
  * precision = valid / generated; recall = claimed instances / instances of the queried
    classes present in the scene.
  * success (per query = queried class present): the class's first candidate, its first
    drive (first_drive if it went again), status reached, stop in the goal region of any
    instance of the class. SPL = S l / max(l, p) with privnav's l and p (not re-derived);
    a query with l = 0 scores SPL 1 only if nothing was driven.

Usage: python rescore.py RESULTS.jsonl OUT.json
"""

from __future__ import annotations

import base64
import json
import math
import sys
import zlib
from collections import defaultdict

import numpy as np
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import unary_union

from sim.scenes import scene_for_seed  # the world (ground truth), not a scorer

RES = 0.05
BASE_R = 0.10
ROBOT_H = 1.0
CAM_H = 0.88
DIST = 1.0
GROW = 1.5 * 0.05
SHARE = 0.5
SAMPLE = 0.02


def decode(text: str) -> np.ndarray:
    return np.frombuffer(zlib.decompress(base64.b64decode(text)), "<i2").reshape(-1, 3).astype(float)


def rect(o, grow=0.0):
    w, d = o.size[0] / 2 + grow, o.size[1] / 2 + grow
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    pts = [(-w, -d), (w, -d), (w, d), (-w, d)]
    return Polygon([(o.position[0] + c * x - s * y, o.position[1] + s * x + c * y) for x, y in pts])


def outline(o):
    if o.params.get("round", False):
        return Point(o.position[:2]).buffer(o.size[0] / 2, 64)
    return rect(o)


def in_box(o, pts: np.ndarray, grow: float) -> np.ndarray:
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    dx, dy = pts[:, 0] - o.position[0], pts[:, 1] - o.position[1]
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    z0, z1 = o.position[2], o.position[2] + o.size[2]
    return (
        (np.abs(lx) <= o.size[0] / 2 + grow)
        & (np.abs(ly) <= o.size[1] / 2 + grow)
        & (pts[:, 2] >= z0 - grow)
        & (pts[:, 2] <= z1 + grow)
    )


class World:
    def __init__(self, seed: int, classes: list[str]):
        sc = scene_for_seed(seed)
        self.scene = sc
        t = sc.config.wall_thickness
        shapes = [box(*r.interior(t)) for r in sc.rooms]
        for d in sc.doorways:
            hw, ht = d.width / 2, t / 2 + 0.01
            cx, cy = d.center
            shapes.append(
                box(cx - hw, cy - ht, cx + hw, cy + ht)
                if d.axis == 0
                else box(cx - ht, cy - hw, cx + ht, cy + hw)
            )
        self.floor = unary_union(shapes)
        xmin = min(r.x0 for r in sc.rooms) - t / 2
        ymin = min(r.y0 for r in sc.rooms) - t / 2
        self.origin = (xmin - 0.2, ymin - 0.2)
        self.furniture = [o for o in sc.objects if o.mount != "structure" and o.z_range[0] < ROBOT_H]
        self.furniture_union = unary_union([outline(o) for o in self.furniture])
        self.floor_edge = self.floor.boundary
        bx = box(*self.floor.buffer(1.0).bounds)
        self.walls = bx.difference(self.floor)
        self.instances = {o.instance_id: o for o in sc.objects if o.category in classes}
        self.sight_blockers = {
            o.instance_id: outline(o)
            for o in sc.objects
            if o.mount != "structure" and o.z_range[0] <= CAM_H <= o.z_range[1]
        }
        self._region_cache = {}

    def cell_centre(self, xy):
        c = math.floor((xy[0] - self.origin[0]) / RES)
        r = math.floor((xy[1] - self.origin[1]) / RES)
        return (self.origin[0] + (c + 0.5) * RES, self.origin[1] + (r + 0.5) * RES)

    def free(self, p) -> bool:
        pt = Point(p)
        if not self.floor.contains(pt) or self.floor_edge.distance(pt) < BASE_R:
            return False
        return self.furniture_union.distance(pt) >= BASE_R

    def sees(self, p, iid) -> bool:
        o = self.instances[iid]
        ol = outline(o)
        occl = [self.walls] + [g for k, g in self.sight_blockers.items() if k != iid]
        occ = unary_union(occl)
        ring = ol.exterior
        n = max(8, int(ring.length / SAMPLE))
        for k in range(n):
            q = ring.interpolate(k * ring.length / n)
            seg = LineString([p, (q.x, q.y)])
            rest = seg.difference(ol)
            if rest.is_empty or rest.intersection(occ).length < 1e-6:
                return True
        return False

    def detail(self, xy, iid, use_cell=True) -> dict:
        p = self.cell_centre(xy) if use_cell else (xy[0], xy[1])
        o = self.instances[iid]
        d = outline(o).distance(Point(p))
        fr = self.free(p)
        near = d <= DIST
        see = self.sees(p, iid) if (near and fr) else None
        return {"free": fr, "dist": round(d, 3), "near": near, "sees": see, "in": bool(fr and near and see)}

    def in_region(self, xy, iid, use_cell=True) -> bool:
        key = (round(xy[0], 4), round(xy[1], 4), iid, use_cell)
        if key not in self._region_cache:
            self._region_cache[key] = self.detail(xy, iid, use_cell)["in"]
        return self._region_cache[key]

    def cluster_of(self, voxels: np.ndarray, cls: str, voxel_size: float):
        pts = (voxels + 0.5) * voxel_size
        best, share_best, shares = None, 0.0, {}
        for iid, o in self.instances.items():
            if o.category != cls:
                continue
            sh = float(in_box(o, pts, GROW).mean()) if len(pts) else 0.0
            if sh > 0:
                shares[iid] = round(sh, 3)
            if sh > share_best:
                best, share_best = iid, sh
        return (best if share_best >= SHARE else None), shares


def _mean(rows: list[dict], key: str) -> float:
    """The mean of ``key`` over the rows that have it."""
    return float(np.mean([r[key] for r in rows if r[key] is not None]))


def score_record(rec: dict, worlds: dict) -> dict:
    seed = int(rec["scene"].split(":")[1])
    if seed not in worlds:
        worlds[seed] = World(seed, list(rec["per_class"]))
    w = worlds[seed]
    vs = rec["voxel_size"]
    gt = defaultdict(list)
    for iid, o in w.instances.items():
        gt[o.category].append(iid)
    claimed = set()
    cands = []
    for i, c in enumerate(rec["candidates"]):
        vox = decode(c["cluster_voxels"])
        inst, shares = w.cluster_of(vox, c["class"], vs)
        if inst is None:
            verdict = "wrong_object"
        elif inst in claimed:
            verdict = "duplicate"
        elif c.get("stop") is None:
            verdict = "no_stop"
        elif w.in_region(c["stop"][:2], inst):
            verdict = "valid"
            claimed.add(inst)
        else:
            verdict = "stop_outside"
        cont = None
        if inst is not None and c.get("stop") is not None:
            cont = w.in_region(c["stop"][:2], inst, use_cell=False)
        cands.append(
            {
                "i": i,
                "class": c["class"],
                "mine": verdict,
                "theirs": c["verdict"],
                "my_instance": inst,
                "their_cluster_instance": c.get("cluster_instance"),
                "shares": shares,
                "n_voxels": len(vox),
                "size": c.get("size"),
                "stop": c.get("stop"),
                "stop_point_in_region": cont,
                "their_stop_in_region": c.get("stop_in_region"),
            }
        )
    n_gt = sum(len(gt[k]) for k in rec["per_class"])
    gen = len(cands)
    valid = sum(x["mine"] == "valid" for x in cands)
    # success per query
    queries = []
    pq = {q["class"]: q for q in rec.get("per_query", [])}
    for cls in rec["per_class"]:
        if not gt[cls]:
            continue
        first = next((c for c in rec["candidates"] if c["class"] == cls), None)
        q = pq.get(cls, {})
        ok = False
        if first is not None:
            drive = first.get("first_drive") or first
            stop, status = drive.get("stop"), drive.get("status")
            if stop is not None and status == "reached":
                ok = any(w.in_region(stop[:2], iid) for iid in gt[cls])
        # SPL from privnav's own l (shortest) and p (driven) with my S; l = 0 scores 1 only
        # if nothing was driven (README: the l = 0 rule is SPL's; success stays Habitat's)
        shortest = q.get("shortest")
        p = (first.get("first_drive") or first).get("driven") if first else None
        if not ok or shortest is None or p is None:
            spl = 0.0
        elif shortest <= 0:
            spl = 1.0 if p <= 0 else 0.0
        else:
            spl = shortest / max(shortest, p)
        queries.append(
            {
                "class": cls,
                "mine": float(ok),
                "theirs": q.get("success"),
                "spl_mine": spl,
                "spl_theirs": q.get("spl"),
            }
        )
    return {
        "key": rec["key"],
        "row": rec["row"],
        "seed": seed,
        "gt": n_gt,
        "generated": gen,
        "valid": valid,
        "claimed": len(claimed),
        "precision": valid / gen if gen else None,
        "recall": len(claimed) / n_gt if n_gt else None,
        "their_precision": rec["grounding_precision"],
        "their_recall": rec["grounding_recall"],
        "their_gt": sum(v["gt"] for v in rec["per_class"].values()),
        "their_valid": sum(v["valid"] for v in rec["per_class"].values()),
        "their_covered": sum(v["covered"] for v in rec["per_class"].values()),
        "success_mine": float(np.mean([q["mine"] for q in queries])) if queries else None,
        "success_theirs": rec["success"],
        "queries": queries,
        "candidates": cands,
    }


def main(path, out):
    worlds = {}
    recs = [json.loads(line) for line in open(path)]
    missions = [score_record(r, worlds) for r in recs]
    rows = {}
    for row in sorted({m["row"] for m in missions}):
        ms = [m for m in missions if m["row"] == row]
        g = sum(m["generated"] for m in ms)
        v = sum(m["valid"] for m in ms)
        n = sum(m["gt"] for m in ms)
        cl = sum(m["claimed"] for m in ms)
        qs = [q for m in ms for q in m["queries"]]
        rows[row] = {
            "missions": len(ms),
            "generated": g,
            "valid": v,
            "gt": n,
            "claimed": cl,
            "precision_pooled": v / g if g else None,
            "recall_pooled": cl / n if n else None,
            "precision_mean": float(np.mean([m["precision"] for m in ms if m["precision"] is not None])),
            "recall_mean": float(np.mean([m["recall"] for m in ms if m["recall"] is not None])),
            "their_precision_mean": float(
                np.mean([m["their_precision"] for m in ms if m["their_precision"] is not None])
            ),
            "their_recall_mean": float(
                np.mean([m["their_recall"] for m in ms if m["their_recall"] is not None])
            ),
            "their_valid": sum(m["their_valid"] for m in ms),
            "their_gt": sum(m["their_gt"] for m in ms),
            "their_covered": sum(m["their_covered"] for m in ms),
            "success_queries_mine": float(np.mean([q["mine"] for q in qs])) if qs else None,
            "success_queries_theirs": float(np.mean([q["theirs"] for q in qs if q["theirs"] is not None]))
            if qs
            else None,
            "spl_queries_mine": float(np.mean([q["spl_mine"] for q in qs])) if qs else None,
            "spl_queries_theirs": float(np.mean([q["spl_theirs"] for q in qs])) if qs else None,
            "success_mission_mean_theirs": float(np.mean([m["success_theirs"] for m in ms])),
            "success_mission_mean_mine": float(
                np.mean([m["success_mine"] for m in ms if m["success_mine"] is not None])
            ),
        }
    dis = [
        {"key": m["key"], **c}
        for m in missions
        for c in m["candidates"]
        if c["mine"] != c["theirs"] or c["my_instance"] != c["their_cluster_instance"]
    ]
    qdis = [
        {"key": m["key"], **q}
        for m in missions
        for q in m["queries"]
        if q["mine"] != q["theirs"] or abs(q["spl_mine"] - (q["spl_theirs"] or 0)) > 1e-6
    ]
    gtdis = [m["key"] for m in missions if m["gt"] != m["their_gt"]]
    border = [
        {"key": m["key"], **c}
        for m in missions
        for c in m["candidates"]
        if c["stop_point_in_region"] is not None
        and c["stop_point_in_region"] != (c["mine"] == "valid")
        and c["mine"] in ("valid", "stop_outside")
    ]
    res = {
        "rows": rows,
        "n_candidates": sum(len(m["candidates"]) for m in missions),
        "candidate_disagreements": dis,
        "query_disagreements": qdis,
        "gt_count_disagreements": gtdis,
        "stop_cell_vs_point_differs": border,
        "missions": missions,
    }
    json.dump(res, open(out, "w"), indent=1)
    print(json.dumps({k: v for k, v in res.items() if k != "missions"}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
