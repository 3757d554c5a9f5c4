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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.metrics import ConfusionMatrix
from perception.models import ASSET_DIR, resolve
from perception.threads import configure_threads
from sim.classes import CLASS_NAMES
from sim.scenes.config import DEFAULT_STYLE

MAPPINGS = ("fused", "lifted", "refine3d", "refine3d_nolift")
REFINERS = {"refine3d": "refine3d.pt", "refine3d_nolift": "refine3d_nolift.pt"}
VERTEX_SPACING = 0.05  # ground-truth mesh subdivided to this edge length (m)
TRANSFER_VOXELS = 1.5  # labels reach vertices this many voxels from a voxel centre


def default_mapping(model: str) -> str:
    """The paper's pipeline for ``ours``, mean lifting for the oracle, fusion for baselines."""
    return {"ours": "refine3d", "oracle": "lifted"}.get(model, "fused")


def reads_fusion(mapping: str) -> bool:
    """Whether a mapping reads the map's fused probabilities (``SemanticMap.fuse_view``): the
    baselines' fusion and the refinement without lifting do; lifting and ``refine3d`` never
    do, so their missions skip the fusion."""
    return mapping in ("fused", "refine3d_nolift")


def voxel_predictions(m, mapping: str, refiner=None) -> tuple[np.ndarray, np.ndarray]:
    """(labels (N,), probabilities (N, C)) of a map's voxels under a mapping; labels are 255
    where the map holds nothing for the voxel."""
    from perception.refine3d import refine
    from sim.classes import IGNORE

    if mapping in ("fused", "lifted"):
        return m.labels(mapping), m.probabilities(mapping)
    if mapping not in REFINERS:
        raise ValueError(f"mapping must be one of {MAPPINGS}, got {mapping!r}")
    if refiner is None:
        raise ValueError(f"mapping {mapping!r} needs its refinement network")
    probs = refine(refiner, m)
    held = m.observed()
    return np.where(held, probs.argmax(1), IGNORE).astype(np.uint8), probs


def load_refiners(mappings, models_dir: Path | None = None) -> dict:
    """The 3D refinement networks the mappings need, from ``models_dir`` (default: shipped)."""
    from perception.train3d import load_refiner

    root = Path(models_dir or ASSET_DIR)
    return {k: load_refiner(root / REFINERS[k])[0] for k in set(mappings) if k in REFINERS}


@dataclass
class SurveyedScene:
    """A scene's survey and its ground truth: the mesh vertices the survey observes."""

    seed: int
    frames: list
    vertices: np.ndarray  # (V, 3) observed ground-truth vertices
    labels: np.ndarray  # (V,) their classes


def survey_scene(seed: int, style: str = DEFAULT_STYLE) -> SurveyedScene:
    """Render the survey of the scene of ``seed`` in ``style`` and its observed ground-truth
    vertices."""
    from perception.mapping import observed_vertices, render_survey
    from sim.scenes import scene_for_seed
    from sim.scenes.export import labelled_mesh

    scene = scene_for_seed(seed, style)
    frames = render_survey(scene)
    mesh = labelled_mesh(scene, max_edge=VERTEX_SPACING)
    vertices = np.asarray(mesh.vertices)
    seen = observed_vertices(
        vertices, np.asarray(mesh.vertex_normals), np.asarray(mesh.vertex_attributes["instance"]), frames
    )
    labels = np.asarray(mesh.vertex_attributes["label"]).astype(np.uint8)
    return SurveyedScene(seed, frames, vertices[seen], labels[seen])


def predictor_for(model: str, backend: str = "torch", stride: int = 1, models_dir: Path | None = None):
    """The survey predictor of a 2D model name (or ``oracle``) on an inference backend
    (``perception.models.backend``), predicting at every ``stride``-th pixel; names read their
    checkpoints from ``models_dir`` (default: the shipped ones); HR-RGB models are refused."""
    from perception.mapping import model_predictor, oracle_predictor
    from perception.models.backend import with_backend

    if model == "oracle":
        return lambda frame: oracle_predictor(frame, stride)
    net, _, feed_hr = resolve(model, models_dir)
    if feed_hr:
        raise ValueError(f"{model} reads HR RGB, which the survey does not render: not private")
    return model_predictor(with_backend(net, backend), stride)


