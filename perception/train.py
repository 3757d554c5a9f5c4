"""Training of the 2D models (``privnav train2d``), cleanrl-style: arguments, data, model, loop.

Seeded; a checkpoint after every epoch (``epoch_NNN.pt`` and ``last.pt``, written
atomically) that carries the model config, the arguments and the data seeds it
saw; re-running with the same ``--out`` resumes from ``last.pt``; losses and
validation mIoU per epoch in ``log.csv``.
"""

from __future__ import annotations

import csv
import functools
import io
import subprocess
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from perception.checkpoints import SEGMENTATION_2D, read_checkpoint
from perception.datasets import PRIVILEGED_FIELD, FrameDataset, check_disjoint
from perception.losses import semantic_loss, sr_loss
from perception.metrics import ConfusionMatrix
from perception.models import CHECKPOINT_FORMAT, TRAINABLE, build
from perception.models.nets import RGB_MEAN
from sim.classes import NUM_CLASSES
from sim.scenes.config import UNNAMED_STYLE
from sim.scenes.export import atomic_write_bytes

LABEL_STRIDE = 4  # losses at 120x160: labels subsampled (nearest), logits upsampled
SS_WEIGHT, AUX_WEIGHT = 0.1, 0.4  # the paper's joint loss: L_SR + 0.1 (L_SS + 0.4 L_aux)


@dataclass(frozen=True)
class TrainArgs:
    """Arguments of ``privnav train2d``.

    model: registry name (ours, ulr_only, depth_only, rgbd_fusion, rgbd_hr).
    data: training dataset directory; val: validation dataset directory (or None).
    out: output directory for checkpoints and the log.
    epochs, batch_size, lr, weight_decay: optimisation (AdamW). With ``patience`` 0 the
    schedule is one-cycle over ``epochs``; with ``patience`` P (a validation set needed) it is
    one epoch of warm-up, then ``lr`` until validation mIoU has not risen by ``MIN_GAIN`` for P
    epochs, then a fifth of it, twice (``PLATEAU_DROPS``), and training stops at the plateau
    after the last drop (or at ``epochs``): the budget is where the curve flattens, not a fixed
    count. Each improvement is kept as ``best.pt``, which ``export2d`` ships. Since that schedule
    never reads ``epochs``, a plateau run that reached its cap resumes under a higher one.
    depth_noise: the share of training frames whose depth gets the sensor's noise model
    (``sim.sensors.apply_depth_noise``), drawn afresh every epoch.
    rgb_dropout: the share of training frames whose RGB input is replaced by a flat grey
    (``RGB_MEAN``), drawn afresh every epoch: modality dropout, so that a colour model cannot
    lean on the 16x12 colour alone and must build its depth pathway too. An SR branch is not
    scored on those frames (there is nothing to super-resolve); for ``rgbd_hr`` its 120x160
    input is greyed.
    class_balance: the power of ``class_weights``, the CE term's weight per class (0 = none).
    ss_weight: the weight of the segmentation terms against super-resolution in the joint loss
    of the models with an SR branch (``ours``, ``ulr_only``); the paper's is ``SS_WEIGHT``.
    separable: ``ours`` with its cheaper convs (``perception.models.nets.Ours``).
    seed: seeds torch (initialisation), the shuffling generator and the depth noise.
    max_frames: use at most this many training frames (0 = all), for quick runs.
    threads: torch intra-op threads.
    """

    model: str
    data: str
    out: str
    val: str | None = None
    epochs: int = 12
    batch_size: int = 8
    lr: float = 2e-3
    weight_decay: float = 1e-4
    seed: int = 0
    max_frames: int = 0
    threads: int = 2
    patience: int = 0
    depth_noise: float = 0.0
    rgb_dropout: float = 0.0
    class_balance: float = 0.0
    ss_weight: float = SS_WEIGHT
    separable: bool = False

    def __post_init__(self) -> None:
        if self.model not in TRAINABLE:
            raise ValueError(f"model: {self.model!r} is not trainable; choose one of {', '.join(TRAINABLE)}")
        if self.separable and self.model != "ours":
            raise ValueError(f"separable: only ours has the separable variant, not {self.model!r}")
        if self.epochs < 1 or self.batch_size < 1 or self.lr <= 0:
            raise ValueError("epochs, batch_size must be >= 1 and lr > 0")
        if self.patience < 0 or (self.patience > 0 and not self.val):
            raise ValueError("patience must be >= 0, and a plateau needs a validation set (--val)")
        if not 0.0 <= self.depth_noise <= 1.0:
            raise ValueError(f"depth_noise must be in [0, 1], got {self.depth_noise}")
        if not 0.0 <= self.rgb_dropout <= 1.0:
            raise ValueError(f"rgb_dropout must be in [0, 1], got {self.rgb_dropout}")
        if not 0.0 <= self.class_balance <= 1.0:
            raise ValueError(f"class_balance must be in [0, 1], got {self.class_balance}")
        if not 0.0 < self.ss_weight < float("inf"):
            raise ValueError(f"ss_weight must be a finite number > 0, got {self.ss_weight}")


