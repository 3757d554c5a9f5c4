"""How much class information the 16x12 colour carries on its own (``privnav data colour-cue``).

Each 16x12 pixel integrates a 40x40 block of the 640x480 view. A block that one class covers
(at least ``purity`` of its labelled pixels) is a region; its feature is the 16x12 pixel's
colour alone. The classifier is the Bayes rule on quantised colour: each of ``bins``^3 colour
cells predicts the class most frequent there in the training frames (the most frequent class
overall where training saw no such colour). Its accuracy on other scenes' frames, against
always answering the most frequent class, is what colour alone tells; scenes whose colours are
class-specific score high, scenes dressed like real homes (``sim.scenes.styles``) should not.
(A histogram is the whole model: with 3 inputs it is the best classifier of that quantisation,
so no learning library would add anything but variance.)
"""

from __future__ import annotations

import numpy as np

from perception.datasets import FrameDataset
from sim.classes import IGNORE, NUM_CLASSES


def regions(data: FrameDataset, purity: float = 0.8) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) uint8 colours and (N,) classes of the single-class blocks of every frame."""
    colours, classes = [], []
    for frame in data:
        rgb, label = frame["rgb_ulr"], frame["label"]
        h, w = rgb.shape[:2]
        blocks = label.reshape(h, label.shape[0] // h, w, label.shape[1] // w).transpose(0, 2, 1, 3)
        blocks = blocks.reshape(h, w, -1)
        counts = np.stack([(blocks == c).sum(-1) for c in range(NUM_CLASSES)], -1)
        labelled = (blocks != IGNORE).sum(-1)
        best = counts.argmax(-1)
        keep = (labelled > 0) & (counts.max(-1) >= purity * np.maximum(labelled, 1))
        colours.append(rgb[keep])
        classes.append(best[keep])
    return np.concatenate(colours), np.concatenate(classes)


def colour_cue(train: FrameDataset, test: FrameDataset, bins: int = 8, purity: float = 0.8) -> dict:
    """Accuracy and balanced accuracy (mean recall over the classes in ``test``) of the colour
    classifier trained on ``train``, with the most-frequent-class baseline's."""
    if not 2 <= bins <= 64:
        raise ValueError(f"bins must be in 2..64, got {bins}")
    xtr, ytr = regions(train, purity)
    xte, yte = regions(test, purity)
    if len(xtr) == 0 or len(xte) == 0:
        raise ValueError("no single-class region in the training or the test frames")

    def cell(x):
        q = (x.astype(np.int64) * bins) // 256
        return (q[:, 0] * bins + q[:, 1]) * bins + q[:, 2]

    table = np.zeros((bins**3, NUM_CLASSES), dtype=np.int64)
    np.add.at(table, (cell(xtr), ytr), 1)
    prior = int(np.bincount(ytr, minlength=NUM_CLASSES).argmax())
    rule = np.where(table.sum(1) > 0, table.argmax(1), prior)
    predicted = rule[cell(xte)]

    def scores(pred):
        present = np.unique(yte)
        recall = [float(np.mean(pred[yte == c] == c)) for c in present]
        return float(np.mean(pred == yte)), float(np.mean(recall))

    acc, bal = scores(predicted)
    base_acc, base_bal = scores(np.full_like(yte, prior))
    return {
        "accuracy": round(acc, 4),
        "balanced_accuracy": round(bal, 4),
        "majority_accuracy": round(base_acc, 4),
        "majority_balanced_accuracy": round(base_bal, 4),
        "train_regions": int(len(ytr)),
        "test_regions": int(len(yte)),
        "classes": int(len(np.unique(yte))),
        "bins": bins,
        "purity": purity,
    }
