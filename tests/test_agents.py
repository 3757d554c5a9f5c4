"""The modular agent's own rules: following a path, exploring on when no frontier is left."""

import math

import numpy as np

from envs.agents import OFF_PATH, ModularAgent, follow_step, path_usable, turn_towards
from envs.objectnav import MOVE_FORWARD, TURN_LEFT, TURN_RIGHT


def test_follow_step_heads_past_the_nearest_point_of_the_path():
    path = np.stack([np.arange(0.0, 2.01, 0.1), np.zeros(21)], 1)
    # a forward step along the path: its start now lies 0.3 m behind, which is not the way on
    assert follow_step(path, (0.3, 0.0, 0.0)) == MOVE_FORWARD
    assert follow_step(path, (0.3, 0.0, math.pi / 2)) == TURN_RIGHT
    assert follow_step(path, (0.3, 0.0, -math.pi / 2)) == TURN_LEFT
    # past the end: back to its last point
    assert follow_step(path, (2.5, 0.0, math.pi)) == MOVE_FORWARD


def test_turn_towards_never_undoes_the_last_turn_within_a_turn():
    just_past = -math.radians(16.6)  # a 32 degree turn of the physics leaves it 15.4 the other way
    assert turn_towards(just_past) == TURN_RIGHT
    assert turn_towards(just_past, TURN_LEFT) is None  # forward, not back and forth
    assert turn_towards(-just_past, TURN_RIGHT) is None
    assert turn_towards(math.radians(10), TURN_LEFT) is None
    assert turn_towards(math.radians(40), TURN_RIGHT) == TURN_LEFT  # a real error still turns
    assert turn_towards(math.radians(-170), None) == TURN_RIGHT


def test_with_no_frontier_left_exploration_goes_on_to_floor_beside_a_viewpoint():
    from nav.explore import next_frontier
    from nav.navmap import FREE, OCCUPIED, UNKNOWN, NavMap, NavMapConfig

    navmap = NavMap((0.0, 0.0), NavMapConfig())
    xy = navmap.spec.cell_centres()
    room = (np.abs(xy[..., 0]) < 1.5) & (np.abs(xy[..., 1]) < 1.5)
    navmap.set_cells(~room, OCCUPIED)
    navmap.set_cells(room, FREE)
    r, c = navmap.cell(0.6, 0.0)  # floor the camera never saw, 0.6 m from where it looked round
    hole = np.zeros(room.shape, bool)
    hole[r, c] = True
    navmap.set_cells(hole, UNKNOWN)
    assert next_frontier(navmap, (0.0, 0.0), [(0.0, 0.0)]) is None  # within the usual 0.75 m
    agent = ModularAgent("ours")
    agent.navmap, agent.visited = navmap, [(0.0, 0.0)]
    agent._next_frontier((0.0, 0.0))
    assert agent.goal is not None and not agent.is_object
    assert math.dist(agent.goal[:2], (0.6, 0.0)) < 0.2
    assert agent.visited[-1] == agent.goal[:2]


def test_a_path_is_kept_until_the_map_closes_it_ahead_or_the_base_leaves_it():
    path = np.stack([np.arange(0.0, 2.01, 0.1), np.zeros(21)], 1)

    def blocked_at(x0):  # the map as it is now: one point of the path blocked
        return lambda p: np.abs(p[:, 0] - x0) > 0.05

    assert path_usable(path, (0.5, 0.05), lambda p: np.ones(len(p), bool))
    assert not path_usable(path, (0.5, 0.05), blocked_at(1.5))  # closed ahead
    assert path_usable(path, (0.5, 0.05), blocked_at(0.2))  # behind the base: passed already
    assert path_usable(path, (0.0, 0.0), blocked_at(0.0))  # its start: the base's own position
    assert not path_usable(path, (0.5, OFF_PATH + 0.05), lambda p: np.ones(len(p), bool))


def test_traversable_at_reads_the_inflated_map_and_is_false_off_it():
    from nav.navmap import FREE, OCCUPIED, NavMap, NavMapConfig

    navmap = NavMap((0.0, 0.0), NavMapConfig())
    xy = navmap.spec.cell_centres()
    navmap.set_cells(np.ones(xy.shape[:2], bool), FREE)
    navmap.set_cells(np.hypot(xy[..., 0] - 1.0, xy[..., 1]) < 0.05, OCCUPIED)
    got = navmap.traversable_at(np.array([[0.0, 0.0], [1.1, 0.0], [1e3, 0.0]]))
    assert got.tolist() == [True, False, False]
    assert navmap.is_traversable(0.0, 0.0) and not navmap.is_traversable(1.1, 0.0)


def test_traversable_at_measures_a_window_with_the_whole_maps_answers():
    from nav.navmap import FREE, OCCUPIED, NavMap, NavMapConfig

    rng = np.random.default_rng(0)
    navmap = NavMap((0.0, 0.0), NavMapConfig(extent=8.0))
    xy = navmap.spec.cell_centres()
    navmap.set_cells(xy[..., 0] < 2.0, FREE)  # unknown beyond x = 2
    navmap.set_cells(rng.random(xy.shape[:2]) < 0.003, OCCUPIED)
    points = rng.uniform(-4.5, 4.5, (400, 2))  # some off the map
    for unknown_is_free in (False, True):
        for margin in (None, 0.04):
            navmap.set_cells(np.zeros(xy.shape[:2], bool), FREE)  # a change: the caches are cold
            window = np.concatenate([navmap.traversable_at(p, unknown_is_free, margin) for p in points])
            whole = navmap.traversable(unknown_is_free, margin)
            cells = navmap.spec.to_cell(points)
            on = navmap.spec.contains(cells)
            expected = np.zeros(len(points), bool)
            expected[on] = whole[cells[on, 0], cells[on, 1]]
            np.testing.assert_array_equal(window, expected)
            assert 0 < expected.sum() < on.sum()
    empty = NavMap((0.0, 0.0), NavMapConfig(extent=4.0))
    empty.set_cells(np.ones(empty.spec.shape, bool), FREE)  # nothing to measure from: all free
    assert empty.traversable_at(np.zeros((1, 2)))[0] and empty.traversable().all()
