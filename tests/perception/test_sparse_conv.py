"""The torch submanifold sparse conv against a dense conv3d, and its gradients."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from perception.sparse_conv import SparseIndex, SubMConv3d, kernel_maps


def _active(rng, n=60, size=6):
    cells = rng.choice(size**3, n, replace=False)
    return np.stack(np.unravel_index(cells, (size,) * 3), 1)


def test_matches_a_dense_conv_at_the_active_sites():
    rng = np.random.default_rng(0)
    coords = _active(rng)
    torch.manual_seed(0)
    conv = SubMConv3d(4, 5).double()
    x = torch.randn(len(coords), 4, dtype=torch.float64)
    out = conv(x, kernel_maps(SparseIndex(coords)))
    # dense reference: inactive sites are zero, read the output back at the active sites
    dense = torch.zeros(1, 4, 6, 6, 6, dtype=torch.float64)
    dense[0, :, coords[:, 0], coords[:, 1], coords[:, 2]] = x.T
    w = conv.weight.detach().view(3, 3, 3, 4, 5).permute(4, 3, 0, 1, 2)  # (cout, cin, kx, ky, kz)
    ref = F.conv3d(dense, w, conv.bias.detach(), padding=1)[0, :, coords[:, 0], coords[:, 1], coords[:, 2]].T
    torch.testing.assert_close(out, ref, atol=1e-10, rtol=1e-10)


def test_gradients_match_finite_differences():
    rng = np.random.default_rng(1)
    coords = _active(rng, n=12, size=3)
    torch.manual_seed(1)
    conv = SubMConv3d(2, 3).double()
    maps = kernel_maps(SparseIndex(coords))
    x = torch.randn(len(coords), 2, dtype=torch.float64, requires_grad=True)
    weight = conv.weight.detach().clone().requires_grad_(True)

    def f(inp, w):
        return torch.func.functional_call(conv, {"weight": w, "bias": conv.bias}, (inp, maps))

    assert torch.autograd.gradcheck(f, (x, weight))


def test_duplicate_coordinates_are_refused():
    with pytest.raises(ValueError, match="unique"):
        SparseIndex(np.array([[0, 0, 0], [0, 0, 0]]))
