"""Independent scorer of a privnav sweep (round 23 review).

Usage: python docs/results/review_r23/score.py out/review_33368/results.jsonl [out.json]

Imports nothing from privnav's `envs` package (nor `nav`, `perception`): the scene is regenerated
from its seed with `sim.scenes.scene_for_seed` and read only as geometry (room interiors and
doorways as one floor polygon, every object's outline and z range). Everything else is built here
with numpy / scipy / shapely:

* my floor grid: 0.05 m cells laid from the apartment's outer bounds minus 0.2 m (the natural
  choice, so cells line up with the records' coordinates); a cell's *clearance* is the exact
  Euclidean distance (shapely) from its centre to the nearest obstacle: the outside of the floor
  polygon (walls) or the outline of any non-structure object whose bottom is below 1.0 m.
* goal region of instance i (README "Scoring", re-implemented from the text): cells whose clearance
  exceeds the slim base's radius (the robot's 0.18 m radius less 4 cm, i.e. a base 8 cm slimmer),
  whose centre lies within 1.0 m of i's outline, and from whose centre a straight segment reaches
  some point of i's outline (sampled every 2 cm) without crossing a sight blocker: outside the floor
  polygon (walls), or the outline of another non-structure object whose z range holds the camera
  height 0.88 m.  A point is "in a region" when the cell holding it is.
* geodesic l: 8-connected Dijkstra (scipy.sparse.csgraph) over cells with clearance > slim radius,
  from the query's start cell to the nearest cell of any goal region of the class.
* cluster identity: decoded voxel centres; share inside i's footprint rectangle (mitre-grown by
  1.5 voxels) and z range (grown by the same); the instance of the class with the largest share is
  the cluster's instance if that share is >= 0.5.
* verdict: no instance -> wrong_object; instance already claimed by an earlier valid candidate
  -> duplicate; final stop not in the instance's region -> stop_outside; else valid (claims it).
* success per query (each queried class present): the class's first candidate's first drive has
  status "reached" and its stop is in a region of some instance of the class; SPL = S l / max(l, p)
  with p the first drive's length (0/0 = 1).
"""

from __future__ import annotations

import base64
import json
import sys
import zlib
from collections import defaultdict

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import box
from shapely.ops import unary_union

sys.path.insert(0, "/work/main")
from sim.scenes import scene_for_seed  # geometry only

RES = 0.05
MARGIN = 0.2
CAM = 0.88
ROBOT_HEIGHT = 1.0
REACH = 1.0
SLIM = 0.04  # radius reduction (8 cm in width)
SHARE = 0.5
QUERIED = ["chair", "sofa", "table", "bed", "toilet", "door"]
TARGET_STEP = 0.02


def decode(text):
    return np.frombuffer(zlib.decompress(base64.b64decode(text)), "<i2").reshape(-1, 3).astype(np.int64)


