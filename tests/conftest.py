"""Shared fixtures: small scenes, worlds and sensors, built once per session."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sim.scenes import SceneConfig, generate_from_seed, preset  # noqa: E402


@pytest.fixture(scope="session")
def lab_scene():
    return generate_from_seed(preset("lab"), 0)


@pytest.fixture(scope="session")
def apartment_scene():
    return generate_from_seed(SceneConfig(num_rooms=3), 2)


@pytest.fixture(scope="session")
def lab_world(lab_scene):
    from sim.world import World

    return World(lab_scene)


@pytest.fixture(scope="session")
def lab_sensor(lab_world):
    from sim.sensors import Sensor

    sensor = Sensor(lab_world)
    yield sensor
    sensor.close()


@pytest.fixture(scope="session")
def lab_poses(lab_scene):
    """A few camera poses at free positions of the lab, looking in different directions."""
    from sim.world import BasePose, RobotConfig, camera_pose

    rng = np.random.default_rng(7)
    poses = []
    for k in range(4):
        x, y = lab_scene.sample_free_position(rng)
        poses.append(camera_pose(BasePose(x, y, k * np.pi / 2 + 0.3), RobotConfig()))
    return poses
