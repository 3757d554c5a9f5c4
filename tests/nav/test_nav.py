"""nav/: the nav map from depth, goal candidates, OMPL planning, the follower."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from nav.follower import FollowerConfig, follow_path
from nav.goals import (
    GROUPED,
    IN_WALL,
    approach_goal,
    cluster_voxels,
    goal_candidates,
    merge_in_wall,
    merge_stacked,
    split_grouped,
)
from nav.navmap import FREE, OCCUPIED, UNKNOWN, NavMap, NavMapConfig, capped_distance
from nav.planner import Planner, PlannerConfig
from perception.semantic_map import SemanticMap
from sim.classes import CLASS_NAMES
from sim.world import BasePose, RobotConfig, World, camera_pose

K = np.array([[577.870605, 0.0, 319.5], [0.0, 577.870605, 239.5], [0.0, 0.0, 1.0]])
CHAIR = CLASS_NAMES.index("chair")


def _open_map(extent: float = 6.0) -> NavMap:
    m = NavMap((0.0, 0.0), NavMapConfig(extent=extent))
    m.set_cells(np.ones(m.spec.shape, bool), FREE)
    return m


def _wall_depth(pose: np.ndarray, x_wall: float) -> np.ndarray:
    v, u = np.mgrid[0:480, 0:640]
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1)
    dirs = rays @ pose[:3, :3].T
    t = (x_wall - pose[0, 3]) / dirs[..., 0]
    return np.where(t > 0, t, 0.0).astype(np.float32)


def test_a_wall_in_view_is_occupied_with_free_floor_before_it_and_unknown_behind():
    pose = camera_pose(BasePose(0.0, 0.0, 0.0), RobotConfig())
    m = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    m.integrate(_wall_depth(pose, 2.0), K, pose)

    def at(x, y):
        return m.grid[m.cell(x, y)]

    assert at(2.0, 0.0) == OCCUPIED
    assert at(1.0, 0.0) == FREE and at(0.2, 0.0) == FREE
    assert at(2.5, 0.0) == UNKNOWN  # behind the wall
    assert at(-1.0, 0.0) == UNKNOWN  # behind the camera
    assert not m.is_traversable(1.9, 0.0)  # inflated by the robot radius
    m.mark_footprint(-1.0, 0.0)
    assert at(-1.0, 0.0) == FREE


def _box_voxels(x0: float, y0: float, z0: float, size: tuple[float, float, float]) -> np.ndarray:
    """Centres of the 5 cm voxels filling a box from corner (x0, y0, z0)."""
    xs, ys, zs = np.meshgrid(
        *(np.arange(a, a + s - 1e-9, 0.05) for a, s in zip((x0, y0, z0), size, strict=True)), indexing="ij"
    )
    return np.stack([xs.ravel(), ys.ravel(), zs.ravel()], 1) + 0.025


def _voxel_map(points: np.ndarray, cls: int = CHAIR) -> SemanticMap:
    """A map holding one voxel of class ``cls`` at each of ``points``: each lifted as the one
    pixel of a 3x3 frame seen from 0.5 m below it."""
    m = SemanticMap(stride=1)
    for p in points:
        pose = np.eye(4)
        pose[:3, 3] = p - (0, 0, 0.5)
        depth = np.zeros((3, 3), np.float32)
        depth[1, 1] = 0.5
        probs = np.zeros((20, 3, 3), np.float32)
        probs[cls] = 1.0
        m.integrate(depth, np.array([[1.0, 0, 1], [0, 1.0, 1], [0, 0, 1]]), pose, probs)
    return m


def _chair_map(x0s=(0.0, 1.5)) -> SemanticMap:
    """Chair-shaped boxes of voxels (class chair, 0.45 m square), at x = ``x0s`` (default two,
    1.5 m apart), on an open floor."""
    return _voxel_map(np.concatenate([_box_voxels(x0, 0.0, 0.0, (0.45, 0.45, 0.9)) for x0 in x0s]))


def test_touching_chairs_are_split_into_one_candidate_each():
    smap = _chair_map((0.0, 0.45))  # side by side: one component at any link
    assert len(set(cluster_voxels(np.floor(smap.centres() / 0.05).astype(int)).tolist())) == 1
    cands = goal_candidates(smap, _open_map(), "chair", robot_xy=(0.7, -2.0))
    assert len(cands) == 2 and sum(c.size for c in cands) == 2 * 9 * 9 * 18
    # cut at the seam, to within a voxel column (k-means on a uniform grid ties there)
    assert np.allclose(sorted(float(c.centre[0]) for c in cands), [0.225, 0.675], atol=0.03)
    # a class whose objects do not stand in groups is not split
    assert "table" not in GROUPED


def test_approach_goal_chooses_a_clusters_goal_again_from_where_the_robot_is_now():
    """The goal ``goal_candidates`` gives a cluster, and the one ``approach_goal`` gives its
    voxel centres, are the same; from elsewhere, or after the map has closed the goal's side,
    it is another cell on the side the robot can reach; with nothing reachable, None."""
    smap = _chair_map((0.0,))
    navmap = _open_map()

    def occupy(xy):
        cells = navmap.spec.to_cell(np.asarray(xy))
        cells = cells[navmap.spec.contains(cells)]
        mask = np.zeros(navmap.spec.shape, bool)
        mask[cells[:, 0], cells[:, 1]] = True
        navmap.set_cells(mask, OCCUPIED)

    occupy(smap.centres()[:, :2])  # the chair, as the nav map sees it
    (cand,) = goal_candidates(smap, navmap, "chair", robot_xy=(0.2, -2.0))
    points = smap.centres()[cand.voxels]
    assert approach_goal(navmap, points, (0.2, -2.0)) == cand.goal
    assert cand.goal[1] < 0.0  # the side facing the robot
    # a wall across the room below the chair: the robot below it has no goal, one above it
    # gets a goal on its own side
    occupy([[x, -1.2] for x in np.arange(-3.0, 3.0, 0.025)])
    assert approach_goal(navmap, points, (0.2, -2.0)) is None
    above = approach_goal(navmap, points, (0.2, 2.0))
    assert above is not None and navmap.is_traversable(*above[:2]) and above[1] > 0.45


def test_split_grouped_cuts_until_each_part_is_one_object_wide():
    rng = np.random.default_rng(0)

    def blob(x, y):
        return np.array([x, y]) + rng.uniform(0, 0.45, (200, 2))

    one = blob(0.0, 0.0)
    assert set(split_grouped(one, 0.8).tolist()) == {0}  # 0.45 m square: 0.64 m across
    four = np.concatenate([blob(0, 0), blob(1.5, 0), blob(0, 1.0), blob(1.5, 1.0)])  # round a table
    parts = split_grouped(four, 0.8)
    assert len(set(parts.tolist())) == 4
    for k in range(4):  # each blob is one part
        assert len(set(parts[200 * k : 200 * (k + 1)].tolist())) == 1
    assert (split_grouped(four, 0.8) == parts).all()  # seeded: a mission repeats


def test_two_separate_chairs_give_two_reachable_candidates():
    smap = _chair_map()
    navmap = _open_map()
    cands = goal_candidates(smap, navmap, "chair", robot_xy=(0.7, -2.0))
    assert len(cands) == 2
    for c in cands:
        assert c.reachable and navmap.is_traversable(*c.goal[:2])
        # the goal is within the approach distance of the chair and faces it
        d = np.hypot(*(np.asarray(c.goal[:2]) - c.centre[:2]))
        assert d < 0.7 + 0.35
        bearing = np.arctan2(c.centre[1] - c.goal[1], c.centre[0] - c.goal[0])
        assert abs(np.angle(np.exp(1j * (bearing - c.goal[2])))) < 1e-6
    assert {round(c.centre[0]) for c in cands} == {0, 2}
    assert goal_candidates(smap, navmap, "sofa", robot_xy=(0.7, -2.0)) == []


def test_unsure_clusters_give_no_candidate():
    smap, navmap = _chair_map(), _open_map()
    probs = np.zeros((len(smap), 20))
    probs[:, CHAIR] = np.where(smap.centres()[:, 0] < 1.0, 0.9, 0.3)  # the second chair is doubtful
    labels = np.full(len(smap), CHAIR)
    both = goal_candidates(smap, navmap, "chair", (0.7, -2.0), labels, probs)
    sure = goal_candidates(smap, navmap, "chair", (0.7, -2.0), labels, probs, min_confidence=0.5)
    assert len(both) == 2 and [round(c.centre[0]) for c in sure] == [0]
    with pytest.raises(ValueError, match="min_confidence"):
        goal_candidates(smap, navmap, "chair", (0.7, -2.0), min_confidence=1.5)


def test_a_bar_by_size_holds_big_clusters_to_its_lower_bar():
    from nav.goals import ConfidenceBar, confidence_bar

    smap, navmap = _chair_map(), _open_map()
    probs = np.zeros((len(smap), 20))
    probs[:, CHAIR] = np.where(smap.centres()[:, 0] < 1.0, 0.9, 0.3)
    labels = np.full(len(smap), CHAIR)
    sizes = sorted(c.size for c in goal_candidates(smap, navmap, "chair", (0.7, -2.0), labels, probs))
    big = ConfidenceBar(0.5, 0.25, sizes[0])  # both chairs count as big: the doubtful one passes
    assert len(goal_candidates(smap, navmap, "chair", (0.7, -2.0), labels, probs, min_confidence=big)) == 2
    bigger = ConfidenceBar(0.5, 0.25, sizes[-1] + 1)  # neither is big enough for the lower bar
    assert len(goal_candidates(smap, navmap, "chair", (0.7, -2.0), labels, probs, min_confidence=bigger)) == 1
    assert confidence_bar({"small": 0.5, "large": 0.25, "large_size": 9}) == ConfidenceBar(0.5, 0.25, 9)
    assert confidence_bar(0.4).as_json() == 0.4 and big.as_json()["large"] == 0.25
    for bad, match in (
        ({"small": 0.5, "large": 0.2}, "together"),
        ({"small": 0.5, "big": 1}, "a number or"),
        ("high", "a number"),
        ({"small": 0.5, "large": 0.2, "large_size": 0}, "large_size"),
    ):
        with pytest.raises(ValueError, match=match):
            confidence_bar(bad)


def test_a_class_held_to_a_bar_of_its_own_keeps_it_and_every_other_class_keeps_the_mappings():
    from nav.goals import ConfidenceBar, confidence_bar

    smap, navmap = _chair_map(), _open_map()
    probs = np.zeros((len(smap), 20))
    probs[:, CHAIR] = np.where(smap.centres()[:, 0] < 1.0, 0.9, 0.3)  # the second chair is doubtful
    labels = np.full(len(smap), CHAIR)
    strict = ConfidenceBar(0.5)
    lenient = ConfidenceBar(0.5, classes=(("chair", ConfidenceBar(0.2)),))
    sofa_only = ConfidenceBar(0.5, classes=(("sofa", ConfidenceBar(0.2)),))
    for bar, n in ((strict, 1), (lenient, 2), (sofa_only, 1)):
        found = goal_candidates(smap, navmap, "chair", (0.7, -2.0), labels, probs, min_confidence=bar)
        assert len(found) == n
    assert lenient(10, "chair") == 0.2 and lenient(10, "sofa") == lenient(10) == 0.5
    assert lenient.for_class("sofa") == strict and lenient.for_class("chair") == ConfidenceBar(0.2)
    # JSON both ways, each class's bar in the bars' own form
    own = (("door", ConfidenceBar(0.8, 0.6, 300)), ("toilet", ConfidenceBar(0.1)))
    by_size = ConfidenceBar(0.9, 0.7, 200, own)
    text = by_size.as_json()
    assert text["classes"] == {"door": {"small": 0.8, "large": 0.6, "large_size": 300}, "toilet": 0.1}
    assert confidence_bar(text) == by_size and by_size(250, "door") == 0.8 and by_size(250) == 0.7
    for bad, match in (
        ({"small": 0.5, "classes": {"spoon": 0.1}}, "unknown class"),
        ({"small": 0.5, "classes": {"chair": {"small": 0.1, "classes": {"sofa": 0.2}}}}, "no classes"),
        ({"small": 0.5, "classes": [0.1]}, "class -> bar"),
        ({"small": 0.5, "classes": {"chair": 1.5}}, r"in \[0, 1\]"),
    ):
        with pytest.raises(ValueError, match=match):
            confidence_bar(bad)
    with pytest.raises(ValueError, match="name order"):
        ConfidenceBar(0.5, classes=(("sofa", ConfidenceBar(0.1)), ("chair", ConfidenceBar(0.1))))


def test_every_cluster_without_a_candidate_is_dropped_with_its_reason():
    smap, navmap = _chair_map(), _open_map()
    n = len(smap)
    probs = np.zeros((n, 20))
    probs[:, CHAIR] = np.where(smap.centres()[:, 0] < 1.0, 0.9, 0.3)
    labels = np.full(n, CHAIR)
    found = goal_candidates(
        smap, navmap, "chair", (0.7, -2.0), labels, probs, min_confidence=0.5, with_dropped=True
    )
    assert [(round(c.centre[0]), c.dropped) for c in found] == [(0, None), (2, "low_confidence")]
    assert found[1].goal is None
    small = goal_candidates(smap, navmap, "chair", (0.7, -2.0), min_voxels=10_000, with_dropped=True)
    assert [c.dropped for c in small] == ["too_small", "too_small"]
    # walled in: the robot's side of the map cannot reach the chairs
    walled = _open_map()
    wall = np.zeros(walled.spec.shape, bool)
    wall[walled.cell(0.0, -1.0)[0], :] = True
    walled.set_cells(wall, OCCUPIED)
    unreachable = goal_candidates(smap, walled, "chair", (0.7, -2.0), with_dropped=True)
    assert [c.dropped for c in unreachable] == ["no_reachable_goal"] * 2
    assert goal_candidates(smap, walled, "chair", (0.7, -2.0)) == []  # candidates only, by default


def test_a_table_top_and_its_pedestal_apart_in_height_are_one_candidate():
    table = CLASS_NAMES.index("table")
    top = _box_voxels(0.0, 0.0, 0.40, (1.0, 0.6, 0.05))  # seen from above
    pedestal = _box_voxels(0.35, 0.15, 0.0, (0.3, 0.3, 0.25))  # under it, 0.15 m lower: unlinked
    coords = np.floor(np.concatenate([top, pedestal]) / 0.05).astype(int)
    assert len(set(cluster_voxels(coords).tolist())) == 2
    assert len(set(merge_stacked(coords, cluster_voxels(coords)).tolist())) == 1
    smap = _voxel_map(np.concatenate([top, pedestal]), table)
    (cand,) = goal_candidates(smap, _open_map(), "table", robot_xy=(0.5, -2.0))
    assert cand.size == len(top) + len(pedestal)
    # beside the top rather than under it (a sixth of its columns under it), it stays apart
    beside = _box_voxels(0.95, 0.15, 0.0, (0.3, 0.3, 0.25))
    coords = np.floor(np.concatenate([top, beside]) / 0.05).astype(int)
    assert len(set(merge_stacked(coords, cluster_voxels(coords)).tolist())) == 2


def test_objects_side_by_side_at_the_same_height_are_not_merged_as_stacked():
    # two chairs whose columns overlap (one reaching over the other's seat) share height
    a = np.floor(_box_voxels(0.0, 0.0, 0.0, (0.45, 0.45, 0.9)) / 0.05).astype(int)
    b = np.floor(_box_voxels(0.3, 0.0, 0.5, (0.45, 0.45, 0.4)) / 0.05).astype(int)
    comp = np.r_[np.zeros(len(a), int), np.ones(len(b), int)]
    assert set(merge_stacked(np.concatenate([a, b]), comp).tolist()) == {0, 1}
    assert len(merge_stacked(np.zeros((0, 3), int), np.zeros(0, int))) == 0


def _door_frame(y0: float, width: float, x: float = 1.0, depth: float = 0.15) -> list[np.ndarray]:
    """The two jambs of a doorway in the wall x = ``x``, its opening from y0 to y0 + width."""
    return [
        _box_voxels(x, y0 - 0.06, 0.0, (depth, 0.06, 2.0)),
        _box_voxels(x, y0 + width, 0.0, (depth, 0.06, 2.0)),
    ]


def _merged(parts: list[np.ndarray]) -> int:
    """How many objects ``merge_in_wall`` makes of ``parts``, one component each."""
    comp = np.concatenate([np.full(len(p), k) for k, p in enumerate(parts)])
    return len(set(merge_in_wall(np.concatenate(parts), comp, *IN_WALL["door"]).tolist()))


def test_a_door_frames_two_jambs_across_its_opening_are_one_candidate():
    jambs = _door_frame(0.5, 1.0)  # the widest generated doorway
    coords = np.floor(np.concatenate(jambs) / 0.05).astype(int)
    assert len(set(cluster_voxels(coords).tolist())) == 2  # the opening parts them
    assert _merged(jambs) == 1
    smap = _voxel_map(np.concatenate(jambs), CLASS_NAMES.index("door"))
    (cand,) = goal_candidates(smap, _open_map(), "door", robot_xy=(-1.0, 1.0))
    assert cand.size == sum(len(j) for j in jambs)
    assert cand.centre[1] == pytest.approx(1.0, abs=0.1)  # the doorway's middle
    # rotated: a doorway in a wall y = const
    assert _merged([j[:, [1, 0, 2]] for j in jambs]) == 1
    assert len(merge_in_wall(np.zeros((0, 3)), np.zeros(0, int), 1.0, 0.3)) == 0


def test_two_doors_in_one_wall_and_doors_in_crossing_walls_stay_apart():
    # two whole frames 0.64 m apart in one wall (the nearest pair over scenes 0-299)
    a, b = _door_frame(0.0, 0.9), _door_frame(0.9 + 0.12 + 0.64, 0.9)
    assert _merged([np.concatenate(a), np.concatenate(b)]) == 2
    # each jamb apart: the chain stops at one frame's width
    assert _merged([*a, *b]) == 2
    # a door in the crossing wall at a corner: not in the same wall plane
    side = _box_voxels(1.2, 0.2, 0.0, (0.9, 0.15, 2.0))
    assert _merged([np.concatenate(a), side]) == 2
    # a fragment high on the wall beside a jamb, apart in height: not the frame
    assert _merged([a[0], _box_voxels(1.0, 0.5, 2.2, (0.15, 0.3, 0.2))]) == 2
    assert "chair" not in IN_WALL  # chairs side by side are split, never merged


def test_cluster_linking_bridges_small_gaps_only():
    a = np.array([[0, 0, 0], [1, 0, 0], [3, 0, 0], [9, 0, 0]])
    assert len(set(cluster_voxels(a, link=2).tolist())) == 2  # 0-1-3 linked across one gap; 9 alone


def test_bad_goal_queries_are_named():
    navmap = _open_map()
    with pytest.raises(ValueError, match="unknown class 'chiar'"):
        goal_candidates(_chair_map(), navmap, "chiar", robot_xy=(0.0, 0.0))
    with pytest.raises(ValueError, match="empty"):
        goal_candidates(SemanticMap(), navmap, "chair", robot_xy=(0.0, 0.0))


def test_planner_avoids_an_inflated_obstacle():
    m = _open_map()
    c = m.spec.cell_centres()
    m.set_cells((np.abs(c[..., 0]) < 0.1) & (c[..., 1] < 1.5), OCCUPIED)  # a wall from below
    result = Planner(m).plan((-1.5, -1.5, 0.0), (1.5, -1.5, 0.0))
    assert result.ok, result.reason
    assert all(m.is_traversable(x, y) for x, y, _ in result.path)
    # around the wall's end: the path climbs past y = 1.5 + radius
    assert result.path[:, 1].max() > 1.5 + m.config.robot_radius
    assert result.length > 6.0


@pytest.mark.parametrize("planner", ["rrtstar", "bitstar", "informedrrtstar"])
def test_every_planner_solves_an_open_map(planner):
    m = _open_map()
    r = Planner(m, PlannerConfig(planner=planner, max_iterations=3000)).plan(
        (-1.0, -1.0, 0.0), (1.0, 1.0, 0.0)
    )
    assert r.ok and r.length == pytest.approx(2 * np.sqrt(2), rel=0.1)


@pytest.mark.parametrize("space", ["dubins", "reedsshepp"])
def test_car_like_spaces_plan_with_a_turning_radius(space):
    m = _open_map()
    # facing away from the goal: a car-like base must loop round, so the path is longer
    r = Planner(m, PlannerConfig(space=space, turning_radius=0.4)).plan((-1.0, 0.0, np.pi), (1.0, 0.0, 0.0))
    assert r.ok and r.length > 2.0
    assert all(m.is_traversable(x, y) for x, y, _ in r.path)


def test_unreachable_goal_and_start_inside_an_obstacle_are_statuses():
    m = _open_map()
    c = m.spec.cell_centres()
    m.set_cells(np.abs(c[..., 0]) < 0.1, OCCUPIED)  # a wall across the whole map
    p = Planner(m)
    assert p.plan((-1.5, 0.0, 0.0), (1.5, 0.0, 0.0)).status == "unreachable"
    r = p.plan((0.0, 0.0, 0.0), (1.5, 0.0, 0.0))
    assert r.status == "invalid_start" and "not traversable" in r.reason
    assert p.plan((-1.5, 0.0, 0.0), (0.05, 0.0, 0.0)).status == "invalid_goal"
    assert p.plan((-1.5, 0.0, 0.0), (50.0, 0.0, 0.0)).status == "invalid_goal"  # off the map
    with pytest.raises(ValueError, match="finite"):
        p.plan((np.nan, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="planner must be one of"):
        PlannerConfig(planner="astar")


def test_follower_reaches_a_goal_in_the_mujoco_world():
    from nav.bench import ground_truth_navmap
    from sim.scenes import generate_from_seed, preset
    from sim.world import World

    scene = generate_from_seed(preset("lab"), 0)
    world = World(scene)
    navmap = ground_truth_navmap(scene)
    free = navmap.spec.cell_centres()[navmap.traversable()]
    rng = np.random.default_rng(0)
    start, goal = free[rng.integers(len(free))], None
    for _ in range(100):  # a goal at least 2 m away
        g = free[rng.integers(len(free))]
        if np.hypot(*(g - start)) > 2.0:
            goal = g
            break
    world.reset(BasePose(float(start[0]), float(start[1]), 0.0))
    plan = Planner(navmap).plan((start[0], start[1], 0.0), (goal[0], goal[1], 0.0))
    assert plan.ok
    config = FollowerConfig()
    result = follow_path(world, plan.path, config)
    assert result.reached, result.status
    end = world.pose
    assert np.hypot(end.x - goal[0], end.y - goal[1]) <= config.goal_tolerance + 0.05
    assert result.collisions == 0
    assert result.distance == pytest.approx(plan.length, rel=0.25)


def test_frontiers_are_free_cells_next_to_unknown_space():
    from nav.explore import frontier_regions, next_frontier

    m = NavMap((0.0, 0.0), NavMapConfig(extent=6.0))
    c = m.spec.cell_centres()
    m.set_cells((np.abs(c[..., 0]) < 1.0) & (np.abs(c[..., 1]) < 1.0), FREE)  # a known 2 m square
    m.set_cells((c[..., 0] > 0.8) & (np.abs(c[..., 1]) < 1.0), OCCUPIED)  # its east side is a wall
    regions = frontier_regions(m)
    assert len(regions) == 1  # the open west, north and south edges form one region
    xy = c[regions[0][:, 0], regions[0][:, 1]]
    assert (xy[:, 0] < 0.8).all()
    goal = next_frontier(m, (0.0, 0.0))
    assert goal is not None and max(abs(goal[0]), abs(goal[1])) > 0.8
    # once looked at from there, the region's cells near that goal are not proposed again
    again = next_frontier(m, (0.0, 0.0), visited=[goal])
    assert again is None or np.hypot(again[0] - goal[0], again[1] - goal[1]) > 0.75
    m.set_cells(np.ones(m.spec.shape, bool), FREE)
    assert frontier_regions(m) == [] and next_frontier(m, (0.0, 0.0)) is None


def test_floor_only_driven_through_leads_back_to_be_looked_at():
    """``unlooked_regions``: the edge of what the look-arounds took in, where it meets floor the
    nav map holds as free (sensed while driving), in patches of at least ``min_area``; a goal
    from them lies on that edge. Nothing is left once the looks cover the floor."""
    from nav.explore import frontier_regions, next_frontier, unlooked_regions

    m = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    c = m.spec.cell_centres()
    room = (np.abs(c[..., 0]) < 3.0) & (np.abs(c[..., 1]) < 1.0)
    m.set_cells(room, FREE)
    m.set_cells(~room, OCCUPIED)
    assert frontier_regions(m) == []  # driving saw it all: no frontier is left
    looked = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    looked.set_cells(room & (c[..., 0] < 0.0), FREE)  # the looks took in the west half only
    (region,) = unlooked_regions(m, looked)
    xy = c[region[:, 0], region[:, 1]]
    assert (np.abs(xy[:, 0]) < 0.1).all() and np.ptp(xy[:, 1]) > 1.5  # the edge at x = 0
    goal = next_frontier(m, (-2.0, 0.0), regions=[region])
    assert goal is not None and abs(goal[0]) < 0.1
    again = next_frontier(m, (-2.0, 0.0), visited=[goal], regions=[region])
    assert again is None or np.hypot(again[0] - goal[0], again[1] - goal[1]) > 0.75
    # the unseen half is 6 m^2: not a patch of 8 m^2
    assert unlooked_regions(m, looked, min_area=8.0) == []
    # a strip of 0.1 m^2 left between the looks is no patch either
    looked.set_cells(room & ~((c[..., 0] > 1.0) & (c[..., 0] < 1.1) & (c[..., 1] > 0.5)), FREE)
    assert unlooked_regions(m, looked) == []
    with pytest.raises(ValueError, match="grid"):
        unlooked_regions(m, NavMap((1.0, 0.0), NavMapConfig(extent=8.0)))


def _gap_map(gap: float) -> NavMap:
    """A known room west of a wall at x = 0 with a doorway ``gap`` metres wide at y = 0, and
    unknown space east of it."""
    m = NavMap((0.0, 0.0), NavMapConfig(extent=6.0))
    c = m.spec.cell_centres()
    m.set_cells((c[..., 0] < 0.0) & (np.abs(c[..., 1]) < 2.0), FREE)
    m.set_cells((np.abs(c[..., 0]) < 0.05) & (np.abs(c[..., 1]) > gap / 2), OCCUPIED)
    m.set_cells((np.abs(c[..., 0]) < 0.05) & (np.abs(c[..., 1]) <= gap / 2), FREE)
    m.set_cells((c[..., 0] >= 0.05) & (c[..., 0] < 0.3) & (np.abs(c[..., 1]) < 2.0), FREE)
    return m


def test_a_tighter_margin_opens_a_gap_the_usual_inflation_closes():
    from nav.explore import next_frontier

    m = _gap_map(0.5)  # under twice radius + margin (0.52 m), over twice radius + 0.04 (0.44 m)
    start, beyond = (-1.0, 0.0, 0.0), (0.2, 0.0, 0.0)
    usual = Planner(m, PlannerConfig(unknown_is_free=True)).plan(start, beyond)
    assert usual.status == "unreachable"
    tight = Planner(m, PlannerConfig(unknown_is_free=True, safety_margin=0.04)).plan(start, beyond)
    assert tight.ok and tight.path[-1][0] > 0.1
    assert not m.traversable(True)[m.cell(0.0, 0.0)] and m.traversable(True, 0.04)[m.cell(0.0, 0.0)]
    # exploration: the room beyond is a frontier only on the tighter map
    far = next_frontier(m, start[:2], safety_margin=0.04)
    assert far is not None and far[0] > 0.0
    near = next_frontier(m, start[:2])
    assert near is None or near[0] < 0.0
    with pytest.raises(ValueError, match="safety_margin"):
        PlannerConfig(safety_margin=-0.1)


def test_goals_behind_a_gap_the_inflation_closes_need_the_tight_margin():
    smap, m = _chair_map(), _open_map()
    c = m.spec.cell_centres()
    m.set_cells((np.abs(c[..., 0] + 1.2) < 0.05) & (np.abs(c[..., 1] - 0.2) > 0.25), OCCUPIED)  # 0.5 m gap
    usual = goal_candidates(smap, m, "chair", (-2.0, 0.2), with_dropped=True)
    assert [g.dropped for g in usual] == ["no_reachable_goal"] * 2
    tight = goal_candidates(smap, m, "chair", (-2.0, 0.2), tight_margin=0.04)
    assert len(tight) == 2 and all(g.goal[0] > -1.2 for g in tight)


def test_goals_behind_a_gap_even_the_tight_margin_closes_are_reached_on_known_floor():
    """A 0.4 m gap between whole occupied cells: no cell centre in it is clear by the base's
    radius plus 0.04 m, all of it is known free, so the last rung (the known margin, known
    floor only) gives the goals; with the fallbacks off there are none."""
    from nav.navmap import KNOWN_MARGIN

    smap, m = _chair_map(), _open_map()
    c = m.spec.cell_centres()
    # cells -1.25..-1.2 wide wall, a gap of 8 cells (0.4 m) from y = 0.0 to 0.4
    m.set_cells((np.abs(c[..., 0] + 1.2) < 0.05) & ((c[..., 1] < 0.0) | (c[..., 1] > 0.4)), OCCUPIED)
    beyond = m.cell(0.0, 0.2)
    assert not m.reachable(-2.0, 0.2, unknown_is_free=True, safety_margin=0.04)[beyond]
    assert m.reachable(-2.0, 0.2, safety_margin=KNOWN_MARGIN)[beyond]
    off = goal_candidates(smap, m, "chair", (-2.0, 0.2), with_dropped=True)
    assert [g.dropped for g in off] == ["no_reachable_goal"] * 2
    known = goal_candidates(smap, m, "chair", (-2.0, 0.2), tight_margin=0.04)
    assert len(known) == 2 and all(g.goal[0] > -1.2 for g in known)


def _chair_behind_a_wall(gap: bool) -> NavMap:
    """The known west side of a wall at x = -0.2 (0.1 m thick), 0.2 m west of a chair's box
    (x, y in [0, 0.45], occupied); east of the wall, unknown space, reached round the wall's
    end at y > 2 when ``gap``."""
    m = _open_map()
    c = m.spec.cell_centres()
    x, y = c[..., 0], c[..., 1]
    m.set_cells(x > -0.15, UNKNOWN)
    m.set_cells((np.abs(x + 0.2) < 0.05) & ((y < 2.0) | (not gap)), OCCUPIED)
    m.set_cells((x > 0.0) & (x < 0.45) & (y > 0.0) & (y < 0.45), OCCUPIED)
    return m


def test_a_goal_in_sight_of_its_object_beats_a_nearer_one_behind_a_wall():
    """The known floor within ``approach`` of the chair lies behind the wall, blind to it; the
    floor east of the wall, reached across unknown space, sees it: the goal is there. With no
    way east the blind goal is still given (sight is preferred, never required)."""
    from nav.goals import in_sight

    smap, m = _chair_map((0.0,)), _chair_behind_a_wall(gap=True)
    footprint = np.zeros(m.spec.shape, bool)
    c = m.spec.cell_centres()
    footprint[(c[..., 0] > 0.0) & (c[..., 0] < 0.45) & (c[..., 1] > 0.0) & (c[..., 1] < 0.45)] = True
    from scipy import ndimage

    near = ndimage.distance_transform_edt(~footprint) * m.spec.resolution <= 0.7 + 0.3
    west = m.reachable(-2.0, 0.2) & near  # the known floor within approach, and FARTHER
    assert west[m.cell(-0.6, 0.2)] and not in_sight(west, m, footprint).any()
    assert in_sight(m.traversable(unknown_is_free=True), m, footprint)[m.cell(0.9, 0.2)]
    (seen,) = goal_candidates(smap, m, "chair", (-2.0, 0.2))
    assert seen.goal[0] > -0.15
    (blind,) = goal_candidates(smap, _chair_behind_a_wall(gap=False), "chair", (-2.0, 0.2))
    assert -0.75 < blind.goal[0] < -0.45
    # with nothing in the way the first rung is in sight: the goal is where it always was, the
    # cell nearest the footprint (ties to the robot's side)
    m = _open_map()
    m.set_cells(footprint, OCCUPIED)
    (plain,) = goal_candidates(smap, m, "chair", (-2.0, 0.2))
    dist = ndimage.distance_transform_edt(~footprint) * m.spec.resolution
    r_xy = np.hypot(c[..., 0] + 2.0, c[..., 1] - 0.2)
    score = np.where(m.reachable(-2.0, 0.2) & (dist <= 0.7), dist + 0.05 * r_xy, np.inf)
    assert m.cell(*plain.goal[:2]) == np.unravel_index(int(np.argmin(score)), score.shape)


def _pocket_map() -> NavMap:
    """A walled room, x in [-1.5, 2.5), |y| < 1.5, unknown outside; a chair's box against the
    west wall, whose cells behind it were never seen (unknown); a slot 0.45 m wide between two
    blocks at the east wall, which is unseen at the slot's end."""
    m = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    c = m.spec.cell_centres()
    x, y = c[..., 0], c[..., 1]
    m.set_cells((x > -1.6) & (x < 2.6) & (np.abs(y) < 1.6), OCCUPIED)
    m.set_cells((x > -1.5) & (x < 2.5) & (np.abs(y) < 1.5), FREE)
    m.set_cells((x > -1.5) & (x < -1.05) & (y > 0.0) & (y < 0.45), OCCUPIED)
    m.set_cells((x > -1.6) & (x < -1.5) & (y > 0.05) & (y < 0.4), UNKNOWN)
    blocks = ((y > 0.4) & (y < 1.0)) | ((y > -0.6) & (y < -0.05))
    m.set_cells((x > 1.5) & (x < 2.5) & blocks, OCCUPIED)
    m.set_cells((x > 2.5) & (x < 2.6) & (y > -0.05) & (y < 0.4), UNKNOWN)
    return m