#: the plateau schedule: a rise in validation mIoU smaller than this is no rise; the learning
#: rate drops this many times, by ``PLATEAU_FACTOR`` each, before a plateau ends training
MIN_GAIN, PLATEAU_DROPS, PLATEAU_FACTOR = 0.002, 2, 0.2


@dataclass
class Plateau:
    """The plateau schedule's state (saved in each checkpoint, so a resumed run goes on)."""

    best: float = -1.0
    best_epoch: int = 0
    waited: int = 0
    drops: int = 0
    scale: float = 1.0

    def update(self, miou: float, epoch: int, patience: int) -> tuple[bool, bool]:
        """After an epoch: (improved, stop)."""
        if miou > self.best + MIN_GAIN:
            self.best, self.best_epoch, self.waited = miou, epoch, 0
            return True, False
        self.waited += 1
        if self.waited < patience:
            return False, False
        if self.drops == PLATEAU_DROPS:
            return False, True
        self.drops, self.waited, self.scale = self.drops + 1, 0, self.scale * PLATEAU_FACTOR
        return False, False


def load_arrays(ds: FrameDataset, limit: int = 0) -> dict[str, np.ndarray]:
    """All frames of a dataset in memory (depth as uint16 mm, labels subsampled for the loss)."""
    n = len(ds) if limit <= 0 else min(limit, len(ds))
    depth = np.empty((n, 480, 640), np.uint16)
    label = np.empty((n, 480 // LABEL_STRIDE, 640 // LABEL_STRIDE), np.uint8)
    rgb = np.empty((n, 12, 16, 3), np.uint8)
    hr = np.empty((n, 120, 160, 3), np.uint8) if ds.privileged else None
    for i in range(n):
        f = ds[i]
        depth[i] = np.round(f["depth"] * 1000).astype(np.uint16)
        label[i] = f["label"][::LABEL_STRIDE, ::LABEL_STRIDE]
        rgb[i] = f["rgb_ulr"]
        if hr is not None:
            hr[i] = f[PRIVILEGED_FIELD]
    return {"depth": depth, "label": label, "rgb": rgb, "hr": hr}


def batch_tensors(
    arrays: dict,
    idx: np.ndarray,
    flip: np.ndarray | None = None,
    noisy: np.ndarray | None = None,
    rng=None,
    grey: np.ndarray | None = None,
    grey_hr: bool = False,
) -> dict[str, torch.Tensor]:
    """A batch of frames ``idx``; ``flip`` and ``noisy`` (per frame) flip them and put the
    sensor's depth noise on them (drawn from ``rng``); ``grey`` (per frame) replaces their RGB
    input by a flat ``RGB_MEAN`` (and the 120x160 image too with ``grey_hr``, where it is an
    input, not the SR target), recorded in the batch's ``grey`` mask."""
    depth_m = arrays["depth"][idx].astype(np.float32) / 1000.0
    if noisy is not None and noisy.any():
        from sim.sensors import DepthNoiseConfig, apply_depth_noise

        for k in np.flatnonzero(noisy):
            depth_m[k] = apply_depth_noise(depth_m[k], DepthNoiseConfig(), rng)
    depth = torch.from_numpy(depth_m)[:, None]
    label = torch.from_numpy(arrays["label"][idx].astype(np.int64))
    rgb = torch.from_numpy(arrays["rgb"][idx]).permute(0, 3, 1, 2).float() / 255.0
    hr = (
        None
        if arrays["hr"] is None
        else torch.from_numpy(arrays["hr"][idx]).permute(0, 3, 1, 2).float() / 255.0
    )
    if flip is not None and flip.any():  # horizontal flip: K is symmetric, so geometry stays valid
        f = torch.from_numpy(flip)
        depth[f], label[f], rgb[f] = depth[f].flip(-1), label[f].flip(-1), rgb[f].flip(-1)
        if hr is not None:
            hr[f] = hr[f].flip(-1)
    mask = (
        torch.zeros(len(idx), dtype=torch.bool) if grey is None else torch.from_numpy(np.asarray(grey, bool))
    )
    if mask.any():
        rgb[mask] = RGB_MEAN
        if grey_hr and hr is not None:
            hr[mask] = RGB_MEAN
    return {"depth": depth, "label": label, "rgb": rgb, "hr": hr, "grey": mask}


#: training frames whose batch statistics replace BatchNorm's running ones after each epoch
BN_FRAMES = 400


@torch.no_grad()
def recalibrate_batchnorm(
    model, arrays: dict, idx: np.ndarray, batch_size: int, feed_hr: bool, flip=None, noisy=None, rng=None
) -> None:
    """Set every BatchNorm layer's running mean and variance to its statistics over the
    frames ``idx``, batched and augmented (``flip``, ``noisy`` per frame of ``idx``) as in
    training: "precise BN" (Wu and Johnson, Rethinking "Batch" in BatchNorm, 2021). The
    running statistics kept by momentum lag weights that a high learning rate moves: a plateau
    pilot's last epoch scored 6.9% validation mIoU with them and 36.8% with these."""
    norms = [m for m in model.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
    saved = [m.momentum for m in norms]
    for m in norms:
        m.reset_running_stats()
        m.momentum = None  # a cumulative average over the batches below
    was_training = model.training
    model.train()
    try:
        for s in range(0, len(idx), batch_size):
            part = slice(s, s + batch_size)
            b = batch_tensors(
                arrays,
                idx[part],
                None if flip is None else flip[part],
                None if noisy is None else noisy[part],
                rng,
            )
            model(b["depth"], b["rgb"], b["hr"] if feed_hr else None)
    finally:
        for m, momentum in zip(norms, saved, strict=True):
            m.momentum = momentum
        model.train(was_training)


def class_weights(labels: np.ndarray, power: float) -> torch.Tensor:
    """Per-class weights of the main and auxiliary CE terms (not the boundary CE) from the
    training labels' pixel frequencies f_c:
    ``(median f / f_c) ** power`` over the classes present (1 for absent ones). The scenes'
    frames are 61% wall and 0.2% toilet, and with the paper's unweighted loss no model
    labelled a single toilet pixel of the test split right; ``power`` 0 is that loss. With
    torch's weighted label smoothing, the smoothing term is weighted by the mean class weight
    over the batch's mean target weight: walls, the bulk of the pixels, weigh below 1, so the
    smoothing is stronger than the unweighted loss's 0.01."""
    counts = np.bincount(labels.ravel(), minlength=256)[:NUM_CLASSES].astype(np.float64)
    weight = np.ones(NUM_CLASSES)
    present = counts > 0
    if power > 0 and present.any():
        freq = counts[present] / counts[present].sum()
        weight[present] = (np.median(freq) / freq) ** power
    return torch.tensor(weight, dtype=torch.float32)


def losses(
    model, out: dict, batch: dict, class_weight: torch.Tensor | None = None, ss_weight: float = SS_WEIGHT
) -> dict[str, torch.Tensor]:
    """The paper's losses (the CE terms weighted per class by ``class_weight``, the semantic
    terms by ``ss_weight`` against SR); models without an SR branch train on the semantic
    terms alone."""
    label = batch["label"]
    main = semantic_loss(
        F.interpolate(out["logits"], size=label.shape[-2:], mode="bilinear", align_corners=False),
        label,
        class_weight=class_weight,
    )
    # the auxiliary head is scored at its own (coarse) resolution: Lovasz-Softmax sorts
    # every pixel, and at full size it would cost as much as the rest of the step
    stride = label.shape[-1] // out["aux"].shape[-1]
    aux = semantic_loss(
        out["aux"], label[:, stride // 2 :: stride, stride // 2 :: stride], class_weight=class_weight
    )
    ss = main + AUX_WEIGHT * aux
    result = {"ss": ss.detach(), "aux": aux.detach()}
    if model.has_sr:
        # frames whose colour was dropped have nothing to super-resolve: SR is scored on the rest
        keep = ~batch["grey"] if "grey" in batch else torch.ones(len(label), dtype=torch.bool)
        sr = sr_loss(out["sr"][keep], batch["hr"][keep]) if keep.any() else out["sr"].sum() * 0.0
        result["sr"] = sr.detach()
        result["total"] = sr + ss_weight * ss
    else:
        result["total"] = ss
    return result


@torch.no_grad()
def validate(model, arrays: dict, feed_hr: bool, batch_size: int = 16) -> dict:
    """mIoU/mAcc at the loss resolution (120x160), the per-epoch training signal."""
    model.eval()
    cm = ConfusionMatrix()
    n = len(arrays["depth"])
    for s in range(0, n, batch_size):
        b = batch_tensors(arrays, np.arange(s, min(n, s + batch_size)))
        out = model(b["depth"], b["rgb"], b["hr"] if feed_hr else None)
        logits = F.interpolate(
            out["logits"], size=b["label"].shape[-2:], mode="bilinear", align_corners=False
        )
        cm.update(logits.argmax(1).numpy(), b["label"].numpy())
    model.train()
    s = cm.summary()
    return {"miou": s["miou"], "macc": s["macc"]}


def _save(obj: dict, path: Path) -> None:
    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(path, buf.getvalue())


def _write_log(history: list[dict], path: Path) -> None:
    buf = io.StringIO()
    keys = list(history[0].keys())
    w = csv.DictWriter(buf, fieldnames=keys)
    w.writeheader()
    w.writerows(history)
    atomic_write_bytes(path, buf.getvalue().encode())


def train(args: TrainArgs, progress: bool = True) -> dict:
    """Train (or resume) one model; returns the final epoch's record."""
    from tqdm import tqdm

    torch.set_num_threads(args.threads)
    out = Path(args.out)
    needs_hr = args.model in ("ours", "ulr_only", "rgbd_hr")  # SR targets or HR input
    train_ds = FrameDataset(Path(args.data), privileged=needs_hr)
    val_ds = FrameDataset(Path(args.val), privileged=needs_hr) if args.val else None
    if val_ds is not None:
        check_disjoint(train_ds, val_ds)
        styles = [ds.manifest.settings.get("style", UNNAMED_STYLE) for ds in (train_ds, val_ds)]
        if styles[0] != styles[1]:  # epochs chosen on another style than trained on: not held out
            raise ValueError(
                f"--val {args.val} is in style {styles[1]!r}, the training data in {styles[0]!r}"
            )
    torch.manual_seed(args.seed)
    model = build(args.model, args.separable)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=args.weight_decay)
    data = load_arrays(train_ds, args.max_frames)
    val = load_arrays(val_ds) if val_ds is not None else None
    n = len(data["depth"])
    weight = class_weights(data["label"], args.class_balance) if args.class_balance else None
    steps_per_epoch = max(1, n // args.batch_size)
    sched = (
        None
        if args.patience
        else torch.optim.lr_scheduler.OneCycleLR(
            opt, max_lr=args.lr, total_steps=args.epochs * steps_per_epoch, pct_start=0.15
        )
    )
    plateau = Plateau()
    gen = torch.Generator().manual_seed(args.seed)
    history: list[dict] = []
    start = 0
    last = out / "last.pt"
    if last.exists():  # resume
        ckpt = read_checkpoint(last, SEGMENTATION_2D)
        # a run from before an argument existed resumes with that argument's default
        defaults = asdict(TrainArgs(model=args.model, data=args.data, out=args.out))
        before, now = {**defaults, **ckpt["args"]}, asdict(args)
        if args.patience and before["patience"]:
            # the plateau schedule never reads the cap, so a run that reached it goes on as if
            # it had been given the higher one from the start
            before["epochs"] = now["epochs"] = max(before["epochs"], now["epochs"])
        if before != now:
            raise ValueError(f"{out} holds a run with other arguments {ckpt['args']}; use another --out")
        model.load_state_dict(ckpt["state_dict"])
        opt.load_state_dict(ckpt["optimizer"])
        if sched is not None:
            sched.load_state_dict(ckpt["scheduler"])
        plateau = Plateau(**ckpt.get("plateau", {}))
        gen.set_state(ckpt["generator"])
        history, start = ckpt["history"], ckpt["epoch"] + 1
        if ckpt.get("stopped"):
            return history[-1]
    feed_hr = args.model == "rgbd_hr"
    model.train()
    for epoch in range(start, args.epochs):
        t0 = time.time()
        order = torch.randperm(n, generator=gen).numpy()
        flips = (torch.rand(n, generator=gen) < 0.5).numpy()
        noise_rng = np.random.default_rng([args.seed, epoch])  # the same draws on a resume
        noisy = noise_rng.random(n) < args.depth_noise
        # its own generator, so that the depth-noise draws of runs without it stay as they were
        grey = np.random.default_rng([args.seed, epoch, 1]).random(n) < args.rgb_dropout
        sums: dict[str, float] = {}
        bar = tqdm(
            range(steps_per_epoch),
            desc=f"{args.model} epoch {epoch + 1}/{args.epochs}",
            disable=not progress,
            leave=False,
        )
        for step in bar:
            idx = order[step * args.batch_size : (step + 1) * args.batch_size]
            batch = batch_tensors(data, idx, flips[idx], noisy[idx], noise_rng, grey[idx], feed_hr)
            out_ = model(batch["depth"], batch["rgb"], batch["hr"] if feed_hr else None)
            terms = losses(model, out_, batch, weight, args.ss_weight)
            opt.zero_grad(set_to_none=True)
            terms["total"].backward()
            if sched is None:  # the plateau schedule: a linear warm-up over the first epoch
                warm = min(1.0, (epoch * steps_per_epoch + step + 1) / steps_per_epoch)
                for group in opt.param_groups:
                    group["lr"] = args.lr * warm * plateau.scale
            opt.step()
            if sched is not None:
                sched.step()
            for k, v in terms.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            bar.set_postfix(loss=f"{float(terms['total'].detach()):.3f}")
        record = {
            "epoch": epoch + 1,
            **{f"loss_{k}": round(v / steps_per_epoch, 5) for k, v in sorted(sums.items())},
        }
        # the statistics of this epoch's weights, on frames drawn and augmented as in training
        # whole batches only: with momentum None every batch counts alike, as in training,
        # which drops the last partial batch too; with the colour kept, as at test time
        bn = order[: max(args.batch_size, min(n, BN_FRAMES) // args.batch_size * args.batch_size)]
        recalibrate_batchnorm(
            model, data, bn, args.batch_size, feed_hr, flip=flips[bn], noisy=noisy[bn], rng=noise_rng
        )
        improved = stop = False
        if val is not None:
            v = validate(model, val, feed_hr)
            record.update(val_miou=round(v["miou"], 4), val_macc=round(v["macc"], 4))
            if args.patience:
                record["lr"] = args.lr * plateau.scale
                improved, stop = plateau.update(v["miou"], epoch + 1, args.patience)
        record["seconds"] = round(time.time() - t0, 1)
        history.append(record)
        ckpt = {
            "format": CHECKPOINT_FORMAT,
            "model": model.config,
            "state_dict": model.state_dict(),
            "optimizer": opt.state_dict(),
            "scheduler": None if sched is None else sched.state_dict(),
            "plateau": asdict(plateau),
            "stopped": stop,
            "generator": gen.get_state(),
            "epoch": epoch,
            "args": asdict(args),
            "history": history,
            "data": {
                "train_seeds": train_ds.seeds,
                "val_seeds": val_ds.seeds if val_ds else [],
                "train_frames": n,
                "style": train_ds.manifest.settings.get("style", UNNAMED_STYLE),
                "val_style": val_ds.manifest.settings.get("style", UNNAMED_STYLE) if val_ds else None,
            },
            "code_commit": code_commit(),
        }
        _save(ckpt, out / f"epoch_{epoch + 1:03d}.pt")
        if improved:
            _save(ckpt, out / "best.pt")
        _save(ckpt, last)
        _write_log(history, out / "log.csv")
        print(record, flush=True)
        if stop:
            break
    return history[-1]


@functools.cache
def code_commit() -> str | None:
    """The git commit of the checkout training runs in (with ``+dirty`` when tracked files
    differ from it), so that a checkpoint says which code, and so which recipe, wrote it (a
    resumed run: the last process's); None outside a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def _train_style(ckpt: dict) -> str | None:
    """The scene style of a run's training frames: recorded in the checkpoint, or (runs from
    before it was) in its dataset's manifest if that is still there."""
    if "style" in ckpt["data"]:
        return ckpt["data"]["style"]
    try:
        return FrameDataset(Path(ckpt["args"]["data"])).manifest.settings.get("style", UNNAMED_STYLE)
    except (OSError, ValueError):
        return None


def export_checkpoint(run_dir: Path, dest: Path) -> dict:
    """Strip a run's best checkpoint (a plateau run's ``best.pt``), else its last, to what
    inference needs (no optimiser state, fp16 weights) and record it in ``manifest.json``
    beside ``dest``; returns that record."""
    import json

    best = Path(run_dir) / "best.pt"
    final = read_checkpoint(Path(run_dir) / "last.pt", SEGMENTATION_2D)
    # a run still training (or killed) would ship a half-trained model as if it had finished
    if not final.get("stopped") and final["epoch"] + 1 < final["args"]["epochs"]:
        raise ValueError(
            f"{run_dir}: the run has not finished (epoch {final['epoch'] + 1} of at most "
            f"{final['args']['epochs']}, no plateau stop): resume it with its train2d command first"
        )
    ckpt = read_checkpoint(best, SEGMENTATION_2D) if best.exists() else final
    # the epoch cap aside: a plateau run resumed under a higher one goes on as the same run
    same_args = {**ckpt["args"], "epochs": 0} == {**final["args"], "epochs": 0}
    if not same_args or ckpt["history"] != final["history"][: len(ckpt["history"])]:
        raise ValueError(f"{best}: not an epoch of the run in {run_dir} (its arguments or history differ)")
    slim = {k: v for k, v in ckpt.items() if k not in ("optimizer", "scheduler", "generator", "plateau")}
    slim["state_dict"] = {k: v.half() if v.is_floating_point() else v for k, v in ckpt["state_dict"].items()}
    dest = Path(dest)
    _save(slim, dest)
    last = ckpt["history"][-1]
    record = {
        "file": dest.name,
        "bytes": dest.stat().st_size,
        "epochs": ckpt["epoch"] + 1,
        "args": ckpt["args"],
        "train_seeds": f"{min(ckpt['data']['train_seeds'])}-{max(ckpt['data']['train_seeds'])}",
        "val_seeds": (
            f"{min(ckpt['data']['val_seeds'])}-{max(ckpt['data']['val_seeds'])}"
            if ckpt["data"]["val_seeds"]
            else None
        ),
        "train_frames": ckpt["data"]["train_frames"],
        "train_style": _train_style(ckpt),
        "code_commit": ckpt.get("code_commit"),
        "val_miou": last.get("val_miou"),
        "epochs_trained": len(final["history"]),
        "train_minutes": round(sum(h["seconds"] for h in final["history"]) / 60, 1),
    }
    manifest_path = dest.parent / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    manifest.setdefault("models", {})[ckpt["model"]["name"]] = record
    atomic_write_bytes(manifest_path, json.dumps(manifest, indent=1, sort_keys=True).encode())
    return record
