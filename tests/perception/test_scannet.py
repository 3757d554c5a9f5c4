"""The ScanNet frame reader on a tiny scene in ScanNet's exported layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from perception.scannet import ScanNetFrames, nyu40_to_index
from sim.classes import IGNORE, NYU40_IDS

FRAMES = (10, 2)  # written out of order; 10 sorts after 2 as an integer, before it as text
CONSTANT_RGB = (200, 30, 90)


def _pose(i: int) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (i, 0.5, -1.25)
    return pose


def _label_ids() -> np.ndarray:
    """At colour resolution: wall (NYU40 1) top-left, chair (5) bottom-left, id 13 (not a benchmark
    class) on the right; the splits fall between the pixels NEAREST samples at 640x480."""
    label = np.full((968, 1296), 13, dtype=np.uint16)
    label[:484, :648] = 1
    label[484:, :648] = 5
    return label


def _write_scene(root: Path) -> dict[int, np.ndarray]:
    rng = np.random.default_rng(0)
    for sub in ("color", "depth", "label-filt", "pose", "intrinsic"):
        (root / sub).mkdir(parents=True)
    intrinsic = np.array([[577.6, 0, 319.5, 0], [0, 578.7, 239.5, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    np.savetxt(root / "intrinsic" / "intrinsic_depth.txt", intrinsic)
    depths = {}
    for i in FRAMES:
        if i == 2:
            color = np.broadcast_to(np.array(CONSTANT_RGB, dtype=np.uint8), (968, 1296, 3))
        else:
            color = rng.integers(0, 256, (968, 1296, 3), dtype=np.uint8)
        Image.fromarray(np.ascontiguousarray(color)).save(root / "color" / f"{i}.jpg", quality=95)
        depth = rng.integers(0, 8000, (480, 640), dtype=np.uint16)
        depth[:10] = 0
        Image.fromarray(depth).save(root / "depth" / f"{i}.png")
        depths[i] = depth
        Image.fromarray(_label_ids()).save(root / "label-filt" / f"{i}.png")
        np.savetxt(root / "pose" / f"{i}.txt", _pose(i))
    return depths


@pytest.fixture
def scene(tmp_path) -> tuple[Path, dict[int, np.ndarray]]:
    root = tmp_path / "scene0000_00"
    return root, _write_scene(root)


def test_frames_sorted_by_integer_stem(scene):
    frames = ScanNetFrames(scene[0])
    assert len(frames) == 2 and frames.frame_ids == [2, 10]
    assert len(list(frames)) == 2
    with pytest.raises(IndexError):
        frames[2]


def test_frame_contents(scene):
    root, depths = scene
    frames = ScanNetFrames(root)
    for index, i in enumerate(frames.frame_ids):
        f = frames[index]
        assert f["depth"].dtype == np.float32 and f["depth"].shape == (480, 640)
        np.testing.assert_allclose(f["depth"], depths[i] / 1000.0, rtol=1e-6)
        assert (f["depth"][:10] == 0).all()
        assert f["rgb_ulr"].dtype == np.uint8 and f["rgb_ulr"].shape == (12, 16, 3)
        assert f["privileged_rgb"].dtype == np.uint8 and f["privileged_rgb"].shape == (120, 160, 3)
        assert f["pose"].dtype == np.float64
        np.testing.assert_array_equal(f["pose"], _pose(i))
        np.testing.assert_allclose(f["K"], [[577.6, 0, 319.5], [0, 578.7, 239.5], [0, 0, 1]])

        label = f["label"]
        assert label.dtype == np.uint8 and label.shape == (480, 640)
        # NEAREST keeps the regions crisp: wall -> 0, chair -> 4, NYU40 id 13 -> ignore
        assert (label[:240, :320] == 0).all()
        assert (label[240:, :320] == 4).all()
        assert (label[:, 320:] == IGNORE).all()


def test_constant_colour_survives_downsampling(scene):
    f = ScanNetFrames(scene[0])[0]  # frame 2 is one flat colour
    for img in (f["rgb_ulr"], f["privileged_rgb"]):
        assert np.abs(img.astype(int) - CONSTANT_RGB).max() <= 3


def test_nyu40_mapping():
    assert nyu40_to_index(np.array(NYU40_IDS)).tolist() == list(range(20))
    assert nyu40_to_index(np.array([0, 13, 40, 41, 65535])).tolist() == [IGNORE] * 5


def test_missing_folder_names_path(scene):
    root, _ = scene
    (root / "intrinsic" / "intrinsic_depth.txt").unlink()
    with pytest.raises(FileNotFoundError, match="intrinsic_depth.txt"):
        ScanNetFrames(root)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        ScanNetFrames(root.parent / "nowhere")


def test_missing_frame_file_names_path(scene):
    root, _ = scene
    (root / "label-filt" / "10.png").unlink()
    frames = ScanNetFrames(root)
    frames[0]
    with pytest.raises(FileNotFoundError, match="10.png"):
        frames[1]


def test_bad_files_raise_value_error(scene, tmp_path):
    root, _ = scene
    (root / "pose" / "2.txt").write_text("1 0 0\n0 1 0\n0 0 1\n")
    with pytest.raises(ValueError, match="2.txt"):
        ScanNetFrames(root)[0]
    Image.fromarray(np.zeros((240, 320), dtype=np.uint16)).save(root / "depth" / "10.png")
    with pytest.raises(ValueError, match="10.png"):
        ScanNetFrames(root)[1]
    empty = tmp_path / "empty"
    for sub in ("color", "depth", "label-filt", "pose", "intrinsic"):
        (empty / sub).mkdir(parents=True)
    np.savetxt(empty / "intrinsic" / "intrinsic_depth.txt", np.eye(4))
    with pytest.raises(ValueError, match="depth"):
        ScanNetFrames(empty)


def test_raw_label_ids_map_through_the_tsv(scene, tmp_path):
    root, _ = scene
    tsv = tmp_path / "scannetv2-labels.combined.tsv"
    # raw ScanNet ids 1 -> NYU40 1 (wall), 5 -> NYU40 5 (chair), 13 -> NYU40 3 (cabinet)
    tsv.write_text("id\traw_category\tnyu40id\n1\twall\t1\n5\tchair\t5\n13\tkitchen cabinets\t3\n")
    label = ScanNetFrames(root, label_map=tsv)[0]["label"]
    assert set(np.unique(label)) == {0, 4, 2}


def test_import_scannet_scenes_into_a_dataset(scene, tmp_path):
    from perception.datasets import PRIVILEGED_FIELD, FrameDataset
    from perception.scannet import import_scenes

    root, _ = scene
    summary = import_scenes([root], tmp_path / "ds", "val", every=1)
    assert summary == {"split": "val", "out": str(tmp_path / "ds"), "scenes": 1, "frames": 2}
    ds = FrameDataset(tmp_path / "ds", privileged=True)
    f = ds[0]
    assert f["depth"].shape == (480, 640) and f["rgb_ulr"].shape == (12, 16, 3)
    assert f[PRIVILEGED_FIELD].shape == (120, 160, 3) and ds.seeds == [0]
    with pytest.raises(ValueError, match="sceneXXXX_YY"):
        import_scenes([tmp_path], tmp_path / "bad", "val")
