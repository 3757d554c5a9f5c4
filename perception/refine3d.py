"""Learned 3D refinement: a feature adapter and a sparse residual 3D U-Net over the map.

Inputs per occupied voxel (``voxel_inputs``):

* ``full``: the adapter A(F2D) on the lifted 2D features (mean and variance of the
  frozen 2D model's features over the voxel's pixels) plus the lifted statistics
  (mean probability, entropy, agreement, viewing angle, distance, normal, height,
  16x12 colour, log count). The adapter is a per-voxel MLP applied after lifting:
  lifting averages, so a linear layer commutes with it, and the voxel has far
  fewer rows than its pixels.
* ``nolift`` (ablation "without feature lifting"): only the baselines' fused
  probabilities and the voxel geometry.

The U-Net (submanifold convs at each of three levels, stride-2 down and up,
skip connections, residual blocks) predicts a correction to the log of the
voxel's input probabilities, so an untrained correction leaves the map as it
was: ``logits = log p_in + delta``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from perception.semantic_map import SemanticMap, unpack
from perception.sparse_conv import Downsample, SparseDown, SparseIndex, SparseUp, SubMConv3d, kernel_maps
from sim.classes import NUM_CLASSES

VARIANTS = ("full", "nolift")
FEATURE_DIM = 16
STAT_DIM = NUM_CLASSES + 1 + 1 + 1 + 1 + 3 + 1 + 3 + 1  # see voxel_inputs


def voxel_inputs(m: SemanticMap) -> dict[str, np.ndarray]:
    """What the refinement reads from a map, as float32 arrays (everything a cache needs)."""
    st = m.statistics()
    stats = np.concatenate(
        [
            st["prob_mean"],
            st["entropy"][:, None],
            st["agreement"][:, None],
            st["view_cos"][:, None],
            st["distance"][:, None] / 5.0,
            st["normal"],
            st["height"][:, None] / 2.0,
            st["color"],
            np.log1p(st["count"])[:, None] / 5.0,
        ],
        1,
    )
    return {
        "coords": unpack(m.keys).astype(np.int32),
        "features": np.concatenate([st["feat_mean"], np.sqrt(st["feat_var"])], 1).astype(np.float32),
        "stats": stats.astype(np.float32),
        "fused": m.probabilities("fused").astype(np.float32),
        "lifted": st["prob_mean"].astype(np.float32),
    }


class Geometry:
    """The sparse structure of one map at every level (built once per map, reused by
    every layer): kernel maps for the submanifold convs and the down/up links."""

    def __init__(self, coords: np.ndarray, levels: int = 3):
        self.maps, self.downs = [], []
        c = np.asarray(coords, np.int64)
        for level in range(levels):
            self.maps.append(kernel_maps(SparseIndex(c)))
            if level < levels - 1:
                d = Downsample(c)
                self.downs.append(d)
                c = d.coords


class _Block(nn.Module):
    """Residual block: two submanifold convs with batch norm."""

    def __init__(self, ch: int):
        super().__init__()
        self.c1, self.c2 = SubMConv3d(ch, ch, bias=False), SubMConv3d(ch, ch, bias=False)
        self.n1, self.n2 = nn.BatchNorm1d(ch), nn.BatchNorm1d(ch)

    def forward(self, x, maps):
        y = torch.relu(self.n1(self.c1(x, maps)))
        return torch.relu(x + self.n2(self.c2(y, maps)))


class RefineNet(nn.Module):
    """Adapter + sparse residual U-Net -> per-voxel logits (N, C)."""

    def __init__(self, variant: str = "full", width: int = 32, adapter_dim: int = 24):
        super().__init__()
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
        self.variant, self.width, self.adapter_dim = variant, width, adapter_dim
        if variant == "full":
            self.adapter = nn.Sequential(
                nn.Linear(2 * FEATURE_DIM, adapter_dim), nn.ReLU(), nn.Linear(adapter_dim, adapter_dim)
            )
            cin = adapter_dim + STAT_DIM
        else:
            self.adapter = None
            cin = NUM_CLASSES + 4  # fused probabilities, normal, height
        ch = (width, int(1.5 * width), 2 * width)
        self.stem = nn.Linear(cin, ch[0])
        self.enc = nn.ModuleList(_Block(c) for c in ch)
        self.down = nn.ModuleList(SparseDown(ch[i], ch[i + 1]) for i in range(2))
        self.up = nn.ModuleList(SparseUp(ch[i + 1], ch[i]) for i in range(2))
        self.dec = nn.ModuleList(_Block(ch[i]) for i in range(2))
        self.head = nn.Linear(ch[0], NUM_CLASSES)
        nn.init.zeros_(self.head.weight)  # start from the input probabilities
        nn.init.zeros_(self.head.bias)

    def inputs(self, v: dict[str, np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
        """(network input, log of the probabilities it refines) from ``voxel_inputs``."""
        if self.variant == "full":
            adapted = self.adapter(torch.from_numpy(v["features"]))
            x = torch.cat([adapted, torch.from_numpy(v["stats"])], 1)
            base = v["lifted"]
        else:
            s = torch.from_numpy(v["stats"])
            geometry = s[:, NUM_CLASSES + 4 : NUM_CLASSES + 8]  # normal, height
            x = torch.cat([torch.from_numpy(v["fused"]), geometry], 1)
            base = v["fused"]
        return x, torch.log(torch.from_numpy(base).clamp_min(1e-4))

    def forward(self, v: dict[str, np.ndarray], geometry: Geometry) -> torch.Tensor:
        x, base = self.inputs(v)
        x = torch.relu(self.stem(x))
        skips = []
        for level, block in enumerate(self.enc):
            x = block(x, geometry.maps[level])
            if level < 2:
                skips.append(x)
                x = self.down[level](x, geometry.downs[level])
        for level in (1, 0):
            x = self.up[level](x, geometry.downs[level]) + skips[level]
            x = self.dec[level](x, geometry.maps[level])
        return base + self.head(x)

    def config(self) -> dict:
        return {"variant": self.variant, "width": self.width, "adapter_dim": self.adapter_dim}


@torch.no_grad()
def refine(net: RefineNet, m: SemanticMap) -> np.ndarray:
    """(N, C) refined class probabilities of a map's voxels."""
    net.eval()
    v = voxel_inputs(m)
    logits = net(v, Geometry(v["coords"]))
    return torch.softmax(logits, 1).numpy()