def predict_vertices(m, mapping: str, vertices: np.ndarray, refiner=None) -> np.ndarray:
    """(V,) labels a map gives the vertices under a mapping (255: unlabelled)."""
    from perception.mapping import transfer_to_vertices

    labels = voxel_predictions(m, mapping, refiner)[0]
    return transfer_to_vertices(m.centres(), labels, vertices, TRANSFER_VOXELS * m.voxel_size)


def evaluate_rows(
    rows: list[tuple[str, str, str]],
    seeds: list[int],
    voxel_size: float = 0.05,
    progress: bool = True,
    style: str = DEFAULT_STYLE,
    models_dir: Path | None = None,
) -> dict[str, dict]:
    """Score rows ``(name, 2D model, mapping)`` on the surveyed scenes ``seeds`` in ``style``,
    with the checkpoints of ``models_dir`` (default: the shipped ones). Each scene is rendered
    once and each 2D model maps it once, whatever rows share them."""
    from tqdm import tqdm

    from perception.mapping import build_map

    for name, model, mapping in rows:
        if mapping not in MAPPINGS:
            raise ValueError(f"row {name!r}: mapping must be one of {MAPPINGS}, got {mapping!r}")
        if mapping in REFINERS and model != "ours":
            raise ValueError(f"row {name!r}: the 3D refinement is trained on 'ours' 2D predictions only")
    if not seeds:
        raise ValueError("no scenes to evaluate")
    if models_dir is not None:
        from perception.models import PROTOCOLS, require_files

        needed = {f"{PROTOCOLS[m][0]}.pt" for _, m, _ in rows if m in PROTOCOLS}
        require_files(models_dir, needed | {REFINERS[k] for _, _, k in rows if k in REFINERS})
    # every checkpoint is loaded before the first scene is rendered: a broken one fails at once
    refiners = load_refiners((m for _, _, m in rows), models_dir)
    predictors = {model: predictor_for(model, models_dir=models_dir) for model in {r[1] for r in rows}}
    cms = {name: ConfusionMatrix() for name, _, _ in rows}
    seconds = {name: 0.0 for name, _, _ in rows}
    for seed in tqdm(seeds, desc="eval3d", unit="scene", disable=not progress):
        truth = survey_scene(seed, style)
        maps, map_s = {}, {}
        for model in predictors:
            t = time.perf_counter()
            maps[model] = build_map(truth.frames, predictors[model], voxel_size)
            map_s[model] = time.perf_counter() - t
        for name, model, mapping in rows:
            t = time.perf_counter()
            pred = predict_vertices(maps[model], mapping, truth.vertices, refiners.get(mapping))
            cms[name].update(pred, truth.labels)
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


