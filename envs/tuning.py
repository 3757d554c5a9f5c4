"""Choosing a model set's confidence bars (``envs.mission.confidence_bars``) on validation
scenes (``privnav choose-confidence``).

The experiment ``assets/experiments/validation.yaml`` runs every model's missions on the
validation scenes with no confidence bar (``min_confidence: 0``). Each bar is then scored by
replaying the candidates at or above it, in their order: a candidate's verdict depends only on
its own cluster and stop, except that a ``duplicate`` becomes ``valid`` when the candidate that
claimed its instance is dropped, which the replay follows. (The robot would drive a shorter
route with fewer candidates, so stops may differ slightly from a mission run at the bar.)
Per mapping, the bar with the best F1 of pooled grounding precision and recall is chosen: a
flat bar, or a ``nav.goals.ConfidenceBar`` that holds clusters of at least ``large_size`` voxels
to a lower ``large`` bar, when that scores a better F1 (ties go to the flat bar). Then, class by
class, a bar of the class's own (flat or by size) replaces the mapping's for that class where
it scores a strictly better pooled F1 with every other class at its bar: ties keep the
mapping's, so a class gets a bar of its own only where validation shows it a better one.
"""

from __future__ import annotations

import numpy as np

BARS = tuple(round(float(b), 2) for b in np.arange(0.0, 0.951, 0.05))
#: the cluster sizes (voxels) from which the lower ``large`` bar may hold
LARGE_SIZES = (100, 200, 300, 500, 1000)
#: how often the class-by-class step goes over the classes: pooled F1 ties each class's best
#: bar to the others', so a second pass may move a class the first set; it settles in two here
CLASS_PASSES = 3


def _counts(candidates: list[dict], bar) -> tuple[int, int, int]:
    """(generated, valid, instances claimed) of ``candidates`` (one mission's, in their order)
    at or above ``bar`` (a ``ConfidenceBar``, by size and class)."""
    claimed: set[tuple[str, int]] = set()
    generated = valid = 0
    for c in candidates:
        if c["confidence"] < bar(c["size"], c["class"]):
            continue
        generated += 1
        # a duplicate counts once the claim before it is barred, if its own stop was in the
        # region (``stop_in_region``; records before round 23 lack it: every duplicate of
        # theirs that was checked had its stop inside)
        right = c["verdict"] == "valid" or (c["verdict"] == "duplicate" and c.get("stop_in_region", True))
        if right and (c["class"], c["cluster_instance"]) not in claimed:
            claimed.add((c["class"], c["cluster_instance"]))
            valid += 1
    return generated, valid, len(claimed)


def replay(result: dict, bar) -> tuple[int, int, int]:
    """(generated, valid, instances claimed) of one mission's candidates at or above ``bar``
    (a number, or a ``ConfidenceBar`` by cluster size and class)."""
    from nav.goals import confidence_bar

    return _counts(result["candidates"], confidence_bar(bar))


def _f1(gen: int, valid: int, claimed: int, gt: int) -> dict:
    p = valid / gen if gen else 0.0
    rec = claimed / gt if gt else 0.0
    f1 = 2 * p * rec / (p + rec) if p + rec else 0.0
    return {"precision": p, "recall": rec, "f1": f1, "generated": gen}


def _score(rs: list[dict], gt: int, bar) -> dict:
    return _f1(*(sum(v) for v in zip(*(replay(r, bar) for r in rs), strict=True)), gt)


def _candidate_bars(bars, large_sizes):
    """Every flat and by-size bar with its tie-break key (after F1): the flat bars first, the
    lower of them first, then the by-size bar that departs least from a flat one (the lower
    ``small``, the higher ``large``, the larger ``large_size``)."""
    from nav.goals import ConfidenceBar

    for b in bars:
        yield ConfidenceBar(b), (1, -b, 0.0, 0)
    for small in bars:
        for large in (b for b in bars if b < small):
            for size in large_sizes:
                yield ConfidenceBar(small, large, size), (0, -small, large, size)


