"""The oracle perception: ground-truth labels as one-hot probabilities.

Lets navigation be tested apart from perception; it reads ground truth, so it
belongs to experiments, never to a deployed robot.
"""

from __future__ import annotations

import numpy as np

from sim.classes import IGNORE, NUM_CLASSES


def oracle_predict(label: np.ndarray, num_classes: int = NUM_CLASSES) -> tuple[np.ndarray, np.ndarray]:
    """label (H, W) 0..C-1 / 255 -> (probs float32 (C, H, W), features = probs).

    Ignore pixels get a uniform distribution: the oracle knows nothing there.
    """
    probs = np.zeros((num_classes, *label.shape), dtype=np.float32)
    valid = label != IGNORE
    rows, cols = np.nonzero(valid)
    probs[label[valid].astype(int), rows, cols] = 1.0
    probs[:, ~valid] = 1.0 / num_classes
    return probs, probs
