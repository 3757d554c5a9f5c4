"""Segmentation and super-resolution losses against values worked out by hand."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F

from perception.losses import (
    BOUNDARY_WEIGHT,
    CE_LABEL_SMOOTHING,
    DICE_WEIGHT,
    LOVASZ_WEIGHT,
    boundary_loss,
    boundary_mask,
    dice_loss,
    lovasz_grad,
    lovasz_softmax,
    semantic_loss,
    sr_loss,
)

IGN = 255


def probs_2px(p0: tuple[float, float]) -> torch.Tensor:
    """[1,2,1,2] probabilities: class 0 gets ``p0`` at the two pixels, class 1 the rest."""
    p = torch.tensor(p0)
    return torch.stack([p, 1 - p]).reshape(1, 2, 1, 2)


def test_dice_hand_computed():
    # pixel 0: logits (0, 0) -> p = (0.5, 0.5); pixel 1: logits (ln 3, 0) -> p = (0.75, 0.25)
    # target (0, 1), eps = 1:
    #   class 0: inter 0.5,  sum p 1.25, sum t 1 -> (2*0.5 + 1) / (1.25 + 1 + 1) = 8/13
    #   class 1: inter 0.25, sum p 0.75, sum t 1 -> (2*0.25 + 1) / (0.75 + 1 + 1) = 6/11
    #   loss = 1 - (8/13 + 6/11) / 2 = 1 - 83/143 = 60/143
    logits = torch.tensor([[0.0, math.log(3.0)], [0.0, 0.0]]).reshape(1, 2, 1, 2)
    target = torch.tensor([[[0, 1]]])
    assert dice_loss(logits, target).item() == pytest.approx(60 / 143, rel=1e-6)
    # eps = 0: 1 - (1/2.25 + 0.5/1.75) / 2
    assert dice_loss(logits, target, eps=0.0).item() == pytest.approx(
        1 - (1 / 2.25 + 0.5 / 1.75) / 2, rel=1e-6
    )


def test_dice_ignores_ignored_pixels():
    logits = torch.tensor([[0.0, math.log(3.0), 5.0], [0.0, 0.0, -5.0]]).reshape(1, 2, 1, 3)
    target = torch.tensor([[[0, 1, IGN]]])
    assert dice_loss(logits, target).item() == pytest.approx(60 / 143, rel=1e-6)


def test_lovasz_grad_hand_computed():
    # foreground sorted (0, 1): Jaccard losses of the prefixes are 1 - 1/2 and 1 - 0 -> steps (0.5, 0.5)
    assert torch.allclose(lovasz_grad(torch.tensor([0.0, 1.0])), torch.tensor([0.5, 0.5]))
    # foreground sorted (1, 0): losing the only fg pixel costs 1 at once -> steps (1, 0)
    assert torch.allclose(lovasz_grad(torch.tensor([1.0, 0.0])), torch.tensor([1.0, 0.0]))


def test_lovasz_perfect_prediction_is_zero():
    target = torch.tensor([[[0, 1], [2, 1]]])
    probs = F.one_hot(target, 3).permute(0, 3, 1, 2).float()
    assert lovasz_softmax(probs, target).item() == pytest.approx(0.0, abs=1e-7)


def test_lovasz_two_pixels_hand_computed():
    # target (0, 1); p_0 = (0.8, 0.4), p_1 = (0.2, 0.6)
    #   class 0: fg (1, 0), errors (0.2, 0.4) -> sorted (0.4, 0.2), fg sorted (0, 1), grad (0.5, 0.5) -> 0.3
    #   class 1: fg (0, 1), errors (0.2, 0.4) -> sorted (0.4, 0.2), fg sorted (1, 0), grad (1, 0)     -> 0.4
    #   mean over present classes = 0.35
    probs = probs_2px((0.8, 0.4))
    target = torch.tensor([[[0, 1]]])
    assert lovasz_softmax(probs, target).item() == pytest.approx(0.35, rel=1e-6)


def test_lovasz_present_versus_all_classes():
    # target (0, 0); p_0 = (0.8, 0.4)
    #   class 0: errors (0.2, 0.6) -> sorted (0.6, 0.2), fg (1, 1), grad (0.5, 0.5) -> 0.4
    #   class 1 (absent): errors (0.2, 0.6) -> sorted (0.6, 0.2), fg (0, 0), grad (1, 0) -> 0.6
    probs = probs_2px((0.8, 0.4))
    target = torch.tensor([[[0, 0]]])
    assert lovasz_softmax(probs, target).item() == pytest.approx(0.4, rel=1e-6)
    assert lovasz_softmax(probs, target, classes="all").item() == pytest.approx(0.5, rel=1e-6)
    assert lovasz_softmax(probs, target, classes=[1]).item() == pytest.approx(0.6, rel=1e-6)
    with pytest.raises(ValueError):
        lovasz_softmax(probs, target, classes="some")


def test_lovasz_ignores_ignored_pixels():
    probs = torch.tensor([[0.8, 0.4, 0.0], [0.2, 0.6, 1.0]]).reshape(1, 2, 1, 3)
    target = torch.tensor([[[0, 1, IGN]]])
    assert lovasz_softmax(probs, target).item() == pytest.approx(0.35, rel=1e-6)


def test_boundary_mask_width_and_ignore():
    target = torch.tensor([[[0, 0, 0, 0, 1, 1, 1, 1]]])
    assert boundary_mask(target, width=1)[0, 0].tolist() == [0, 0, 0, 1, 1, 0, 0, 0]
    assert boundary_mask(target, width=2)[0, 0].tolist() == [0, 0, 1, 1, 1, 1, 0, 0]
    # an ignored pixel is never marked and does not make an edge by itself
    gap = torch.tensor([[[0, 0, IGN, 1, 1]]])
    assert not boundary_mask(gap, width=1).any()
    assert boundary_mask(gap, width=2)[0, 0].tolist() == [0, 1, 0, 1, 0]
    assert not boundary_mask(torch.tensor([[[0, 0, IGN, 0, 0]]]), width=3).any()


def test_boundary_loss_is_ce_on_boundary_pixels():
    # logits all 0 over 2 classes: every pixel's CE is ln 2; off-boundary pixels get a large CE
    target = torch.tensor([[[0, 0, 0, 0, 1, 1, 1, 1]]])
    logits = torch.zeros(1, 2, 1, 8)
    logits[0, 1, 0, :3] = 10.0  # wrong and far from the edge: must not count at width 1
    assert boundary_loss(logits, target, width=1).item() == pytest.approx(math.log(2), rel=1e-6)


def test_boundary_loss_without_boundary_is_connected_zero():
    logits = torch.randn(1, 3, 4, 4, requires_grad=True)
    loss = boundary_loss(logits, torch.zeros(1, 4, 4, dtype=torch.long))
    assert loss.item() == 0.0 and loss.grad_fn is not None
    loss.backward()
    assert torch.equal(logits.grad, torch.zeros_like(logits))


def test_semantic_loss_combines_terms():
    torch.manual_seed(0)
    logits = torch.randn(2, 4, 6, 5)
    target = torch.randint(0, 4, (2, 6, 5))
    target[0, 0, :3] = IGN
    expected = (
        F.cross_entropy(logits, target, ignore_index=IGN, label_smoothing=CE_LABEL_SMOOTHING)
        + DICE_WEIGHT * dice_loss(logits, target)
        + LOVASZ_WEIGHT * lovasz_softmax(F.softmax(logits, dim=1), target)
        + BOUNDARY_WEIGHT * boundary_loss(logits, target)
    )
    assert semantic_loss(logits, target).item() == pytest.approx(expected.item(), rel=1e-6)


def test_class_weighted_ce_is_torchs_weighted_mean_and_changes_only_the_ce_term():
    torch.manual_seed(0)
    logits = torch.randn(2, 4, 6, 5)
    target = torch.randint(0, 4, (2, 6, 5))
    target[0, 0, :3] = IGN
    weight = torch.tensor([0.2, 1.0, 3.0, 0.5])
    ce = F.cross_entropy(logits, target, ignore_index=IGN, label_smoothing=CE_LABEL_SMOOTHING)
    weighted = F.cross_entropy(
        logits, target, weight=weight, ignore_index=IGN, label_smoothing=CE_LABEL_SMOOTHING
    )
    assert weighted.item() != pytest.approx(ce.item(), rel=1e-3)
    difference = semantic_loss(logits, target, class_weight=weight) - semantic_loss(logits, target)
    assert difference.item() == pytest.approx((weighted - ce).item(), abs=1e-6)
    ones = semantic_loss(logits, target, class_weight=torch.ones(4))
    assert ones.item() == pytest.approx(semantic_loss(logits, target).item(), rel=1e-6)
    every = torch.full((2, 6, 5), IGN)
    assert semantic_loss(logits, every, class_weight=weight).item() == 0.0


@pytest.mark.parametrize(
    "loss_fn",
    [
        dice_loss,
        lambda x, t: lovasz_softmax(F.softmax(x, dim=1), t),
        boundary_loss,
        semantic_loss,
    ],
    ids=["dice", "lovasz", "boundary", "semantic"],
)
def test_gradients_flow_and_all_ignored_gives_zero(loss_fn):
    torch.manual_seed(1)
    logits = torch.randn(2, 3, 5, 5, requires_grad=True)
    target = torch.randint(0, 3, (2, 5, 5))
    loss_fn(logits, target).backward()
    assert torch.isfinite(logits.grad).all() and logits.grad.abs().sum() > 0

    logits.grad = None
    loss = loss_fn(logits, torch.full((2, 5, 5), IGN))
    assert torch.isfinite(loss) and loss.item() == 0.0
    loss.backward()
    assert torch.isfinite(logits.grad).all()


def test_shape_mismatch_raises():
    with pytest.raises(ValueError):
        dice_loss(torch.zeros(1, 2, 3, 3), torch.zeros(1, 3, 4, dtype=torch.long))
    with pytest.raises(ValueError):
        semantic_loss(torch.zeros(1, 2, 3, 3), torch.zeros(1, 3, 3))


def test_sr_loss_hand_computed():
    zeros = torch.zeros(1, 3, 2, 2)
    # constant error 1: full L1 = 1, half-scale L1 = 1 -> 1 + 0.5
    assert sr_loss(zeros, torch.ones(1, 3, 2, 2)).item() == pytest.approx(1.5)
    # checkerboard of 0/1: full L1 = 0.5; its 2x2 average 0.5 against 0 -> 0.5 + 0.5 * 0.5
    checker = torch.tensor([[1.0, 0.0], [0.0, 1.0]]).expand(1, 3, 2, 2)
    assert sr_loss(zeros, checker).item() == pytest.approx(0.75)
    pred = torch.zeros(1, 3, 4, 4, requires_grad=True)
    sr_loss(pred, torch.rand(1, 3, 4, 4)).backward()
    assert pred.grad.abs().sum() > 0
    with pytest.raises(ValueError):
        sr_loss(zeros, torch.zeros(1, 3, 4, 4))
