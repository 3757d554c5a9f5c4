"""Training losses for semantic segmentation and RGB super-resolution.

The mix follows Huang et al., *Privacy-Preserving Semantic Segmentation from HR
Depth and ULR RGB*: cross entropy with light label smoothing, plus soft Dice,
Lovasz-Softmax and a boundary-restricted cross entropy for segmentation, and a
two-scale L1 for the super-resolved RGB.

Every loss returns a finite zero that stays connected to the graph when a batch
has no labelled pixel, so a fully ignored crop never poisons training with NaN.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor

from sim.classes import IGNORE

CE_LABEL_SMOOTHING = 0.01
DICE_WEIGHT = 0.05
LOVASZ_WEIGHT = 0.2
BOUNDARY_WEIGHT = 0.1
SR_FULL_WEIGHT = 1.0
SR_HALF_WEIGHT = 0.5


def _check_seg(scores: Tensor, target: Tensor) -> None:
    if scores.dim() != 4 or target.dim() != 3:
        raise ValueError(
            "expected scores [B,C,H,W] and target [B,H,W], "
            f"got {tuple(scores.shape)} and {tuple(target.shape)}"
        )
    if scores.shape[0] != target.shape[0] or scores.shape[2:] != target.shape[1:]:
        raise ValueError(
            f"scores {tuple(scores.shape)} and target {tuple(target.shape)} disagree in B, H or W"
        )
    if target.dtype.is_floating_point or target.dtype == torch.bool:
        raise ValueError(f"target must be an integer tensor, got {target.dtype}")


def _zero(x: Tensor) -> Tensor:
    """A zero that keeps ``x`` in the graph, so ``backward()`` still works."""
    return x.sum() * 0.0


def _masked_cross_entropy(
    logits: Tensor,
    target: Tensor,
    ignore_index: int,
    label_smoothing: float = 0.0,
    weight: Tensor | None = None,
) -> Tensor:
    # F.cross_entropy's "mean" is 0/0 = NaN when every pixel is ignored: sum, then divide by
    # the labelled pixels' total weight (their count unweighted) clamped to 1e-12 (identical
    # otherwise)
    total = F.cross_entropy(
        logits,
        target,
        weight=weight,
        ignore_index=ignore_index,
        label_smoothing=label_smoothing,
        reduction="sum",
    )
    labelled = target != ignore_index
    count = labelled.sum() if weight is None else weight[target[labelled]].sum()
    return total / count.clamp(min=1e-12)


def dice_loss(logits: Tensor, target: Tensor, ignore_index: int = IGNORE, eps: float = 1.0) -> Tensor:
    """Multi-class soft Dice loss over the whole batch.

    With ``p = softmax(logits, dim=1)``, ``t`` the one-hot target and ``V`` the
    pixels whose target is not ``ignore_index``, for every class ``c``::

        dice_c = (2 * sum_V p_c * t_c + eps) / (sum_V p_c + sum_V t_c + eps)
        loss   = 1 - mean_c dice_c            (mean over all C classes)

    Sums run over all images and pixels of the batch. A class absent from both
    target and prediction scores ``dice_c`` close to 1, which is what ``eps``
    is for; with no labelled pixel at all every ``dice_c`` is 1 and the loss 0.
    """
    _check_seg(logits, target)
    num_classes = logits.shape[1]
    valid = (target != ignore_index).unsqueeze(1)
    probs = F.softmax(logits, dim=1) * valid
    onehot = F.one_hot(torch.where(valid[:, 0], target, 0).long(), num_classes).permute(0, 3, 1, 2)
    onehot = onehot.to(probs.dtype) * valid
    dims = (0, 2, 3)
    inter = (probs * onehot).sum(dims)
    dice = (2.0 * inter + eps) / (probs.sum(dims) + onehot.sum(dims) + eps)
    return 1.0 - dice.mean()


def lovasz_grad(gt_sorted: Tensor) -> Tensor:
    """Gradient of the Lovasz extension of the Jaccard loss (Berman et al. 2018, Alg. 1).

    ``gt_sorted`` is the binary foreground indicator of the pixels sorted by
    decreasing error; entry ``i`` is the increase of the Jaccard loss when the
    ``i``-th worst pixel joins the set of mispredicted pixels.
    """
    gts = gt_sorted.sum()
    intersection = gts - gt_sorted.cumsum(0)
    union = gts + (1.0 - gt_sorted).cumsum(0)
    jaccard = 1.0 - intersection / union
    return torch.cat([jaccard[:1], jaccard[1:] - jaccard[:-1]])


def lovasz_softmax(
    probs: Tensor,
    target: Tensor,
    ignore_index: int = IGNORE,
    classes: str | Sequence[int] = "present",
) -> Tensor:
    """Lovasz-Softmax loss (Berman, Rannen Triki, Blaschko, CVPR 2018) of class probabilities.

    ``probs`` are softmax outputs [B,C,H,W]. Pixels of the whole batch are
    pooled and ignored pixels dropped; for each class ``c`` the errors
    ``|fg_c - p_c|`` are sorted in decreasing order and dotted with
    :func:`lovasz_grad` of the sorted foreground; the loss is the mean over
    ``classes``: ``"present"`` (classes in the labelled target), ``"all"``, or
    an explicit list of class indices.
    """
    # Written here after the authors' reference code: no Lovasz package is installed.
    _check_seg(probs, target)
    num_classes = probs.shape[1]
    flat_probs = probs.permute(0, 2, 3, 1).reshape(-1, num_classes)
    flat_target = target.reshape(-1)
    valid = flat_target != ignore_index
    flat_probs, flat_target = flat_probs[valid], flat_target[valid]
    if flat_target.numel() == 0:
        return _zero(probs)
    if classes == "present":
        chosen = torch.unique(flat_target).tolist()
    elif classes == "all":
        chosen = list(range(num_classes))
    elif isinstance(classes, str):
        raise ValueError(f"classes must be 'present', 'all' or a list of indices, got {classes!r}")
    else:
        chosen = list(classes)
    losses = []
    # one sort per class rather than one over [N, C]: the per-class loop keeps
    # memory at O(N) for full-resolution batches and there are only 20 classes
    for c in chosen:
        fg = (flat_target == c).to(flat_probs.dtype)
        errors = (fg - flat_probs[:, c]).abs()
        errors_sorted, perm = torch.sort(errors, descending=True)
        losses.append(torch.dot(errors_sorted, lovasz_grad(fg[perm])))
    if not losses:
        return _zero(probs)
    return torch.stack(losses).mean()


def boundary_mask(target: Tensor, ignore_index: int = IGNORE, width: int = 3) -> Tensor:
    """Bool [B,H,W]: labelled pixels within ``width`` pixels (Chebyshev) of a label change.

    A pixel is on a boundary when the max and min label of its
    ``(2*width+1)``-square window differ. Ignored pixels take no part: they
    neither create a boundary (an unlabelled hole is not a class edge) nor are
    marked.
    """
    valid = target != ignore_index
    labels = target.to(torch.float32)
    # ignored pixels lose every max (-1) and every min (+inf) of the window
    hi = torch.where(valid, labels, -1.0).unsqueeze(1)
    lo = torch.where(valid, labels, float("inf")).unsqueeze(1)
    k = 2 * width + 1
    win_max = F.max_pool2d(hi, k, stride=1, padding=width)[:, 0]
    win_min = -F.max_pool2d(-lo, k, stride=1, padding=width)[:, 0]
    return valid & (win_max > win_min)


def boundary_loss(logits: Tensor, target: Tensor, ignore_index: int = IGNORE, width: int = 3) -> Tensor:
    """Cross entropy averaged over the pixels of :func:`boundary_mask`; a graph-connected 0 if none."""
    _check_seg(logits, target)
    mask = boundary_mask(target, ignore_index, width)
    if not mask.any():
        return _zero(logits)
    per_pixel = F.cross_entropy(
        logits, torch.where(mask, target, ignore_index).long(), reduction="none", ignore_index=ignore_index
    )
    return per_pixel[mask].mean()


def semantic_loss(
    logits: Tensor, target: Tensor, ignore_index: int = IGNORE, class_weight: Tensor | None = None
) -> Tensor:
    """The paper's segmentation loss:
    ``CE(label_smoothing=0.01) + 0.05 Dice + 0.2 Lovasz-Softmax + 0.1 boundary CE``;
    ``class_weight`` (per class) weights the CE term's pixels by their class."""
    _check_seg(logits, target)
    target = target.long()
    ce = _masked_cross_entropy(logits, target, ignore_index, CE_LABEL_SMOOTHING, class_weight)
    return (
        ce
        + DICE_WEIGHT * dice_loss(logits, target, ignore_index)
        + LOVASZ_WEIGHT * lovasz_softmax(F.softmax(logits, dim=1), target, ignore_index)
        + BOUNDARY_WEIGHT * boundary_loss(logits, target, ignore_index)
    )


def sr_loss(pred: Tensor, target: Tensor) -> Tensor:
    """Super-resolution loss: ``1.0 L1(pred, target) + 0.5 L1`` of both after ``avg_pool2d(2)``."""
    if pred.shape != target.shape or pred.dim() != 4:
        raise ValueError(
            f"expected equal [B,3,H,W] shapes, got {tuple(pred.shape)} and {tuple(target.shape)}"
        )
    full = F.l1_loss(pred, target)
    half = F.l1_loss(F.avg_pool2d(pred, 2), F.avg_pool2d(target, 2))
    return SR_FULL_WEIGHT * full + SR_HALF_WEIGHT * half
