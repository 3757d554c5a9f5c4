"""2D evaluation (``privnav eval2d``) and the perception benchmark.

ScanNet's protocol: ignore pixels are skipped, IoU = TP / (TP + FP + FN) from a
confusion matrix over all frames at 480x640, classes absent from both ground
truth and predictions are left out of the mean and reported as null.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from perception.datasets import COLOUR_INPUTS, PRIVILEGED_FIELD, FrameDataset
from perception.metrics import ConfusionMatrix, confusion_png
from perception.models import ASSET_DIR, resolve
from perception.models.nets import RGB_MEAN
from perception.models.oracle import oracle_predict
from perception.threads import configure_threads
from sim.classes import IGNORE, colorize
from sim.scenes.export import atomic_write_bytes
from sim.viz import class_legend, contact_sheet, depth_to_rgb, enlarge, stack, with_depth_colorbar, write_png


def _colour_input(frames: list[dict], field: str, colour: str) -> torch.Tensor:
    """(B, 3, H, W) colour input in [0, 1] from ``frames``' ``field``, or the flat grey."""
    x = torch.from_numpy(np.stack([f[field] for f in frames])).permute(0, 3, 1, 2).float() / 255
    return torch.full_like(x, RGB_MEAN) if colour == "grey" else x


def _batches(ds: FrameDataset, n: int, size: int):
    for s in range(0, n, size):
        frames = [ds[i] for i in range(s, min(n, s + size))]
        yield frames


