"""Frame datasets: shards, manifest, resume, splits, the privileged field."""

from __future__ import annotations

import numpy as np
import pytest

from envs.datagen import generate_dataset
from perception.datasets import PRIVILEGED_FIELD, FrameDataset, Manifest, check_disjoint, parse_seeds


def test_frames_have_the_documented_fields(tiny_dataset):
    ds = FrameDataset(tiny_dataset)
    assert len(ds) == 6 and ds.seeds == [500, 501]
    f = ds[0]
    assert f["depth"].shape == (480, 640) and f["depth"].dtype == np.float32
    assert f["rgb_ulr"].shape == (12, 16, 3) and f["rgb_ulr"].dtype == np.uint8
    assert f["label"].shape == (480, 640) and set(np.unique(f["label"])) <= set(range(20)) | {255}
    assert f["pose"].shape == (4, 4) and f["K"].shape == (3, 3)
    assert PRIVILEGED_FIELD not in f  # not read unless asked for
    hr = FrameDataset(tiny_dataset, privileged=True)[0][PRIVILEGED_FIELD]
    assert hr.shape == (120, 160, 3)
    # depth is stored as uint16 millimetres
    with np.load(tiny_dataset / "scene_000500.npz") as z:
        assert z["depth_mm"].dtype == np.uint16


def test_generation_is_deterministic_and_resumable(tmp_path, tiny_dataset):
    generate_dataset(tmp_path, [500], 3, "train", progress=False)
    with np.load(tmp_path / "scene_000500.npz") as a, np.load(tiny_dataset / "scene_000500.npz") as b:
        for k in ("depth_mm", "rgb_ulr", "label", "pose"):
            assert np.array_equal(a[k], b[k])
    before = (tmp_path / "scene_000500.npz").stat().st_mtime_ns
    summary = generate_dataset(tmp_path, [500, 501], 3, "train", progress=False)
    assert summary["rendered_now"] == 1 and summary["frames"] == 6  # only the new scene was rendered
    assert (tmp_path / "scene_000500.npz").stat().st_mtime_ns == before
    assert Manifest.load(tmp_path).seeds == [500, 501]


def test_a_shard_of_a_scene_that_changed_is_rendered_again(tmp_path):
    import json

    generate_dataset(tmp_path, [500, 501], 1, "train", progress=False)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert all(len(s["scene"]) == 16 for s in manifest["shards"])
    manifest["shards"][0]["scene"] = "rendered-before"  # as if the generator had changed since
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    summary = generate_dataset(tmp_path, [500, 501], 1, "train", progress=False)
    assert summary["rendered_now"] == 1 and summary["frames"] == 2


def test_resume_refuses_a_different_dataset(tmp_path):
    generate_dataset(tmp_path, [500], 2, "train", progress=False)
    with pytest.raises(ValueError, match="different dataset"):
        generate_dataset(tmp_path, [501], 3, "train", progress=False)


def test_public_dataset_has_no_privileged_field(tmp_path):
    generate_dataset(tmp_path, [500], 2, "deploy", privileged=False, progress=False)
    with np.load(tmp_path / "scene_000500.npz") as z:
        assert PRIVILEGED_FIELD not in z.files
        for name in z.files:  # nothing above 16x12 in colour
            if z[name].ndim == 4 and z[name].shape[-1] == 3:
                assert z[name].shape[1:3] == (12, 16), name
    with pytest.raises(ValueError, match="privileged"):
        FrameDataset(tmp_path, privileged=True)


def test_splits_must_be_disjoint(tmp_path, tiny_dataset):
    generate_dataset(tmp_path, [501], 1, "val", progress=False)
    with pytest.raises(ValueError, match="share scene seeds"):
        check_disjoint(FrameDataset(tiny_dataset), FrameDataset(tmp_path))


@pytest.mark.parametrize(("text", "seeds"), [("0-3", [0, 1, 2, 3]), ("5,2,2", [2, 5]), ("0-1,7", [0, 1, 7])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a-b", "5-2", "-3"])
def test_parse_seeds_rejects(text):
    with pytest.raises(ValueError, match="--seeds"):
        parse_seeds(text)


def test_missing_manifest_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="manifest"):
        FrameDataset(tmp_path)