class Truth:
    """My own ground truth of one scene."""

    def __init__(self, scene):
        self.scene = scene
        xs = [r.x0 for r in scene.rooms] + [r.x1 for r in scene.rooms]
        ys = [r.y0 for r in scene.rooms] + [r.y1 for r in scene.rooms]
        t = scene.config.wall_thickness / 2
        self.x0, self.y0 = min(xs) - t - MARGIN, min(ys) - t - MARGIN
        x1, y1 = max(xs) + t + MARGIN, max(ys) + t + MARGIN
        self.cols = int(np.ceil((x1 - self.x0) / RES))
        self.rows = int(np.ceil((y1 - self.y0) / RES))
        self.r_robot = scene.config.robot_radius
        self.r_slim = self.r_robot - SLIM
        # floor polygon: room interiors and doorway strips
        wt = scene.config.wall_thickness
        shapes = [box(r.x0 + wt / 2, r.y0 + wt / 2, r.x1 - wt / 2, r.y1 - wt / 2) for r in scene.rooms]
        for d in scene.doorways:
            hw, ht = d.width / 2, wt / 2 + 0.01
            cx, cy = d.center
            shapes.append(
                box(cx - hw, cy - ht, cx + hw, cy + ht)
                if d.axis == 0
                else box(cx - ht, cy - hw, cx + ht, cy + hw)
            )
        self.floor = unary_union(shapes)
        frame = box(self.x0 - 1, self.y0 - 1, x1 + 1, y1 + 1)
        self.outside = frame.difference(self.floor)
        furn = [o for o in scene.objects if o.mount != "structure"]
        self.base_blockers = [o.outline() for o in furn if o.z_range[0] < ROBOT_HEIGHT]
        self.obstacle = unary_union([self.outside] + self.base_blockers)
        self.sight = {o.instance_id: o.outline() for o in furn if o.z_range[0] <= CAM <= o.z_range[1]}
        cx = self.x0 + (np.arange(self.cols) + 0.5) * RES
        cy = self.y0 + (np.arange(self.rows) + 0.5) * RES
        self.cx, self.cy = np.meshgrid(cx, cy)  # (rows, cols)
        shapely.prepare(self.obstacle)
        self.clear = shapely.distance(
            self.obstacle, shapely.points(self.cx.ravel(), self.cy.ravel())
        ).reshape(self.rows, self.cols)
        inside_obs = shapely.contains_xy(self.obstacle, self.cx.ravel(), self.cy.ravel()).reshape(
            self.rows, self.cols
        )
        self.clear[inside_obs] = 0.0
        self.free_slim = self.clear > self.r_slim
        self.free_robot = self.clear > self.r_robot
        self._regions = {}
        self._graphs = {}

    def cell(self, x, y):
        return int(np.floor((y - self.y0) / RES)), int(np.floor((x - self.x0) / RES))

    def objects_of(self, cls):
        return [o for o in self.scene.objects if o.category == cls]

    def region(self, inst):
        if inst in self._regions:
            return self._regions[inst]
        o = self.scene.object(inst)
        outline = o.outline()
        d = shapely.distance(outline, shapely.points(self.cx.ravel(), self.cy.ravel())).reshape(
            self.rows, self.cols
        )
        cand = self.free_slim & (d <= REACH)
        sight = unary_union([self.outside] + [g for i, g in self.sight.items() if i != inst])
        sight = sight.buffer(-0.001)  # touching a wall face or another object is not crossing it
        shapely.prepare(sight)
        ring = outline.exterior
        n = max(8, int(np.ceil(ring.length / TARGET_STEP)))
        tgt = np.array([ring.interpolate(k / n, normalized=True).coords[0] for k in range(n)])
        idx = np.argwhere(cand)
        pts = np.stack([self.cx[cand], self.cy[cand]], 1)
        seen = np.zeros(len(idx), bool)
        dd = np.hypot(pts[:, None, 0] - tgt[None, :, 0], pts[:, None, 1] - tgt[None, :, 1])
        order = np.argsort(dd, axis=1)
        for k in range(len(tgt)):
            todo = np.flatnonzero(~seen)
            if len(todo) == 0:
                break
            a = pts[todo]
            b = tgt[order[todo, k]]
            lines = shapely.linestrings(np.stack([a, b], 1))
            ok = ~shapely.intersects(sight, lines)
            seen[todo[ok]] = True
        reg = np.zeros_like(cand)
        reg[idx[seen, 0], idx[seen, 1]] = True
        self._regions[inst] = reg
        return reg

    def in_region(self, inst, xy):
        r, c = self.cell(*xy[:2])
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            return False
        return bool(self.region(inst)[r, c])

    def regions_holding(self, cls, xy):
        return [o.instance_id for o in self.objects_of(cls) if self.in_region(o.instance_id, xy)]

    def graph(self, free_name):
        if free_name in self._graphs:
            return self._graphs[free_name]
        free = getattr(self, free_name)
        idx = np.arange(self.rows * self.cols).reshape(self.rows, self.cols)
        src, dst, w = [], [], []
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr == 0 and dc == 0:
                    continue
                r0, r1 = max(0, -dr), self.rows - max(0, dr)
                c0, c1 = max(0, -dc), self.cols - max(0, dc)
                a = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
                src.append(idx[r0:r1, c0:c1][a])
                dst.append(idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][a])
                w.append(np.full(int(a.sum()), RES * np.hypot(dr, dc)))
        n = self.rows * self.cols
        g = coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)).tocsr()
        self._graphs[free_name] = g
        return g

    def geodesic(self, cls, xy, free_name="free_slim"):
        """Shortest 8-connected path (m) from xy's cell to the nearest goal cell of the class."""
        goal = np.zeros((self.rows, self.cols), bool)
        for o in self.objects_of(cls):
            goal |= self.region(o.instance_id)
        free = getattr(self, free_name)
        r, c = self.cell(*xy[:2])
        if goal[r, c]:
            return 0.0
        if not free[r, c]:
            # start cell not free on my grid: start from the nearest free cell
            fr = np.argwhere(free)
            k = np.argmin((fr[:, 0] - r) ** 2 + (fr[:, 1] - c) ** 2)
            r, c = fr[k]
            extra = RES * float(np.hypot(fr[k][0] - self.cell(*xy[:2])[0], fr[k][1] - self.cell(*xy[:2])[1]))
        else:
            extra = 0.0
        dist = dijkstra(self.graph(free_name), indices=int(r * self.cols + c)).reshape(self.rows, self.cols)
        vals = dist[goal & free]
        return float(vals.min()) + extra if len(vals) else float("inf")


