"""Why a sweep's row missed each instance it missed (``privnav misses``): for every ground-truth
instance of a queried class that no candidate of the row claimed, the stage that lost it.

Scoring only: it reads the answer key (the scenes' instances), as ``envs.scoring`` does, and
never feeds anything back to a mission. A mission's record (``results.jsonl``) holds its
candidates and its dropped clusters, each with the instance its voxels are made of
(``cluster_instance``), so the reason is read from them, in this order:

* ``confidence_bar``: a cluster of the instance reached grounding but was less sure than the
  mission's bar for its size (a run with a lower bar than the default, e.g. validation's 0);
* ``navigation``: a candidate of it passed the bar, but the robot's stop did not count (it
  stopped outside the instance's view points, or never reached its goal);
* ``low_confidence``, ``too_small``, ``no_reachable_goal``: its largest cluster was dropped for
  that reason (``nav.goals.DROP_REASONS``);
* ``never_mapped``: no cluster of the queried class was made of it (never seen, or labelled as
  another class).
"""

from __future__ import annotations

import collections
from pathlib import Path

from nav.goals import confidence_bar
from sim.scenes.config import UNNAMED_STYLE

#: the stages an instance can be lost at, in the order they are read
MISS_REASONS = (
    "confidence_bar",
    "navigation",
    "low_confidence",
    "too_small",
    "no_reachable_goal",
    "never_mapped",
)


def record_scene(record: dict):
    """The scene a results record ran in (its style is named in its key, as ``Mission.key``)."""
    from envs.runner import mission_scene

    style = next(
        (p.split("=", 1)[1] for p in record["key"].split("|") if p.startswith("style=")), UNNAMED_STYLE
    )
    return mission_scene(record["scene"], style)


def instance_misses(record: dict, scene) -> list[dict]:
    """One mission's missed instances: scene, class, instance id and reason, with the size and
    confidence of the cluster that reason was read from (None for ``never_mapped``)."""
    from envs.scoring import scene_instances

    bar = confidence_bar(record["min_confidence"])
    claimed = {
        c["cluster_instance"]
        for c in record["candidates"]
        if c["verdict"] in ("valid", "duplicate") and c["confidence"] >= bar(c["size"], c["class"])
    }
    out = []
    for inst in scene_instances(scene, list(record["per_class"])):
        if inst.instance_id in claimed:
            continue
        own = [c for c in record["candidates"] if c["cluster_instance"] == inst.instance_id]
        # a cluster of another class is not this instance's miss (records before round 23
        # named the instance of any queried class a dropped cluster was made of)
        drops = [
            d
            for d in record["dropped"]
            if d.get("cluster_instance") == inst.instance_id and d.get("class") == inst.cls
        ]
        entry = {"scene": record["scene"], "class": inst.cls, "instance": inst.instance_id}
        if own:
            best = max(own, key=lambda c: c["confidence"])
            passed = best["confidence"] >= bar(best["size"], best["class"])
            entry |= {
                "reason": "navigation" if passed else "confidence_bar",
                "size": best["size"],
                "confidence": round(best["confidence"], 3),
            }
            if passed:
                entry |= {
                    "verdict": best["verdict"],
                    "status": best.get("status"),
                    "went_again": best.get("went_again", False),  # absent before round 21
                }
        elif drops:
            d = max(drops, key=lambda d: d["size"])
            entry |= {"reason": d["reason"], "size": d["size"], "confidence": round(d["confidence"], 3)}
        else:
            entry |= {"reason": "never_mapped", "size": None, "confidence": None}
        out.append(entry)
    return out


def row_misses(out: Path, row: str) -> dict:
    """Every missed instance of a row of a sweep (the folder ``privnav run --out`` wrote) and
    the count per reason, over the missions of the experiment it last ran (``run.json``: a
    resumed run keeps the results of missions no longer in its experiment); ValueError naming
    the rows there when ``row`` is not one of them."""
    import json

    from envs.runner import read_results

    out = Path(out)
    results, run = out / "results.jsonl", out / "run.json"
    if not out.is_dir() or not results.is_file() or not run.is_file():
        raise FileNotFoundError(
            f"no sweep at {out}: expected the folder of `privnav run --out` (results.jsonl, run.json)"
        )
    try:
        current = set(json.loads(run.read_text())["missions"])
        records = [r for r in read_results(results) if isinstance(r, dict) and r.get("key") in current]
    except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError):
        raise ValueError(
            f"{out} is not a sweep `privnav run` wrote: unreadable results.jsonl or run.json"
        ) from None
    if not records or not all(
        {"per_class", "row", "candidates", "dropped", "scene"} <= set(r) for r in records
    ):
        raise ValueError(f"{results} holds no mission records of the experiment in {run}")
    rows = sorted({r["row"] for r in records})
    if row not in rows:
        raise ValueError(f"no row {row!r} in {out}; its rows: {', '.join(rows)}")
    missions = [r for r in records if r["row"] == row]
    missed = []
    for record in missions:
        missed += instance_misses(record, record_scene(record))
    counts = collections.Counter(m["reason"] for m in missed)
    return {
        "row": row,
        "missions": len(missions),
        "missed": len(missed),
        "by_reason": {k: counts[k] for k in MISS_REASONS if counts[k]},
        "instances": missed,
    }
