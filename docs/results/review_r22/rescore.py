"""Independent re-scoring of out/multiroom/results.jsonl (round 22 review).

Imports nothing from privnav's `envs` package: the simulator (`sim.scenes`) is used only
for ground truth (instances, outlines, z ranges). Voxels are decoded here with
base64/zlib/numpy.

Identity rule (README "Scoring"): a cluster is made of instance i of the candidate's class
when at least half of its voxel centres lie inside i's footprint grown by 1.5 voxels
(0.075 m at 0.05 m voxels) in xy and inside i's z_range grown by the same; the instance with
the largest share is the one considered.  Three xy growths are scored side by side:
  mitre  - outline buffered with mitre joins (the box grown, main rule),
  round  - outline buffered with round joins,
  aabb   - the outline's axis-aligned bounding box grown.
"""

import base64
import json
import sys
import zlib
from collections import Counter, defaultdict

import numpy as np
import shapely
from shapely.geometry import box

sys.path.insert(0, "/work/main")
from sim.scenes import scene_for_seed  # ground truth only

RESULTS = "/work/main/out/multiroom/results.jsonl"
OUT = "/work/review22/rescore.json"
SHARE = 0.5
QUERIED = ["chair", "sofa", "table", "bed", "toilet", "door"]


def decode(text):
    raw = zlib.decompress(base64.b64decode(text))
    return np.frombuffer(raw, "<i2").reshape(-1, 3).astype(np.int64)


def regions(obj, grow):
    poly = obj.outline()
    out = {
        "mitre": poly.buffer(grow, join_style="mitre", mitre_limit=10.0),
        "round": poly.buffer(grow, join_style="round", quad_segs=32),
        "aabb": box(*poly.bounds).buffer(grow, join_style="mitre"),
    }
    return out


def shares(centres, objs, grow):
    """{variant: {instance_id: share}} over the given instances."""
    res = {"mitre": {}, "round": {}, "aabb": {}}
    if len(centres) == 0:
        return res
    x, y, z = centres[:, 0], centres[:, 1], centres[:, 2]
    for o in objs:
        zmin, zmax = o.z_range
        inz = (z >= zmin - grow) & (z <= zmax + grow)
        for k, reg in regions(o, grow).items():
            inxy = shapely.intersects_xy(reg, x, y)  # boundary counts as inside
            res[k][o.instance_id] = float(np.mean(inz & inxy))
    return res


def pick(share_map):
    if not share_map:
        return None, 0.0
    iid, s = max(share_map.items(), key=lambda kv: (kv[1], -kv[0]))
    return (iid if s >= SHARE else None), s


