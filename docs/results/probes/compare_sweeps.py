"""Two sweeps of the same missions, row by row and mission by mission (round 23's choice of
the follower's start-contact allowance; docs/results/validation_start_contact.json):
``python docs/results/probes/compare_sweeps.py BEFORE_DIR AFTER_DIR --what TEXT > OUT.json``.

Per row: grounding precision / recall, success, SPL and collisions of each sweep's
summary.json; per mission whose candidates changed: each changed candidate's class, verdict
and drive status before and after; and how many drives ended in a collision within 2 cm of
where they began (a base left touching the scene: the signature the allowance answers)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

KEYS = ("grounding_precision", "grounding_recall", "success", "spl")


def _missions(folder: Path) -> dict:
    from envs.runner import read_results  # SPL as scored now

    return {(m["scene"], m["row"]): m for m in read_results(folder / "results.jsonl")}


def _pinned(m: dict) -> int:
    n = 0
    for c in m["candidates"]:
        for d in (c.get("first_drive") or {}, c):
            if d.get("status") == "collision" and (d.get("driven") or 0.0) < 0.02:
                n += 1
    return n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--what", default="")
    a = ap.parse_args()
    sums = {
        k: json.loads((getattr(a, k) / "summary.json").read_text())["models"] for k in ("before", "after")
    }
    rows = {}
    for row in sums["before"]:
        rows[row] = {k: {x: round(sums[k][row][x], 4) for x in KEYS} for k in ("before", "after")}
    before, after = _missions(a.before), _missions(a.after)
    changed = []
    pinned = {"before": 0, "after": 0}
    collisions = {"before": {}, "after": {}}
    for key in sorted(before):
        b, f = before[key], after[key]
        for name, m in (("before", b), ("after", f)):
            pinned[name] += _pinned(m)
            collisions[name][key[1]] = collisions[name].get(key[1], 0) + m["collisions"]

        def brief(m):
            return [(c["class"], c["verdict"], c["status"]) for c in m["candidates"]]

        if brief(b) != brief(f) or abs(b["spl"] - f["spl"]) > 1e-9:
            diff = [
                {
                    "class": x[0],
                    "before": {"verdict": x[1], "status": x[2]},
                    "after": {"verdict": y[1], "status": y[2]},
                }
                for x, y in zip(brief(b), brief(f), strict=False)  # counts differ: see "candidates"
                if x != y
            ]
            changed.append(
                {
                    "scene": key[0],
                    "row": key[1],
                    "candidates": [len(b["candidates"]), len(f["candidates"])],
                    "precision": [round(b["grounding_precision"], 4), round(f["grounding_precision"], 4)],
                    "recall": [round(b["grounding_recall"], 4), round(f["grounding_recall"], 4)],
                    "success": [round(b["success"], 4), round(f["success"], 4)],
                    "spl": [round(b["spl"], 4), round(f["spl"], 4)],
                    "changed": diff,
                }
            )
    for row in rows:
        for k in ("before", "after"):
            rows[row][k]["collisions"] = collisions[k].get(row, 0)
    out = {
        "what": a.what,
        "before": str(a.before),
        "after": str(a.after),
        "missions": len(before),
        "rows": rows,
        "drives_ended_pinned": pinned,
        "missions_changed": changed,
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
