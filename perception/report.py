"""The testbed's version of the paper's Table I, written from ``eval2d`` runs."""

from __future__ import annotations

from pathlib import Path

from perception.evaluate import evaluate
from sim.classes import CLASS_NAMES
from sim.scenes.export import atomic_write_bytes

#: (protocol, input, trained on, privacy-preserving) in the paper's order
ROWS = [
    ("rgbd_hr", "HR RGB-D (120x160 RGB)", "HR RGB-D", False),
    ("rgbd_fusion_hr", "depth + 16x12 RGB", "HR RGB-D", True),
    ("ulr_only", "16x12 RGB", "16x12 RGB", True),
    ("depth_only", "depth", "depth", True),
    ("rgbd_fusion", "depth + 16x12 RGB", "depth + 16x12 RGB", True),
    ("ours", "depth + 16x12 RGB", "depth + 16x12 RGB", True),
]


def record_fixture(data: Path, seeds: list[int], frames_per_scene: int) -> dict:
    """Evaluate every protocol on the small fixed set and state the results in
    ``assets/models/manifest.json`` (the shipped-checkpoint tests check against them)."""
    import json

    from perception.models import ASSET_DIR, PROTOCOLS

    miou = {name: round(evaluate(name, data)["miou"], 4) for name in PROTOCOLS}
    path = ASSET_DIR / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["fixture"] = {
        "seeds": seeds,
        "frames_per_scene": frames_per_scene,
        "miou": miou,
        "made_by": f"privnav data gen --seeds {seeds[0]}-{seeds[-1]} --frames-per-scene {frames_per_scene} "
        "--split fixture --out DIR; privnav fixture2d --data DIR",
    }
    atomic_write_bytes(path, json.dumps(manifest, indent=1, sort_keys=True).encode())
    return manifest["fixture"]


def report2d(data: Path, out: Path, figures: Path | None = None) -> dict:
    """Evaluate every protocol on ``data``; write a markdown table (and figures) to ``out``."""
    results = {}
    for name, *_ in ROWS:
        results[name] = evaluate(name, data, figures / name if figures else None)
    frames, seeds = results["ours"]["frames"], results["ours"]["scene_seeds"]
    lines = [
        "# 2D semantic segmentation: the testbed's Table I",
        "",
        f"Held-out test split: {len(seeds)} scenes (seeds {seeds[0]}-{seeds[-1]}), {frames} frames, 480x640, "
        "ScanNet 20-class protocol (ignore label skipped; classes absent from ground truth and prediction "
        "left out of the mean). Made by:",
        "",
        "```",
        f"privnav data gen --seeds {seeds[0]}-{seeds[-1]} --frames-per-scene {frames // len(seeds)} "
        f"--split test --out {data}",
        f"privnav report2d --data {data} --out {out}" + (f" --figures {figures}" if figures else ""),
        "```",
        "",
        "| model | input at test time | trained on | privacy-preserving | mIoU | mAcc |",
        "| --- | --- | --- | --- | ---: | ---: |",
    ]
    for name, inp, trained, private in ROWS:
        r = results[name]
        flag = "yes" if private else "**no** (reference)"
        lines.append(
            f"| `{name}` | {inp} | {trained} | {flag} | {100 * r['miou']:.1f} | {100 * r['macc']:.1f} |"
        )
    lines += [
        "",
        "Per-class IoU (%), `-` where a class is absent from ground truth and predictions:",
        "",
        "| class | " + " | ".join(f"`{n}`" for n, *_ in ROWS) + " |",
        "| --- |" + " ---: |" * len(ROWS),
    ]
    for c in CLASS_NAMES:
        cells = []
        for name, *_ in ROWS:
            v = results[name]["per_class_iou"][c]
            cells.append("-" if v is None else f"{100 * v:.1f}")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    atomic_write_bytes(out, ("\n".join(lines) + "\n").encode())
    return {name: {"miou": r["miou"], "macc": r["macc"]} for name, r in results.items()}