def test_goals_from_a_pocket_the_inflation_closes_stay_on_the_floor_it_joins():
    """The robot stands deep in the slot, where the usual inflation leaves no cell near it;
    across unknown space the slot's unseen end leads outside, round to the west wall, which
    the chair hid. The goal is the room's floor that known free space at KNOWN_MARGIN joins
    the robot to, not the outside cell that sees the chair through the unseen wall."""
    from nav.navmap import KNOWN_MARGIN

    m, robot = _pocket_map(), (2.35, 0.175)
    room = m.cell(0.0, 0.0)
    assert not m.reachable(*robot).any()
    assert m.reachable(*robot, safety_margin=KNOWN_MARGIN)[room]
    assert not m.reachable(*robot, unknown_is_free=True)[room]  # across unknown: outside only
    smap = _voxel_map(_box_voxels(-1.45, 0.0, 0.0, (0.4, 0.45, 0.9)))
    (chair,) = goal_candidates(smap, m, "chair", robot, tight_margin=0.04)
    assert -1.5 < chair.goal[0] < 0.0 and m.traversable()[m.cell(*chair.goal[:2])]


def _walled_rooms(gap: float) -> NavMap:
    """Two known rooms, x in [-2, 0) and [0.1, 1.5), |y| < 1.5, walled all round but for a gap
    of ``gap`` (a multiple of the 5 cm cell) in the wall between them and the east room's far
    side, which is open to unknown space (a frontier)."""
    m = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    c = m.spec.cell_centres()
    x, y = c[..., 0], c[..., 1]
    m.set_cells((x > -2.1) & (x < 1.5) & (np.abs(y) < 1.6), OCCUPIED)
    m.set_cells((((x > -2.0) & (x < 0.0)) | ((x > 0.1) & (x < 1.5))) & (np.abs(y) < 1.5), FREE)
    m.set_cells((x > 0.0) & (x < 0.1) & (np.abs(y - 0.025) < gap / 2), FREE)
    return m


