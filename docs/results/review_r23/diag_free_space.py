"""Diagnostic for review.md: why my geodesic l differs from the records' `shortest`.

Re-runs score.py's geodesic with one change: the free cells (where goal cells and paths may lie)
are taken from `sim.scenes` `Scene.navigable(clearance=-0.08)` (robot radius less 8 cm, one-cell
margin on a rasterised grid, largest component) instead of my exact clearance > 0.14 m.
Nothing from `envs` is imported. Reads docs/results/review_r23/score.json (run score.py first).
"""

import json
import sys

import numpy as np

sys.path.insert(0, "/work/main/docs/results/review_r23")
sys.path.insert(0, "/work/main")
import score  # noqa: E402

from sim.scenes import scene_for_seed  # noqa: E402

d = json.load(open("/work/main/docs/results/review_r23/score.json"))
Q = [q for q in d["queries"] if q["l_theirs"] > 0]
T = {}
for q in Q:
    seed = int(q["scene"].split(":")[1])
    if seed not in T:
        t = score.Truth(scene_for_seed(seed))
        spec, f = t.scene.navigable(clearance=-0.08)
        assert spec.shape == (t.rows, t.cols)
        print(
            seed,
            "free cells: mine",
            int(t.free_slim.sum()),
            "navigable(-0.08)",
            int(f.sum()),
            "mine only",
            int((t.free_slim & ~f).sum()),
            "theirs only",
            int((f & ~t.free_slim).sum()),
        )
        t.free_slim, t._regions, t._graphs = f, {}, {}
        T[seed] = t
diff = np.array([T[int(q["scene"].split(":")[1])].geodesic(q["cls"], q["start"]) - q["l_theirs"] for q in Q])
base = np.array([q["l_mine"] - q["l_theirs"] for q in Q])
for name, x in (("my free cells", base), ("navigable(-0.08)", diff)):
    print(
        f"{name}: |l - shortest| <= 1.5 mm for {int(np.sum(np.abs(x) <= 0.0015))} of {len(x)}, "
        f"range {x.min():+.3f} .. {x.max():+.3f} m"
    )

# The residuals: the records' start is rounded to 1 mm; where it lies within 1 mm of a cell edge
# the robot's true start may sit in the neighbouring cell. Try every cell within 1 mm of it.
print("residuals with navigable(-0.08):")
for q, x in zip(Q, diff, strict=True):
    if abs(x) <= 0.0015:
        continue
    t = T[int(q["scene"].split(":")[1])]
    sx, sy = q["start"][:2]
    ls = sorted(
        {
            round(t.geodesic(q["cls"], (sx + dx, sy + dy)), 4)
            for dx in (-0.001, 0, 0.001)
            for dy in (-0.001, 0, 0.001)
        }
    )
    hit = any(abs(v - q["l_theirs"]) <= 0.0015 for v in ls)
    print(
        f"  {q['scene']} {q['row']} {q['cls']}: shortest {q['l_theirs']}, start {q['start'][:2]}, "
        f"l over starts within 1 mm {ls}: {'matches' if hit else 'no match'}"
    )
