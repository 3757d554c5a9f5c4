"""Building blocks of the 2D models, sized for a 2-core CPU.

The structure follows the paper (Sec. III): RRDB trunks with Spatial Feature
Transform for depth-conditioned super-resolution, channel- and spatial-wise
cross-modal weighting for stage-wise RGB-D fusion, geometry-guided
self-attention at the coarsest stage, and a DeepLabV3+-style ASPP decoder.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def channel_softmax(x: torch.Tensor) -> torch.Tensor:
    """``torch.softmax(x, 1)``, for the fusion's two modality shares. In an ONNX export it is
    written out as exp(x - max) times the sum's reciprocal: ONNX Runtime's Softmax over a
    non-last axis transposes around its kernel, 4x the time, and for two (or three) channels
    the written-out form gives its floats (``tests/perception/test_backend.py``, on this
    machine's AVX-512 kernels); for eight or more its sums are ordered otherwise."""
    if not torch.onnx.is_in_onnx_export():
        return torch.softmax(x, 1)
    e = torch.exp(x - x.max(1, keepdim=True).values)
    return e * (1 / e.sum(1, keepdim=True))


def conv_bn(cin: int, cout: int, stride: int = 1, k: int = 3) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, k, stride, k // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


def separable_bn(cin: int, cout: int) -> nn.Sequential:
    """A 3x3 conv as a depthwise 3x3 and a pointwise 1x1, each with BN and ReLU (MobileNet's):
    about a ninth of a full 3x3's multiply-adds at these widths, for the stages at 60x80 and
    120x160 that are most of the network's time on a CPU."""
    return nn.Sequential(
        nn.Conv2d(cin, cin, 3, 1, 1, groups=cin, bias=False),
        nn.BatchNorm2d(cin),
        nn.ReLU(inplace=True),
        conv_bn(cin, cout, k=1),
    )


class NarrowConv(nn.Conv2d):
    """A conv with fewer than 8 output channels, computed as 8 and sliced.

    PyTorch's CPU backend (oneDNN) has no fast kernel for 1-7 output channels and
    falls back to a path that is 20-40x slower; 8 channels then slicing is cheaper.
    """

    def __init__(self, cin: int, cout: int, k: int, padding: int = 0):
        super().__init__(cin, max(8, cout), k, 1, padding)
        self.cout = cout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x)[:, : self.cout]


class Encoder(nn.Module):
    """Four-stage CNN: features at strides 1, 2, 4, 8 of its input (a compact stand-in
    for the paper's DAT/ResNet backbones; the hierarchy, not the size, is the point)."""

    def __init__(
        self, cin: int, widths: tuple[int, int, int, int], first_stride: int = 2, separable: bool = False
    ):
        """separable: each stage's second conv is ``separable_bn``."""
        super().__init__()
        w1, w2, w3, w4 = widths
        second = separable_bn if separable else conv_bn
        self.stages = nn.ModuleList(
            [
                nn.Sequential(conv_bn(cin, w1, first_stride), second(w1, w1)),
                nn.Sequential(conv_bn(w1, w2, 2), second(w2, w2)),
                nn.Sequential(conv_bn(w2, w3, 2), second(w3, w3)),
                nn.Sequential(conv_bn(w3, w4, 2), second(w4, w4)),
            ]
        )

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        feats = []
        for stage in self.stages:
            x = stage(x)
            feats.append(x)
        return feats


class SFT(nn.Module):
    """Spatial Feature Transform: F * (1 + gamma) + beta, with gamma and beta predicted
    from a condition map (here: depth features resized to F's resolution)."""

    def __init__(self, channels: int, cond_channels: int):
        super().__init__()
        self.shared = nn.Sequential(nn.Conv2d(cond_channels, 32, 1), nn.LeakyReLU(0.1, inplace=True))
        self.gamma = nn.Conv2d(32, channels, 1)
        self.beta = nn.Conv2d(32, channels, 1)
        for m in (self.gamma, self.beta):  # start as the identity transform
            nn.init.zeros_(m.weight)
            nn.init.zeros_(m.bias)

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        cond = F.interpolate(cond, size=x.shape[-2:], mode="bilinear", align_corners=False)
        h = self.shared(cond)
        return x * (1 + self.gamma(h)) + self.beta(h)


