"""Choosing ``envs.mission.MIN_CONFIDENCE`` on validation scenes (``privnav choose-confidence``).

The experiment ``assets/experiments/validation.yaml`` runs every model's missions on the
validation scenes with no confidence bar (``min_confidence: 0``). Each bar is then scored by
replaying the candidates at or above it, in their order: a candidate's verdict depends only on
its own cluster and stop, except that a ``duplicate`` becomes ``valid`` when the candidate that
claimed its instance is dropped, which the replay follows. (The robot would drive a shorter
route with fewer candidates, so stops may differ slightly from a mission run at the bar.)
Per mapping, the bar with the best F1 of pooled grounding precision and recall is chosen.
"""

from __future__ import annotations

import numpy as np

BARS = tuple(round(float(b), 2) for b in np.arange(0.0, 0.951, 0.05))


def replay(result: dict, bar: float) -> tuple[int, int, int]:
    """(generated, valid, instances claimed) of one mission's candidates at or above ``bar``."""
    claimed: set[tuple[str, int]] = set()
    generated = valid = 0
    for c in result["candidates"]:
        if c["confidence"] < bar:
            continue
        generated += 1
        if c["verdict"] in ("valid", "duplicate") and (c["class"], c["cluster_instance"]) not in claimed:
            claimed.add((c["class"], c["cluster_instance"]))
            valid += 1
    return generated, valid, len(claimed)


def choose_min_confidence(results: list[dict], bars=BARS) -> dict:
    """Per mapping (results pooled over its models and scenes): precision, recall and F1 at
    every bar, and the chosen bar (best F1; the lower bar on ties)."""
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
        rows = []
        for bar in bars:
            gen, valid, claimed = (sum(v) for v in zip(*(replay(r, bar) for r in rs), strict=True))
            p = valid / gen if gen else 0.0
            rec = claimed / gt if gt else 0.0
            f1 = 2 * p * rec / (p + rec) if p + rec else 0.0
            rows.append({"bar": bar, "precision": p, "recall": rec, "f1": f1, "generated": gen})
        best = max(rows, key=lambda row: (round(row["f1"], 9), -row["bar"]))
        out[mapping] = {
            "models": sorted({r["perception"] for r in rs}),
            "missions": len(rs),
            "chosen": best["bar"],
            "bars": rows,
        }
    return {"scenes": sorted({r["scene"] for r in results}), "mappings": out}