def test_exploration_crosses_a_gap_only_the_known_margin_opens():
    """The frontier lies in a room behind a 0.4 m gap that even the thin margin closes, and the
    robot has looked around beside the gap (from where the wall hid the room): ``next_frontier``
    finds nothing at either margin, ``across_gap`` gives known floor beyond the gap; not once
    the robot has stood there, nor when the room beyond has no frontier."""
    from nav.explore import across_gap, next_frontier

    m = _walled_rooms(0.4)
    robot, looked = (-1.0, 0.0), [(-1.0, 0.0), (-0.3, 0.0)]
    assert next_frontier(m, robot, looked) is None
    assert next_frontier(m, robot, looked, safety_margin=0.04) is None
    goal = across_gap(m, robot, 0.04, looked)
    assert goal is not None and goal[0] > 0.1
    assert m.traversable(safety_margin=0.04)[m.cell(*goal)]  # exploration goes on from there
    assert across_gap(m, robot, 0.04, [*looked, (1.0, 1.0)]) is None  # been there
    closed = _walled_rooms(0.4)
    c = closed.spec.cell_centres()
    closed.set_cells((c[..., 0] > 1.45) & (c[..., 0] < 1.6) & (np.abs(c[..., 1]) < 1.6), OCCUPIED)
    assert across_gap(closed, robot, 0.04, looked) is None  # nothing left to see beyond
    assert across_gap(_walled_rooms(0.2), robot, 0.04, looked) is None  # too narrow for the base


