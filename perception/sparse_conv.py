"""Submanifold sparse 3D convolution in plain torch, for training on the CPU.

spconv's CPU build runs only the forward pass (its backward calls CUDA), so the
3D refinement network needs a sparse convolution of its own here: gather the
input rows at each kernel offset, multiply by that offset's weights, and
scatter-add into the output rows (``index_select`` and in-place ``index_add_``: the same
sums in the same order as fancy indexing and out-of-place ``index_add``, which copy their
operands, in 0.4x the time; autograd takes both). "Submanifold": outputs exist exactly at the
active input sites, so the sparsity pattern never dilates.
"""

from __future__ import annotations

import itertools

import numpy as np
import torch
from torch import nn

from perception.semantic_map import PACK_LIMIT, pack, unpack


class SparseIndex:
    """A coordinate hash over active voxel coordinates (N, 3): sorted packed keys."""

    def __init__(self, coords: np.ndarray):
        keys = pack(np.asarray(coords))
        self.order = np.argsort(keys, kind="stable")
        self.keys = keys[self.order]
        if len(self.keys) > 1 and (np.diff(self.keys) == 0).any():
            raise ValueError("coordinates must be unique")
        self.coords = np.asarray(coords)

    def lookup(self, coords: np.ndarray) -> np.ndarray:
        """Row of each coordinate, -1 where it is not active."""
        keys = pack(coords)
        pos = np.minimum(np.searchsorted(self.keys, keys), len(self.keys) - 1)
        return np.where(self.keys[pos] == keys, self.order[pos], -1)

    def neighbours(self, offset: tuple[int, int, int]) -> np.ndarray:
        """``lookup(coords + offset)`` for an offset of at most one voxel per axis. Packing adds
        each axis into a field of its own, so away from the fields' ends a neighbour's key is the
        site's key plus one constant: the queries are the sorted keys shifted, still sorted,
        which ``searchsorted`` walks about twice as fast as the same keys in row order."""
        if len(self.coords) == 0 or np.abs(self.coords).max() >= PACK_LIMIT - 1:
            return self.lookup(self.coords + np.asarray(offset))  # a field could carry
        delta = int(pack(np.asarray([offset]))[0] - pack(np.zeros((1, 3), np.int64))[0])
        queries = self.keys + delta
        pos = np.minimum(np.searchsorted(self.keys, queries), len(self.keys) - 1)
        rows = np.empty(len(queries), np.int64)
        rows[self.order] = np.where(self.keys[pos] == queries, self.order[pos], -1)
        return rows


def kernel_maps(index: SparseIndex, kernel_size: int = 3) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """For each kernel offset (x-major order), the (input rows, output rows) it connects, the
    output rows ascending.

    Offset -o links the same pairs of sites as o, the other way round, and comes as many places
    from the end of the order as o from the start: the second half is the first half's pairs
    swapped and sorted, half the lookups' time for the same arrays."""
    r = kernel_size // 2
    offsets = list(itertools.product(range(-r, r + 1), repeat=3))
    maps: list[tuple[np.ndarray, np.ndarray]] = []
    for k, offset in enumerate(offsets):
        if k > len(offsets) // 2:
            src, out = maps[len(offsets) - 1 - k]  # each input row once per offset
            order = np.argsort(src)
            maps.append((out[order], src[order]))
            continue
        src = index.neighbours(offset)
        out = np.flatnonzero(src >= 0)
        maps.append((src[out], out))
    return [(torch.from_numpy(src), torch.from_numpy(out)) for src, out in maps]


class SubMConv3d(nn.Module):
    """out[p] = bias + sum_o W[o] x[p + o] over the active sites p + o (o in the kernel)."""

    def __init__(self, cin: int, cout: int, kernel_size: int = 3, bias: bool = True):
        super().__init__()
        if kernel_size % 2 != 1:
            raise ValueError(f"kernel_size must be odd, got {kernel_size}")
        self.kernel_size = kernel_size
        self.weight = _kernel_weight(kernel_size**3, cin, cout)
        self.bias = nn.Parameter(torch.zeros(cout)) if bias else None

    def forward(self, x: torch.Tensor, maps: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
        if len(maps) != self.kernel_size**3:
            raise ValueError(f"expected {self.kernel_size**3} kernel maps, got {len(maps)}")
        out = x.new_zeros(x.shape[0], self.weight.shape[2])
        centre = len(maps) // 2  # kernel_maps' offset (0, 0, 0): every site to itself, in order
        for k, (w, (src, dst)) in enumerate(zip(self.weight, maps, strict=True)):
            if k == centre:  # the same sums without gathering and scattering every row
                out += x @ w
            elif len(src):
                out.index_add_(0, dst, x.index_select(0, src) @ w)
        return out if self.bias is None else out + self.bias


class Downsample:
    """The coarser level of a sparse grid: voxel ``p`` goes to ``p // 2``; ``parent`` is the
    coarse row of each fine voxel, ``children[k]`` the fine rows at child position k of 2^3
    (grouped once here: every down and up layer of a level reuses them)."""

    def __init__(self, coords: np.ndarray):
        coarse = np.floor_divide(coords, 2)
        # unique packed keys: the rows of ``np.unique(coarse, axis=0)`` in the same (lexicographic)
        # order, in a fifth of the time (packing preserves that order)
        keys, parent = np.unique(pack(coarse), return_inverse=True)
        self.coords = unpack(keys).astype(coarse.dtype)
        rel = coords - 2 * coarse  # in {0, 1}^3
        self.parent = torch.from_numpy(parent.reshape(-1))
        child = rel[:, 0] * 4 + rel[:, 1] * 2 + rel[:, 2]
        self.children = [torch.from_numpy(np.flatnonzero(child == k)) for k in range(8)]


def _kernel_weight(offsets: int, cin: int, cout: int) -> nn.Parameter:
    """One (cin, cout) matrix per kernel offset, initialised as torch's Linear layers are."""
    w = nn.Parameter(torch.empty(offsets, cin, cout))
    nn.init.kaiming_uniform_(w.view(-1, cout).T, a=5**0.5)
    return w


class SparseDown(nn.Module):
    """Stride-2 sparse convolution with a 2^3 kernel: each coarse voxel sums its children,
    each child through the weights of its position."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.weight = _kernel_weight(8, cin, cout)

    def forward(self, x: torch.Tensor, down: Downsample) -> torch.Tensor:
        out = x.new_zeros(len(down.coords), self.weight.shape[2])
        for w, sel in zip(self.weight, down.children, strict=True):
            if len(sel):
                out.index_add_(0, down.parent[sel], x.index_select(0, sel) @ w)
        return out


class SparseUp(nn.Module):
    """The transpose of :class:`SparseDown`: each fine voxel reads its parent through the
    weights of its position (back onto exactly the fine level's voxels)."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.weight = _kernel_weight(8, cin, cout)

    def forward(self, y: torch.Tensor, down: Downsample) -> torch.Tensor:
        out = y.new_zeros(len(down.parent), self.weight.shape[2])
        for w, sel in zip(self.weight, down.children, strict=True):
            if len(sel):
                out.index_add_(0, sel, y.index_select(0, down.parent[sel]) @ w)
        return out