class DenseBlock(nn.Module):
    """Residual dense block (ESRGAN): densely connected convs, scaled residual."""

    def __init__(self, channels: int, growth: int = 16, layers: int = 3):
        super().__init__()
        self.convs = nn.ModuleList(nn.Conv2d(channels + i * growth, growth, 3, 1, 1) for i in range(layers))
        self.fuse = nn.Conv2d(channels + layers * growth, channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        feats = [x]
        for conv in self.convs:
            feats.append(F.leaky_relu(conv(torch.cat(feats, 1)), 0.2))
        return x + 0.2 * self.fuse(torch.cat(feats, 1))


class RRDB(nn.Module):
    """Residual-in-residual dense block: dense blocks inside a scaled residual."""

    def __init__(self, channels: int, blocks: int = 2):
        super().__init__()
        self.body = nn.Sequential(*[DenseBlock(channels) for _ in range(blocks)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + 0.2 * self.body(x)


class SRBranch(nn.Module):
    """Super-resolution of the 16x12 image to the SR resolution (120x160).

    With ``cond_channels`` (depth features, coarse to fine) every RRDB of the
    trunk and every upsampling stage is modulated by SFT from the depth-guidance
    pyramid; without them it is a plain RRDB super-resolver (the ULR-only baseline).
    """

    def __init__(
        self,
        width: int = 32,
        trunk: int = 2,
        cond_channels: tuple[int, ...] | None = None,
        out_size: tuple[int, int] = (120, 160),
        separable: bool = False,
    ):
        """separable: the last upsampling conv, at ``out_size``, is depthwise then pointwise."""
        super().__init__()
        self.out_size = out_size
        self.head = nn.Conv2d(3, width, 3, 1, 1)
        self.trunk = nn.ModuleList(RRDB(width) for _ in range(trunk))
        half = width // 2
        # upsampling: 12x16 -> 24x32 -> 48x64 -> out_size, built in this order: a seed gives the
        # same initial weights as the code the shipped ``ours`` was trained with
        ups = [nn.Conv2d(width, width, 3, 1, 1), nn.Conv2d(width, half, 3, 1, 1)]
        ups.append(
            nn.Sequential(nn.Conv2d(half, half, 3, 1, 1, groups=half), nn.Conv2d(half, half, 1))
            if separable
            else nn.Conv2d(half, half, 3, 1, 1)
        )
        self.ups = nn.ModuleList(ups)
        self.tail = NarrowConv(width // 2, 3, 3, 1)
        self.conditioned = cond_channels is not None
        if self.conditioned:
            c1, c2, c3, c4 = cond_channels
            self.sft_trunk = nn.ModuleList(SFT(width, c4) for _ in range(trunk))
            self.sft_up = nn.ModuleList([SFT(width, c3), SFT(width // 2, c2), SFT(width // 2, c1)])

    def forward(
        self, rgb_ulr: torch.Tensor, depth_feats: list[torch.Tensor] | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns (SR image in [0, 1] at ``out_size``, last feature map)."""
        x = self.head(rgb_ulr)
        for k, block in enumerate(self.trunk):
            x = block(x)
            if self.conditioned:
                x = self.sft_trunk[k](x, depth_feats[3])
        sizes = [(24, 32), (48, 64), self.out_size]
        for k, (conv, size) in enumerate(zip(self.ups, sizes, strict=True)):
            x = F.leaky_relu(conv(F.interpolate(x, size=size, mode="nearest")), 0.2)
            if self.conditioned:
                x = self.sft_up[k](x, depth_feats[2 - k])
        return torch.sigmoid(self.tail(x)), x


class CrossModalFusion(nn.Module):
    """Channel- and spatial-wise cross-modal weighting of RGB and depth features."""

    def __init__(self, channels: int, separable: bool = False):
        """separable: the per-pixel modality shares come from a 1x1 conv, not a 3x3."""
        super().__init__()
        hidden = max(8, channels // 4)
        self.channel = nn.Sequential(
            nn.Linear(2 * channels, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, 2 * channels)
        )
        self.spatial = NarrowConv(2 * channels, 2, 1, 0) if separable else NarrowConv(2 * channels, 2, 3, 1)
        self.out = conv_bn(channels, channels, k=1)

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        b, c = rgb.shape[:2]
        both = torch.cat([rgb, depth], 1)
        w = torch.sigmoid(self.channel(both.mean((2, 3)))).view(b, 2, c, 1, 1)
        s = channel_softmax(self.spatial(both)).unsqueeze(2)  # per-pixel share of each modality
        return self.out(2 * (w[:, 0] * s[:, 0] * rgb + w[:, 1] * s[:, 1] * depth))


class GeometryAttention(nn.Module):
    """Self-attention over the coarsest feature map, biased by 3D geometry: tokens whose
    back-projected points are far apart attend less (a learned Gaussian in metres)."""

    def __init__(self, channels: int, heads: int = 4):
        super().__init__()
        self.heads = heads
        self.qkv = nn.Conv2d(channels, 3 * channels, 1)
        self.proj = nn.Conv2d(channels, channels, 1)
        self.log_sigma = nn.Parameter(torch.tensor(0.0))  # sigma = 1 m at the start
        self.norm = nn.BatchNorm2d(channels)

    def forward(self, x: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        """x (B, C, h, w); points (B, 3, h, w) camera-frame coordinates of each token."""
        b, c, h, w = x.shape
        q, k, v = self.qkv(x).reshape(b, 3, self.heads, c // self.heads, h * w).unbind(1)
        logits = torch.einsum("bhcn,bhcm->bhnm", q, k) / (c // self.heads) ** 0.5
        p = points.flatten(2).transpose(1, 2)  # (B, N, 3)
        dist2 = torch.cdist(p, p).pow(2)
        logits = logits - dist2.unsqueeze(1) / (2 * torch.exp(2 * self.log_sigma))
        out = torch.einsum("bhnm,bhcm->bhcn", torch.softmax(logits, -1), v).reshape(b, c, h, w)
        return x + self.norm(self.proj(out))


class ASPPDecoder(nn.Module):
    """DeepLabV3+ decoder: ASPP on the coarsest features, a low-level skip at stride 4
    of the model input, a classifier, and an embedding head for the 3D map."""

    def __init__(
        self,
        cin: int,
        low_channels: int,
        num_classes: int,
        width: int = 64,
        rates: tuple[int, ...] = (1, 2, 4),
        feature_dim: int = 16,
        separable: bool = False,
    ):
        """separable: the two 3x3 convs at the skip's resolution are ``separable_bn``."""
        super().__init__()
        self.branches = nn.ModuleList(
            [conv_bn(cin, width, k=1)]
            + [
                nn.Sequential(
                    nn.Conv2d(cin, width, 3, 1, r, dilation=r, bias=False),
                    nn.BatchNorm2d(width),
                    nn.ReLU(inplace=True),
                )
                for r in rates[1:]
            ]
        )
        self.pool = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Conv2d(cin, width, 1), nn.ReLU(inplace=True))
        self.project = conv_bn(width * (len(rates) + 1), width, k=1)
        self.low = conv_bn(low_channels, 24, k=1)
        fuse = separable_bn if separable else conv_bn
        self.fuse = nn.Sequential(fuse(width + 24, width), fuse(width, width))
        self.classifier = nn.Conv2d(width, num_classes, 1)
        self.embed = nn.Conv2d(width, feature_dim, 1)

    def forward(self, coarse: torch.Tensor, low: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns (logits, features) at the resolution of ``low``."""
        pooled = F.interpolate(self.pool(coarse), size=coarse.shape[-2:], mode="nearest")
        x = self.project(torch.cat([b(coarse) for b in self.branches] + [pooled], 1))
        x = F.interpolate(x, size=low.shape[-2:], mode="bilinear", align_corners=False)
        x = self.fuse(torch.cat([x, self.low(low)], 1))
        return self.classifier(x), self.embed(x)
