"""Training of the 3D refinement (``privnav train3d``) on lifted maps of training scenes.

Each training scene is surveyed (``perception.mapping``), its frames segmented by
the frozen 2D model, lifted and fused into a map; the map's refinement inputs
and its voxel targets (majority ground-truth label of the voxel's pixels) are
cached per scene, so epochs only run the 3D network. The 3D scenes are seeds
the 2D model never trained on: on its own training frames the 2D model is
better than on new ones, and the 3D network would learn to trust it too much.

Loss: voxel-wise cross entropy + Lovasz-Softmax. Augmentation: mirror x and y
(coordinates and normals). A checkpoint after every epoch, resumable; log.csv.
"""

from __future__ import annotations

import csv
import io
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from perception.checkpoints import CHECKPOINT_FORMAT, REFINEMENT_3D, read_checkpoint
from perception.losses import lovasz_softmax
from perception.metrics import ConfusionMatrix
from perception.refine3d import NUM_CLASSES, VARIANTS, Geometry, RefineNet, voxel_inputs
from sim.classes import IGNORE
from sim.scenes.config import DEFAULT_STYLE, UNNAMED_STYLE
from sim.scenes.export import atomic_write_bytes

NORMAL_COLS = slice(NUM_CLASSES + 4, NUM_CLASSES + 7)  # the normal inside voxel_inputs' stats


def _cache_dir(cache: Path, model2d: str, style: str = DEFAULT_STYLE) -> Path:
    """The cache of one 2D checkpoint and scene style: named by the checkpoint's content, so a
    retrained model never reads maps lifted from its predecessor's predictions."""
    import hashlib

    from perception.models import ASSET_DIR, PROTOCOLS

    ckpt = ASSET_DIR / f"{PROTOCOLS[model2d][0]}.pt" if model2d in PROTOCOLS else Path(model2d)
    if not ckpt.is_file():
        raise FileNotFoundError(f"no 2D checkpoint for {model2d!r} at {ckpt}")
    digest = hashlib.sha256(ckpt.read_bytes()).hexdigest()[:12]
    # classic maps keep the name they had before styles existed
    return Path(cache) / (f"{ckpt.stem}-{digest}" + ("" if style == UNNAMED_STYLE else f"-{style}"))


def scene_map_inputs(
    seed: int, model2d: str, cache: Path | None, style: str = DEFAULT_STYLE
) -> dict[str, np.ndarray]:
    """Refinement inputs and voxel targets of one surveyed scene in ``style``, from the cache
    if there."""
    path = None if cache is None else _cache_dir(cache, model2d, style) / f"scene_{seed:06d}.npz"
    if path is not None and path.exists():
        with np.load(path) as z:
            return dict(z)
    from perception.mapping import build_map, model_predictor, render_survey, voxel_targets
    from perception.models import resolve
    from sim.scenes import scene_for_seed

    model, _, feed_hr = resolve(model2d)
    if feed_hr:
        raise ValueError(f"{model2d} reads HR RGB: the 3D refinement is trained on private models only")
    frames = render_survey(scene_for_seed(seed, style))
    m = build_map(frames, model_predictor(model))
    out = voxel_inputs(m) | {"target": voxel_targets(m, frames)}
    if path is not None:
        buf = io.BytesIO()
        np.savez_compressed(buf, **out)
        atomic_write_bytes(path, buf.getvalue())
    return out


def lift_scenes(
    seeds: list[int], model2d: str, cache: Path, style: str = DEFAULT_STYLE, progress: bool = True
) -> dict:
    """Survey and lift scenes in ``style`` into the cache (``privnav data lift``); resumable."""
    from tqdm import tqdm

    voxels = 0
    for s in tqdm(seeds, desc=f"lifting ({model2d})", unit="scene", disable=not progress):
        voxels += len(scene_map_inputs(s, model2d, cache, style)["coords"])
    return {
        "scenes": len(seeds),
        "voxels": voxels,
        "style": style,
        "cache": str(_cache_dir(cache, model2d, style)),
    }


