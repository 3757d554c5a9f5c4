"""ScanNet-protocol 2D segmentation metrics: confusion matrix, IoU, accuracy, a PNG view."""

from __future__ import annotations

from collections.abc import Sequence
from io import BytesIO
from pathlib import Path

import numpy as np
import torch
from PIL import Image, ImageDraw, ImageFont

from sim.classes import CLASS_NAMES, IGNORE, NUM_CLASSES
from sim.scenes.export import atomic_write_bytes


def _as_int_array(x: np.ndarray | torch.Tensor) -> np.ndarray:
    if isinstance(x, torch.Tensor):
        x = x.detach().cpu().numpy()
    x = np.asarray(x)
    if not np.issubdtype(x.dtype, np.integer):
        raise ValueError(f"expected an integer array, got dtype {x.dtype}")
    return x.astype(np.int64).ravel()


def _nanmean(x: np.ndarray) -> float | None:
    # np.nanmean warns on an all-NaN input; "nothing counted yet" is not worth a warning
    finite = x[~np.isnan(x)]
    return float(finite.mean()) if finite.size else None


class ConfusionMatrix:
    """Accumulates a confusion matrix over frames, as ScanNet's evaluation scripts do.

    Pixels whose target is ``ignore_index`` are skipped. A prediction outside
    ``0..num_classes-1`` (e.g. 255, "unlabelled") is always wrong: it is a
    false negative of the target class and a false positive of no class.
    """

    def __init__(self, num_classes: int = NUM_CLASSES, ignore_index: int = IGNORE) -> None:
        self.num_classes = num_classes
        self.ignore_index = ignore_index
        # the last column counts predictions outside the classes
        self._counts = np.zeros((num_classes, num_classes + 1), dtype=np.int64)

    def update(self, pred: np.ndarray | torch.Tensor, target: np.ndarray | torch.Tensor) -> None:
        """Add one batch of integer predictions and targets of the same shape."""
        p, t = _as_int_array(pred), _as_int_array(target)
        if p.shape != t.shape:
            raise ValueError(f"pred has {p.size} pixels but target has {t.size}")
        keep = t != self.ignore_index
        p, t = p[keep], t[keep]
        if t.size and (t.min() < 0 or t.max() >= self.num_classes):
            raise ValueError(
                f"target labels must be 0..{self.num_classes - 1} or {self.ignore_index}, "
                f"got values in [{t.min()}, {t.max()}]"
            )
        c = self.num_classes
        p = np.where((p >= 0) & (p < c), p, c)
        self._counts += np.bincount(t * (c + 1) + p, minlength=c * (c + 1)).reshape(c, c + 1)

    @property
    def matrix(self) -> np.ndarray:
        """C x C int64 counts, rows = ground truth, columns = prediction.

        Pixels predicted outside the classes are not in it (see :attr:`unassigned`),
        so a row sums to the class's pixels minus its unassigned ones.
        """
        return self._counts[:, : self.num_classes].copy()

    @property
    def unassigned(self) -> np.ndarray:
        """Per ground-truth class, the pixels predicted outside ``0..C-1``."""
        return self._counts[:, self.num_classes].copy()

    def iou(self) -> np.ndarray:
        """Per-class IoU = TP / (TP + FP + FN); NaN for classes absent from ground truth and predictions."""
        tp = np.diag(self._counts).astype(np.float64)
        fn = self._counts.sum(axis=1) - tp
        fp = self._counts[:, : self.num_classes].sum(axis=0) - tp
        denom = tp + fp + fn
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(denom > 0, tp / denom, np.nan)

    def accuracy(self) -> np.ndarray:
        """Per-class accuracy (recall) TP / (TP + FN); NaN for classes absent from ground truth."""
        tp = np.diag(self._counts).astype(np.float64)
        total = self._counts.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, tp / total, np.nan)

    def summary(self, class_names: Sequence[str] = CLASS_NAMES) -> dict:
        """``miou``, ``miou_present`` (over the classes with ground-truth pixels only), ``macc``
        (NaN-skipping means; None if no class has data),
        ``per_class_iou`` (name -> IoU or None where undefined) and ``pixels`` counted."""
        if len(class_names) != self.num_classes:
            raise ValueError(f"{len(class_names)} class names for {self.num_classes} classes")
        iou = self.iou()
        present = self._counts.sum(axis=1) > 0
        return {
            "miou": _nanmean(iou),
            # the same classes for every model: those the ground truth holds (a model's stray
            # pixels of a class the split lacks give that class IoU 0 in ``miou``)
            "miou_present": _nanmean(np.where(present, iou, np.nan)),
            "macc": _nanmean(self.accuracy()),
            "per_class_iou": {
                name: None if np.isnan(v) else float(v) for name, v in zip(class_names, iou, strict=True)
            },
            "pixels": int(self._counts.sum()),
        }


