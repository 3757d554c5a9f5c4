"""Mapping a scene: a fixed survey trajectory, per-frame 2D predictions, the lifted map.

The survey is what the 3D evaluation (``privnav eval3d``) and the 3D training
data share: from a few navigable stand points per room the robot turns in
place through ``headings`` directions, so every scene is mapped the same way
for every model. Ground-truth labels are rendered alongside (privileged) only
for training targets, the oracle and the ground-truth vertex set; the models
see depth and the 16x12 RGB.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from shapely.geometry import box as shapely_box

from perception.semantic_map import SemanticMap
from sim.classes import IGNORE, NUM_CLASSES
from sim.scenes.scene import Scene
from sim.sensors import Sensor
from sim.world import BasePose, World, camera_pose

#: rooms up to this floor area (m^2) get one stand point, up to three times it two, larger four
AREA_PER_STAND = 10.0


@dataclass
class SurveyFrame:
    """One survey view: the public observation, and the privileged label and instance images."""

    depth: np.ndarray  # (480, 640) m
    rgb_ulr: np.ndarray  # (12, 16, 3) uint8
    pose: np.ndarray  # 4x4 camera-to-world
    K: np.ndarray
    label: np.ndarray | None  # (480, 640) uint8, privileged
    instance: np.ndarray | None  # (480, 640) int32, privileged


def survey_poses(scene: Scene, headings: int = 12) -> list[BasePose]:
    """Stand points (the navigable cells nearest to the centres of one, two or four parts of
    each room, by its area) times ``headings`` evenly spaced yaws."""
    spec, free = scene.navigable(clearance=0.05)
    centres = spec.cell_centres()
    poses = []
    for room in scene.rooms:
        x0, y0, x1, y1 = room.interior(scene.config.wall_thickness)
        inside = free & spec.rasterize([shapely_box(x0, y0, x1, y1)])
        if not inside.any():
            continue
        xy = centres[inside]
        area = (x1 - x0) * (y1 - y0)
        wide = (x1 - x0) >= (y1 - y0)
        if area < AREA_PER_STAND:
            gx, gy = 1, 1
        elif area < 3 * AREA_PER_STAND:  # two stands along the long side
            gx, gy = (2, 1) if wide else (1, 2)
        else:
            gx, gy = 2, 2
        aims = [
            (x0 + (i + 0.5) / gx * (x1 - x0), y0 + (j + 0.5) / gy * (y1 - y0))
            for i in range(gx)
            for j in range(gy)
        ]
        stands = {tuple(xy[np.argmin(np.linalg.norm(xy - aim, axis=1))]) for aim in aims}
        for x, y in sorted(stands):
            for h in range(headings):
                poses.append(BasePose(float(x), float(y), -math.pi + 2 * math.pi * h / headings))
    if not poses:
        raise ValueError("survey: no room has a navigable cell")
    return poses


def render_survey(scene: Scene, labels: bool = True, headings: int = 12) -> list[SurveyFrame]:
    """Render the survey of ``scene`` (noise-free depth, as the training data)."""
    world = World(scene)
    frames = []
    with Sensor(world) as sensor:
        for base in survey_poses(scene, headings):
            pose = camera_pose(base, world.robot)
            obs = sensor.observe(pose)
            gt = sensor.privileged_ground_truth(pose) if labels else None
            frames.append(
                SurveyFrame(
                    obs.depth,
                    obs.rgb,
                    obs.pose,
                    obs.K,
                    None if gt is None else gt.semantic,
                    None if gt is None else gt.instance,
                )
            )
    return frames


#: frame -> (probs (C, H, W), features (F, H, W) or None)
Predictor = Callable[[SurveyFrame], tuple[np.ndarray, np.ndarray | None]]


def model_predictor(model, stride: int = 1) -> Predictor:
    """A 2D segmentation model (or its ``perception.models.backend`` form) as a predictor: it
    sees depth and the 16x12 RGB only, and predicts at every ``stride``-th pixel (1: all;
    ``SemanticMap.stride``: what ``integrate`` reads, which ``fuse_view`` does not suffice for)."""
    return lambda f: model.predict(f.depth, f.rgb_ulr, stride=stride)


def oracle_predictor(frame: SurveyFrame, stride: int = 1) -> tuple[np.ndarray, None]:
    """Ground-truth labels as one-hot probabilities (no features), at every ``stride``-th pixel."""
    from perception.models.oracle import oracle_predict

    if frame.label is None:
        raise ValueError("the oracle needs survey frames rendered with labels")
    return oracle_predict(frame.label[::stride, ::stride])[0], None


def build_map(
    frames: list[SurveyFrame],
    predictor: Predictor,
    voxel_size: float = 0.05,
    feature_dim: int = 16,
    fuse: bool = True,
) -> SemanticMap:
    """Lift every frame into a new map, then, with ``fuse``, fuse every frame's probabilities
    into it (the baselines' fusion needs the voxels first, to test them for occlusion; a caller
    whose mappings never read it, ``perception.evaluate3d.reads_fusion``, skips that pass)."""
    m = SemanticMap(voxel_size=voxel_size, feature_dim=feature_dim)
    predictions = []
    for f in frames:
        probs, feats = predictor(f)
        m.integrate(f.depth, f.K, f.pose, probs, feats, f.rgb_ulr)
        if fuse:  # the fusion pass needs every frame's probabilities after the last lift
            predictions.append(probs)
    if fuse:
        for f, probs in zip(frames, predictions, strict=True):
            m.fuse_view(f.depth, f.K, f.pose, probs)
    return m


def voxel_targets(m: SemanticMap, frames: list[SurveyFrame]) -> np.ndarray:
    """(N,) majority ground-truth label of the pixels lifted into each voxel (255 where
    none is labelled): the 3D refinement's training target."""
    votes = np.zeros((len(m), NUM_CLASSES), np.int64)
    for f in frames:
        if f.label is None:
            raise ValueError("voxel targets need survey frames rendered with labels")
        rows, v, u = m.pixel_rows(f.depth, f.K, f.pose)
        lab = f.label[v, u].astype(np.int64)
        keep = (rows >= 0) & (lab != IGNORE)
        np.add.at(votes, (rows[keep], lab[keep]), 1)
    return np.where(votes.sum(1) > 0, votes.argmax(1), IGNORE).astype(np.uint8)


