"""The 2D segmentation models: the paper's joint SR + RGB-D framework and its baselines.

Every model maps 480x640 metric depth and a 16x12 RGB image (and, for the
non-private reference only, a 120x160 RGB image) to class logits and per-pixel
features. Internally depth is used at 240x320 and predictions are made at
60x80, then ``predict`` upsamples to 480x640: the 2-core CPU budget
(<= 50 ms per frame) allows no more, and the structure, not the size, is what
the testbed reproduces.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from perception.models.blocks import (
    ASPPDecoder,
    CrossModalFusion,
    Encoder,
    GeometryAttention,
    SRBranch,
    conv_bn,
)
from sim.classes import NUM_CLASSES

DEPTH_SCALE = 5.0  # metres -> network input units
DEFAULT_K = np.array([[577.870605, 0.0, 319.5], [0.0, 577.870605, 239.5], [0.0, 0.0, 1.0]])
WIDTHS = (16, 32, 64, 96)
RGB_MEAN, RGB_STD = 0.45, 0.25


def depth_input(depth: torch.Tensor) -> torch.Tensor:
    """(B, 1, 480, 640) metres -> (B, 2, 240, 320): scaled depth and its validity mask.

    Every other pixel rather than an average: averaging would blend depths across edges.
    """
    d = depth[:, :, ::2, ::2]
    return torch.cat([d / DEPTH_SCALE, (d > 0).to(d.dtype)], 1)


def token_points(depth: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Camera-frame 3D points (B, 3, h, w) of a coarse grid: mean valid depth per cell times its ray."""
    valid = (depth > 0).to(depth.dtype)
    h, w = size
    if torch.onnx.is_in_onnx_export() and depth.shape[-2] % h == 0 and depth.shape[-1] % w == 0:
        # the cells' sums by a reshape: ONNX Runtime's AveragePool over a 32x32 window is 5x
        # slower than its ReduceSum over the same window, which adds in the same order (the
        # same floats, ``tests/perception/test_backend.py``); the division by the cell size is exact
        b, _, hh, ww = depth.shape
        cells = torch.cat([depth, valid], 1).reshape(b, 2, h, hh // h, w, ww // w).sum((3, 5))
        cells = cells / ((hh // h) * (ww // w))
        mean = cells[:, :1] / cells[:, 1:].clamp_min(1e-3)
    else:
        mean = F.adaptive_avg_pool2d(depth, size) / F.adaptive_avg_pool2d(valid, size).clamp_min(1e-3)
    fx, cx, cy = DEFAULT_K[0, 0], DEFAULT_K[0, 2], DEFAULT_K[1, 2]
    v = (torch.arange(h, dtype=depth.dtype) + 0.5) * (480 / h) - 0.5
    u = (torch.arange(w, dtype=depth.dtype) + 0.5) * (640 / w) - 0.5
    rays = torch.stack(
        [
            ((u[None, :] - cx) / fx).expand(h, w),
            ((v[:, None] - cy) / fx).expand(h, w),
            torch.ones(h, w, dtype=depth.dtype),
        ]
    )
    return rays.unsqueeze(0) * mean


class SegmentationModel(nn.Module):
    """Common interface. Subclasses set ``name``, ``private`` and implement ``forward``.

    ``forward(depth, rgb_ulr, rgb_hr=None)`` takes depth (B, 1, 480, 640) metres,
    rgb_ulr (B, 3, 12, 16) in [0, 1] and returns a dict with ``logits`` and
    ``aux`` (class scores), ``features`` and, for models with an SR branch, ``sr``.
    """

    name = "base"
    private = True  # False: needs high-resolution RGB, not privacy-preserving
    has_sr = False
    feature_dim = 16

    def __init__(self, num_classes: int = NUM_CLASSES):
        super().__init__()
        self.num_classes = num_classes

    @property
    def config(self) -> dict:
        return {"name": self.name, "num_classes": self.num_classes}

    def predict(
        self, depth: np.ndarray, rgb_ulr: np.ndarray, rgb_hr: np.ndarray | None = None, stride: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """One frame (``predict_frame``): probabilities and features at 480x640, or at every
        ``stride``-th pixel of it."""
        self.eval()
        return predict_frame(self, depth, rgb_ulr, rgb_hr, stride)


@torch.inference_mode()
def predict_frame(
    forward, depth: np.ndarray, rgb_ulr: np.ndarray, rgb_hr: np.ndarray | None = None, stride: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """One frame through ``forward`` (a model, or a backend's model: called as
    ``forward(depth, rgb_ulr, rgb_hr)`` on batches of one, returning ``logits`` and ``features``):
    depth (480, 640) m and rgb_ulr uint8 (12, 16, 3) -> (probs float32 (C, H, W), features float32
    (F, H, W)) with (H, W) = (480, 640) at stride 1, else the pixels (stride*i, stride*j) of that
    grid, (ceil(480 / stride), ceil(640 / stride)): what a consumer that reads every stride-th
    pixel needs, without upsampling to the full frame (``upsample_at``)."""
    if depth.shape != (480, 640) or rgb_ulr.shape != (12, 16, 3):
        raise ValueError(
            f"predict expects depth (480, 640) and rgb_ulr (12, 16, 3), got {depth.shape}, {rgb_ulr.shape}"
        )
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    d = torch.from_numpy(np.ascontiguousarray(depth, dtype=np.float32))[None, None]
    r = torch.from_numpy(np.array(rgb_ulr, dtype=np.uint8)).permute(2, 0, 1)[None].float() / 255.0
    hr = None if rgb_hr is None else torch.from_numpy(rgb_hr).permute(2, 0, 1)[None].float() / 255.0
    out = forward(d, r, hr)
    # softmax before upsampling: bilinear weights are convex, so the result still sums
    # to one, and the exponentials are taken at 60x80 instead of 480x640
    probs = torch.softmax(out["logits"], 1)[0]
    feats = out["features"][0]
    if stride == 1:
        size = (480, 640)
        return (
            F.interpolate(probs[None], size=size, mode="bilinear", align_corners=False)[0].numpy(),
            F.interpolate(feats[None], size=size, mode="bilinear", align_corners=False)[0].numpy(),
        )
    return upsample_at(probs.numpy(), stride), upsample_at(feats.numpy(), stride)


def _bilinear_axis(n_in: int, n_out: int, stride: int):
    """Source indices and weights of the output pixels 0, stride, 2 stride, ... of a bilinear
    resize n_in -> n_out (half-pixel centres, as ``F.interpolate(align_corners=False)``)."""
    scale = np.float32(n_in / n_out)
    dst = np.arange(0, n_out, stride, dtype=np.float32)
    src = np.maximum(scale * (dst + np.float32(0.5)) - np.float32(0.5), np.float32(0.0))
    i0 = np.minimum(np.floor(src).astype(np.int64), n_in - 1)
    w1 = np.clip(src - i0.astype(np.float32), 0.0, 1.0).astype(np.float32)
    return i0, i0 + (i0 < n_in - 1), np.float32(1.0) - w1, w1


def upsample_at(x: np.ndarray, stride: int, size: tuple[int, int] = (480, 640)) -> np.ndarray:
    """(K, h, w) -> (K, ceil(H / stride), ceil(W / stride)): the bilinear resize of ``x`` to
    ``size`` (as ``F.interpolate(align_corners=False)``, to within a float32 rounding) at every
    ``stride``-th pixel only. torch has no resize at a subset of the output pixels; this is
    separable, columns first on the small input, so it costs a ninth of the full resize at
    stride 3. ``np.take`` and in-place products rather than fancy indexing: the same
    arithmetic in the same order (the same floats), in 0.37x the time (2.6 against 7.0 ms for
    36 channels of 60x80 at stride 3, one thread)."""
    r0, r1, h0, h1 = _bilinear_axis(x.shape[1], size[0], stride)
    c0, c1, w0, w1 = _bilinear_axis(x.shape[2], size[1], stride)
    cols = np.take(x, c0, axis=2)
    cols *= w0
    other = np.take(x, c1, axis=2)
    other *= w1
    cols += other
    out = np.take(cols, r0, axis=1)
    out *= h0[:, None]
    other = np.take(cols, r1, axis=1)
    other *= h1[:, None]
    out += other
    return out


class Ours(SegmentationModel):
    """The paper's framework: a shared depth encoder; depth-conditioned SR (RRDB + SFT from
    the depth pyramid); an RGB encoder on the SR image fused stage by stage with depth
    (cross-modal weighting), geometry-guided attention at the coarsest stage, ASPP decoder
    and an auxiliary head."""

    name = "ours"
    has_sr = True

    def __init__(self, num_classes: int = NUM_CLASSES, separable: bool = False):
        """separable: the convs at 60x80 and 120x160 (each encoder stage's second conv, the
        decoder's two at the skip, the SR branch's last) depthwise then pointwise, and the
        fusion's modality shares from a 1x1 conv: about half the network's time on one CPU
        thread under ONNX Runtime (issue 13's 25 ms a frame), with 0.63x the parameters."""
        super().__init__(num_classes)
        self.separable = separable
        self.depth_encoder = Encoder(2, WIDTHS, separable=separable)
        self.sr = SRBranch(cond_channels=WIDTHS, separable=separable)
        self.rgb_encoder = Encoder(3, WIDTHS, first_stride=1, separable=separable)
        self.fusion = nn.ModuleList(CrossModalFusion(w, separable) for w in WIDTHS)
        self.attention = GeometryAttention(WIDTHS[3])
        self.decoder = ASPPDecoder(
            WIDTHS[3], WIDTHS[1], num_classes, feature_dim=self.feature_dim, separable=separable
        )
        self.aux = nn.Sequential(conv_bn(WIDTHS[2], 32), nn.Conv2d(32, num_classes, 1))

    @property
    def config(self) -> dict:
        # named only when on: the configs of checkpoints from before the option stay as they were
        return {**super().config, "separable": True} if self.separable else super().config

    def forward(self, depth, rgb_ulr, rgb_hr=None):
        dfeats = self.depth_encoder(depth_input(depth))
        sr, _ = self.sr(rgb_ulr, dfeats)
        x = (sr - RGB_MEAN) / RGB_STD
        fused = []
        for stage, fuse, d in zip(self.rgb_encoder.stages, self.fusion, dfeats, strict=True):
            x = fuse(stage(x), d)
            fused.append(x)
        coarse = self.attention(fused[3], token_points(depth, fused[3].shape[-2:]))
        logits, feats = self.decoder(coarse, fused[1])
        return {"logits": logits, "aux": self.aux(fused[2]), "features": feats, "sr": sr}


class DepthOnly(SegmentationModel):
    """DeepLabV3+-style segmentation from depth alone."""

    name = "depth_only"

    def __init__(self, num_classes: int = NUM_CLASSES):
        super().__init__(num_classes)
        self.encoder = Encoder(2, WIDTHS)
        self.decoder = ASPPDecoder(WIDTHS[3], WIDTHS[1], num_classes, feature_dim=self.feature_dim)
        self.aux = nn.Sequential(conv_bn(WIDTHS[2], 32), nn.Conv2d(32, num_classes, 1))

    def forward(self, depth, rgb_ulr, rgb_hr=None):
        f = self.encoder(depth_input(depth))
        logits, feats = self.decoder(f[3], f[1])
        return {"logits": logits, "aux": self.aux(f[2]), "features": feats}


class UlrOnly(SegmentationModel):
    """SR then segmentation from the 16x12 image alone (like ULRSS): no depth anywhere."""

    name = "ulr_only"
    has_sr = True

    def __init__(self, num_classes: int = NUM_CLASSES):
        super().__init__(num_classes)
        self.sr = SRBranch(cond_channels=None)
        self.encoder = Encoder(3, WIDTHS, first_stride=1)
        self.decoder = ASPPDecoder(WIDTHS[3], WIDTHS[1], num_classes, feature_dim=self.feature_dim)
        self.aux = nn.Sequential(conv_bn(WIDTHS[2], 32), nn.Conv2d(32, num_classes, 1))

    def forward(self, depth, rgb_ulr, rgb_hr=None):
        sr, _ = self.sr(rgb_ulr)
        f = self.encoder((sr - RGB_MEAN) / RGB_STD)
        logits, feats = self.decoder(f[3], f[1])
        return {"logits": logits, "aux": self.aux(f[2]), "features": feats, "sr": sr}


class RGBDFusion(SegmentationModel):
    """A conventional RGB-D fusion network (two encoders, features summed stage by stage,
    like DFormer-style fusion without SR), on 120x160 RGB.

    ``rgb="ulr"``: the 16x12 image upsampled bicubically (privacy-preserving);
    ``rgb="hr"``: the privileged 120x160 image (the non-private reference ``rgbd_hr``).
    """

    name = "rgbd_fusion"

    def __init__(self, num_classes: int = NUM_CLASSES, rgb: str = "ulr"):
        super().__init__(num_classes)
        if rgb not in ("ulr", "hr"):
            raise ValueError(f"rgb must be 'ulr' or 'hr', got {rgb!r}")
        self.rgb = rgb
        self.private = rgb == "ulr"
        self.depth_encoder = Encoder(2, WIDTHS)
        self.rgb_encoder = Encoder(3, WIDTHS, first_stride=1)
        self.mix = nn.ModuleList(conv_bn(w, w, k=1) for w in WIDTHS)
        self.decoder = ASPPDecoder(WIDTHS[3], WIDTHS[1], num_classes, feature_dim=self.feature_dim)
        self.aux = nn.Sequential(conv_bn(WIDTHS[2], 32), nn.Conv2d(32, num_classes, 1))

    @property
    def config(self) -> dict:
        return {**super().config, "rgb": self.rgb}

    def forward(self, depth, rgb_ulr, rgb_hr=None):
        if self.rgb == "hr" and rgb_hr is not None:
            rgb = rgb_hr
        else:  # the 16x12 protocol: bicubic upsampling of the sensor image
            rgb = F.interpolate(rgb_ulr, size=(120, 160), mode="bicubic", align_corners=False).clamp(0, 1)
        dfeats = self.depth_encoder(depth_input(depth))
        x = (rgb - RGB_MEAN) / RGB_STD
        fused = []
        for stage, mix, d in zip(self.rgb_encoder.stages, self.mix, dfeats, strict=True):
            x = mix(stage(x) + d)
            fused.append(x)
        logits, feats = self.decoder(fused[3], fused[1])
        return {"logits": logits, "aux": self.aux(fused[2]), "features": feats}