def test_the_search_stops_on_an_iteration_budget_not_the_clock():
    """A doorway the sampler finds slowly: a tiny iteration budget answers ``timeout``, the
    default finds the way; the same seed plans the same path again."""
    from nav.planner import seed_ompl

    m = _open_map()
    c = m.spec.cell_centres()
    m.set_cells((np.abs(c[..., 0]) < 0.1) & (np.abs(c[..., 1] - 1.0) > 0.33), OCCUPIED)  # a wall, one door
    start, goal = (-2.0, -2.0, 0.0), (2.0, -2.0, 0.0)
    seed_ompl(0)
    hasty = Planner(m, PlannerConfig(max_iterations=3)).plan(start, goal)
    patient = Planner(m).plan(start, goal)
    seed_ompl(0)
    Planner(m)  # the k-th planner after seeding samples from seed + k
    again = Planner(m).plan(start, goal)
    seed_ompl(None)
    assert hasty.status == "timeout" and "3 iterations" in hasty.reason
    assert patient.ok and all(m.is_traversable(x, y) for x, y, _ in patient.path)
    np.testing.assert_array_equal(again.path, patient.path)
    with pytest.raises(ValueError, match="max_iterations"):
        PlannerConfig(max_iterations=0)
    with pytest.raises(TypeError, match="max_iterations"):
        PlannerConfig(max_iterations=2.5)


