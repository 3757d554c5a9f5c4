"""Sensor throughput: the bare depth render against a full Observation, in one run."""

from __future__ import annotations

import platform
import time

import numpy as np

from sim.scenes import SceneConfig, generate_from_seed, preset
from sim.sensors import Sensor, SensorConfig
from sim.world import BasePose, World


def bench_sensors(
    seed: int = 0, preset_name: str | None = "lab", backend: str = "mujoco", frames: int = 40, rounds: int = 5
) -> dict:
    """Frames per second of the bare shaded render pass (``render``: depth and colour, what an
    observation needs; ``raw_fps``), of ``Sensor.observe`` (``observe_fps``, with ``ratio`` =
    observe / raw: the sensor's own overhead) and of the depth-only pass (``render_depth``,
    flat-coloured on MuJoCo: ``depth_pass_fps``) in the same scene.

    The three are measured in alternating rounds from poses along a turn in
    place, so that machine load affects them alike; the median round is reported.
    """
    if frames < 1 or rounds < 1:
        raise ValueError("frames and rounds must be >= 1")
    config = preset(preset_name) if preset_name else SceneConfig()
    scene = generate_from_seed(config, seed)
    world = World(scene)
    x, y = scene.sample_free_position(np.random.default_rng(seed))
    world.reset(BasePose(x, y, 0.0))
    with Sensor(world, SensorConfig(backend=backend)) as sensor:
        renderer = sensor.privileged_renderer  # the bare renderer is the reference
        poses = []
        for k in range(frames):
            world.reset(BasePose(x, y, 2 * np.pi * k / frames))
            poses.append(world.camera_pose())
        renderer.render(poses[0])
        renderer.render_depth(poses[0])
        sensor.observe(poses[0])  # warm-up: first frames upload textures
        rates: dict[str, list[float]] = {"raw": [], "observe": [], "depth": []}
        calls = {"raw": renderer.render, "observe": sensor.observe, "depth": renderer.render_depth}
        for _ in range(rounds):
            for name, call in calls.items():
                t = time.perf_counter()
                for p in poses:
                    call(p)
                rates[name].append(frames / (time.perf_counter() - t))
    raw_fps, observe_fps = float(np.median(rates["raw"])), float(np.median(rates["observe"]))
    return {
        "benchmark": "sensors",
        "backend": backend,
        "scene": {"seed": seed, "preset": preset_name},
        "resolution": [480, 640],
        "frames": frames,
        "rounds": rounds,
        "raw_fps": round(raw_fps, 2),
        "observe_fps": round(observe_fps, 2),
        "depth_pass_fps": round(float(np.median(rates["depth"])), 2),
        "ratio": round(observe_fps / raw_fps, 3),
        "machine": platform.machine(),
    }


def render_fps(world: World, camera, frames: int) -> dict[str, float]:
    """Frames per second of the bare renders (no Observation) of ``world`` from its base's
    current pose, with a sensor of ``camera`` (a ``CameraConfig``), in alternating rounds:
    ``render_fps``, the shaded pass that gives depth and colour (what an observation needs:
    an env's ceiling), and ``depth_render_fps``, depth alone (the flat pass of ``render_depth``)."""
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    with Sensor(world, SensorConfig(camera=camera)) as sensor:
        renderer = sensor.privileged_renderer
        pose = world.camera_pose()
        renderer.render(pose)  # warm-up: the first frame uploads textures
        renderer.render_depth(pose)
        spent = {"render_fps": 0.0, "depth_render_fps": 0.0}
        for _ in range(frames):
            t = time.perf_counter()
            renderer.render(pose)
            spent["render_fps"] += time.perf_counter() - t
            t = time.perf_counter()
            renderer.render_depth(pose)
            spent["depth_render_fps"] += time.perf_counter() - t
        return {k: frames / v for k, v in spent.items()}