def _own_bars(rs: list[dict], gt: int, base, bars, large_sizes) -> tuple:
    """The (class, bar) pairs that beat ``base`` for their class, as ``ConfidenceBar.classes``."""
    from nav.goals import ConfidenceBar

    classes = sorted({c["class"] for r in rs for c in r["candidates"]})
    by_class = {cls: [[c for c in r["candidates"] if c["class"] == cls] for r in rs] for cls in classes}

    def counts(cls, bar):
        return np.sum([_counts(cands, bar) for cands in by_class[cls]], axis=0)

    options = list(_candidate_bars(bars, large_sizes))
    own: dict[str, ConfidenceBar] = {}
    for _ in range(CLASS_PASSES):
        moved = False
        for cls in classes:
            rest = sum((counts(k, own.get(k, base)) for k in classes if k != cls), np.zeros(3, int))
            current = own.get(cls, base)
            to_beat = round(_f1(*(rest + counts(cls, current)), gt)["f1"], 9)
            best, best_key = current, None
            for bar, tie in options:
                key = (round(_f1(*(rest + counts(cls, bar)), gt)["f1"], 9), *tie)
                if key[0] > to_beat and (best_key is None or key > best_key):
                    best, best_key = bar, key
            if best != current:
                own[cls], moved = best, True
        if not moved:
            break
    return tuple((cls, own[cls]) for cls in classes if cls in own and own[cls] != base)


def _choose(rs: list[dict], bars, large_sizes) -> dict:
    """``choose_min_confidence``'s choice and scores on the missions ``rs``."""
    from nav.goals import ConfidenceBar

    gt = sum(c["gt"] for r in rs for c in r["per_class"].values())
    rows = [{"bar": bar, **_score(rs, gt, bar)} for bar in bars]
    best, best_key, by_size = None, None, []
    for bar, tie in _candidate_bars(bars, large_sizes):
        row = {"bar": bar.as_json(), **_score(rs, gt, bar)}
        if bar.large_size is not None:
            by_size.append(row)
        key = (round(row["f1"], 9), *tie)
        if best_key is None or key > best_key:
            best, best_key = bar, key
    top = sorted(by_size, key=lambda row: -row["f1"])[:10]
    size_rule = {"bar": best.as_json(), **_score(rs, gt, best)}
    own = _own_bars(rs, gt, best, bars, large_sizes)
    best = ConfidenceBar(best.small, best.large, best.large_size, own)
    chosen = {"bar": best.as_json(), **_score(rs, gt, best)}
    return {
        "models": sorted({r["perception"] for r in rs}),
        "missions": len(rs),
        "chosen": best.as_json(),
        "chosen_score": chosen,
        "without_classes": size_rule,
        "bars": rows,
        "best_by_size": top,
    }


def choose_min_confidence(results: list[dict], bars=BARS, large_sizes=LARGE_SIZES) -> dict:
    """Per mapping (results pooled over its models and scenes): precision, recall and F1 at
    every flat bar (``bars``), and the chosen bar: the best F1 over the flat bars and the
    by-size ones (``small`` and ``large`` from ``bars``, large below small, ``large_size``
    from ``large_sizes``). Ties go to the flat bar (and among flat bars to the lower), then to
    the lower ``small``, the higher ``large`` and the larger ``large_size``: the by-size rule
    that departs least from a flat bar. Then each class's own bar where one scores a strictly
    better F1 (``ConfidenceBar.classes``; the same candidates and ties). Where several models
    share a mapping (the baselines' fused maps), each model also gets a bar of its own, chosen
    the same way on its missions alone, under ``"<mapping>:<model>"`` (``bar_for``): one pooled
    bar suits one model's confidences and not another's."""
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
        out[mapping] = _choose(rs, bars, large_sizes)
        models = sorted({r["perception"] for r in rs})
        for model in models if len(models) > 1 else ():
            mine = [r for r in rs if r["perception"] == model]
            out[f"{mapping}:{model}"] = _choose(mine, bars, large_sizes)
    return {"scenes": sorted({r["scene"] for r in results}), "mappings": out}
