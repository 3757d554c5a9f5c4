"""The closed loop: a whole mission on the lab preset (scoring by hand: test_scoring.py)."""

from __future__ import annotations

import json

import pytest


def test_unknown_target_class_is_refused():
    from envs.mission import MissionConfig

    with pytest.raises(ValueError, match="unknown class 'sofaa'"):
        MissionConfig(targets=("chair", "sofaa"))
    with pytest.raises(ValueError, match="tight_margin"):
        MissionConfig(tight_margin=-0.01)
    assert MissionConfig().tight_margin == 0.04  # the fallback is on by default (chosen on validation)
    with pytest.raises(ValueError, match="second_look"):
        MissionConfig(second_look=1.5)


def test_a_model_set_without_bars_runs_only_with_a_bar_given_and_the_second_look_off(tmp_path):
    """The bar-free sweep that chooses a new set's bars: the second look reads the set's own
    bar, so it must be off there, and that is said before any work."""
    import shutil

    from envs.mission import MissionConfig
    from perception.models import ASSET_DIR

    for name in ("ours.pt", "refine3d.pt"):
        shutil.copyfile(ASSET_DIR / name, tmp_path / name)
    with pytest.raises(ValueError, match="no min_confidence.json"):
        MissionConfig(models=str(tmp_path))
    with pytest.raises(ValueError, match="turn it off"):
        MissionConfig(models=str(tmp_path), min_confidence=0.0)
    assert MissionConfig(models=str(tmp_path), min_confidence=0.0, second_look=None).second_look is None
    # and the mission runs so: what a new set's first bar-free sweep does
    from envs.cli import main

    out = tmp_path / "run"
    args = ["--models", str(tmp_path), "--min-confidence", "0", "--second-look", "off"]
    assert main(["navigate", "--preset", "lab", *args, "--out", str(out), "--json"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["second_looks"] == 0 and metrics["candidates"]


def test_oracle_mission_on_the_lab_grounds_every_object(tmp_path):
    from envs.cli import main

    out = tmp_path / "run"
    assert main(["navigate", "--preset", "lab", "--perception", "oracle", "--out", str(out), "--json"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["grounding_precision"] == 1.0 and metrics["grounding_recall"] == 1.0
    assert metrics["backend"] == "onnx"  # the default, recorded with the results
    chair = metrics["per_class"]["chair"]
    assert (chair["gt"], chair["generated"], chair["valid"], chair["covered"]) == (2, 2, 2, 2)
    assert chair["duplicates"] == chair["wrong_object"] == 0
    assert all(
        c["verdict"] == "valid" and c["cluster_instance"] == c["instance"] for c in metrics["candidates"]
    )
    # the cluster record judges identity again without our code: its voxels, decoded, give the
    # same instance and box
    from envs.records import decode_voxels
    from envs.scoring import cluster_instance, scene_instances
    from sim.scenes import generate_from_seed, preset

    instances = scene_instances(generate_from_seed(preset("lab"), 0), metrics["targets"])
    for c in metrics["candidates"]:
        points = decode_voxels(c["cluster_voxels"], metrics["voxel_size"])
        assert len(points) == c["size"]
        own = [i for i in instances if i.cls == c["class"]]
        assert cluster_instance(points, own) == c["cluster_instance"]
        assert [round(float(v), 3) for v in (*points.min(0), *points.max(0))] == c["cluster_bbox"]
    # every queried class is one episode, each reached at a view point
    assert [q["class"] for q in metrics["per_query"]] == metrics["targets"]
    assert metrics["success"] == 1.0 and all(0 < q["spl"] <= 1.0 for q in metrics["per_query"])
    assert 0 < metrics["chance_stop_precision"] < 0.6
    assert metrics["collisions"] <= 2  # a brush at most: the bumper puts what it felt on the map
    for name in ("report.html", "semantic_map.ply", "map.png", "navmap.png", "frames.png"):
        assert (out / name).stat().st_size > 0
    html = (out / "report.html").read_text()
    assert "Table IV" in html and "data:image/png;base64," in html
    for field, words in (
        ("retraces", "drives back"),
        ("gap_crossings", "crossings"),
        ("second_looks", "second"),
        ("look_backs", "look-backs"),
        ("went_again", "second drives"),
    ):
        assert f"{metrics[field]} {words}" in html


def test_cli_refuses_bad_mission_and_3d_input(capsys):
    from envs.cli import main

    assert main(["navigate", "--preset", "lab", "--scene-seed", "3"]) == 2
    assert "exactly one of" in capsys.readouterr().err
    assert main(["navigate", "--preset", "lab", "--targets", "chair,unicorn"]) == 2
    assert "unknown class 'unicorn'" in capsys.readouterr().err
    assert main(["eval3d", "--model", "depth_only", "--mapping", "refine3d", "--scenes", "2000"]) == 2
    assert "trained on 'ours'" in capsys.readouterr().err


def test_a_queried_class_absent_from_the_scene_is_reported_not_scored(tmp_path, capsys):
    from envs.cli import main

    assert (
        main(["navigate", "--preset", "lab", "--perception", "oracle", "--targets", "chair,bed", "--json"])
        == 0
    )
    captured = capsys.readouterr()
    assert "the scene has no bed" in captured.err
    metrics = json.loads(captured.out)
    assert metrics["absent_classes"] == ["bed"]
    assert [q["class"] for q in metrics["per_query"]] == ["chair"]  # one episode: the chair
    assert metrics["per_class"]["bed"]["gt"] == 0 and metrics["per_class"]["bed"]["generated"] == 0


def test_the_default_exploration_reads_no_stand_point_and_covers_the_lab(monkeypatch):
    """Frontier exploration from a sampled start: the scripted survey (ground-truth stands) is
    never consulted, the start is no stand, and the robot still sees the whole lab."""
    import perception.mapping
    from envs.mission import MissionConfig, _stands, run_mission, start_pose
    from sim.scenes import generate_from_seed, preset

    scene = generate_from_seed(preset("lab"), 0)
    stands = _stands(scene, 12)
    config = MissionConfig(perception="oracle", targets=("chair",))
    start = start_pose(scene, config)
    assert (start.x, start.y) not in stands
    assert start == start_pose(scene, config) != start_pose(scene, MissionConfig(perception="oracle", seed=1))

    def privileged(*args, **kwargs):
        raise AssertionError("the default mission read the scripted survey")

    monkeypatch.setattr(perception.mapping, "survey_poses", privileged)
    result = run_mission(scene, config, progress=False)
    m = result.metrics
    assert m["exploration"] == "frontier" and m["explore_ended"] == "no_frontier"
    assert m["coverage"] >= 0.95 and m["explore_path_m"] > 1.0 and m["viewpoints"] >= 2
    assert 0.5 < m["semantic_coverage"] <= 1.0
    assert m["start"] == [round(start.x, 3), round(start.y, 3), round(start.yaw, 3)]
    assert m["grounding_recall"] == 1.0
    assert all(d["reason"] in ("too_small", "low_confidence", "no_reachable_goal") for d in m["dropped"])


def test_a_user_explorer_replaces_the_stage(monkeypatch):
    """A mission's stages can be swapped: an explorer that only looks around where it starts
    sees one view's worth, and the rest of the mission runs on what it mapped."""
    from envs.mission import Exploration, MissionConfig, run_mission
    from sim.scenes import generate_from_seed, preset

    def look_once(robot, progress):
        robot.look_around()
        p = robot.world.pose
        return Exploration("look_once", [(p.x, p.y)], 0.0, "done")

    scene = generate_from_seed(preset("lab"), 0)
    config = MissionConfig(perception="oracle", targets=("chair",), headings=4)
    m = run_mission(scene, config, progress=False, explorer=look_once).metrics
    assert m["exploration"] == "look_once" and m["frames"] == 4 and m["explore_path_m"] == 0.0
    assert 0 < m["coverage"] < 0.95
    # four frames from one place: the floor they look over is a fraction of the reachable floor
    assert 0 < m["semantic_coverage"] < 0.95


@pytest.mark.parametrize("on", [True, False])
def test_the_second_drive_stage_runs_only_when_the_mission_asks_for_it(monkeypatch, on):
    from envs import mission
    from sim.scenes import generate_from_seed, preset

    calls = []

    def go_again(robot, records, progress=False):
        calls.append(records)
        return 0

    monkeypatch.setattr(mission, "go_again", go_again)

    def look_once(robot, progress):
        robot.look_around()
        p = robot.world.pose
        return mission.Exploration("look_once", [(p.x, p.y)], 0.0, "done")

    config = mission.MissionConfig(perception="oracle", targets=("chair",), headings=2, go_again=on)
    scene = generate_from_seed(preset("lab"), 0)
    m = mission.run_mission(scene, config, progress=False, explorer=look_once).metrics
    assert len(calls) == int(on) and m["went_again"] == 0
    with pytest.raises(ValueError, match="go_again must be true or false"):
        mission.MissionConfig(perception="oracle", go_again="no")


@pytest.mark.parametrize(
    ("noise", "smooth", "filtered"), [(True, True, True), (True, False, False), (False, True, False)]
)
def test_noisy_depth_reaches_the_maps_through_the_drivers_filter(noise, smooth, filtered):
    """With depth noise on, the robot's sensor runs the driver's filter (on every frame it
    gives: tests/sim/test_sensors.py), unless the mission turns it off; ideal depth is read as
    rendered."""
    from envs.mission import Exploration, MissionConfig, run_mission
    from sim.scenes import generate_from_seed, preset

    seen = {}

    def look_once(robot, progress):
        seen["filter"] = robot.sensor.config.depth_filter
        robot.look_around()
        p = robot.world.pose
        return Exploration("look_once", [(p.x, p.y)], 0.0, "done")

    scene = generate_from_seed(preset("lab"), 0)
    config = MissionConfig(
        perception="oracle", targets=("chair",), headings=2, depth_noise=noise, depth_filter=smooth
    )
    m = run_mission(scene, config, progress=False, explorer=look_once).metrics
    assert (seen["filter"] is not None) == filtered and m["depth_filter"] == filtered


def test_the_second_look_visits_each_unsure_cluster_once_and_adds_its_frames(lab_scene):
    """``look_again`` drives to every cluster the bar would drop but that clears the
    second-look floor, and captures ``SECOND_LOOK_YAWS`` frames there. A bar that drops
    nothing, or the look turned off, adds nothing."""
    from envs.mission import (
        SECOND_LOOK_YAWS,
        MissionConfig,
        Robot,
        look_again,
        start_pose,
    )
    from nav.goals import ConfidenceBar

    def robot(second_look):
        config = MissionConfig(
            perception="ours", targets=("chair", "table"), headings=6, second_look=second_look
        )
        r = Robot(lab_scene, config, start_pose(lab_scene, config))
        r.look_around()
        return r

    r = robot(0.0)
    try:
        assert look_again(r, ConfidenceBar(0.0)) == 0  # nothing is unsure
        assert len(r.frames) == 6
        looks = look_again(r, ConfidenceBar(1.0))  # every cluster is unsure
        assert looks >= 1
        assert len(r.frames) == 6 + looks * len(SECOND_LOOK_YAWS)
    finally:
        r.close()
    r = robot(None)
    try:
        assert look_again(r, ConfidenceBar(1.0)) == 0 and len(r.frames) == 6
    finally:
        r.close()


def test_voxel_predictions_are_computed_again_only_after_a_capture(lab_scene):
    """The look-again and ground stages both read the map's voxel labels: the second read
    reuses the first unless a frame was captured in between."""
    from envs.mission import MissionConfig, Robot, start_pose

    config = MissionConfig(perception="oracle", targets=("chair",), headings=2)
    robot = Robot(lab_scene, config, start_pose(lab_scene, config))
    try:
        robot.look_around()
        first = robot.voxel_predictions()
        assert robot.voxel_predictions() is first
        robot.capture()
        again = robot.voxel_predictions()
        assert again is not first and len(again[0]) == len(robot.smap)
    finally:
        robot.close()


def test_a_boxed_in_explorer_drives_back_once_then_searches_again(lab_scene, monkeypatch):
    """When no frontier is found and no plan can start where the base stands, the explorer
    drives back along its trajectory (``nav.navigate.retrace``), counts it in ``retraces`` and
    its path, and searches again; boxed in again before it has driven anywhere, it stops."""
    import nav.explore
    from envs import mission
    from nav.follower import FollowResult

    config = mission.MissionConfig(perception="oracle", targets=("chair",), headings=2)
    robot = mission.Robot(lab_scene, config, mission.start_pose(lab_scene, config))
    calls = {"retrace": 0, "search": 0}

    def no_frontier(*args, **kwargs):
        calls["search"] += 1
        return None

    def back(*args, **kwargs):
        calls["retrace"] += 1
        return FollowResult("reached", 10, 0.5, 0)

    monkeypatch.setattr(nav.explore, "next_frontier", no_frontier)
    monkeypatch.setattr(nav.explore, "across_gap", lambda *args: None)
    monkeypatch.setattr(mission, "_boxed_in", lambda *args: True)
    monkeypatch.setattr(mission, "retrace", back)
    try:
        exploration = mission.explore_frontiers(robot)
    finally:
        robot.close()
    assert calls["retrace"] == 1 and exploration.retraces == 1
    assert exploration.path_m == 0.5 and exploration.ended == "no_frontier"
    # the usual and the thin margin before driving back; after it, those and the look-back's two
    assert calls["search"] == 6


def _explore_scripted(robot, monkeypatch, driven: float):
    """Run the frontier explorer with the base never boxed in, every drive reaching its goal
    after ``driven`` metres and the looks only counted: (exploration, drives, looks)."""
    from envs import mission
    from nav.navigate import NavigationResult

    drives, looks = [], []
    monkeypatch.setattr(mission, "_boxed_in", lambda *args: False)
    monkeypatch.setattr(
        robot,
        "go",
        lambda goal, planner: drives.append((goal, planner)) or NavigationResult("reached", driven),
    )
    monkeypatch.setattr(robot, "look_around", lambda: looks.append(1))
    try:
        return mission.explore_frontiers(robot), drives, looks
    finally:
        robot.close()


def test_the_explorer_crosses_a_gap_only_the_known_margin_opens_last(lab_scene, monkeypatch):
    """With no frontier at either margin and the base not boxed in, the explorer asks
    ``across_gap`` last, drives there on known floor at the known margin (the grid planner),
    looks around, counts it in ``gap_crossings``, and searches again."""
    import nav.explore
    from envs import mission
    from nav.navmap import KNOWN_MARGIN

    config = mission.MissionConfig(perception="oracle", targets=("chair",), headings=2)
    robot = mission.Robot(lab_scene, config, mission.start_pose(lab_scene, config))
    gaps = [(1.0, 2.0)]
    monkeypatch.setattr(nav.explore, "next_frontier", lambda *args, **kwargs: None)
    monkeypatch.setattr(nav.explore, "across_gap", lambda *args: gaps.pop() if gaps else None)
    exploration, drives, looks = _explore_scripted(robot, monkeypatch, 2.5)
    assert exploration.gap_crossings == 1 and exploration.path_m == 2.5 and len(looks) == 2
    ((goal, planner),) = drives
    assert goal[:2] == (1.0, 2.0) and exploration.viewpoints[-1] == (1.0, 2.0)
    assert (planner.planner, planner.safety_margin, planner.unknown_is_free) == ("grid", KNOWN_MARGIN, False)
    assert exploration.ended == "no_frontier"


@pytest.mark.parametrize("look_back", [True, False])
def test_with_no_frontier_left_the_explorer_looks_back_at_floor_it_only_drove_through(
    lab_scene, monkeypatch, look_back
):
    """With no frontier, gap or retrace left, the explorer asks ``next_frontier`` for the
    regions of ``unlooked_regions`` (the nav map against the map of what its looks took in),
    drives there with the usual planner, looks around, counts it in ``look_backs`` and searches
    again; with ``look_back`` off it stops at the first search that finds nothing."""
    import numpy as np

    import nav.explore
    from envs import mission

    config = mission.MissionConfig(perception="oracle", targets=("chair",), headings=2, look_back=look_back)
    robot = mission.Robot(lab_scene, config, mission.start_pose(lab_scene, config))
    marker, goals, asked = [np.zeros((8, 2), int)], [(1.5, -0.5)], []

    def unlooked(navmap, looked):
        asked.append((navmap, looked))
        return marker

    def search(*args, regions=None, **kwargs):
        return goals.pop() if regions is marker and goals else None

    monkeypatch.setattr(nav.explore, "unlooked_regions", unlooked)
    monkeypatch.setattr(nav.explore, "next_frontier", search)
    monkeypatch.setattr(nav.explore, "across_gap", lambda *args: None)
    exploration, drives, looks = _explore_scripted(robot, monkeypatch, 1.5)
    if not look_back:
        assert asked == [] and drives == [] and exploration.look_backs == 0 and len(looks) == 1
        return
    assert all(navmap is robot.navmap and looked is robot.looked for navmap, looked in asked)
    assert exploration.look_backs == 1 and exploration.path_m == 1.5 and len(looks) == 2
    ((goal, planner),) = drives
    assert goal[:2] == (1.5, -0.5) and planner.planner == config.planner.planner and planner.unknown_is_free
    assert exploration.ended == "no_frontier"


def test_go_again_drives_once_more_to_each_goal_a_failed_drive_left_far_behind(lab_scene, monkeypatch):
    """``go_again`` re-chooses the goal of each record whose drive failed farther than
    ``FARTHER`` from its goal, from where the robot stands, drives there once, and keeps both
    drives' path, collisions and planning times; a failed drive that stopped near its goal, a
    reached one, and one whose cluster has no goal left stand as they were."""
    import numpy as np

    from envs import mission
    from nav.goals import FARTHER
    from nav.navigate import NavigationResult

    config = mission.MissionConfig(perception="oracle", targets=("chair",), headings=2)
    robot = mission.Robot(lab_scene, config, mission.start_pose(lab_scene, config))

    def record(status, stop_off, mark=1.0):
        return mission.CandidateRecord(
            "chair", (1.0, 0.0, 0.0), (1.0 + stop_off, 0.0, 0.0), 50, 0.9, status, 2.0, [1.0],
            np.zeros((3, 3)), np.full((50, 3), mark), collisions=4,
        )  # fmt: skip

    far, near, reached, lost = (
        record("collision", 1.0),
        record("collision", FARTHER - 0.05),
        record("reached", 1.0),
        record("invalid_goal", 2.0, mark=2.0),  # its cluster has no goal left
    )
    asked, drives = [], []

    def approach(navmap, points, robot_xy, tight_margin=None):
        asked.append((navmap, len(points), robot_xy, tight_margin))
        return None if points[0, 0] == 2.0 else (2.0, 1.0, 0.5)

    def go(goal, planner):
        drives.append((goal, planner))
        return NavigationResult(
            "reached", driven=1.5, collisions=1, plan_ms=[3.0], trajectory=np.ones((4, 3))
        )

    monkeypatch.setattr(mission, "approach_goal", approach)
    monkeypatch.setattr(robot, "go", go)
    try:
        assert mission.go_again(robot, [far, near, reached, lost]) == 1
    finally:
        robot.close()
    p = robot.world.pose
    assert [a[0] is robot.navmap and a[2] == (p.x, p.y) and a[3] == config.tight_margin for a in asked] == [
        True,
        True,
    ]
    assert drives == [((2.0, 1.0, 0.5), config.planner)]
    assert far.went_again and far.goal == (2.0, 1.0, 0.5) and far.status == "reached"
    assert far.stop[:2] == (p.x, p.y) and far.driven == 3.5 and far.collisions == 5
    assert far.plan_ms == [1.0, 3.0] and far.path.shape == (4, 3)  # the second drive's path
    first = far.first_drive  # what Habitat's success and SPL score
    assert (first.stop, first.status, first.driven) == ((2.0, 0.0, 0.0), "collision", 2.0)
    assert first.path.shape == (3, 3)
    assert far.episode == ((2.0, 0.0, 0.0), "collision", 2.0)
    for r in (near, reached, lost):
        assert not r.went_again and r.driven == 2.0 and r.goal == (1.0, 0.0, 0.0) and r.first_drive is None
        assert r.episode == (r.stop, r.status, r.driven)


def test_a_second_drive_counts_for_grounding_and_not_for_habitat_success(lab_scene):
    """The query's episode ended at its first stop: a second drive that reaches a view point
    makes the candidate valid, but the query's success and SPL stay those of the first drive."""
    import numpy as np

    from envs import mission
    from envs.scoring import SceneGoals
    from nav.navmap import NavMap

    goals = SceneGoals(lab_scene)
    chair = next(o for o in lab_scene.objects if o.category == "chair")
    (x, y) = goals.centres[goals.region(chair.instance_id)][0]  # one of its view points
    cx, cy = chair.outline().centroid.coords[0]
    z = float(np.mean(chair.z_range))
    points = np.array([[cx, cy, z], [cx + 0.02, cy, z], [cx, cy + 0.02, z]])
    start = (x, y, 0.0)  # the query began at the view point itself: shortest path 0

    def score(first_drive):
        r = mission.CandidateRecord(
            "chair", (x, y, 0.0), (x, y, 0.0), 3, 0.9, "reached", 0.5, [1.0], np.zeros((2, 3)),
            points, went_again=first_drive is not None, first_drive=first_drive,
        )  # fmt: skip
        return mission.score_mission(lab_scene, [r], {"chair": (0, start)}, NavMap((x, y)), ["chair"], goals)

    once = score(None)
    again = score(mission.FirstDrive((x + 5.0, y, 0.0), "collision", 1.5, np.zeros((2, 3))))
    for m in (once, again):
        assert m["per_class"]["chair"]["valid"] == 1  # grounding scores the last stop
    assert once["per_query"][0]["success"] == 1.0 and once["per_query"][0]["driven"] == 0.5
    assert again["per_query"][0]["success"] == 0.0 and again["per_query"][0]["spl"] == 0.0
    assert again["per_query"][0]["driven"] == 1.5


def test_the_mission_picture_ends_where_the_robot_ended():
    """Second drives come after every other drive, and one may not move at all: the end
    marker is the robot's pose at the mission's end, else the end of its route."""
    from types import SimpleNamespace

    import numpy as np

    from envs.report import _mission_end

    def px(x, y):
        return (x, y)

    route = np.array([[0.0, 0.0, 0.0], [3.0, 3.0, 0.0]])
    assert _mission_end(SimpleNamespace(end=(2.0, 2.0, 0.5), mapping_trajectory=route), px) == [(2.0, 2.0)]
    assert _mission_end(SimpleNamespace(end=None, mapping_trajectory=route), px) == [(3.0, 3.0)]
    assert _mission_end(SimpleNamespace(end=None, mapping_trajectory=np.zeros((0, 3))), px) == []


def _navigate_config(monkeypatch, *flags):
    """The ``MissionConfig`` that ``privnav navigate --preset lab --targets chair FLAGS`` builds,
    caught before any work."""
    import envs.mission
    from envs.cli import build_parser

    seen = []

    class Stop(Exception):
        pass

    def fake_run_mission(scene, config, progress=True):
        seen.append(config)
        raise Stop

    monkeypatch.setattr(envs.mission, "run_mission", fake_run_mission)
    args = build_parser().parse_args(["navigate", "--preset", "lab", "--targets", "chair", *flags])
    with pytest.raises(Stop):
        args.func(args)
    (config,) = seen
    return config


@pytest.mark.parametrize(("flag", "go_again"), [((), True), (("--no-go-again",), False)])
def test_navigate_passes_go_again_to_the_mission_and_a_sweep_keys_it(monkeypatch, flag, go_again):
    """``privnav navigate`` drives again to failed goals by default; ``--no-go-again`` turns it
    off; an experiment's missions name it in their keys (a resumed run never mixes the two)."""
    from envs.runner import Mission

    assert _navigate_config(monkeypatch, *flag).go_again is go_again
    m = Mission("preset:lab", "oracle", "rrtconnect", ("chair",), "frontier", 0, go_again=go_again)
    assert ("|go_again" in m.key) is go_again


@pytest.mark.parametrize(("flag", "look_back"), [((), True), (("--no-look-back",), False)])
def test_navigate_passes_look_back_to_the_mission(monkeypatch, flag, look_back):
    """``privnav navigate`` looks back by default; ``--no-look-back`` turns it off."""
    assert _navigate_config(monkeypatch, *flag).look_back is look_back
