"""The modular agent's own rules: following a path, exploring on when no frontier is left."""

import math

import numpy as np

from envs.agents import ModularAgent, follow_step, turn_towards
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
