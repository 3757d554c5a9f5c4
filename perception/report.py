"""The testbed's version of the paper's Table I, written from ``eval2d`` runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from perception.evaluate import evaluate
from sim.classes import CLASS_NAMES
from sim.scenes.config import UNNAMED_STYLE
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
    style = _style(data)
    manifest["fixture"] = {
        "seeds": seeds,
        "frames_per_scene": frames_per_scene,
        "style": style,
        "miou": miou,
        "made_by": f"privnav data gen --seeds {seeds[0]}-{seeds[-1]} --frames-per-scene {frames_per_scene} "
        f"--split fixture --style {style} --out DIR; privnav fixture2d --data DIR",
    }
    atomic_write_bytes(path, json.dumps(manifest, indent=1, sort_keys=True).encode())
    return manifest["fixture"]


def _style(data: Path) -> str:
    from perception.datasets import FrameDataset

    return FrameDataset(data).manifest.settings.get("style", UNNAMED_STYLE)


def _split_text(results: dict, data: Path) -> tuple[str, str]:
    """(a description of the split ``results`` ran on, the command that renders it)."""
    frames, seeds = results["ours"]["frames"], results["ours"]["scene_seeds"]
    style = _style(data)
    text = f"{len(seeds)} scenes (seeds {seeds[0]}-{seeds[-1]}, style `{style}`), {frames} frames"
    gen = (
        f"privnav data gen --seeds {seeds[0]}-{seeds[-1]} --frames-per-scene {frames // len(seeds)} "
        f"--split test --style {style} --out {data}"
    )
    return text, gen


def _poses(ds) -> np.ndarray:
    """Every frame's camera pose (N, 4, 4), read from the shards without their images."""
    poses = []
    for shard in ds.manifest.shards:
        with np.load(ds.dir / shard["file"]) as z:
            poses.append(z["pose"])
    return np.concatenate(poses)


def check_held_out(data: Path, zero_shot: Path | None, models_dir: Path | None) -> None:
    """ValueError unless the table measures what it says: no checkpoint was trained or chosen
    on a scene of the test (or zero-shot) split, and the zero-shot split holds the test split's
    scenes and frames in a style no checkpoint was trained on."""
    from perception.checkpoints import SEGMENTATION_2D, read_checkpoint
    from perception.datasets import FrameDataset
    from perception.models import ASSET_DIR, PROTOCOLS

    test = FrameDataset(data)
    splits = [("the test split", data, test)]
    if zero_shot is not None:
        shifted = FrameDataset(zero_shot)
        if shifted.seeds != test.seeds or len(shifted) != len(test):
            raise ValueError(
                f"--zero-shot {zero_shot}: not the test split's scenes and frames ({len(shifted)} "
                f"frames of seeds {shifted.seeds[:3]}..., against {len(test)} of {test.seeds[:3]}...)"
            )
        if not np.allclose(_poses(shifted), _poses(test), atol=1e-5):
            raise ValueError(f"--zero-shot {zero_shot}: the test split's scenes, but not its viewpoints")
        splits.append(("the zero-shot split", zero_shot, shifted))
        unseen_style = shifted.manifest.settings.get("style", UNNAMED_STYLE)
    for ckpt in sorted({c for c, _ in PROTOCOLS.values()}):
        path = Path(models_dir or ASSET_DIR) / f"{ckpt}.pt"
        # the record alone: ``evaluate`` builds each model once, later
        seen = read_checkpoint(path, SEGMENTATION_2D).get("data")
        if not isinstance(seen, dict) or "train_seeds" not in seen:
            raise ValueError(f"{path}: records no training scenes, so it cannot be shown held out")
        used = set(seen.get("train_seeds", [])) | set(seen.get("val_seeds", []))
        for what, folder, ds in splits:
            overlap = sorted(used & set(ds.seeds))
            if overlap:
                raise ValueError(
                    f"{path}: trained or chosen on scenes of {what} {folder} (seeds {overlap[:5]})"
                )
        trained = seen.get("style", UNNAMED_STYLE)
        if zero_shot is not None and unseen_style in (trained, seen.get("val_style") or trained):
            raise ValueError(f"{path}: trained or chosen on the zero-shot split's style {unseen_style!r}")