def test_the_bulk_motion_check_gives_the_default_validators_paths(monkeypatch):
    """The numpy segment check answers as OMPL's DiscreteMotionValidator would: same paths."""
    from nav import planner as P

    m = _open_map()
    c = m.spec.cell_centres()
    m.set_cells((np.abs(c[..., 0]) < 0.1) & (np.abs(c[..., 1] - 1.0) > 0.33), OCCUPIED)
    queries = [((-2.0, -2.0, 0.0), (2.0, -2.0, 0.0)), ((-1.5, 1.5, 1.0), (1.8, -0.5, -2.0))]

    def paths():
        P.seed_ompl(3)
        out = [P.Planner(m).plan(a, b).path for a, b in queries]
        P.seed_ompl(None)
        return out

    bulk = paths()
    monkeypatch.setattr(P, "_grid_motion_validator_class", lambda: lambda si, *_: si.getMotionValidator())
    default = paths()
    assert all(len(p) > 2 for p in bulk)
    for a, b in zip(bulk, default, strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_bulk_motion_check_answers_every_segment_as_the_default_validator(monkeypatch):
    """Random segments of every length among single blocked cells (no inflation, so segments
    graze them), ends on the map's bounds included: the clearance accepts and the numpy check
    answer exactly as OMPL's own validator."""
    from nav import planner as P

    m = _open_map()
    rng = np.random.default_rng(0)
    free = rng.random(m.spec.shape) > 0.02
    planner = P.Planner(m)
    ours = P._grid_motion_validator_class()(planner._si, planner._space, free, m.spec)
    monkeypatch.setattr(P, "_grid_motion_validator_class", lambda: lambda si, *_: si.getMotionValidator())
    reference = P.Planner(m)
    default = reference._validator  # OMPL's DiscreteMotionValidator, on the same cells
    reference.free = free
    for p in (planner, reference):  # as ``solve`` does: the segment counts need the setup
        p._ss.setup()
    lo = np.array(m.spec.origin[:2])
    hi = lo + np.array(m.spec.shape[::-1]) * m.spec.resolution
    answers = []
    for i in range(3000):
        a = rng.uniform(lo, hi)
        b = a + rng.normal(0.0, [0.1, 0.4, 1.5][i % 3], 2)
        if i % 50 == 0:  # an end on the map's bounds
            b = np.array([hi[0], rng.uniform(lo[1], hi[1])])
        b = np.clip(b, lo, hi)
        s1, s2 = reference._state(*a, 0.0), reference._state(*b, 1.0)
        want = default.checkMotion(s1, s2)
        assert ours.checkMotion(s1, s2) == want, (a, b)
        answers.append(want)
    assert 0.2 < np.mean(answers) < 0.9  # both answers, many of them


def test_a_thin_margin_path_is_moved_off_the_walls_but_keeps_its_gap():
    from nav.navigate import centre_path

    m = _open_map()
    cfg = m.config
    centres = m.spec.cell_centres()
    x, y = centres[..., 0], centres[..., 1]
    wall = np.abs(y - 0.025) < 0.01  # a wall along y = 0.025 (one row of cells)
    # a second wall at y = 1.025 with a gap of 9 free cells round x = 2.525: 0.5 m between the
    # blocked cells' centres, closed at the usual inflation (2 x 0.26 m), open at 2 x 0.22 m
    wall |= (np.abs(y - 1.025) < 0.01) & (np.abs(x - 2.525) > 0.24)
    m.set_cells(wall, OCCUPIED)
    thin = 0.04
    hug = np.array([[1.0, 0.26, 0.0], [2.525, 0.26, 0.0], [2.525, 1.025, 1.57], [2.525, 1.6, 1.57]])
    assert m.traversable_at(hug[:, :2], True, thin).all()
    assert not m.traversable_at(np.array([[2.525, 1.025]]), True).all()  # the usual map is closed
    got = centre_path(m, hug, thin, unknown_is_free=True)
    assert np.allclose(got[0, :2], hug[0, :2]) and np.allclose(got[-1], hug[-1])
    assert m.traversable_at(got[1:-1, :2], True, thin).all()
    clear = m.clearance(True)
    cells = m.spec.to_cell(got[:, :2])
    have = clear[cells[:, 0], cells[:, 1]]
    want = cfg.robot_radius + cfg.safety_margin
    along_wall = (got[:, 0] > 1.3) & (got[:, 0] < 2.2)
    assert have[along_wall].min() >= want - 0.01 > 0.26 - 0.025  # off the wall, where there is room
    k = int(np.argmax(got[:, 1] >= 1.025))  # where it crosses the second wall's line
    assert abs(got[k, 0] - 2.525) < 0.03  # through the middle of the gap
    # a path already clear of everything is left as it was
    far = np.array([[1.0, 0.5, 0.0], [3.0, 0.5, 0.0]])
    assert np.allclose(centre_path(m, far, thin)[:, :2][[0, -1]], far[:, :2])


def test_the_grid_planner_passes_a_gap_of_a_cell_or_two_that_sampling_misses():
    """A wall with a gap a cell or two wide on the thin-margin map: RRTConnect on a small budget
    answers ``timeout``; the grid planner finds the way, every waypoint free, shortcut to
    near the straight-line length, and the same again for the same seed."""
    from nav.planner import seed_ompl

    m = _open_map()
    c = m.spec.cell_centres()
    wall = np.abs(c[..., 0]) < 0.05
    m.set_cells(wall & (np.abs(c[..., 1] - 1.0) > 0.22), OCCUPIED)  # inflated by 0.22 m: one cell left
    thin = PlannerConfig(safety_margin=0.0, max_iterations=300)
    free = m.traversable(False, 0.0)
    assert 0 < free[wall].sum() <= 4  # the gap: at most two cells high in the wall's two columns
    start, goal = (-1.5, -1.0, 0.0), (1.5, -1.0, 0.0)
    seed_ompl(3)
    assert Planner(m, thin).plan(start, goal).status == "timeout"
    paths = []
    for _ in range(2):
        seed_ompl(3)
        r = Planner(m, replace(thin, planner="grid")).plan(start, goal)
        assert r.ok, r.reason
        paths.append(r.path)
    assert np.array_equal(paths[0], paths[1])
    path = paths[0]
    assert np.allclose(path[0, :2], start[:2]) and np.allclose(path[-1, :2], goal[:2])
    assert all(free[m.cell(x, y)] for x, y, _ in path)
    # through the gap at y = 1: two sides of the triangle, not a staircase
    assert path[:, 1].max() > 0.9 and r.length < 1.1 * 2 * np.hypot(1.5, 2.0)
    with pytest.raises(ValueError, match="se2 only"):
        PlannerConfig(planner="grid", space="dubins")


def test_the_grid_planner_answers_unreachable_across_a_diagonal_only_link():
    """Free regions that touch at a corner only are one 8-connected component, but no
    4-connected route joins them: a status, never an empty 'solved' path."""
    from scipy import ndimage

    m = _open_map()
    p = Planner(m, PlannerConfig(planner="grid"))
    free = np.zeros(m.spec.shape, bool)
    free[10:60, 10:60] = True
    free[60:110, 60:110] = True  # meets the first square at the corner (59, 59)-(60, 60) only
    p.free, p._components = free, ndimage.label(free, structure=np.ones((3, 3)))[0]
    xy = m.spec.cell_centres()
    a, b = xy[30, 30], xy[90, 90]
    r = p.plan((a[0], a[1], 0.0), (b[0], b[1], 0.0))
    assert r.status == "unreachable" and "4-connected" in r.reason and len(r.path) == 0


@pytest.mark.parametrize("density", [0.0, 0.002, 0.05, 0.6, 0.97, 1.0])
def test_the_capped_distance_is_the_transform_up_to_its_cap_and_a_lower_bound_beyond(density):
    """Random blocked cells, some grids with a blocked surround (unknown space) or in a small
    patch (obstacles in open space): exact wherever the distance is at most the cap, never
    more than the true distance, and past the cap wherever that is."""
    from scipy import ndimage

    rng = np.random.default_rng(int(density * 1000))
    for trial in range(6):
        shape = (int(rng.integers(1, 90)), int(rng.integers(1, 90)))
        blocked = rng.random(shape) < density
        if trial % 3 == 1:  # a known island in blocked (unknown) space
            blocked[:] = True
            blocked[shape[0] // 3 : shape[0] // 2 + 1, shape[1] // 4 : shape[1] // 2 + 1] = rng.random() < 0.5
        if trial % 3 == 2:  # a few obstacles in open space
            blocked[:] = False
            blocked[rng.integers(0, shape[0], 3), rng.integers(0, shape[1], 3)] = density > 0
        cap = int(rng.integers(1, 12))
        got = capped_distance(blocked, cap)
        if blocked.any():
            true = ndimage.distance_transform_edt(~blocked)
            near = true <= cap
            np.testing.assert_array_equal(got[near], true[near])
            assert (got <= true).all() and (got[~near] > cap).all()
        else:
            assert (got == cap + 1).all()


def test_traversable_cells_are_those_of_the_whole_maps_transform():
    """Inflation through the capped transform marks the cells the full transform marks, with
    unknown space blocked or free, at the default and a thin margin."""
    from scipy import ndimage

    m = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    rng = np.random.default_rng(1)
    grid = np.full(m.spec.shape, UNKNOWN, np.uint8)
    grid[40:120, 30:140] = np.where(rng.random((80, 110)) < 0.01, OCCUPIED, FREE)
    m.set_cells(grid == FREE, FREE)
    m.set_cells(grid == OCCUPIED, OCCUPIED)
    for unknown_is_free in (False, True):
        for margin in (None, 0.04):
            blocked = (grid == OCCUPIED) | ((grid == UNKNOWN) & (not unknown_is_free))
            reach = m.config.robot_radius + (m.config.safety_margin if margin is None else margin)
            want = ndimage.distance_transform_edt(~blocked) * m.config.resolution > reach
            np.testing.assert_array_equal(m.traversable(unknown_is_free, margin), want)


def test_a_strided_frame_marks_the_cells_of_the_full_frame():
    """``integrate`` reads every 4th pixel: given only those (with their stride), it marks the
    same cells bit for bit; a stride that does not divide its steps is refused."""
    from sim.scenes import scene_for_seed
    from sim.sensors import Sensor

    scene = scene_for_seed(2)
    world = World(scene)
    rng = np.random.default_rng(3)
    full, strided = NavMap((0.0, 0.0)), NavMap((0.0, 0.0))
    with Sensor(world) as sensor:
        for k in range(6):
            x, y = scene.sample_free_position(rng)
            world.reset(BasePose(x, y, k))
            depth, K, pose = sensor.observe_depth()
            full.integrate(depth, K, pose)
            strided.integrate(depth[::4, ::4], K, pose, stride=4)
    np.testing.assert_array_equal(full.grid, strided.grid)
    assert full.pixel_stride == 4
    with pytest.raises(ValueError, match="stride 3"):
        full.integrate(depth[::3, ::3], K, pose, stride=3)


def test_back_off_moves_the_base_away_from_what_it_grazed(lab_scene):
    """A base that touches a wall beside it (not ahead) ends a back-off clear of the wall, its
    centre past the bumped cell's inflation; reversing along its heading would slide it along."""
    from nav.navigate import BACK_OFF_M, back_off

    world = World(lab_scene)
    rng = np.random.default_rng(2)
    for _ in range(100):  # driving on an arc until it touches something well off its heading
        x, y = lab_scene.sample_free_position(rng)
        world.reset(BasePose(x, y, float(rng.uniform(-np.pi, np.pi))))
        if not any(world.step(0.3, 0.6) for _ in range(150)) or not len(world.contact_points()):
            continue
        p = world.pose
        contact = world.contact_points()[:, :2].mean(0)
        bearing = np.arctan2(contact[1] - p.y, contact[0] - p.x) - p.yaw
        if abs(np.arctan2(np.sin(bearing), np.cos(bearing))) > np.pi / 4:  # reversing would slide
            break
    else:
        pytest.fail("no start grazes a wall")
    before = np.hypot(p.x - contact[0], p.y - contact[1])
    back_off(world)
    p = world.pose
    assert len(world.contact_points()) == 0
    assert np.hypot(p.x - contact[0], p.y - contact[1]) >= before + 0.8 * BACK_OFF_M


def test_the_follower_drives_a_detour_that_first_leads_away_from_its_end():
    """A U-shaped path whose end lies behind the start: the straight line to the end grows for
    the first leg, but what is left of the path shrinks, so the follower is never stuck."""
    from nav.bench import ground_truth_navmap
    from sim.scenes import generate_from_seed, preset

    scene = generate_from_seed(preset("lab"), 0)
    navmap = ground_truth_navmap(scene)
    legs = np.array([[0.0, 0.0], [1.6, 0.0], [1.6, 0.9], [0.0, 0.9]])
    rng = np.random.default_rng(0)
    for _ in range(500):  # a place where the whole U is traversable
        x, y = scene.sample_free_position(rng)
        corners = legs + (x, y)
        pairs = zip(corners[:-1], corners[1:], strict=True)
        dense = np.concatenate([np.linspace(a, b, 20) for a, b in pairs])
        if navmap.traversable_at(dense).all():
            break
    else:
        pytest.fail("no room for the U")
    world = World(scene)
    world.reset(BasePose(float(x), float(y), 0.0))
    result = follow_path(world, dense, FollowerConfig())
    assert result.reached, result.status
    assert result.distance > 3.0


def _straight_run(scene, world: World, metres: float = 1.0) -> np.ndarray:
    """Put the base where it can drive ``metres`` straight without touching anything, drive
    it there, and return its trajectory (N, 3)."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        x, y = scene.sample_free_position(rng)
        world.reset(BasePose(x, y, float(rng.uniform(-np.pi, np.pi))))
        trajectory = []
        for _ in range(int(metres / (0.25 * world.robot.control_dt))):
            if world.step(0.25, 0.0):
                break
            p = world.pose
            trajectory.append((p.x, p.y, p.yaw))
        else:
            return np.array(trajectory)
    pytest.fail(f"no start has {metres} m of free run")


def test_a_base_boxed_in_by_its_map_drives_back_the_way_it_came(lab_scene):
    """The map closed round the base as it drove (a pocket narrower than its inflated
    footprint): no cell near it is traversable, and ``retrace`` drives back along its own
    trajectory to the latest point of it that is, where plans start again. With no such
    point it answers None and does not move."""
    from nav.navigate import retrace

    world = World(lab_scene)
    trajectory = _straight_run(lab_scene, world)
    end = world.pose
    navmap = _open_map(extent=8.0)
    centres = navmap.spec.cell_centres()
    # a pocket 0.3 m wide round the last 0.6 m driven, closed ahead: the base's inflation
    # (0.26 m) closes it, and its open end is farther than ``nearest_traversable`` looks
    heading = np.array([np.cos(end.yaw), np.sin(end.yaw)])
    rel = centres - np.array([end.x, end.y])
    along = rel @ heading
    across = rel @ np.array([-heading[1], heading[0]])
    box = (along > -0.6) & (along < 0.9) & (np.abs(across) < 0.7)
    navmap.set_cells(box & ((np.abs(across) >= 0.15) | (along >= 0.3)), OCCUPIED)
    assert navmap.nearest_traversable(end.x, end.y, unknown_is_free=True) is None

    result = retrace(world, navmap, trajectory)
    assert result is not None and result.reached, result
    assert result.collisions == 0
    p = world.pose
    assert navmap.nearest_traversable(p.x, p.y, unknown_is_free=True) is not None
    latest = trajectory[np.flatnonzero(navmap.traversable_at(trajectory[:, :2], unknown_is_free=True))[-1]]
    assert np.hypot(p.x - latest[0], p.y - latest[1]) <= FollowerConfig().goal_tolerance + 0.05

    navmap.set_cells(np.ones(navmap.spec.shape, bool), OCCUPIED)  # nowhere to go back to
    before = world.pose
    assert retrace(world, navmap, trajectory) is None
    assert (world.pose.x, world.pose.y) == (before.x, before.y)


def test_navigation_cut_off_by_its_own_map_drives_back_the_way_it_came(lab_scene, monkeypatch):
    """The map closed a gap the base has just passed (its bumps in a doorway): no plan leads
    from where it stands to the goal. Given the trajectory, ``navigate_to`` drives back along
    it to its latest point in the goal's free region, grazing allowed, and reaches the goal
    from there; without the trajectory, or when that point is farther back than it may
    retrace, it gives up where it stands."""
    from nav import navigate
    from nav.navigate import navigate_to

    world = World(lab_scene)
    trajectory = _straight_run(lab_scene, world, 1.5)
    end = world.pose
    heading = np.array([np.cos(end.yaw), np.sin(end.yaw)])
    goal = (*trajectory[0, :2], float(end.yaw))  # where the run began

    def cut_map() -> NavMap:
        # a wall across the whole map 0.4 m behind the base: the goal lies beyond it
        navmap = _open_map(extent=8.0)
        along = (navmap.spec.cell_centres() - np.array([end.x, end.y])) @ heading
        navmap.set_cells(np.abs(along + 0.4) < 0.03, OCCUPIED)
        return navmap

    planner = PlannerConfig(planner="grid", unknown_is_free=True)
    stay = navigate_to(world, cut_map(), goal, planner)
    assert stay.status == "unreachable" and stay.retraces == 0
    assert (world.pose.x, world.pose.y) == (end.x, end.y)
    navmap = cut_map()
    back = navigate_to(world, navmap, goal, planner, came_by=list(map(tuple, trajectory)))
    assert back.reached and back.retraces == 1, back
    p = world.pose
    assert np.hypot(p.x - goal[0], p.y - goal[1]) <= FollowerConfig().goal_tolerance

    world.reset(end)  # now the way back is farther than the base may retrace
    monkeypatch.setattr(navigate, "RETRACE_MAX_M", 0.3)
    assert navigate_to(world, cut_map(), goal, planner, came_by=trajectory).retraces == 0


def test_navigation_passes_a_gap_only_the_known_margin_opens(lab_scene):
    """A wall across the way back with a 0.4 m gap between whole occupied cells: no plan at the
    usual or the thin margin, the last rung (known floor at the known margin) plans
    through it, and the base drives there; with the fallbacks off it does not."""
    from nav.navigate import navigate_to, plan_near, thin_margin_planner
    from nav.navmap import KNOWN_MARGIN

    world = World(lab_scene)
    trajectory = _straight_run(lab_scene, world, 1.5)
    end = world.pose
    goal = (*trajectory[0, :2], float(end.yaw))
    axis = 0 if abs(np.cos(end.yaw)) >= abs(np.sin(end.yaw)) else 1  # the wall across it
    res = 0.05
    wall = round((trajectory[0, axis] + trajectory[-1, axis]) / 2 / res) * res  # on a cell edge
    crossing = trajectory[np.argmin(np.abs(trajectory[:, axis] - wall)), 1 - axis]
    g0 = np.floor(crossing / res) * res - 0.2  # 8 cells from a cell edge: centres 0.2 m off the wall cells
    navmap = _open_map(extent=8.0)
    c = navmap.spec.cell_centres()
    along, across = c[..., axis], c[..., 1 - axis]
    navmap.set_cells((np.abs(along - wall) < res) & ((across < g0) | (across > g0 + 0.4)), OCCUPIED)
    start = (end.x, end.y, end.yaw)
    planner = PlannerConfig(planner="grid", unknown_is_free=True)
    assert not plan_near(navmap, thin_margin_planner(planner, 0.04), start, goal).ok
    assert plan_near(
        navmap, thin_margin_planner(planner, KNOWN_MARGIN, unknown_is_free=False), start, goal
    ).ok

    off = navigate_to(world, navmap, goal, planner)
    assert off.status == "unreachable" and (world.pose.x, world.pose.y) == (end.x, end.y)
    on = navigate_to(world, navmap, goal, planner, tight_margin=0.04)
    assert on.reached, on
    p = world.pose
    assert np.hypot(p.x - goal[0], p.y - goal[1]) <= FollowerConfig().goal_tolerance