def main():
    missions = [json.loads(line) for line in open(RESULTS)]
    scenes = {}
    rows = defaultdict(lambda: Counter())
    disagreements = []
    size_mismatch = []
    second_drives = []
    status_violations = []
    verdict_issues = []
    count_issues = []
    near_threshold = []
    for m in missions:
        seed = int(m["scene"].split(":")[1])
        if seed not in scenes:
            scenes[seed] = scene_for_seed(seed)
        scene = scenes[seed]
        vs = float(m["voxel_size"])
        grow = 1.5 * vs
        row = m["row"]
        r = rows[row]
        r["missions"] += 1
        claimed = defaultdict(set)  # class -> instances claimed by valid candidates
        mine = Counter()
        n_again = 0
        for ci, c in enumerate(m["candidates"]):
            cls = c["class"]
            r["candidates"] += 1
            vox = decode(c["cluster_voxels"])
            if len(vox) != c["size"]:
                size_mismatch.append(
                    dict(scene=m["scene"], row=row, idx=ci, cls=cls, decoded=len(vox), size=c["size"])
                )
            else:
                r["size_ok"] += 1
            centres = (vox + 0.5) * vs
            objs = [o for o in scene.objects if o.category == cls]
            sh = shares(centres, objs, grow)
            picks = {k: pick(v) for k, v in sh.items()}
            mine_inst = picks["mitre"][0]
            theirs = c.get("cluster_instance")
            for k, (iid, _share) in picks.items():
                if iid == theirs:
                    r[f"agree_{k}"] += 1
            if mine_inst != theirs:
                disagreements.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        privnav=theirs,
                        mine=mine_inst,
                        shares={k: {str(i): round(s, 4) for i, s in v.items()} for k, v in sh.items()},
                    )
                )
            best = picks["mitre"][1]
            if abs(best - SHARE) < 0.05:
                near_threshold.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        share=round(best, 4),
                        mine=mine_inst,
                        privnav=theirs,
                    )
                )
            # verdict logic consistent with identity (stop side not recomputed)
            v = c["verdict"]
            if mine_inst is None and v not in ("wrong_object",):
                verdict_issues.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        verdict=v,
                        why="no instance by voxels but not wrong_object",
                    )
                )
            if mine_inst is not None and v == "wrong_object":
                verdict_issues.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        verdict=v,
                        why="instance by voxels but wrong_object",
                    )
                )
            if v == "duplicate" and mine_inst not in claimed[cls]:
                verdict_issues.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        verdict=v,
                        why="duplicate but no earlier valid claim of instance",
                    )
                )
            if v == "valid" and mine_inst in claimed[cls]:
                verdict_issues.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        verdict=v,
                        why="valid but instance already claimed",
                    )
                )
            if v == "valid" and c.get("instance") != mine_inst:
                verdict_issues.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        verdict=v,
                        why=f"valid but stop instance {c.get('instance')} != {mine_inst}",
                    )
                )
            if mine_inst is not None:
                inst = next(o for o in objs if o.instance_id == mine_inst)
                d = float(inst.outline().distance(shapely.Point(c["stop"][0], c["stop"][1])))
                stop_dist[v].append(d)
                if v == "valid" and c.get("instance") != mine_inst:
                    other = [o for o in scene.objects if o.instance_id == c.get("instance")]
                    d2 = float(other[0].outline().distance(shapely.Point(*c["stop"][:2]))) if other else None
                    verdict_issues[-1].update(
                        stop_to_cluster_inst_m=round(d, 3),
                        stop_to_stop_inst_m=None if d2 is None else round(d2, 3),
                    )
                if v == "stop_outside":
                    stop_outside_log.append(
                        dict(
                            scene=m["scene"],
                            row=row,
                            idx=ci,
                            cls=cls,
                            stop_to_inst_m=round(d, 3),
                            status=c["status"],
                            went_again=c["went_again"],
                        )
                    )
            if v == "valid":
                claimed[cls].add(mine_inst)
            mine[(cls, "generated")] += 1
            mine[(cls, v)] += 1
            # second drives
            if c["went_again"]:
                n_again += 1
                r["went_again"] += 1
                fd = c["first_drive"] or {}
                second_drives.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        first_status=fd.get("status"),
                        final_status=c["status"],
                        verdict=v,
                    )
                )
                if fd.get("status") == "reached":
                    verdict_issues.append(
                        dict(
                            scene=m["scene"],
                            row=row,
                            idx=ci,
                            cls=cls,
                            verdict=v,
                            why="went again after a reached first drive",
                        )
                    )
            elif c["first_drive"] is not None:
                verdict_issues.append(
                    dict(
                        scene=m["scene"],
                        row=row,
                        idx=ci,
                        cls=cls,
                        verdict=v,
                        why="first_drive set without went_again",
                    )
                )
        if n_again != m["went_again"]:
            count_issues.append(
                dict(
                    scene=m["scene"], row=row, field="went_again", mission=m["went_again"], candidates=n_again
                )
            )
        # per_class counts from verdicts and ground truth
        for cls in QUERIED:
            pc = m["per_class"][cls]
            gt = len([o for o in scene.objects if o.category == cls])
            exp = dict(
                gt=gt,
                generated=mine[(cls, "generated")],
                valid=mine[(cls, "valid")],
                covered=len(claimed[cls]),
                duplicates=mine[(cls, "duplicate")],
                wrong_object=mine[(cls, "wrong_object")],
            )
            for k, val in exp.items():
                if pc[k] != val:
                    count_issues.append(
                        dict(scene=m["scene"], row=row, cls=cls, field=k, mission=pc[k], mine=val)
                    )
            if (gt == 0) != (cls in m["absent_classes"]):
                count_issues.append(dict(scene=m["scene"], row=row, cls=cls, field="absent_classes"))
        gen = sum(mine[(c, "generated")] for c in QUERIED)
        val = sum(mine[(c, "valid")] for c in QUERIED)
        gts = sum(len([o for o in scene.objects if o.category == c]) for c in QUERIED)
        cov = sum(len(claimed[c]) for c in QUERIED)
        gp = val / gen if gen else None
        gr = cov / gts if gts else None
        for k, mineval in (("grounding_precision", gp), ("grounding_recall", gr)):
            if mineval is None or m[k] is None:
                if mineval != m[k]:
                    count_issues.append(dict(scene=m["scene"], row=row, field=k, mission=m[k], mine=mineval))
            elif abs(m[k] - mineval) > 1e-9:
                count_issues.append(dict(scene=m["scene"], row=row, field=k, mission=m[k], mine=mineval))
        # status logic of success: first candidate of the query, its first drive
        first = {}
        for c in m["candidates"]:
            first.setdefault(c["class"], c)
        queries = {q["class"]: q for q in m["per_query"]}
        present = [c for c in QUERIED if any(o.category == c for o in scene.objects)]
        if sorted(queries) != sorted(present):
            count_issues.append(
                dict(
                    scene=m["scene"],
                    row=row,
                    field="per_query classes",
                    mission=sorted(queries),
                    mine=sorted(present),
                )
            )
        succ = []
        for cls, q in queries.items():
            r["queries"] += 1
            c = first.get(cls)
            if c is None:
                fstat = None
            elif c["went_again"]:
                fstat = (c["first_drive"] or {}).get("status")
            else:
                fstat = c["status"]
            if c is not None and c["went_again"]:
                r["queries_first_cand_went_again"] += 1
                second_drives_q = dict(
                    scene=m["scene"],
                    row=row,
                    cls=cls,
                    first_status=fstat,
                    final_status=c["status"],
                    success=q["success"],
                    spl=q["spl"],
                )
                second_query_log.append(second_drives_q)
            if q["success"] > 0 and fstat != "reached":
                status_violations.append(
                    dict(scene=m["scene"], row=row, cls=cls, first_status=fstat, success=q["success"])
                )
            if q["success"] == 0 and q["spl"] != 0:
                status_violations.append(
                    dict(scene=m["scene"], row=row, cls=cls, why="spl>0 with success 0", spl=q["spl"])
                )
            if c is not None and c["went_again"] and q["success"] > 0:
                # SPL must use the first drive's length
                fd = c["first_drive"]["driven"]
                if q["driven"] != fd:
                    status_violations.append(
                        dict(
                            scene=m["scene"],
                            row=row,
                            cls=cls,
                            why="per_query driven != first_drive.driven",
                            driven=q["driven"],
                            first=fd,
                        )
                    )
            succ.append(q["success"])
        if succ and abs(np.mean(succ) - m["success"]) > 1e-9:
            count_issues.append(
                dict(
                    scene=m["scene"],
                    row=row,
                    field="success",
                    mission=m["success"],
                    mine=float(np.mean(succ)),
                )
            )
        if succ:
            r["success_sum"] += float(np.sum(succ))
    out = dict(
        rows={k: {kk: vv for kk, vv in v.items() if not kk.startswith("_")} for k, v in rows.items()},
        totals=dict(
            candidates=sum(v["candidates"] for v in rows.values()),
            agree_mitre=sum(v["agree_mitre"] for v in rows.values()),
            agree_round=sum(v["agree_round"] for v in rows.values()),
            agree_aabb=sum(v["agree_aabb"] for v in rows.values()),
            size_ok=sum(v["size_ok"] for v in rows.values()),
            went_again=sum(v["went_again"] for v in rows.values()),
        ),
        disagreements=disagreements,
        size_mismatch=size_mismatch,
        second_drives=second_drives,
        second_drive_queries=second_query_log,
        status_violations=status_violations,
        verdict_issues=verdict_issues,
        count_issues=count_issues,
        near_threshold=near_threshold,
        stop_to_instance_outline_m={
            k: dict(n=len(v), min=round(min(v), 3), max=round(max(v), 3)) for k, v in stop_dist.items()
        },
        stop_outside=stop_outside_log,
    )
    json.dump(out, open(OUT, "w"), indent=1)
    print(json.dumps({k: out[k] for k in ("rows", "totals", "stop_to_instance_outline_m")}, indent=1))
    for k in (
        "disagreements",
        "size_mismatch",
        "second_drives",
        "second_drive_queries",
        "status_violations",
        "verdict_issues",
        "count_issues",
        "near_threshold",
        "stop_outside",
    ):
        print(k, len(out[k]))
        for e in out[k][:40]:
            print("  ", json.dumps(e))


second_query_log = []
stop_dist = defaultdict(list)
stop_outside_log = []

if __name__ == "__main__":
    main()
