"""3D evaluation (``privnav eval3d``, ``privnav report3d``): maps scored on mesh vertices.

ScanNet's 3D protocol: labels are transferred from the map to the ground-truth
mesh vertices (nearest labelled voxel within 1.5 voxels); vertices the map has
no label for count as "unlabelled" predictions, i.e. false negatives of their
class. The ground-truth vertices are those the survey observes
(``perception.mapping.observed_vertices``), as a ScanNet mesh is the
reconstruction of its own scan.

Mappings (how a 2D model's frames become voxel labels):

* ``fused``: the 3D baselines' fusion of per-view probabilities;
* ``lifted``: mean lifted probability (feature lifting, no 3D network);
* ``refine3d``: lifted features refined by the 3D network (the paper's method);
* ``refine3d_nolift``: the 3D network on fused probabilities (no feature lifting).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from perception.metrics import ConfusionMatrix
from perception.models import ASSET_DIR, resolve
from sim.classes import CLASS_NAMES

MAPPINGS = ("fused", "lifted", "refine3d", "refine3d_nolift")
REFINERS = {"refine3d": "refine3d.pt", "refine3d_nolift": "refine3d_nolift.pt"}
VERTEX_SPACING = 0.05  # ground-truth mesh subdivided to this edge length (m)
TRANSFER_VOXELS = 1.5  # labels reach vertices this many voxels from a voxel centre


def default_mapping(model: str) -> str:
    """The paper's pipeline for ``ours``, mean lifting for the oracle, fusion for baselines."""
    return {"ours": "refine3d", "oracle": "lifted"}.get(model, "fused")


def vertex_labels(m, mapping: str, refiner=None) -> np.ndarray:
    """(N,) voxel labels of a map under a mapping (255 where it holds none)."""
    from perception.refine3d import refine
    from sim.classes import IGNORE

    if mapping in ("fused", "lifted"):
        return m.labels(mapping)
    if mapping not in REFINERS:
        raise ValueError(f"mapping must be one of {MAPPINGS}, got {mapping!r}")
    if refiner is None:
        raise ValueError(f"mapping {mapping!r} needs its refinement network")
    held = m.statistics()["valid"]
    return np.where(held, refine(refiner, m).argmax(1), IGNORE).astype(np.uint8)


def load_refiners(mappings) -> dict:
    from perception.train3d import load_refiner

    return {k: load_refiner(ASSET_DIR / REFINERS[k])[0] for k in set(mappings) if k in REFINERS}


def evaluate_rows(
    rows: list[tuple[str, str, str]],
    seeds: list[int],
    voxel_size: float = 0.05,
    progress: bool = True,
) -> dict[str, dict]:
    """Score rows ``(name, 2D model, mapping)`` on the surveyed scenes ``seeds``. Each
    scene is rendered once and each 2D model maps it once, whatever rows share them."""
    from tqdm import tqdm

    from envs.datagen import scene_for_seed
    from perception.mapping import (
        build_map,
        model_predictor,
        observed_vertices,
        oracle_predictor,
        render_survey,
        transfer_to_vertices,
    )
    from sim.scenes.export import labelled_mesh

    for name, model, mapping in rows:
        if mapping not in MAPPINGS:
            raise ValueError(f"row {name!r}: mapping must be one of {MAPPINGS}, got {mapping!r}")
        if mapping in REFINERS and model != "ours":
            raise ValueError(f"row {name!r}: the 3D refinement is trained on 'ours' 2D predictions only")
    if not seeds:
        raise ValueError("no scenes to evaluate")
    refiners = load_refiners(m for _, _, m in rows)
    predictors = {}
    for model in {r[1] for r in rows}:
        if model == "oracle":
            predictors[model] = oracle_predictor
            continue
        net, _, feed_hr = resolve(model)
        if feed_hr:
            raise ValueError(f"{model} reads HR RGB, which the survey does not render: not private")
        predictors[model] = model_predictor(net)
    cms = {name: ConfusionMatrix() for name, _, _ in rows}
    seconds = {name: 0.0 for name, _, _ in rows}
    for seed in tqdm(seeds, desc="eval3d", unit="scene", disable=not progress):
        scene = scene_for_seed(seed)
        frames = render_survey(scene)
        mesh = labelled_mesh(scene, max_edge=VERTEX_SPACING)
        vertices = np.asarray(mesh.vertices)
        gt = np.asarray(mesh.vertex_attributes["label"]).astype(np.uint8)
        seen = observed_vertices(
            vertices, np.asarray(mesh.vertex_normals), np.asarray(mesh.vertex_attributes["instance"]), frames
        )
        maps, map_s = {}, {}
        for model in {r[1] for r in rows}:
            t = time.perf_counter()
            maps[model] = build_map(frames, predictors[model], voxel_size)
            map_s[model] = time.perf_counter() - t
        for name, model, mapping in rows:
            t = time.perf_counter()
            m = maps[model]
            labels = vertex_labels(m, mapping, refiners.get(mapping))
            pred = transfer_to_vertices(m.centres(), labels, vertices[seen], TRANSFER_VOXELS * voxel_size)
            cms[name].update(pred, gt[seen])
            seconds[name] += map_s[model] + time.perf_counter() - t
    out = {}
    for name, model, mapping in rows:
        s = cms[name].summary()
        out[name] = {
            "model": model,
            "mapping": mapping,
            "miou": s["miou"],
            "macc": s["macc"],
            "per_class_iou": s["per_class_iou"],
            "scenes": list(seeds),
            "seconds_per_scene": round(seconds[name] / len(seeds), 2),
        }
    return out