def observed_vertices(
    vertices: np.ndarray,
    normals: np.ndarray,
    instances: np.ndarray,
    frames: list[SurveyFrame],
    tolerance: float = 0.03,
) -> np.ndarray:
    """(V,) whether each vertex is seen by some frame: it faces the camera, and its pixel
    shows the vertex's own instance within ``tolerance`` (+1% of the range) of its depth.
    (The instance test keeps a wall behind a picture hanging 1 cm in front of it unseen,
    the facing test the far side of a thin wall.) The survey's ground truth is these
    vertices, as ScanNet's is the mesh its scan reconstructs."""
    seen = np.zeros(len(vertices), bool)
    for f in frames:
        if f.instance is None:
            raise ValueError("observed vertices need survey frames rendered with labels")
        inv = np.linalg.inv(f.pose)
        cam = vertices @ inv[:3, :3].T + inv[:3, 3]
        z = cam[:, 2]
        zs = np.maximum(z, 1e-6)
        h, w = f.depth.shape
        u = np.round(cam[:, 0] / zs * f.K[0, 0] + f.K[0, 2]).astype(np.int64)
        v = np.round(cam[:, 1] / zs * f.K[1, 1] + f.K[1, 2]).astype(np.int64)
        idx = np.flatnonzero((z > 0.05) & (u >= 0) & (u < w) & (v >= 0) & (v < h))
        d = f.depth[v[idx], u[idx]]
        same = f.instance[v[idx], u[idx]] == instances[idx]
        facing = ((f.pose[:3, 3] - vertices[idx]) * normals[idx]).sum(1) > 0
        seen[idx[same & facing & (d > 0) & (np.abs(d - z[idx]) <= tolerance + 0.01 * d)]] = True
    return seen


def transfer_to_vertices(
    centres: np.ndarray, labels: np.ndarray, vertices: np.ndarray, max_distance: float
) -> np.ndarray:
    """Label of the nearest labelled voxel centre per vertex; 255 (unlabelled, a false
    negative in the metric) where none lies within ``max_distance``."""
    from scipy.spatial import cKDTree

    keep = labels != IGNORE
    out = np.full(len(vertices), IGNORE, np.uint8)
    if not keep.any():
        return out
    dist, idx = cKDTree(centres[keep]).query(vertices, distance_upper_bound=max_distance)
    hit = np.isfinite(dist)
    out[hit] = labels[keep][idx[hit]]
    return out
