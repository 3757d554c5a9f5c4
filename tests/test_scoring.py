"""Scoring against the answer key: view-point goal regions, identity-checked verdicts,
Habitat's success over every query. On the lab preset, with candidates made by hand."""

from __future__ import annotations

import json

import numpy as np
import pytest
from shapely.geometry import Point
from shapely.ops import nearest_points

from envs.scoring import (
    VERDICTS,
    CandidateView,
    SceneGoals,
    cluster_instance,
    grounding,
    query_success,
    scene_instances,
    spl,
)


@pytest.fixture(scope="module")
def lab():
    from sim.scenes import generate_from_seed, preset

    scene = generate_from_seed(preset("lab"), 0)
    return scene, SceneGoals(scene)


def _inside(obj, n: int = 60, seed: int = 0) -> np.ndarray:
    """n points inside an object's box (its outline x its height range)."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = obj.outline().bounds
    pts = []
    while len(pts) < n:
        p = rng.uniform([x0, y0, obj.z_range[0]], [x1, y1, obj.z_range[1]])
        if obj.outline().contains(Point(p[:2])):
            pts.append(p)
    return np.array(pts)


def _view_point(goals: SceneGoals, instance_id: int) -> tuple[float, float]:
    cells = np.argwhere(goals.region(instance_id))
    r, c = cells[len(cells) // 2]
    return tuple(goals.spec.cell_centres()[r, c])


def test_a_cluster_is_the_instance_holding_most_of_its_voxels(lab):
    scene, _ = lab
    chairs = scene_instances(scene, ["chair"])
    chair = scene.object(chairs[0].instance_id)
    pts = _inside(chair)
    assert cluster_instance(pts, chairs) == chair.instance_id
    far = pts + np.array([5.0, 5.0, 0.0])  # a cluster nowhere near a chair
    assert cluster_instance(far, chairs) is None
    half = np.concatenate([pts[:20], far[:30]])  # 40% chair: not made of it
    assert cluster_instance(half, chairs) is None


def test_a_wrong_object_fragment_near_a_chair_is_wrong_object_though_the_stop_rule_counts_it(lab):
    scene, goals = lab
    chair = scene.objects_of("chair")[0]
    table = scene.objects_of("table")[0]
    stop = _view_point(goals, chair.instance_id)
    fragment = _inside(table, 40)  # table voxels labelled chair
    s = grounding([CandidateView("chair", stop, fragment)], goals, ["chair"])
    (scored,) = s["scored"]
    assert scored.verdict == "wrong_object" and scored.cluster_instance is None
    assert scored.instance == chair.instance_id  # by the stop: the paper's literal rule says valid
    assert s["grounding_precision"] == 0.0 and s["stop_precision"] == 1.0
    assert s["per_class"]["chair"]["wrong_object"] == 1
    assert len(scored.cluster_bbox) == 6
    np.testing.assert_allclose(scored.cluster_bbox[:3], fragment.min(0), atol=1e-3)


def test_a_second_candidate_on_a_claimed_chair_is_a_duplicate(lab):
    scene, goals = lab
    chairs = scene.objects_of("chair")
    assert len(chairs) >= 2
    a, b = chairs[:2]
    cands = [
        CandidateView("chair", _view_point(goals, a.instance_id), _inside(a, seed=1)),
        CandidateView("chair", _view_point(goals, a.instance_id), _inside(a, seed=2)),
        CandidateView("chair", _view_point(goals, b.instance_id), _inside(b)),
        CandidateView("chair", None, _inside(b, seed=3)),
    ]
    s = grounding(cands, goals, ["chair"])
    assert [x.verdict for x in s["scored"]] == ["valid", "duplicate", "valid", "no_stop"]
    assert {x.verdict for x in s["scored"]} <= set(VERDICTS)
    c = s["per_class"]["chair"]
    assert (c["generated"], c["valid"], c["covered"], c["duplicates"]) == (4, 2, 2, 1)
    assert s["grounding_precision"] == 0.5 and s["grounding_recall"] == 2 / c["gt"]
    assert s["stop_precision"] == 0.75  # the stop rule counts the duplicate
    assert [x.in_region for x in s["scored"]] == [True, True, True, None]
    # a duplicate whose stop lies at the other chair: judged a duplicate first, but its stop
    # is outside its own instance's region, which a replay without the claimer reads
    cands[1] = CandidateView("chair", _view_point(goals, b.instance_id), _inside(a, seed=2))
    s = grounding(cands, goals, ["chair"])
    assert s["scored"][1].verdict == "duplicate" and s["scored"][1].in_region is False
    assert grounding(cands[1:2], goals, ["chair"])["scored"][0].verdict == "stop_outside"


def test_a_right_cluster_with_a_stop_at_another_instance_is_stop_outside(lab):
    scene, goals = lab
    a, b = scene.objects_of("chair")[:2]
    stop = _view_point(goals, b.instance_id)
    if goals.in_region(stop, a.instance_id):  # pick a view point of b only
        cells = np.argwhere(goals.region(b.instance_id) & ~goals.region(a.instance_id))
        stop = tuple(goals.spec.cell_centres()[tuple(cells[0])])
    (scored,) = grounding([CandidateView("chair", stop, _inside(a))], goals, ["chair"])["scored"]
    assert scored.verdict == "stop_outside" and scored.cluster_instance == a.instance_id


def test_a_stop_within_a_metre_but_behind_a_wall_is_outside_the_region():
    """Scene 3 (four rooms): cells within 1 m of an object that a wall hides from it are not
    its view points, and every cell left out has a blocker between it and the object."""
    from shapely import contains_xy

    from sim.scenes import scene_for_seed

    scene = scene_for_seed(3)
    goals = SceneGoals(scene)
    centres = goals.spec.cell_centres()
    walls = ~goals.spec.rasterize([scene.interior_polygon()], outline=False)
    hidden_total, behind_walls = 0, 0
    for o in scene.objects_of("table") + scene.objects_of("toilet"):
        near = goals.stop_free & contains_xy(o.outline().buffer(1.0), centres[..., 0], centres[..., 1])
        region = goals.region(o.instance_id)
        assert region.any() and not (region & ~near).any()
        hidden = np.argwhere(near & ~region)
        hidden_total += len(hidden)
        blocked = goals._blockers[0] & ~goals.spec.rasterize([o.outline()])
        for r, c in hidden[:: max(1, len(hidden) // 10)]:
            xy = centres[r, c]
            nearest = nearest_points(Point(xy), o.outline())[1]
            cells = goals.spec.to_cell(np.linspace(xy, [nearest.x, nearest.y], 200))
            assert blocked[cells[:, 0], cells[:, 1]].any()  # the straight line to it is blocked
        # the behind-the-wall case itself: a free cell within 1 m whose line crosses a wall
        stop = None
        for r, c in hidden:
            xy = centres[r, c]
            cells = goals.spec.to_cell(np.linspace(xy, np.asarray(o.position[:2]), 200))
            if walls[cells[:, 0], cells[:, 1]].any():
                stop = tuple(xy)
                break
        if stop is not None:
            behind_walls += 1
            assert not goals.in_region(stop, o.instance_id)
            (scored,) = grounding([CandidateView(o.category, stop, _inside(o))], goals, [o.category])[
                "scored"
            ]
            assert scored.verdict == "stop_outside" and scored.instance is None
    assert hidden_total > 0 and behind_walls > 0


def test_a_query_with_no_candidate_scores_success_zero(lab):
    from envs.mission import score_mission
    from nav.bench import ground_truth_navmap

    scene, goals = lab
    navmap = ground_truth_navmap(scene)
    start = (*_view_point(goals, scene.objects_of("table")[0].instance_id), 0.0)
    m = score_mission(
        scene, [], {"chair": (None, start), "table": (None, start)}, navmap, ["chair", "table", "bed"]
    )
    assert m["success"] == 0.0 and m["spl"] == 0.0  # scored, not skipped
    assert [q["class"] for q in m["per_query"]] == ["chair", "table"]
    assert all(q["success"] == 0.0 and q["spl"] == 0.0 for q in m["per_query"])
    assert m["absent_classes"] == ["bed"]  # the lab has no bed: reported, not scored
    assert m["grounding_recall"] == 0.0 and m["grounding_precision"] is None
    chance = m["per_class"]["chair"]["chance_stop_precision"]
    assert 0.0 < chance < 1.0 and m["per_class"]["bed"]["chance_stop_precision"] is None


def test_success_needs_the_goal_reached_at_a_view_point(lab):
    scene, goals = lab
    chair = scene.objects_of("chair")[0]
    at = _view_point(goals, chair.instance_id)
    assert query_success(goals, "chair", at, "reached")
    assert not query_success(goals, "chair", at, "timeout")  # a failed plan fails the query
    assert not query_success(goals, "chair", None, None)
    assert not query_success(goals, "chair", (at[0] + 30.0, at[1]), "reached")
    assert goals.distance_to("chair", at) == 0.0


def test_spl_follows_habitat():
    assert spl(True, 4.0, 5.0) == pytest.approx(0.8)
    assert spl(True, 4.0, 3.0) == 1.0
    assert spl(False, 4.0, 4.0) == 0.0
    # a query that begins in a goal region: the shortest path is 0, so any drive scores 0
    assert spl(True, 0.0, 2.9) == 0.0
    assert spl(True, 0.0, 0.0) == 1.0  # it stopped where it stood
    assert spl(False, 0.0, 0.0) == 0.0


def test_stored_records_are_read_with_the_current_spl(tmp_path):
    """A record written before the correction (SPL 1 for a query that began in a goal region
    and drove 2.9 m) reads with SPL 0 there; the others' values are kept, the mission's is
    their mean, and a line that is not a mission record is passed on as it is."""
    from envs.runner import read_results

    queries = [
        {"class": "chair", "success": 1.0, "spl": 1.0, "shortest": 0.0, "driven": 2.9},
        {"class": "table", "success": 1.0, "spl": 0.8, "shortest": 4.0, "driven": 5.0},
        {"class": "bed", "success": 0.0, "spl": 0.0, "shortest": 3.0, "driven": 1.0},
    ]
    old = {"key": "m", "spl": 0.6, "per_query": queries}
    path = tmp_path / "results.jsonl"
    path.write_text(json.dumps(old) + "\n" + json.dumps({"a": 1}) + "\n")
    record, other = read_results(path)
    assert [q["spl"] for q in record["per_query"]] == [0.0, pytest.approx(0.8), 0.0]
    assert record["spl"] == pytest.approx(0.8 / 3)
    assert other == {"a": 1}


def test_a_candidate_for_a_class_not_queried_is_refused(lab):
    _, goals = lab
    with pytest.raises(ValueError, match="not queried"):
        grounding([CandidateView("sofa", (0.0, 0.0), np.zeros((0, 3)))], goals, ["chair"])