def stage_confusion(cls: str, seeds: list[int], model: str = "ours", progress: bool = True) -> dict:
    """Where one class's ground truth goes at each stage of a 2D model's pipeline, on the
    surveyed scenes ``seeds`` (the issue of a sofa mapped as window and curtain: which stage
    makes it so). Stages: ``2d``, the share of the class's labelled pixels (every survey
    frame) that the 2D model's argmax gives each class; ``lifted``, the share of its observed
    mesh vertices that the lifted map gives each class (``unlabelled``: none within reach);
    ``refined``, the same after the 3D refinement (the shipped ``ours`` only, by name: the refinement
    is trained on its maps; another checkpoint file gets the first two stages).
    Shares under 0.5% are left out; each stage gives its ``total``."""
    from tqdm import tqdm

    from perception.mapping import build_map
    from sim.classes import class_index

    k = class_index(cls)
    if not seeds:
        raise ValueError("no scenes to evaluate")
    mappings = ["lifted", "refine3d"] if model == "ours" else ["lifted"]
    refiners = load_refiners(mappings)
    predictor = predictor_for(model)
    counts = {"2d": np.zeros(len(CLASS_NAMES), np.int64)}
    counts |= {m: np.zeros(len(CLASS_NAMES) + 1, np.int64) for m in mappings}  # last: unlabelled

    def counting(frame):
        probs, feats = predictor(frame)
        at = frame.label == k
        counts["2d"] += np.bincount(probs.argmax(0)[at], minlength=len(CLASS_NAMES))
        return probs, feats

    for seed in tqdm(seeds, desc="stage confusion", unit="scene", disable=not progress):
        truth = survey_scene(seed)
        m = build_map(truth.frames, counting, fuse=False)  # lifted and refine3d never read fusion
        at = truth.labels == k
        for mapping in mappings:
            pred = predict_vertices(m, mapping, truth.vertices[at], refiners.get(mapping))
            counts[mapping] += np.bincount(np.minimum(pred, len(CLASS_NAMES)), minlength=len(CLASS_NAMES) + 1)
    names = [*CLASS_NAMES, "unlabelled"]
    stages = {}
    for stage, c in counts.items():
        total = int(c.sum())
        shares = {
            names[i]: round(float(c[i]) / total, 4) for i in np.argsort(-c) if total and c[i] / total >= 0.005
        }
        stages["refined" if stage == "refine3d" else stage] = {"total": total, "shares": shares}
    return {"class": cls, "model": model, "scenes": list(seeds), "stages": stages}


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


def report3d(
    seeds: list[int],
    out: Path,
    progress: bool = True,
    style: str = DEFAULT_STYLE,
    models_dir: Path | None = None,
) -> dict:
    """Table II and the ablation as markdown at ``out``, on scenes in ``style`` with the
    checkpoints of ``models_dir`` (default: the shipped ones); returns every row's result."""
    from sim.scenes.export import atomic_write_bytes

    rows = list(dict.fromkeys(TABLE_ROWS + ABLATION_ROWS))
    t0 = time.time()
    results = evaluate_rows(rows, seeds, progress=progress, style=style, models_dir=models_dir)
    span = f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else str(seeds)
    flags = ("" if style == DEFAULT_STYLE else f" --style {style}") + (
        f" --models {models_dir}" if models_dir else ""
    )
    lines = [
        "# 3D semantic segmentation (the testbed's Table II)",
        "",
        f"Made by `privnav report3d --scenes {span}{flags} --out {out}` ({len(seeds)} held-out scenes, "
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


def bench_mapping(seed: int = 2001, refiner: str = "refine3d", rounds: int = 3) -> dict:
    """Median ``SemanticMap.integrate`` time per frame (full-resolution probabilities and
    features of the shipped ``ours`` model over a survey), and the time of the 3D
    refinement of the whole map (inputs, sparse structure, network)."""
    import torch

    from perception.mapping import model_predictor, render_survey
    from perception.refine3d import refine
    from perception.semantic_map import SemanticMap
    from perception.train3d import load_refiner
    from sim.scenes import scene_for_seed

    configure_threads()
    frames = render_survey(scene_for_seed(seed), labels=False)
    predict = model_predictor(resolve("ours")[0])
    outputs = [predict(f) for f in frames]
    times = []
    for _ in range(rounds):  # a fresh map each round: the median over every frame of every round
        m = SemanticMap()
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
        "rounds": rounds,
        "voxels": len(m),
        "voxel_size": m.voxel_size,
        "stride": m.stride,
        "threads": torch.get_num_threads(),
        "integrate_ms_per_frame": round(1000 * float(np.median(times)), 2),
        "integrate_ms_p90": round(1000 * float(np.percentile(times, 90)), 2),
        "refine_s_per_scene": round(float(np.median(refine_times)), 3),
        "targets": {"integrate_ms_per_frame": 20, "refine_s_per_scene": 1.4},
    }