@torch.no_grad()
def evaluate(
    model_name: str,
    data: Path,
    out: Path | None = None,
    max_frames: int = 0,
    batch_size: int = 8,
    examples: int = 6,
    backend: str = "torch",
    models_dir: Path | None = None,
    colour: str = "own",
) -> dict:
    """Evaluate a model (protocol name, checkpoint path or ``oracle``) on a dataset directory,
    on an inference backend (``perception.models.backend``); protocol names read their
    checkpoints from ``models_dir`` (default: the shipped ones).

    colour: the modality ablation, what a colour model is given in place of each frame's own
    colour input (``COLOUR_INPUTS``): ``own``; ``grey``, the flat ``RGB_MEAN`` that
    ``train2d --rgb-dropout`` trains on; ``other``, the colour of the frame half the evaluated
    set away (another scene's, as frames are stored scene by scene). How far a model falls
    without its colour says how much it leans on that cue rather than on depth; a model that
    reads no colour scores the same under all three. For ``rgbd_hr`` its 120x160 input is
    replaced alike."""
    from perception.models.backend import with_backend

    if colour not in COLOUR_INPUTS:
        raise ValueError(f"colour must be one of {', '.join(COLOUR_INPUTS)}, got {colour!r}")
    configure_threads()
    if model_name == "oracle":
        model, meta, feed_hr, private = None, {}, False, True
    else:
        model, meta, feed_hr = resolve(model_name, models_dir)
        model = with_backend(model, backend, feed_hr)
        private = not feed_hr
    # private models read a dataset without touching its privileged field
    ds = FrameDataset(Path(data), privileged=feed_hr)
    n = len(ds) if max_frames <= 0 else min(max_frames, len(ds))
    if colour == "other" and n < 2:
        raise ValueError("--colour other needs at least two frames to swap colour between")
    cm = ConfusionMatrix()
    shown: list[np.ndarray] = []
    captions: list[str] = []
    shown_classes: set[int] = set()
    # examples spread over the evaluated frames (stored scene by scene): several scenes
    pick = set(np.linspace(0, n - 1, min(examples, n)).astype(int).tolist()) if n else set()
    t0 = time.time()
    index = 0
    for frames in _batches(ds, n, batch_size):
        labels = np.stack([f["label"] for f in frames])
        sources = frames  # the frames the colour input comes from
        if colour == "other":
            sources = [ds[(index + i + n // 2) % n] for i in range(len(frames))]
        rgb = _colour_input(sources, "rgb_ulr", colour)
        if model is None:
            pred = np.stack([oracle_predict(f["label"])[0].argmax(0) for f in frames])
        else:
            depth = torch.from_numpy(np.stack([f["depth"] for f in frames]))[:, None]
            hr = _colour_input(sources, PRIVILEGED_FIELD, colour) if feed_hr else None
            logits = model(depth, rgb, hr)["logits"]
            pred = (
                F.interpolate(logits, size=(480, 640), mode="bilinear", align_corners=False).argmax(1).numpy()
            )
        cm.update(pred, labels)
        for f, p, given in zip(frames, pred, rgb, strict=True):
            if index in pick:
                label, predicted = f["label"][::2, ::2], p[::2, ::2].astype(np.uint8)
                # the colour input the model was given (its own, or the ablation's)
                shown_rgb = (given.permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
                tiles = [depth_to_rgb(f["depth"][::2, ::2]), enlarge(shown_rgb, 20)]
                shown.append(np.concatenate([*tiles, colorize(label), colorize(predicted)], axis=1))
                rgb_name = "16x12 RGB" if colour == "own" else f"16x12 RGB ({colour})"
                captions.append(f"scene {f['scene_seed']}: depth | {rgb_name} | ground truth | {model_name}")
                shown_classes |= {int(c) for c in np.unique(np.concatenate([label, predicted], axis=None))}
            index += 1
    summary = cm.summary()
    result = {
        "model": model_name,
        "privacy_preserving": private,
        "miou": summary["miou"],
        "miou_present": summary["miou_present"],
        "macc": summary["macc"],
        "per_class_iou": summary["per_class_iou"],
        "frames": n,
        "backend": backend,
        "colour": colour,
        "data": str(data),
        "scene_seeds": ds.seeds,
        "seconds": round(time.time() - t0, 1),
    }
    if meta:
        result["checkpoint"] = {"epoch": int(meta["epoch"]) + 1, "train_seeds": meta["data"]["train_seeds"]}
    if out is not None:
        out = Path(out)
        confusion_png(cm.matrix, out / "confusion.png")
        sheet = with_depth_colorbar(contact_sheet(shown, cols=1, labels=captions))
        classes = sorted(c for c in shown_classes if c != IGNORE)
        legend = class_legend(classes, sheet.shape[1], unlabelled="unlabelled (not scored)")
        write_png(out / "examples.png", stack([sheet, legend]))
        atomic_write_bytes(out / "result.json", json.dumps(result, indent=1).encode())
    return result


def _bench_model(model_name: str):
    """(model, which weights) to time: the shipped checkpoint, or random weights where none is
    shipped (the time does not depend on them)."""
    from perception.models import build

    if (ASSET_DIR / f"{model_name}.pt").exists():
        return resolve(model_name)[0], "shipped"
    return build(model_name), "random-init (no shipped checkpoint)"


def _bench_frame() -> tuple[np.ndarray, np.ndarray]:
    """The synthetic frame the benchmarks time the 2D model on: 480x640 depth, 16x12 colour."""
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 6.0, (480, 640)).astype(np.float32)
    rgb = rng.integers(0, 256, (12, 16, 3), dtype=np.uint8)
    return depth, rgb


def _reference_net():
    """The benchmarks' yardstick: ``ours``' full architecture (the shipped ``ours`` of rounds
    13-27), with random weights seeded 0 (its time does not depend on them). Every benchmark
    ratio divides by its eager time, so a ratio keeps its unit when the shipped ``ours``
    changes architecture."""
    from perception.models import build

    torch.manual_seed(0)
    return build("ours", separable=False).eval()


def reference_predict_ms(frames: int = 10) -> float:
    """Median ms of the yardstick network (``_reference_net``) predicting the full 480x640
    benchmark frame in eager torch on this machine, one thread, after one warm-up call: a
    measure of the CPU that other benchmarks divide by."""
    configure_threads()
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    model = _reference_net()
    depth, rgb = _bench_frame()
    model.predict(depth, rgb)
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        model.predict(depth, rgb)
        times.append(time.perf_counter() - t)
    return 1000 * float(np.median(times))


def bench_perception(frames: int = 50, model_name: str = "ours", separable: bool = False) -> dict:
    """Median wall time of ``predict`` on this CPU, per backend (``perception.models.backend``)
    and output resolution: the full 480x640 frame (eval2d, fused maps) and every third pixel
    (what lifting reads: missions with ``refine3d`` or ``lifted``), all measured in one run in
    alternating rounds with the yardstick network (``_reference_net``, eager torch at full
    resolution), whose median is ``reference_ms`` and which every ``ratio`` divides by.
    ``separable``: also ``ours``' separable variant (``Ours(separable=True)``, random weights:
    the time does not depend on them), as ``separable_*`` variants of the same rounds."""
    from perception.models import build
    from perception.models.backend import BACKENDS, with_backend

    configure_threads()
    if separable and model_name != "ours":
        raise ValueError(f"--separable: only ours has the separable variant, not {model_name!r}")
    model, weights = _bench_model(model_name)
    if frames < 1:
        raise ValueError(f"--frames must be >= 1, got {frames}")
    depth, rgb = _bench_frame()
    nets = {"": model}
    if separable:
        torch.manual_seed(0)
        nets["separable_"] = build("ours", separable=True).eval()
    backends = {(n, b): with_backend(net, b) for n, net in nets.items() for b in BACKENDS}  # a session each
    runs = {(n, b, s): backends[(n, b)] for n in nets for b in BACKENDS for s in (1, 3)}
    yardstick = ("reference", "torch", 1)
    runs[yardstick] = _reference_net()
    times: dict = {k: [] for k in runs}
    for k, m in runs.items():  # warm-up (and the ONNX export, once)
        m.predict(depth, rgb, stride=k[2])
    for _ in range(frames):  # alternating, so that load affects every variant alike
        for k, m in runs.items():
            t = time.perf_counter()
            m.predict(depth, rgb, stride=k[2])
            times[k].append(time.perf_counter() - t)
    ms = {k: 1000 * float(np.median(v)) for k, v in times.items()}
    reference = ms.pop(yardstick)
    return {
        "benchmark": "perception",
        "model": model_name,
        "weights": weights,
        "frames": frames,
        "threads": torch.get_num_threads(),
        "variants": {
            f"{n}{b}_stride{s}": {
                "ms_per_frame": round(v, 2),
                "ms_p90": round(1000 * float(np.percentile(times[(n, b, s)], 90)), 2),
                "ratio": round(v / reference, 3),
            }
            for (n, b, s), v in ms.items()
        },
        "reference_ms": round(reference, 2),
        "reference": "ours' full architecture (shipped in rounds 13-27), random weights, eager, 480x640",
        "target_ms": {"onnx": 25},
    }