def report2d(
    data: Path,
    out: Path,
    figures: Path | None = None,
    zero_shot: Path | None = None,
    models_dir: Path | None = None,
) -> dict:
    """Evaluate every protocol on the test split ``data`` (and, given ``zero_shot``, on that
    split too: a style that no model was trained on, the paper's SUN RGB-D column), with the
    checkpoints of ``models_dir`` (default: the shipped ones); write a markdown table (and the
    test split's figures) to ``out``."""
    from perception.datasets import FrameDataset
    from perception.models import PROTOCOLS, require_files

    for d in (data, zero_shot):  # both splits readable before any model runs
        if d is not None:
            FrameDataset(d)
    if models_dir is not None:
        require_files(models_dir, (f"{c}.pt" for c, _ in PROTOCOLS.values()))
    check_held_out(data, zero_shot, models_dir)

    def run(name: str, split: Path, fig: Path | None = None) -> dict:
        return evaluate(name, split, fig, models_dir=models_dir)

    results = {name: run(name, data, figures / name if figures else None) for name, *_ in ROWS}
    shifted = {name: run(name, zero_shot) for name, *_ in ROWS} if zero_shot else None
    test_text, test_gen = _split_text(results, data)
    made_by = [test_gen]
    header = "| model | input at test time | trained on | privacy-preserving | mIoU "
    header += "| mIoU, classes in ground truth | mAcc |"
    rule = "| --- | --- | --- | --- | ---: | ---: | ---: |"
    intro = f"Held-out test split: {test_text}"
    if shifted is not None:
        zs_text, zs_gen = _split_text(shifted, zero_shot)
        made_by.append(zs_gen)
        header += " zero-shot mIoU | zero-shot mAcc |"
        rule += " ---: | ---: |"
        intro += f"; zero-shot split: {zs_text}"
    report = f"privnav report2d --data {data} --out {out}"
    report += f" --figures {figures}" if figures else ""
    report += f" --zero-shot {zero_shot}" if zero_shot else ""
    report += f" --models {models_dir}" if models_dir else ""
    lines = [
        "# 2D semantic segmentation: the testbed's Table I",
        "",
        f"{intro}; 480x640, ScanNet 20-class protocol (ignore label skipped; classes absent from "
        "ground truth and prediction left out of the mean; a class absent from ground truth that a "
        "model predicts counts as 0, so the second column also gives the mean over the classes "
        "the split's ground truth holds, the same classes for every model); checkpoints from "
        f"`{models_dir or 'assets/models'}`. Made by:",
        "",
        "```",
        *made_by,
        report,
        "```",
        "",
        header,
        rule,
    ]
    for name, inp, trained, private in ROWS:
        r = results[name]
        flag = "yes" if private else "**no** (reference)"
        row = (
            f"| `{name}` | {inp} | {trained} | {flag} | {100 * r['miou']:.1f} | "
            f"{100 * r['miou_present']:.1f} | {100 * r['macc']:.1f} |"
        )
        if shifted is not None:
            row += f" {100 * shifted[name]['miou']:.1f} | {100 * shifted[name]['macc']:.1f} |"
        lines.append(row)
    lines += [
        "",
        "Per-class IoU (%) on the test split, `-` where a class is absent from ground truth and predictions:",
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
    summary = {
        name: {"miou": r["miou"], "miou_present": r["miou_present"], "macc": r["macc"]}
        for name, r in results.items()
    }
    if shifted is not None:
        for name, r in shifted.items():
            summary[name] |= {"zero_shot_miou": r["miou"], "zero_shot_macc": r["macc"]}
    return summary