def vertex_topdown(
    vertices: np.ndarray, labels: np.ndarray, bounds: tuple[float, float, float, float], resolution: float
) -> np.ndarray:
    """RGB top-down image of labelled vertices: per cell the colour of the highest vertex
    (ScanNet colours; unlabelled black, empty cells white); +y up as in an image. Each vertex
    covers the cells up to its neighbour (``VERTEX_SPACING``), so surfaces read as surfaces
    rather than as a sparse pattern of dots."""
    from sim.classes import colorize

    x0, y0, x1, y1 = bounds
    w, h = int(np.ceil((x1 - x0) / resolution)), int(np.ceil((y1 - y0) / resolution))
    img = np.full((h, w, 3), 255, np.uint8)
    col = np.clip(((vertices[:, 0] - x0) / resolution).astype(int), 0, w - 1)
    row = np.clip(h - 1 - ((vertices[:, 1] - y0) / resolution).astype(int), 0, h - 1)
    order = np.argsort(vertices[:, 2])  # higher vertices drawn last
    colours = colorize(labels)
    colours[labels == 255] = 0
    reach = max(1, round(VERTEX_SPACING / resolution))
    for dr in range(reach):
        for dc in range(reach):
            img[np.minimum(row[order] + dr, h - 1), np.minimum(col[order] + dc, w - 1)] = colours[order]
    return img


def map_scene(seed: int, model: str, mapping: str | None, out: Path) -> dict:
    """Map one surveyed scene and write what a user looks at: ``map.ply`` (voxel points,
    ScanNet colours, ``label``), ``mesh.ply`` (open3d TSDF of the same depth frames),
    ``vertices.png`` (ground truth | prediction on the observed vertices, top-down) and
    ``result.json`` (the scene's 3D metrics)."""
    import json

    from perception.mapping import build_map
    from perception.reconstruction import TSDFReconstruction, write_semantic_ply
    from sim.classes import IGNORE
    from sim.scenes.export import atomic_write_bytes
    from sim.viz import class_legend, contact_sheet, metric_axes, stack, write_png

    mapping = mapping or default_mapping(model)
    if mapping in REFINERS and model != "ours":
        raise ValueError("the 3D refinement is trained on 'ours' 2D predictions only")
    out = Path(out)
    truth = survey_scene(seed)
    m = build_map(truth.frames, predictor_for(model))
    refiner = load_refiners([mapping]).get(mapping)
    pred = predict_vertices(m, mapping, truth.vertices, refiner)
    cm = ConfusionMatrix()
    cm.update(pred, truth.labels)
    write_semantic_ply(m.points(), voxel_predictions(m, mapping, refiner)[0], out / "map.ply")
    tsdf = TSDFReconstruction()
    for f in truth.frames:
        tsdf.integrate(f.depth, f.K, f.pose, f.rgb_ulr)
    tsdf.write_ply(out / "mesh.ply")
    lo, hi = truth.vertices.min(0) - 0.1, truth.vertices.max(0) + 0.1
    bounds = (lo[0], lo[1], hi[0], hi[1])
    tiles = [
        metric_axes(vertex_topdown(truth.vertices, lab, bounds, 0.02), (lo[0], lo[1]), 0.02)
        for lab in (truth.labels, pred)
    ]
    summary = cm.summary()
    sheet = contact_sheet(tiles, cols=2, labels=["ground truth (observed vertices)", f"{model} / {mapping}"])
    present = sorted({int(c) for c in np.unique(np.concatenate([truth.labels, pred])) if c != IGNORE})
    legend = class_legend(present, sheet.shape[1], unlabelled="unlabelled, or not mapped")
    write_png(out / "vertices.png", stack([sheet, legend]))
    result = {
        "seed": seed,
        "model": model,
        "mapping": mapping,
        "miou": summary["miou"],
        "macc": summary["macc"],
        "per_class_iou": summary["per_class_iou"],
        "voxels": len(m),
        "frames": len(truth.frames),
        "out": str(out),
    }
    atomic_write_bytes(out / "result.json", json.dumps(result, indent=1).encode())
    return result
