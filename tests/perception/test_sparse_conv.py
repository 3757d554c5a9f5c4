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


def test_matches_spconv_forward():
    spconv = pytest.importorskip("spconv.pytorch")
    rng = np.random.default_rng(2)
    coords = _active(rng, n=120, size=8)
    torch.manual_seed(2)
    conv = SubMConv3d(4, 6)
    x = torch.randn(len(coords), 4)
    ours = conv(x, kernel_maps(SparseIndex(coords)))
    # spconv's CPU path asserts on a bias: compare without it and add ours afterwards
    ref_conv = spconv.SubMConv3d(4, 6, 3, bias=False, indice_key="subm")
    with torch.no_grad():  # spconv 2.x stores (cout, kx, ky, kz, cin)
        ref_conv.weight.copy_(conv.weight.view(3, 3, 3, 4, 6).permute(4, 0, 1, 2, 3))
    indices = torch.from_numpy(np.concatenate([np.zeros((len(coords), 1)), coords], 1).astype(np.int32))
    # spconv's multi-threaded CPU path differs run to run on a few outputs here (a race; one
    # thread is stable), so the reference runs on one thread
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        ref = ref_conv(spconv.SparseConvTensor(x, indices, [8, 8, 8], 1))
    finally:
        torch.set_num_threads(threads)
    # submanifold: outputs at exactly the input sites (match rows by coordinate, not by order)
    out_coords = ref.indices[:, 1:].numpy()
    assert sorted(map(tuple, out_coords)) == sorted(map(tuple, coords))
    rows = SparseIndex(coords).lookup(out_coords)
    torch.testing.assert_close(ours[torch.from_numpy(rows)], ref.features + conv.bias, atol=1e-5, rtol=1e-5)


def test_down_and_up_match_dense_strided_convs():
    from perception.sparse_conv import Downsample, SparseDown, SparseUp

    rng = np.random.default_rng(3)
    coords = _active(rng, n=70, size=6)
    torch.manual_seed(3)
    down, up = SparseDown(3, 4).double(), SparseUp(4, 3).double()
    links = Downsample(coords)
    x = torch.randn(len(coords), 3, dtype=torch.float64)
    y = down(x, links)
    dense = torch.zeros(1, 3, 6, 6, 6, dtype=torch.float64)
    dense[0, :, coords[:, 0], coords[:, 1], coords[:, 2]] = x.T
    w = down.weight.detach().view(2, 2, 2, 3, 4).permute(4, 3, 0, 1, 2)
    ref = F.conv3d(dense, w, stride=2)[0]
    c = links.coords
    torch.testing.assert_close(y, ref[:, c[:, 0], c[:, 1], c[:, 2]].T)
    # up: the transposed conv of the coarse map, read back at the fine voxels
    coarse = torch.zeros(1, 4, 3, 3, 3, dtype=torch.float64)
    coarse[0, :, c[:, 0], c[:, 1], c[:, 2]] = y.detach().T
    wt = up.weight.detach().view(2, 2, 2, 4, 3).permute(3, 4, 0, 1, 2)  # (cin, cout, kx, ky, kz)
    ref_up = F.conv_transpose3d(coarse, wt, stride=2)[0]
    torch.testing.assert_close(up(y.detach(), links), ref_up[:, coords[:, 0], coords[:, 1], coords[:, 2]].T)


def test_the_coarse_level_is_np_uniques_rows_in_its_order():
    """``Downsample`` groups packed keys; the coarse voxels and each fine voxel's parent are
    ``np.unique(coords // 2, axis=0)``'s, in the same order, negative coordinates included."""
    from perception.sparse_conv import Downsample

    rng = np.random.default_rng(5)
    coords = np.unique(rng.integers(-40, 40, size=(3000, 3)), axis=0)
    rng.shuffle(coords)
    links = Downsample(coords)
    ref, parent = np.unique(np.floor_divide(coords, 2), axis=0, return_inverse=True)
    np.testing.assert_array_equal(links.coords, ref)
    np.testing.assert_array_equal(links.parent.numpy(), parent.reshape(-1))


def test_neighbours_are_the_lookup_of_the_shifted_sites():
    import itertools

    from perception.semantic_map import PACK_LIMIT

    rng = np.random.default_rng(3)
    coords = _active(rng, n=150, size=8) - 4  # negative coordinates too
    # sites whose neighbours' keys a shift would carry into another axis's field
    edge = np.array([[0, 1, PACK_LIMIT - 1], [0, 2, -PACK_LIMIT], [PACK_LIMIT - 2, 0, 0], [0, 0, 0]])
    for c in (coords, edge):  # at the packing's ends the shift would carry: the lookup is used
        index = SparseIndex(c)
        for offset in itertools.product((-1, 0, 1), repeat=3):
            expected = index.lookup(c + np.asarray(offset))
            np.testing.assert_array_equal(index.neighbours(offset), expected)
        assert (index.neighbours((0, 0, 0)) == np.arange(len(c))).all()
