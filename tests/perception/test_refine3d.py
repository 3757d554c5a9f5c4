"""The 3D refinement network and its training loop (on synthetic lifted maps)."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch

from perception.refine3d import Geometry, RefineNet, refine, voxel_inputs
from perception.semantic_map import SemanticMap
from perception.train3d import (
    Train3DArgs,
    _cache_dir,
    crop,
    export_refiner,
    load_refiner,
    mirror,
    train3d,
)

K = np.array([[577.870605, 0.0, 319.5], [0.0, 577.870605, 239.5], [0.0, 0.0, 1.0]])


def _noisy_map(seed: int) -> tuple[SemanticMap, np.ndarray]:
    """A wall (x = 2) whose upper half is class 0 and lower half class 5, seen through
    noisy probabilities that favour the true class only slightly."""
    rng = np.random.default_rng(seed)
    pose = np.array([[0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 1.0], [0, 0, 0, 1]], float)
    depth = np.full((480, 640), 2.0, np.float32)
    truth = np.where(np.arange(480)[:, None] < 240, 0, 5) * np.ones((1, 640), int)
    m = SemanticMap()
    for _ in range(2):
        p = rng.random((20, 480, 640)).astype(np.float32)
        p[truth, np.arange(480)[:, None], np.arange(640)[None]] += 0.3
        p /= p.sum(0)
        m.integrate(depth, K, pose, p, rng.standard_normal((16, 480, 640)).astype(np.float32))
        m.fuse_view(depth, K, pose, p)
    target = np.where(m.points()[:, 2] > 1.0, 0, 5).astype(np.uint8)
    return m, target


@pytest.mark.parametrize("variant", ["full", "nolift"])
def test_untrained_refinement_returns_its_input_probabilities(variant):
    m, _ = _noisy_map(0)
    torch.manual_seed(0)
    p = refine(RefineNet(variant), m)
    source = m.probabilities("lifted" if variant == "full" else "fused")
    np.testing.assert_allclose(p, source, atol=2e-3)  # up to the log's 1e-4 floor
    assert p.shape == (len(m), 20)


def test_mirror_flips_coordinates_and_normals():
    m, target = _noisy_map(0)
    v = voxel_inputs(m) | {"target": target}
    w = mirror(v, 1)
    assert np.array_equal(w["coords"][:, 1], -v["coords"][:, 1] - 1)
    assert np.array_equal(w["coords"][:, [0, 2]], v["coords"][:, [0, 2]])
    assert len(np.unique(w["coords"], axis=0)) == len(v["coords"])
    Geometry(w["coords"])  # still a valid sparse structure


def test_crop_keeps_one_square_of_every_per_voxel_array():
    m, target = _noisy_map(0)
    v = voxel_inputs(m) | {"target": target}
    c = crop(v, 10, np.random.default_rng(0))
    assert 0 < len(c["coords"]) < len(v["coords"])
    assert all(len(a) == len(c["coords"]) for a in c.values())
    span = c["coords"][:, :2].max(0) - c["coords"][:, :2].min(0)
    assert (span < 10).all()


def _write_cache(root, seeds, style="classic"):
    for s in seeds:
        m, target = _noisy_map(s)
        buf = io.BytesIO()
        np.savez_compressed(buf, **(voxel_inputs(m) | {"target": target}))
        path = _cache_dir(root, "ours", style) / f"scene_{s:06d}.npz"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(buf.getvalue())


def test_training_learns_resumes_and_exports(tmp_path):
    # shifted-style maps only (not the default): a run that read another style's cache would
    # survey the scenes
    _write_cache(tmp_path / "cache", [1, 2, 3], style="shifted")
    assert _cache_dir(tmp_path / "cache", "ours") == _cache_dir(
        tmp_path / "cache", "ours", "home"
    )  # the default
    classic = _cache_dir(tmp_path / "cache", "ours", "classic")  # named as before styles existed
    assert classic != _cache_dir(tmp_path / "cache", "ours") and "-" not in classic.name.split("ours-", 1)[1]
    args = dict(
        out=str(tmp_path / "run"),
        train_seeds=(1, 2),
        val_seeds=(3,),
        cache=str(tmp_path / "cache"),
        epochs=6,
        lr=5e-3,
        width=8,
        style="shifted",
    )
    result = train3d(Train3DArgs(**args), progress=False)
    last = result["last"]
    # the noisy input is often wrong; the refined map, smoothing over the wall, is better
    assert last["val_miou"] > last["val_miou_input"]
    log = (tmp_path / "run" / "log.csv").read_text().splitlines()
    assert len(log) == 7 and log[0].startswith("epoch,loss")
    # resuming a finished run trains nothing more; other arguments are refused
    again = train3d(Train3DArgs(**args), progress=False)
    assert again["last"] == last
    with pytest.raises(ValueError, match="other arguments"):
        train3d(Train3DArgs(**(args | {"lr": 1e-3})), progress=False)
    ckpt = torch.load(tmp_path / "run" / "last.pt", weights_only=True)
    del ckpt["args"]["style"]  # as written before styles existed: resumes as classic
    torch.save(ckpt, tmp_path / "run" / "last.pt")
    assert train3d(Train3DArgs(**(args | {"style": "classic"})), progress=False)["last"] == last
    ckpt["args"]["style"] = "shifted"
    torch.save(ckpt, tmp_path / "run" / "last.pt")
    info = export_refiner(tmp_path / "run", tmp_path / "refine3d.pt")
    assert info["epochs"] == 6 and info["train_seeds"] == "1-2" and info["style"] == "shifted"
    net, meta = load_refiner(tmp_path / "refine3d.pt")
    assert meta["net"]["width"] == 8 and not net.training


def test_overlapping_splits_are_refused(tmp_path):
    with pytest.raises(ValueError, match="overlap"):
        train3d(Train3DArgs(out=str(tmp_path), train_seeds=(1, 2), val_seeds=(2,)), progress=False)
