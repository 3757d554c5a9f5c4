"""``privnav misses``: each missed instance of a sweep's row, with the stage that lost it."""

from __future__ import annotations

import json

import pytest

from envs.cli import main
from envs.misses import MISS_REASONS, instance_misses, row_misses
from envs.scoring import scene_instances
from sim.scenes import scene_for_seed

TARGETS = ["chair", "sofa", "table", "bed", "toilet", "door"]
BAR = {"small": 0.9, "large": 0.6, "large_size": 200}


@pytest.fixture(scope="module")
def scene():
    return scene_for_seed(1003)


def _record(scene, scene_seed: int = 1003) -> tuple[dict, list]:
    """A mission record over a real scene's instances: one claimed, and one lost at each stage."""
    instances = scene_instances(scene, TARGETS)
    assert len(instances) >= 6
    a, b, c, d, e, f = (i.instance_id for i in instances[:6])

    cls_of = {i.instance_id: i.cls for i in instances}

    def other_than(cls: str) -> str:
        return next(t for t in TARGETS if t != cls)

    def cand(inst, confidence, size, verdict):
        return {
            "class": cls_of[inst],
            "cluster_instance": inst,
            "confidence": confidence,
            "size": size,
            "verdict": verdict,
            "status": "reached",
        }

    record = {
        "key": f"seed:{scene_seed}|ours|rrtconnect|x|frontier|seed=0|min_confidence=0",
        "row": "ours",
        "scene": f"seed:{scene_seed}",
        "per_class": dict.fromkeys(TARGETS, {}),
        "min_confidence": BAR,
        "candidates": [
            cand(a, 0.95, 120, "valid"),  # claimed
            cand(b, 0.80, 120, "valid"),  # right, under the small clusters' 0.9
            cand(c, 0.70, 300, "stop_outside"),  # over the large clusters' 0.6: navigation
        ],
        "dropped": [
            {"class": cls_of[d], "cluster_instance": d, "reason": "too_small", "size": 12, "confidence": 0.5},
            {
                "class": cls_of[d],
                "cluster_instance": d,
                "reason": "low_confidence",
                "size": 60,
                "confidence": 0.4,
            },
            {
                "class": cls_of[e],
                "cluster_instance": e,
                "reason": "no_reachable_goal",
                "size": 90,
                "confidence": 0.99,
            },
            {"class": "sofa", "cluster_instance": None, "reason": "too_small", "size": 3, "confidence": 0.2},
            # a cluster of another class over f (records before round 23 named it so): f was
            # never mapped as its own class
            {
                "class": other_than(cls_of[f]),
                "cluster_instance": f,
                "reason": "low_confidence",
                "size": 69,
                "confidence": 0.65,
            },
        ],
    }
    return record, [a, b, c, d, e, f]


def test_each_missed_instance_gets_the_stage_that_lost_it(scene):
    record, (a, b, c, d, e, f) = _record(scene)
    missed = {m["instance"]: m for m in instance_misses(record, scene)}
    assert a not in missed
    assert missed[b]["reason"] == "confidence_bar" and missed[b]["size"] == 120
    assert missed[c]["reason"] == "navigation" and missed[c]["verdict"] == "stop_outside"
    assert missed[c]["went_again"] is False  # a record from before the second drive: not driven again
    assert missed[d]["reason"] == "low_confidence" and missed[d]["size"] == 60  # its largest drop
    assert missed[e]["reason"] == "no_reachable_goal"
    assert missed[f]["reason"] == "never_mapped" and missed[f]["size"] is None
    n = len(scene_instances(scene, TARGETS))
    assert len(missed) == n - 1 and {m["reason"] for m in missed.values()} <= set(MISS_REASONS)
    # a class held to a bar of its own: b's class at 0.75 claims b
    cls_b = next(i.cls for i in scene_instances(scene, TARGETS) if i.instance_id == b)
    own = dict(record, min_confidence={**BAR, "classes": {cls_b: 0.75}})
    assert b not in {m["instance"] for m in instance_misses(own, scene)}


def test_a_sweeps_row_counts_only_its_experiments_missions_and_bad_input_is_one_line(scene, tmp_path, capsys):
    record, _ = _record(scene)
    stale = dict(record, key=record["key"] + "|depth_noise")  # a mission no longer in the experiment
    (tmp_path / "results.jsonl").write_text(json.dumps(stale) + "\n" + json.dumps(record) + "\n")
    (tmp_path / "run.json").write_text(json.dumps({"missions": [record["key"]]}))
    result = row_misses(tmp_path, "ours")
    assert result["missions"] == 1 and result["missed"] == len(result["instances"])
    assert result["by_reason"]["confidence_bar"] == 1 and result["by_reason"]["navigation"] == 1
    assert main(["misses", str(tmp_path), "--row", "ours", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == result
    assert main(["misses", str(tmp_path), "--row", "oracle"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "its rows: ours" in err
    assert main(["misses", str(tmp_path / "nowhere"), "--row", "ours"]) == 2
    assert "no sweep at" in capsys.readouterr().err
    (tmp_path / "run.json").write_bytes(bytes(range(256)))
    assert main(["misses", str(tmp_path), "--row", "ours"]) == 2
    assert "is not a sweep" in capsys.readouterr().err
