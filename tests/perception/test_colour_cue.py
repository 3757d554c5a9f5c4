"""The colour-cue measure: high where colour tells the class, at the baseline where it does not."""

import numpy as np

from perception.colour_cue import colour_cue, regions
from perception.datasets import PRIVILEGED_FIELD, FrameDataset, ShardWriter


def _dataset(path, seeds, colour_of_class, rng):
    """Frames of 4x4 blocks of one class each (its 16x12 pixel coloured by ``colour_of_class``)."""
    writer = ShardWriter(path, "t", seeds, 2, False, {})
    for seed in seeds:
        labels = rng.integers(0, 4, (2, 12, 16))
        label = np.repeat(np.repeat(labels, 40, 1), 40, 2).astype(np.uint8)
        label[:, :40, :40] = 255  # an unlabelled block is no region
        rgb = np.stack([colour_of_class(labels[i], rng) for i in range(2)]).astype(np.uint8)
        frames = {
            "depth_mm": np.ones((2, 480, 640), np.uint16),
            "rgb_ulr": rgb,
            "label": label,
            "pose": np.tile(np.eye(4), (2, 1, 1)),
            "K": np.tile(np.eye(3), (2, 1, 1)),
        }
        writer.write_scene(seed, frames)
    return FrameDataset(path)


def test_colour_that_tells_the_class_scores_high_and_random_colour_scores_the_baseline(tmp_path):
    rng = np.random.default_rng(0)
    palette = np.array([[200, 30, 30], [30, 200, 30], [30, 30, 200], [220, 220, 220]])

    def coded(labels, rng):
        return palette[labels] + rng.integers(-10, 10, labels.shape + (3,))

    def random(labels, rng):
        return rng.integers(0, 256, labels.shape + (3,))

    coded_train = _dataset(tmp_path / "a", [0, 1, 2], coded, rng)
    coded_test = _dataset(tmp_path / "b", [3, 4], coded, rng)
    got = colour_cue(coded_train, coded_test)
    assert got["accuracy"] == 1.0 and got["balanced_accuracy"] == 1.0
    assert got["test_regions"] == 2 * 2 * (12 * 16 - 1) and got["classes"] == 4
    assert 0.2 < got["majority_accuracy"] < 0.35 and got["majority_balanced_accuracy"] == 0.25
    noise = colour_cue(
        _dataset(tmp_path / "c", [5, 6, 7], random, rng), _dataset(tmp_path / "d", [8, 9], random, rng)
    )
    assert noise["balanced_accuracy"] < 0.35


def test_a_block_needs_one_class_over_the_purity_bar(tmp_path):
    writer = ShardWriter(tmp_path, "t", [0], 1, False, {})
    label = np.zeros((1, 480, 640), np.uint8)
    label[0, :40, 40:60] = 1  # block (0, 1): half class 0, half class 1
    label[0, :40, 80:84] = 1  # block (0, 2): 90% class 0
    frames = {
        "depth_mm": np.ones((1, 480, 640), np.uint16),
        "rgb_ulr": np.zeros((1, 12, 16, 3), np.uint8),
        "label": label,
        "pose": np.eye(4)[None],
        "K": np.eye(3)[None],
    }
    writer.write_scene(0, frames)
    _, classes = regions(FrameDataset(tmp_path), purity=0.8)
    assert len(classes) == 12 * 16 - 1 and not classes.any()
    assert len(regions(FrameDataset(tmp_path), purity=0.95)[1]) == 12 * 16 - 2
    assert PRIVILEGED_FIELD not in FrameDataset(tmp_path)[0]
