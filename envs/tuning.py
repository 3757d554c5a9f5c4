"""Choosing ``envs.mission.MIN_CONFIDENCE`` on validation scenes (``privnav choose-confidence``).

The experiment ``assets/experiments/validation.yaml`` runs every model's missions on the
validation scenes with no confidence bar (``min_confidence: 0``). Each bar is then scored by
replaying the candidates at or above it, in their order: a candidate's verdict depends only on
its own cluster and stop, except that a ``duplicate`` becomes ``valid`` when the candidate that
claimed its instance is dropped, which the replay follows. (The robot would drive a shorter
route with fewer candidates, so stops may differ slightly from a mission run at the bar.)
Per mapping, the bar with the best F1 of pooled grounding precision and recall is chosen: a
flat bar, or a ``nav.goals.ConfidenceBar`` that holds clusters of at least ``large_size`` voxels
to a lower ``large`` bar, when that scores a better F1 (ties go to the flat bar).
"""

from __future__ import annotations

import numpy as np

BARS = tuple(round(float(b), 2) for b in np.arange(0.0, 0.951, 0.05))
#: the cluster sizes (voxels) from which the lower ``large`` bar may hold
LARGE_SIZES = (100, 200, 300, 500, 1000)


def replay(result: dict, bar) -> tuple[int, int, int]:
    """(generated, valid, instances claimed) of one mission's candidates at or above ``bar``
    (a number, or a ``ConfidenceBar`` by cluster size)."""
    from nav.goals import confidence_bar

    bar = confidence_bar(bar)
    claimed: set[tuple[str, int]] = set()
    generated = valid = 0
    for c in result["candidates"]:
        if c["confidence"] < bar(c["size"]):
            continue
        generated += 1
        if c["verdict"] in ("valid", "duplicate") and (c["class"], c["cluster_instance"]) not in claimed:
            claimed.add((c["class"], c["cluster_instance"]))
            valid += 1
    return generated, valid, len(claimed)


def _score(rs: list[dict], gt: int, bar) -> dict:
    gen, valid, claimed = (sum(v) for v in zip(*(replay(r, bar) for r in rs), strict=True))
    p = valid / gen if gen else 0.0
    rec = claimed / gt if gt else 0.0
    f1 = 2 * p * rec / (p + rec) if p + rec else 0.0
    return {"precision": p, "recall": rec, "f1": f1, "generated": gen}


def choose_min_confidence(results: list[dict], bars=BARS, large_sizes=LARGE_SIZES) -> dict:
    """Per mapping (results pooled over its models and scenes): precision, recall and F1 at
    every flat bar (``bars``), and the chosen bar: the best F1 over the flat bars and the
    by-size ones (``small`` and ``large`` from ``bars``, large below small, ``large_size``
    from ``large_sizes``). Ties go to the flat bar (and among flat bars to the lower), then to
    the lower ``small``, the higher ``large`` and the larger ``large_size``: the by-size rule
    that departs least from a flat bar."""
    from nav.goals import ConfidenceBar
    from perception.evaluate3d import default_mapping

    if not results:
        raise ValueError("no finished missions to choose from")
    if any(r.get("min_confidence") not in (None, 0, 0.0) for r in results):
        raise ValueError("the validation missions must run without a bar (min_confidence: 0)")
    by_mapping: dict[str, list[dict]] = {}
    for r in results:
        by_mapping.setdefault(default_mapping(r["perception"]), []).append(r)
    out = {}
    for mapping, rs in sorted(by_mapping.items()):
        gt = sum(c["gt"] for r in rs for c in r["per_class"].values())
        rows = [{"bar": bar, **_score(rs, gt, bar)} for bar in bars]
        flat = max(rows, key=lambda row: (round(row["f1"], 9), -row["bar"]))
        best, best_key = ConfidenceBar(flat["bar"]), (round(flat["f1"], 9), 1, 0.0, 0.0, 0)
        by_size = []
        for small in bars:
            for large in (b for b in bars if b < small):
                for size in large_sizes:
                    bar = ConfidenceBar(small, large, size)
                    row = {"bar": bar.as_json(), **_score(rs, gt, bar)}
                    by_size.append(row)
                    key = (round(row["f1"], 9), 0, -small, large, size)
                    if key > best_key:
                        best, best_key = bar, key
        top = sorted(by_size, key=lambda row: -row["f1"])[:10]
        chosen = {"bar": best.as_json(), **_score(rs, gt, best)}
        out[mapping] = {
            "models": sorted({r["perception"] for r in rs}),
            "missions": len(rs),
            "chosen": best.as_json(),
            "chosen_score": chosen,
            "bars": rows,
            "best_by_size": top,
        }
    return {"scenes": sorted({r["scene"] for r in results}), "mappings": out}
