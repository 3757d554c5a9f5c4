"""The closed loop: scoring by hand, and a whole mission on the lab preset."""

from __future__ import annotations

import json

import pytest
from shapely.geometry import box

from envs.scoring import Instance, Stop, grounding, match_stop, spl

CHAIRS = [Instance(1, "chair", box(0, 0, 0.5, 0.5)), Instance(2, "chair", box(4, 0, 4.5, 0.5))]


def test_a_stop_counts_within_one_metre_of_the_footprint():
    assert match_stop((1.4, 0.25), CHAIRS) == 1  # 0.9 m from the first chair's edge
    assert match_stop((1.6, 0.25), CHAIRS) is None  # 1.1 m
    assert match_stop((1.4, 0.25), CHAIRS, navigable=lambda x, y: False) is None  # not in free space
    assert match_stop(None, CHAIRS) is None


def test_two_candidates_on_one_chair_give_precision_one_recall_half():
    stops = [Stop("chair", (1.4, 0.25)), Stop("chair", (0.25, 1.2))]
    s = grounding(stops, CHAIRS, ["chair"])
    assert s["grounding_precision"] == 1.0
    assert s["grounding_recall"] == 0.5
    assert s["per_class"]["chair"] == {"gt": 2, "generated": 2, "valid": 2, "covered": 1}
    # an invalid stop lowers precision, not recall
    s = grounding([*stops, Stop("chair", (2.25, 3.0))], CHAIRS, ["chair"])
    assert s["grounding_precision"] == pytest.approx(2 / 3) and s["grounding_recall"] == 0.5
    with pytest.raises(ValueError, match="not queried"):
        grounding([Stop("sofa", (0, 0))], CHAIRS, ["chair"])


def test_spl_follows_habitat():
    assert spl(True, 4.0, 5.0) == pytest.approx(0.8)
    assert spl(True, 4.0, 3.0) == 1.0
    assert spl(False, 4.0, 4.0) == 0.0


def test_unknown_target_class_is_refused():
    from envs.mission import MissionConfig

    with pytest.raises(ValueError, match="unknown class 'sofaa'"):
        MissionConfig(targets=("chair", "sofaa"))


def test_oracle_mission_on_the_lab_grounds_every_object(tmp_path):
    from envs.cli import main

    out = tmp_path / "run"
    assert main(["navigate", "--preset", "lab", "--perception", "oracle", "--out", str(out), "--json"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["grounding_precision"] == 1.0 and metrics["grounding_recall"] == 1.0
    assert metrics["per_class"]["chair"] == {"gt": 2, "generated": 2, "valid": 2, "covered": 2}
    assert metrics["success"] == 1.0 and 0 < metrics["spl"] <= 1.0
    assert metrics["collisions"] <= 2  # a brush at most: the bumper puts what it felt on the map
    for name in ("report.html", "semantic_map.ply", "map.png", "navmap.png", "frames.png"):
        assert (out / name).stat().st_size > 0
    html = (out / "report.html").read_text()
    assert "Table IV" in html and "data:image/png;base64," in html


def test_cli_refuses_bad_mission_and_3d_input(capsys):
    from envs.cli import main

    assert main(["navigate", "--preset", "lab", "--scene-seed", "3"]) == 2
    assert "exactly one of" in capsys.readouterr().err
    assert main(["navigate", "--preset", "lab", "--targets", "chair,unicorn"]) == 2
    assert "unknown class 'unicorn'" in capsys.readouterr().err
    assert main(["eval3d", "--model", "depth_only", "--mapping", "refine3d", "--scenes", "2000"]) == 2
    assert "trained on 'ours'" in capsys.readouterr().err
