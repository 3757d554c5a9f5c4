"""The MuJoCo world and its mobile base: driving, collisions, reset, state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.world import BasePose, RobotConfig, World


def _face_nearest_wall(scene):
    """A free start pose and the heading straight at the nearest wall of the (single) room."""
    room = scene.rooms[0]
    x0, y0, x1, y1 = room.interior(scene.config.wall_thickness)
    spec, free = scene.navigable()
    xy = spec.cell_centres()[free]
    # a free cell far from furniture, facing the closest wall face
    best = None
    for x, y in xy[:: max(1, len(xy) // 400)]:
        for d, yaw in ((x - x0, math.pi), (x1 - x, 0.0), (y - y0, -math.pi / 2), (y1 - y, math.pi / 2)):
            line = [(x + t * math.cos(yaw), y + t * math.sin(yaw)) for t in np.arange(0, d, 0.05)]
            if all(free[tuple(spec.to_cell(np.array(p)))] for p in line[:-4]) and (
                best is None or d < best[0]
            ):
                if d > 0.5:
                    best = (d, BasePose(float(x), float(y), yaw))
    return best


def test_driving_into_a_wall_stops_and_counts(lab_scene):
    world = World(lab_scene)
    d, pose = _face_nearest_wall(lab_scene)
    world.reset(pose)
    collided_steps = 0
    for _ in range(int(d / 0.05) + 30):  # far more than needed to reach the wall at 0.5 m/s
        collided_steps += world.step(0.5, 0.0)
    moved = math.hypot(world.pose.x - pose.x, world.pose.y - pose.y)
    assert world.collisions == collided_steps > 0
    # it stopped at the wall: moved about the free distance minus its radius, not through the wall
    assert moved == pytest.approx(d - world.robot.radius, abs=0.05)
    assert world.in_collision()


def test_free_driving_does_not_collide(lab_scene):
    world = World(lab_scene)
    d, pose = _face_nearest_wall(lab_scene)
    world.reset(pose)
    for _ in range(5):
        world.step(0.2, 0.0)
    assert world.collisions == 0
    assert math.hypot(world.pose.x - pose.x, world.pose.y - pose.y) == pytest.approx(0.2 * 0.5, abs=0.03)


def test_turning_in_place(lab_world, lab_scene):
    x, y = lab_scene.sample_free_position(np.random.default_rng(3))
    lab_world.reset(BasePose(x, y, 0.0))
    for _ in range(10):
        lab_world.step(0.0, 1.0)
    p = lab_world.pose
    assert p.yaw == pytest.approx(1.0, abs=0.05)
    assert math.hypot(p.x - x, p.y - y) < 1e-3


def test_commands_are_clipped(lab_world, lab_scene):
    x, y = lab_scene.sample_free_position(np.random.default_rng(3))
    lab_world.reset(BasePose(x, y, 0.0))
    lab_world.step(0.0, 100.0)
    assert abs(lab_world.data.ctrl[2]) == lab_world.robot.max_angular


@pytest.mark.parametrize("cmd", [(math.nan, 0.0), (0.0, math.inf)])
def test_non_finite_command_raises(lab_world, cmd):
    with pytest.raises(ValueError, match="finite"):
        lab_world.step(*cmd)


def test_reset_into_an_obstacle_raises(lab_world, lab_scene):
    sofa = lab_scene.objects_of("sofa")[0]
    with pytest.raises(ValueError, match="collision"):
        lab_world.reset(BasePose(sofa.position[0], sofa.position[1], 0.0))


def test_state_save_and_restore(lab_world, lab_scene):
    x, y = lab_scene.sample_free_position(np.random.default_rng(4))
    lab_world.reset(BasePose(x, y, 0.5))
    lab_world.step(0.3, 0.2)
    state = lab_world.get_state()
    for _ in range(5):
        lab_world.step(0.4, -0.5)
    first = lab_world.pose
    lab_world.set_state(state)
    for _ in range(5):
        lab_world.step(0.4, -0.5)
    assert lab_world.pose == first


def test_camera_pose_is_opencv(lab_world, lab_scene):
    x, y = lab_scene.sample_free_position(np.random.default_rng(5))
    lab_world.reset(BasePose(x, y, math.pi / 2))
    pose = lab_world.camera_pose()
    np.testing.assert_allclose(pose[:3, 2], [0, 1, 0], atol=1e-9)  # looks along the heading
    np.testing.assert_allclose(pose[:3, 1], [0, 0, -1], atol=1e-9)  # image y points down
    assert pose[2, 3] == pytest.approx(lab_world.robot.camera_height)
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-12)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("radius", 0.0),
        ("camera_height", 5.0),
        ("max_linear", 0.0),
        ("physics_dt", 0.3),
        ("control_dt", 0.0123),
        ("mass", -1.0),
    ],
)
def test_invalid_robot_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        RobotConfig(**{field: value})
