"""Rendering frame datasets from procedural scenes (``privnav data gen``).

Viewpoints are collision-free poses of the robot's camera: a navigable
position, and a heading that mostly looks at some object from 0.8 to 5 m away
(otherwise a random heading), as a robot exploring the scene would see it.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image

from perception.datasets import SR_SHAPE, ShardWriter, depth_to_mm
from sim.scenes import scene_for_seed
from sim.scenes.config import DEFAULT_STYLE, UNNAMED_STYLE
from sim.sensors import DepthNoiseConfig, Sensor, SensorConfig
from sim.world import BasePose, World, camera_pose


def scene_fingerprint(scene) -> str:
    """A short digest of the scene's full JSON: shards remember what they were rendered from."""
    import hashlib

    return hashlib.sha256(scene.to_json().encode()).hexdigest()[:16]


def viewpoints(scene, n: int, rng: np.random.Generator) -> list[BasePose]:
    """``n`` collision-free base poses, most of them facing an object."""
    spec, free = scene.navigable(clearance=0.05)
    xy = spec.cell_centres()[free]
    targets = np.array([o.position[:2] for o in scene.objects if o.mount != "structure"])
    poses = []
    while len(poses) < n:
        x, y = xy[int(rng.integers(len(xy)))]
        yaw = rng.uniform(-math.pi, math.pi)
        if len(targets) and rng.random() < 0.8:
            d = np.linalg.norm(targets - (x, y), axis=1)
            near = np.flatnonzero((d > 0.8) & (d < 5.0))
            if len(near):
                tx, ty = targets[near[int(rng.integers(len(near)))]]
                yaw = math.atan2(ty - y, tx - x) + rng.normal(0.0, 0.35)
        poses.append(BasePose(float(x), float(y), float(yaw)))
    return poses


def render_scene(scene, frames: int, privileged: bool, depth_noise: bool) -> dict[str, np.ndarray]:
    """All frames of one scene, as the arrays of a dataset shard."""
    world = World(scene)
    rng = np.random.default_rng([scene.seed, 1])  # viewpoints and noise: a stream of their own per scene
    config = SensorConfig(noise=DepthNoiseConfig() if depth_noise else None)
    out: dict[str, list] = {k: [] for k in ("depth_mm", "rgb_ulr", "label", "pose", "K")}
    if privileged:
        out["privileged_rgb"] = []
    with Sensor(world, config, rng=rng) as sensor:
        for base in viewpoints(scene, frames, rng):
            pose = camera_pose(base, world.robot)
            obs = sensor.observe(pose)
            gt = sensor.privileged_ground_truth(pose)
            out["depth_mm"].append(depth_to_mm(obs.depth))
            out["rgb_ulr"].append(obs.rgb)
            out["label"].append(gt.semantic)
            out["pose"].append(obs.pose)
            out["K"].append(obs.K)
            if privileged:
                # area-integrated like the sensor's own 16x12 image, at the SR resolution
                hr = Image.fromarray(gt.rgb_hr).reduce(
                    (gt.rgb_hr.shape[1] // SR_SHAPE[1], gt.rgb_hr.shape[0] // SR_SHAPE[0])
                )
                out["privileged_rgb"].append(np.asarray(hr))
    return {k: np.stack(v) for k, v in out.items()}


def generate_dataset(
    out_dir,
    seeds: list[int],
    frames_per_scene: int,
    split: str,
    privileged: bool = True,
    depth_noise: bool = False,
    progress: bool = True,
    style: str = DEFAULT_STYLE,
) -> dict:
    """Render (or resume) a dataset of scenes in ``style``; returns a summary of what is on
    disk."""
    if frames_per_scene < 1:
        raise ValueError(f"--frames-per-scene must be >= 1, got {frames_per_scene}")
    settings = {"scene_rooms": "1 + seed % 4", "depth_noise": depth_noise, "sr_shape": list(SR_SHAPE)}
    if style != UNNAMED_STYLE:  # classic datasets keep the settings they were rendered with
        settings["style"] = style
    writer = ShardWriter(out_dir, split, seeds, frames_per_scene, privileged, settings)
    # a shard of a scene that generates differently now (the generator changed) is stale
    scenes = {s: scene_for_seed(s, style) for s in seeds}
    fingerprints = {s: scene_fingerprint(scene) for s, scene in scenes.items()}
    todo = writer.pending(seeds, fingerprints)
    from tqdm import tqdm

    for seed in tqdm(todo, desc=f"data gen {split}", unit="scene", disable=not progress):
        frames = render_scene(scenes[seed], frames_per_scene, privileged, depth_noise)
        writer.write_scene(seed, frames, fingerprints[seed])
    m = writer.manifest
    return {
        "split": split,
        "out": str(out_dir),
        "scenes": len(m.shards),
        "frames": m.frames,
        "rendered_now": len(todo),
        "privileged": privileged,
        "style": style,
    }