def _blues(x: np.ndarray) -> np.ndarray:
    """White (0) to dark blue (1) colour ramp, uint8 RGB."""
    white = np.array([255.0, 255.0, 255.0])
    blue = np.array([8.0, 48.0, 107.0])
    return (white + (blue - white) * x[..., None]).round().astype(np.uint8)


def confusion_png(matrix: np.ndarray, path: Path, class_names: Sequence[str] = CLASS_NAMES) -> None:
    """Write the row-normalised confusion matrix (rows = ground truth) as a PNG, atomically.

    Each cell shows its percentage of the row's sum (so pixels predicted outside the
    classes, which ``matrix`` leaves out, are not in it); rows without pixels stay white.
    """
    m = np.asarray(matrix, dtype=np.float64)
    n = len(class_names)
    if m.shape != (n, n):
        raise ValueError(f"matrix of shape {m.shape} for {n} class names")
    rows = m.sum(axis=1, keepdims=True)
    norm = np.divide(m, rows, out=np.zeros_like(m), where=rows > 0)

    font = ImageFont.load_default()
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    label_w = max(int(probe.textlength(name, font=font)) for name in class_names) + 8
    cell, title = 26, 16
    left, top = title + label_w, title + label_w
    canvas = Image.new("RGB", (left + n * cell + 4, top + n * cell + 4), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    grid = np.kron(_blues(norm), np.ones((cell, cell, 1), dtype=np.uint8))
    canvas.paste(Image.fromarray(grid), (left, top))

    for i, name in enumerate(class_names):
        y = top + i * cell + cell // 2
        draw.text((left - 4, y), name, fill=(0, 0, 0), font=font, anchor="rm")
        # column names run upwards: draw them on a strip, then rotate it
        strip = Image.new("RGB", (label_w, cell), (255, 255, 255))
        ImageDraw.Draw(strip).text((4, cell // 2), name, fill=(0, 0, 0), font=font, anchor="lm")
        canvas.paste(strip.rotate(90, expand=True), (left + i * cell, title))
        for j in range(n):
            if round(100 * norm[i, j]) > 0:
                ink = (255, 255, 255) if norm[i, j] > 0.5 else (0, 0, 0)
                centre = (left + j * cell + cell // 2, y)
                draw.text(centre, f"{round(100 * norm[i, j])}", fill=ink, font=font, anchor="mm")
    draw.text((left + n * cell // 2, 2), "prediction", fill=(0, 0, 0), font=font, anchor="mt")
    gt_title = Image.new("RGB", (n * cell, title), (255, 255, 255))
    ImageDraw.Draw(gt_title).text((n * cell // 2, 2), "ground truth", fill=(0, 0, 0), font=font, anchor="mt")
    canvas.paste(gt_title.rotate(90, expand=True), (0, top))

    buf = BytesIO()
    canvas.save(buf, format="PNG")
    atomic_write_bytes(Path(path), buf.getvalue())