def identity(centres, objs, grow):
    best, share = None, 0.0
    for o in sorted(objs, key=lambda o: o.instance_id):
        zmin, zmax = o.z_range
        inz = (centres[:, 2] >= zmin - grow) & (centres[:, 2] <= zmax + grow)
        reg = o.footprint().buffer(grow, join_style="mitre", mitre_limit=10.0)
        inxy = shapely.intersects_xy(reg, centres[:, 0], centres[:, 1])
        s = float(np.mean(inz & inxy)) if len(centres) else 0.0
        if s > share:
            best, share = o.instance_id, s
    return (best if share >= SHARE else None), share


def spl(s, shortest, p):
    """Habitat's S l / max(l, p), l the shortest path and p the path driven."""
    if not s:
        return 0.0
    if max(shortest, p) == 0:
        return 1.0
    return shortest / max(shortest, p)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "/work/main/out/review_33368/results.jsonl"
    out_path = sys.argv[2] if len(sys.argv) > 2 else "/work/main/docs/results/review_r23/score.json"
    missions = [json.loads(line) for line in open(path)]
    truths = {}
    rows = defaultdict(lambda: defaultdict(float))
    cand_log, query_log = [], []
    for m in sorted(missions, key=lambda m: (m["row"], m["scene"])):
        seed = int(m["scene"].split(":")[1])
        if seed not in truths:
            truths[seed] = Truth(scene_for_seed(seed))
            print(f"scene {seed}: {len(truths[seed].scene.rooms)} rooms", file=sys.stderr, flush=True)
        T = truths[seed]
        vs = float(m["voxel_size"])
        row = rows[m["row"]]
        row["missions"] += 1
        claimed = defaultdict(set)
        for ci, c in enumerate(m["candidates"]):
            cls = c["class"]
            objs = T.objects_of(cls)
            centres = (decode(c["cluster_voxels"]) + 0.5) * vs
            inst, share = identity(centres, objs, 1.5 * vs)
            if inst is None:
                v = "wrong_object"
            elif inst in claimed[cls]:
                v = "duplicate"
            elif not T.in_region(inst, c["stop"]):
                v = "stop_outside"
            else:
                v = "valid"
                claimed[cls].add(inst)
            # sensitivity: exact stop point instead of its cell
            holding = T.regions_holding(cls, c["stop"])
            row["candidates"] += 1
            row["valid"] += v == "valid"
            row["verdict_agree"] += v == c["verdict"]
            row["valid_agree"] += (v == "valid") == bool(c["valid"])
            cand_log.append(
                dict(
                    scene=m["scene"],
                    row=m["row"],
                    idx=ci,
                    cls=cls,
                    mine=v,
                    privnav=c["verdict"],
                    inst=inst,
                    share=round(share, 3),
                    privnav_cluster_instance=c.get("cluster_instance"),
                    privnav_stop_instance=c.get("instance"),
                    stop=c["stop"],
                    stop_regions=holding,
                    stop_clearance=round(float(T.clear[T.cell(*c["stop"][:2])]), 3),
                    status=c["status"],
                    went_again=c["went_again"],
                    decoded=len(centres),
                    size=c["size"],
                )
            )
        present = [k for k in QUERIED if T.objects_of(k)]
        row["instances"] += sum(len(T.objects_of(k)) for k in present)
        row["claimed"] += sum(len(claimed[k]) for k in present)
        pq = {q["class"]: q for q in m["per_query"]}
        if sorted(pq) != sorted(present):
            print("query classes differ", m["scene"], m["row"], sorted(pq), present, file=sys.stderr)
        for cls in present:
            q = pq.get(cls)
            first = next((c for c in m["candidates"] if c["class"] == cls), None)
            if first is None:
                fd = None
            elif first["went_again"]:
                fd = first["first_drive"]
            else:
                fd = dict(stop=first["stop"], status=first["status"], driven=first["driven"])
            s = bool(fd) and fd["status"] == "reached" and bool(T.regions_holding(cls, fd["stop"]))
            start = q["start"] if q else None
            l_mine = T.geodesic(cls, start) if start else None
            l_robot = T.geodesic(cls, start, "free_robot") if start else None
            p = fd["driven"] if fd else 0.0
            l_theirs = q["shortest"] if q else None
            if l_mine is not None and not np.isfinite(l_mine):
                s_eff = False
            else:
                s_eff = s
            spl_mine = spl(s_eff, l_mine, p) if l_mine is not None else 0.0
            spl_mixed = spl(s_eff, l_theirs, p) if l_theirs is not None else 0.0
            row["queries"] += 1
            row["success"] += s_eff
            row["spl"] += spl_mine
            row["spl_their_l"] += spl_mixed
            if l_mine and l_mine > 0:
                row["outside_q"] += 1
                row["spl_outside"] += spl_mine
            if l_theirs and l_theirs > 0:
                row["outside_q_their_l"] += 1
                row["spl_outside_their_l"] += spl_mixed
            row["success_agree"] += q is not None and float(s_eff) == q["success"]
            row["spl_agree"] += q is not None and abs(spl_mine - q["spl"]) < 1e-6
            query_log.append(
                dict(
                    scene=m["scene"],
                    row=m["row"],
                    cls=cls,
                    success=float(s_eff),
                    spl=spl_mine,
                    spl_their_l=spl_mixed,
                    l_mine=l_mine,
                    l_robot=l_robot,
                    l_theirs=l_theirs,
                    p=p,
                    p_theirs=q["driven"] if q else None,
                    privnav_success=q["success"] if q else None,
                    privnav_spl=q["spl"] if q else None,
                    start=start,
                    start_in_regions=T.regions_holding(cls, start) if start else None,
                    first_status=fd["status"] if fd else None,
                    first_stop=fd["stop"] if fd else None,
                    first_stop_regions=T.regions_holding(cls, fd["stop"]) if fd else None,
                )
            )
    summary = {}
    for name, r in sorted(rows.items()):
        summary[name] = dict(
            missions=int(r["missions"]),
            candidates=int(r["candidates"]),
            valid=int(r["valid"]),
            precision=r["valid"] / r["candidates"] if r["candidates"] else None,
            claimed=int(r["claimed"]),
            instances=int(r["instances"]),
            recall=r["claimed"] / r["instances"] if r["instances"] else None,
            queries=int(r["queries"]),
            success=r["success"] / r["queries"],
            spl=r["spl"] / r["queries"],
            spl_started_outside=r["spl_outside"] / r["outside_q"] if r["outside_q"] else None,
            queries_started_in_goal=int(r["queries"] - r["outside_q"]),
            spl_their_l=r["spl_their_l"] / r["queries"],
            spl_started_outside_their_l=(
                r["spl_outside_their_l"] / r["outside_q_their_l"] if r["outside_q_their_l"] else None
            ),
            verdict_agree=int(r["verdict_agree"]),
            valid_agree=int(r["valid_agree"]),
            success_agree=int(r["success_agree"]),
            spl_agree=int(r["spl_agree"]),
        )
    json.dump(dict(rows=summary, candidates=cand_log, queries=query_log), open(out_path, "w"), indent=1)
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