def evaluate3d(model: str, seeds: list[int], mapping: str | None = None, progress: bool = True) -> dict:
    """One model's 3D result (``privnav eval3d``)."""
    mapping = mapping or default_mapping(model)
    return evaluate_rows([(model, model, mapping)], seeds, progress=progress)[model]


#: Table II of the testbed: the paper's method against the fused 2D baselines, and its ablation
TABLE_ROWS = [
    ("ours", "ours", "refine3d"),
    ("ulr_only (fused)", "ulr_only", "fused"),
    ("depth_only (fused)", "depth_only", "fused"),
    ("rgbd_fusion (fused)", "rgbd_fusion", "fused"),
    ("rgbd_fusion_hr (fused)", "rgbd_fusion_hr", "fused"),
]
ABLATION_ROWS = [
    ("ours", "ours", "refine3d"),
    ("ours w/o feature lifting", "ours", "refine3d_nolift"),
    ("ours w/o 3D refinement", "ours", "lifted"),
    ("ours w/o both (fused)", "ours", "fused"),
    ("oracle 2D (lifted)", "oracle", "lifted"),
]


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f}"


def report3d(seeds: list[int], out: Path, progress: bool = True) -> dict:
    """Table II and the ablation as markdown at ``out``; returns every row's result."""
    from sim.scenes.export import atomic_write_bytes

    rows = list(dict.fromkeys(TABLE_ROWS + ABLATION_ROWS))
    t0 = time.time()
    results = evaluate_rows(rows, seeds, progress=progress)
    span = f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else str(seeds)
    lines = [
        "# 3D semantic segmentation (the testbed's Table II)",
        "",
        f"Made by `privnav report3d --scenes {span} --out {out}` ({len(seeds)} held-out scenes, "
        f"{time.time() - t0:.0f} s on this CPU). mIoU / mAcc (%) over the ground-truth mesh vertices "
        "the survey observes; unlabelled vertices count as false negatives.",
        "",
    ]
    for title, table in (("Methods", TABLE_ROWS), ("Ablation", ABLATION_ROWS)):
        lines += [f"## {title}", "", "| method | mIoU | mAcc | s / scene |", "|---|---:|---:|---:|"]
        for name, _, _ in table:
            r = results[name]
            lines.append(f"| {name} | {_pct(r['miou'])} | {_pct(r['macc'])} | {r['seconds_per_scene']} |")
        lines.append("")
    lines += ["## Per-class IoU (%)", "", "| class | " + " | ".join(n for n, _, _ in rows) + " |"]
    lines.append("|---|" + "---:|" * len(rows))
    for c in CLASS_NAMES:
        cells = " | ".join(_pct(results[n]["per_class_iou"][c]) for n, _, _ in rows)
        lines.append(f"| {c} | {cells} |")
    atomic_write_bytes(Path(out), ("\n".join(lines) + "\n").encode())
    return results


def bench_mapping(seed: int = 2001, refiner: str = "refine3d") -> dict:
    """Median ``SemanticMap.integrate`` time per frame (full-resolution probabilities and
    features of the shipped ``ours`` model over a survey), and the time of the 3D
    refinement of the whole map (inputs, sparse structure, network)."""
    import torch

    from envs.datagen import scene_for_seed
    from perception.mapping import model_predictor, render_survey
    from perception.refine3d import refine
    from perception.semantic_map import SemanticMap
    from perception.train3d import load_refiner

    torch.set_num_threads(2)
    frames = render_survey(scene_for_seed(seed), labels=False)
    predict = model_predictor(resolve("ours")[0])
    outputs = [predict(f) for f in frames]
    m = SemanticMap()
    times = []
    for f, (probs, feats) in zip(frames, outputs, strict=True):
        t = time.perf_counter()
        m.integrate(f.depth, f.K, f.pose, probs, feats, f.rgb_ulr)
        times.append(time.perf_counter() - t)
    net = load_refiner(ASSET_DIR / REFINERS[refiner])[0]
    refine(net, m)  # warm-up
    refine_times = []
    for _ in range(3):
        t = time.perf_counter()
        refine(net, m)
        refine_times.append(time.perf_counter() - t)
    return {
        "benchmark": "mapping",
        "scene_seed": seed,
        "frames": len(frames),
        "voxels": len(m),
        "voxel_size": m.voxel_size,
        "stride": m.stride,
        "threads": torch.get_num_threads(),
        "integrate_ms_per_frame": round(1000 * float(np.median(times)), 2),
        "integrate_ms_p90": round(1000 * float(np.percentile(times, 90)), 2),
        "refine_s_per_scene": round(float(np.median(refine_times)), 3),
        "targets": {"integrate_ms_per_frame": 20, "refine_s_per_scene": 1.4},
    }