def crop(v: dict[str, np.ndarray], size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The voxels within a ``size`` x ``size`` voxel square (all heights) around a random voxel:
    cheaper steps on big scenes, and more varied ones."""
    xy = v["coords"][:, :2]
    centre = xy[int(rng.integers(len(xy)))]
    keep = np.all(np.abs(xy - centre) < size / 2, axis=1)
    return {k: a[keep] for k, a in v.items()}


def mirror(v: dict[str, np.ndarray], axis: int) -> dict[str, np.ndarray]:
    """The map mirrored along x (axis 0) or y (1): coordinates and normals flip."""
    out = dict(v)
    coords = v["coords"].copy()
    coords[:, axis] = -coords[:, axis] - 1  # voxel i covers [i, i+1): its mirror is -i-1
    out["coords"] = coords
    stats = v["stats"].copy()
    stats[:, NORMAL_COLS.start + axis] *= -1
    out["stats"] = stats
    return out


@dataclass(frozen=True)
class Train3DArgs:
    """Arguments of ``privnav train3d``.

    variant: ``full`` (adapter + lifted statistics) or ``nolift`` (fused probabilities only).
    model2d: the frozen 2D model whose predictions are lifted (a protocol name or checkpoint).
    train_seeds, val_seeds: scene seeds (disjoint); cache: where lifted maps are kept.
    style: the scenes' appearance (``sim.scenes.styles``), as the 2D model's training data.
    epochs, lr, weight_decay, width: optimisation and network size; seed: torch and shuffling.
    crop: train on a random square of this many voxels per side of each scene (0: whole).
    """

    out: str
    train_seeds: tuple[int, ...]
    val_seeds: tuple[int, ...] = ()
    variant: str = "full"
    model2d: str = "ours"
    cache: str | None = None
    epochs: int = 30
    lr: float = 2e-3
    weight_decay: float = 1e-4
    width: int = 32
    lovasz_weight: float = 1.0
    crop: int = 80
    seed: int = 0
    threads: int = 2
    style: str = DEFAULT_STYLE


def _loss(logits: torch.Tensor, target: torch.Tensor, lovasz_weight: float) -> torch.Tensor:
    ce = F.cross_entropy(logits, target, ignore_index=IGNORE)
    probs = torch.softmax(logits, 1).T[None, :, :, None]  # as [B, C, H, W] for the 2D loss
    return ce + lovasz_weight * lovasz_softmax(probs, target[None, :, None])


@torch.no_grad()
def _validate(net: RefineNet, scenes: list[dict]) -> dict:
    net.eval()
    cm, base = ConfusionMatrix(), ConfusionMatrix()
    for v in scenes:
        cm.update(net(v, v["_geometry"]).argmax(1), v["target"])
        base.update(v["lifted" if net.variant == "full" else "fused"].argmax(1), v["target"])
    return {"val_miou": cm.summary()["miou"], "val_miou_input": base.summary()["miou"]}


def train3d(args: Train3DArgs, progress: bool = True) -> dict:
    """Train (or resume) a refinement network; returns the final summary."""
    from tqdm import tqdm

    if args.variant not in VARIANTS:
        raise ValueError(f"--variant must be one of {VARIANTS}, got {args.variant!r}")
    if not args.train_seeds:
        raise ValueError("--train-seeds: no training scenes")
    overlap = set(args.train_seeds) & set(args.val_seeds)
    if overlap:
        raise ValueError(f"train and val scenes overlap: seeds {sorted(overlap)[:10]}")
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = None if args.cache is None else Path(args.cache)
    t0 = time.time()
    train = [
        scene_map_inputs(s, args.model2d, cache, args.style)
        for s in tqdm(args.train_seeds, desc="lifting train scenes", disable=not progress)
    ]
    val = [
        scene_map_inputs(s, args.model2d, cache, args.style)
        for s in tqdm(args.val_seeds, desc="lifting val scenes", disable=not progress)
    ]
    for v in val:
        v["_geometry"] = Geometry(v["coords"])
    lifting_s = time.time() - t0

    torch.manual_seed(args.seed)
    net = RefineNet(args.variant, width=args.width)
    opt = torch.optim.AdamW(net.parameters(), lr=args.lr, weight_decay=args.weight_decay)
    steps = args.epochs * len(train)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=steps, pct_start=0.1)
    history, start = [], 0
    last = out / "last.pt"
    if last.exists():
        ckpt = read_checkpoint(last, REFINEMENT_3D)
        # a run from before an argument existed resumes with that argument's default (and a
        # run from before styles existed was on classic scenes)
        defaults = asdict(Train3DArgs(out=args.out, train_seeds=args.train_seeds, style=UNNAMED_STYLE))
        if {**defaults, **ckpt["args"]} != asdict(args):
            raise ValueError(f"{last} was trained with other arguments; use a new --out")
        net.load_state_dict(ckpt["state_dict"])
        opt.load_state_dict(ckpt["optimizer"])
        sched.load_state_dict(ckpt["scheduler"])
        history, start = ckpt["history"], ckpt["epoch"] + 1
    rng = np.random.default_rng([args.seed, start])
    for epoch in range(start, args.epochs):
        net.train()
        total, t_epoch = 0.0, time.time()
        for i in tqdm(rng.permutation(len(train)), desc=f"epoch {epoch}", disable=not progress, leave=False):
            v = train[i] if args.crop <= 0 else crop(train[i], args.crop, rng)
            for axis in (0, 1):
                if rng.random() < 0.5:
                    v = mirror(v, axis)
            target = torch.from_numpy(v["target"].astype(np.int64))
            loss = _loss(net(v, Geometry(v["coords"])), target, args.lovasz_weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach())
        row = {"epoch": epoch, "loss": total / len(train), "seconds": round(time.time() - t_epoch, 1)}
        if val:
            row |= _validate(net, val)
        history.append(row)
        state = {
            "format": CHECKPOINT_FORMAT,
            "kind": "refine3d",
            "net": net.config(),
            "args": asdict(args),
            "epoch": epoch,
            "history": history,
            "state_dict": net.state_dict(),
            "optimizer": opt.state_dict(),
            "scheduler": sched.state_dict(),
        }
        buf = io.BytesIO()
        torch.save(state, buf)
        atomic_write_bytes(last, buf.getvalue())
        _write_log(history, out / "log.csv")
    return {
        "out": str(out),
        "variant": args.variant,
        "epochs": args.epochs,
        "lifting_seconds": round(lifting_s, 1),
        "last": history[-1] if history else None,
    }


def _write_log(history: list[dict], path: Path) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(history[-1]))
    writer.writeheader()
    writer.writerows(history)
    atomic_write_bytes(path, buf.getvalue().encode())


def load_refiner(path: Path) -> tuple[RefineNet, dict]:
    """A refinement network and its metadata from a checkpoint (``weights_only``)."""
    ckpt = read_checkpoint(path, REFINEMENT_3D)
    net = RefineNet(**ckpt["net"])
    net.load_state_dict({k: v.float() for k, v in ckpt["state_dict"].items()})
    net.eval()
    return net, {k: v for k, v in ckpt.items() if k not in ("state_dict", "optimizer", "scheduler")}


def export_refiner(run_dir: Path, dest: Path) -> dict:
    """Strip a run's ``last.pt`` to weights and metadata (fp16) at ``dest`` and record it in
    ``manifest.json`` beside it; returns that record."""
    import json

    ckpt = read_checkpoint(Path(run_dir) / "last.pt", REFINEMENT_3D)
    keep = {k: v for k, v in ckpt.items() if k not in ("optimizer", "scheduler")}
    keep["state_dict"] = {k: v.half() if v.is_floating_point() else v for k, v in ckpt["state_dict"].items()}
    buf = io.BytesIO()
    torch.save(keep, buf)
    dest = Path(dest)
    atomic_write_bytes(dest, buf.getvalue())
    args, last = ckpt["args"], ckpt["history"][-1]
    record = {
        "file": dest.name,
        "bytes": dest.stat().st_size,
        "epochs": ckpt["epoch"] + 1,
        "args": args,
        "train_seeds": f"{min(args['train_seeds'])}-{max(args['train_seeds'])}",
        "style": args.get("style", UNNAMED_STYLE),
        "val_miou": last.get("val_miou"),
        "val_miou_input": last.get("val_miou_input"),
        "train_minutes": round(sum(h["seconds"] for h in ckpt["history"]) / 60, 1),
    }
    manifest_path = dest.parent / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    manifest.setdefault("refiners", {})[dest.stem] = record
    atomic_write_bytes(manifest_path, json.dumps(manifest, indent=1, sort_keys=True).encode())
    return record
