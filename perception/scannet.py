"""Reader for ScanNet's exported 2D frames, under the paper's HR-depth + ULR-RGB protocol.

A scene folder as written by ScanNet's SensReader / 2D export scripts::

    color/<i>.jpg                     1296x968 RGB
    depth/<i>.png                     640x480 uint16 millimetres (0 = invalid)
    label-filt/<i>.png                uint16 NYU40 ids, at colour resolution
    pose/<i>.txt                      4x4 camera-to-world
    intrinsic/intrinsic_depth.txt     4x4, top-left 3x3 is the depth camera's K

ScanNet's colour and depth are registered once the colour is resized to the
depth size, so colour and labels are brought to 640x480 first; the model's
RGB input is then the 16x12 bicubic downsample of that image.
"""

from __future__ import annotations

import operator
from collections.abc import Sequence
from pathlib import Path
from typing import TypedDict

import numpy as np
from PIL import Image

from sim.classes import IGNORE, NYU40_IDS

DEPTH_SIZE = (640, 480)  # (width, height), as PIL sizes go
ULR_SIZE = (16, 12)
PRIVILEGED_SIZE = (160, 120)
DEPTH_SCALE = 1000.0  # ScanNet depth PNGs hold millimetres

# NYU40 id -> 0..19 for the benchmark classes, IGNORE for every other id
_NYU40_TO_INDEX = np.full(2**16, IGNORE, dtype=np.uint8)
_NYU40_TO_INDEX[list(NYU40_IDS)] = np.arange(len(NYU40_IDS), dtype=np.uint8)


class ScanNetFrame(TypedDict):
    """One frame: model inputs (``depth``, ``rgb_ulr``), ``label`` and geometry.

    ``privileged_rgb`` (160x120) is the super-resolution training target only:
    it is never a model input at inference, where only 16x12 RGB is available.
    """

    depth: np.ndarray  # float32 (480, 640), metres, 0 = invalid
    rgb_ulr: np.ndarray  # uint8 (12, 16, 3)
    label: np.ndarray  # uint8 (480, 640), 0..19 or 255
    pose: np.ndarray  # float64 (4, 4) camera-to-world
    K: np.ndarray  # float64 (3, 3) depth intrinsics
    privileged_rgb: np.ndarray  # uint8 (120, 160, 3)


def _require(path: Path) -> Path:
    if not path.exists():
        raise FileNotFoundError(f"missing ScanNet file or folder: {path}")
    return path


def _load_matrix(path: Path) -> np.ndarray:
    try:
        m = np.loadtxt(_require(path), dtype=np.float64)
    except ValueError as e:
        raise ValueError(f"cannot parse a matrix from {path}: {e}") from None
    if m.shape != (4, 4):
        raise ValueError(f"expected a 4x4 matrix in {path}, got shape {m.shape}")
    return m


def nyu40_to_index(labels: np.ndarray) -> np.ndarray:
    """Map NYU40 ids to the 20 benchmark indices (0..19), every other id to 255."""
    return _NYU40_TO_INDEX[np.asarray(labels, dtype=np.uint16)]


def load_label_map(path: Path) -> np.ndarray:
    """Raw ScanNet label id -> NYU40 id lookup from ``scannetv2-labels.combined.tsv``."""
    import csv

    lut = np.zeros(2**16, dtype=np.uint16)  # unknown raw ids -> 0 (unlabelled) -> ignore
    with open(_require(path), newline="") as f:
        rows = csv.DictReader(f, delimiter="\t")
        if rows.fieldnames is None or not {"id", "nyu40id"} <= set(rows.fieldnames):
            raise ValueError(
                f"{path}: expected the columns 'id' and 'nyu40id' of scannetv2-labels.combined.tsv"
            )
        for row in rows:
            lut[int(row["id"])] = int(row["nyu40id"])
    return lut


