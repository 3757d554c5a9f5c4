"""Confusion-matrix metrics against a hand-counted case, and the PNG view."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from PIL import Image

from perception.metrics import ConfusionMatrix, confusion_png
from sim.classes import CLASS_NAMES, NUM_CLASSES

NAMES = ("a", "b", "c", "d", "e")


@pytest.fixture
def cm() -> ConfusionMatrix:
    """5 classes. Counted (target, pred) pairs, ignored targets dropped:
    (0,0) (0,0) (0,1) (1,1) (1,255) (2,0), then (2,3) from a second update.

        rows = gt    pred 0  1  2  3  4 | outside
        0                 2  1  0  0  0 | 0
        1                 0  1  0  0  0 | 1
        2                 1  0  0  1  0 | 0
        3, 4              all zero
    """
    m = ConfusionMatrix(num_classes=5)
    m.update(np.array([0, 0, 1, 1, 255, 0, 2, 0]), np.array([0, 0, 0, 1, 1, 2, 255, 255]))
    m.update(torch.tensor([[3]]), torch.tensor([[2]]))
    return m


def test_matrix_hand_counted(cm):
    expected = np.zeros((5, 5), dtype=np.int64)
    expected[0, :2] = (2, 1)
    expected[1, 1] = 1
    expected[2, 0] = expected[2, 3] = 1
    assert cm.matrix.dtype == np.int64
    np.testing.assert_array_equal(cm.matrix, expected)
    np.testing.assert_array_equal(cm.unassigned, [0, 1, 0, 0, 0])


def test_iou_and_accuracy_hand_computed(cm):
    # IoU = TP / (TP + FP + FN)
    #   0: TP 2, FN 1, FP 1 (the gt-2 pixel) -> 2/4
    #   1: TP 1, FN 1 (the 255 prediction), FP 1 -> 1/3
    #   2: TP 0, FN 2 -> 0
    #   3: predicted once, never in gt -> TP 0, FP 1 -> 0 (not NaN)
    #   4: absent everywhere -> NaN
    iou = cm.iou()
    np.testing.assert_allclose(iou[:4], [0.5, 1 / 3, 0.0, 0.0])
    assert np.isnan(iou[4])
    # accuracy = TP / gt pixels: 2/3, 1/2, 0/2, and NaN for classes 3 and 4 absent from gt
    acc = cm.accuracy()
    np.testing.assert_allclose(acc[:3], [2 / 3, 0.5, 0.0])
    assert np.isnan(acc[3:]).all()


def test_summary(cm):
    s = cm.summary(NAMES)
    assert s["miou"] == pytest.approx((0.5 + 1 / 3) / 4)
    # class d is predicted but absent from ground truth: left out of the present-class mean
    assert s["miou_present"] == pytest.approx((0.5 + 1 / 3) / 3)
    assert s["macc"] == pytest.approx((2 / 3 + 0.5) / 3)
    assert s["per_class_iou"] == pytest.approx({"a": 0.5, "b": 1 / 3, "c": 0.0, "d": 0.0, "e": None})
    assert s["pixels"] == 7
    with pytest.raises(ValueError):
        cm.summary(CLASS_NAMES)


def test_defaults_and_empty_summary():
    cm = ConfusionMatrix()
    assert cm.matrix.shape == (NUM_CLASSES, NUM_CLASSES)
    s = cm.summary()
    assert s["miou"] is None and s["miou_present"] is None and s["macc"] is None and s["pixels"] == 0
    assert list(s["per_class_iou"]) == list(CLASS_NAMES)
    assert all(v is None for v in s["per_class_iou"].values())


def test_perfect_prediction_and_uint8_input():
    cm = ConfusionMatrix()
    labels = np.array([[0, 4, 19], [255, 4, 1]], dtype=np.uint8)
    cm.update(labels, labels)
    s = cm.summary()
    assert s["miou"] == 1.0 and s["macc"] == 1.0 and s["pixels"] == 5


def test_bad_inputs_raise():
    cm = ConfusionMatrix(num_classes=3)
    with pytest.raises(ValueError):
        cm.update(np.zeros(3, dtype=int), np.zeros(4, dtype=int))
    with pytest.raises(ValueError):
        cm.update(np.zeros(2, dtype=int), np.array([0, 3]))
    with pytest.raises(ValueError):
        cm.update(np.zeros(2), np.zeros(2, dtype=int))


def test_confusion_png(tmp_path, cm):
    path = tmp_path / "out" / "confusion.png"
    confusion_png(cm.matrix, path, NAMES)
    assert [p.name for p in path.parent.iterdir()] == ["confusion.png"]  # no temporary left behind
    with Image.open(path) as im:
        assert im.format == "PNG" and im.mode == "RGB"
        assert im.width > 5 * 20 and im.height > 5 * 20
    confusion_png(ConfusionMatrix().matrix, tmp_path / "empty.png", CLASS_NAMES)
    with pytest.raises(ValueError):
        confusion_png(cm.matrix, tmp_path / "bad.png", CLASS_NAMES)