def import_scenes(
    scene_dirs: list[Path], out: Path, split: str, every: int = 1, label_map: Path | None = None
) -> dict:
    """Convert exported ScanNet scenes into a privnav dataset directory (one shard per
    scene, keyed by its number: scene0123_01 -> 12301), so ``train2d`` and ``eval2d``
    run on real data under the same protocol."""
    import re

    from perception.datasets import PRIVILEGED_FIELD, ShardWriter, depth_to_mm

    keys = {}
    for d in scene_dirs:
        m = re.fullmatch(r"scene(\d{4})_(\d{2})", Path(d).name)
        if m is None:
            raise ValueError(f"{d}: expected a ScanNet scene folder named sceneXXXX_YY")
        keys[int(m.group(1)) * 100 + int(m.group(2))] = Path(d)
    writer = ShardWriter(out, split, sorted(keys), 0, True, {"source": "scannet", "every": every})
    for key in writer.pending(sorted(keys)):
        frames = ScanNetFrames(keys[key], label_map)
        picked = [frames[i] for i in range(0, len(frames), every)]
        writer.write_scene(
            key,
            {
                "depth_mm": np.stack([depth_to_mm(f["depth"]) for f in picked]),
                "rgb_ulr": np.stack([f["rgb_ulr"] for f in picked]),
                "label": np.stack([f["label"] for f in picked]),
                "pose": np.stack([f["pose"] for f in picked]),
                "K": np.stack([f["K"] for f in picked]),
                PRIVILEGED_FIELD: np.stack([f["privileged_rgb"] for f in picked]),
            },
        )
    return {
        "split": split,
        "out": str(out),
        "scenes": len(writer.manifest.shards),
        "frames": writer.manifest.frames,
    }


class ScanNetFrames(Sequence[ScanNetFrame]):
    """The frames of one exported ScanNet scene; frame ids are the sorted integer stems of ``depth/``.

    Folders and the intrinsics are checked on construction, a frame's files
    when it is read; missing ones raise ``FileNotFoundError`` naming the path.
    ScanNet marks frames with failed tracking by ``-inf`` poses: they are
    returned as stored.
    """

    def __init__(self, scene_dir: Path | str, label_map: Path | str | None = None) -> None:
        """``label_map``: ScanNet's ``scannetv2-labels.combined.tsv``, for exports whose
        ``label-filt`` images hold raw ScanNet label ids rather than NYU40 ids."""
        self.scene_dir = Path(scene_dir)
        self._raw_to_nyu40 = None if label_map is None else load_label_map(Path(label_map))
        for sub in ("color", "depth", "label-filt", "pose"):
            _require(self.scene_dir / sub)
        self.K = _load_matrix(self.scene_dir / "intrinsic" / "intrinsic_depth.txt")[:3, :3].copy()
        depth_dir = self.scene_dir / "depth"
        self.frame_ids: list[int] = sorted(int(p.stem) for p in depth_dir.glob("*.png") if p.stem.isdigit())
        if not self.frame_ids:
            raise ValueError(f"no <integer>.png depth frames in {depth_dir}")

    def __len__(self) -> int:
        return len(self.frame_ids)

    def __getitem__(self, index: int) -> ScanNetFrame:  # type: ignore[override]
        """The frame at position ``index`` (not frame id) of :attr:`frame_ids`."""
        i = self.frame_ids[operator.index(index)]  # IndexError past the end ends iteration
        d = self.scene_dir

        depth_path = _require(d / "depth" / f"{i}.png")
        with Image.open(depth_path) as im:
            depth_mm = np.asarray(im)
        if depth_mm.shape != DEPTH_SIZE[::-1] or depth_mm.dtype != np.uint16:
            raise ValueError(
                f"expected a {DEPTH_SIZE[0]}x{DEPTH_SIZE[1]} uint16 depth image in {depth_path}, "
                f"got shape {depth_mm.shape} dtype {depth_mm.dtype}"
            )

        with Image.open(_require(d / "color" / f"{i}.jpg")) as im:
            rgb = im.convert("RGB").resize(DEPTH_SIZE, Image.BICUBIC)
        with Image.open(_require(d / "label-filt" / f"{i}.png")) as im:
            # NEAREST: ids are categories, interpolating them would invent classes
            label_ids = np.asarray(im.convert("I").resize(DEPTH_SIZE, Image.NEAREST))

        return ScanNetFrame(
            depth=depth_mm.astype(np.float32) / np.float32(DEPTH_SCALE),
            rgb_ulr=np.asarray(rgb.resize(ULR_SIZE, Image.BICUBIC)),
            label=nyu40_to_index(label_ids if self._raw_to_nyu40 is None else self._raw_to_nyu40[label_ids]),
            pose=_load_matrix(d / "pose" / f"{i}.txt"),
            K=self.K.copy(),
            privileged_rgb=np.asarray(rgb.resize(PRIVILEGED_SIZE, Image.BICUBIC)),
        )
