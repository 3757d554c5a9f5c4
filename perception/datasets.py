"""Frame datasets on disk: one compressed shard per scene and a manifest.

Layout of a dataset directory::

    manifest.json          format, split, scene seeds, shards, sensor and scene settings
    scene_000123.npz       the frames of scene 123

Each shard holds, for its N frames: ``depth_mm`` uint16 (N, 480, 640) (ScanNet's
millimetres, 0 invalid), ``rgb_ulr`` uint8 (N, 12, 16, 3), ``label`` uint8
(N, 480, 640) (0..19, 255 ignore), ``pose`` (N, 4, 4) camera-to-world, ``K``
(N, 3, 3) and ``scene_seed``. Training sets also carry ``privileged_rgb`` uint8
(N, 120, 160, 3): the colour target of the super-resolution branch, and the
high-resolution input of the non-private reference models. It is the only field
above 16x12 and is named so that nothing reads it by accident; datasets written
with ``privileged=False`` (for deployment) do not have it.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.scenes.export import atomic_write_bytes

FORMAT_VERSION = 1
PRIVILEGED_FIELD = "privileged_rgb"
PUBLIC_FIELDS = ("depth_mm", "rgb_ulr", "label", "pose", "K")
#: what ``perception.evaluate.evaluate`` gives a colour model as its colour input (the modality
#: ablation): each frame's own, a flat grey, another frame's
COLOUR_INPUTS = ("own", "grey", "other")
#: (height, width) of the privileged RGB target: the resolution the SR branch reconstructs
SR_SHAPE = (120, 160)


def depth_to_mm(depth: np.ndarray) -> np.ndarray:
    """Metric float depth to uint16 millimetres (0 stays invalid, clipped at 65.535 m)."""
    return np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16)


def mm_to_depth(depth_mm: np.ndarray) -> np.ndarray:
    return depth_mm.astype(np.float32) / 1000.0


@dataclass
class Manifest:
    """What a dataset directory holds; ``shards`` lists finished scenes in order."""

    split: str
    seeds: list[int]
    frames_per_scene: int
    privileged: bool
    settings: dict
    shards: list[dict]

    @property
    def frames(self) -> int:
        return sum(s["frames"] for s in self.shards)

    @property
    def done_seeds(self) -> set[int]:
        return {s["seed"] for s in self.shards}

    def to_json(self) -> str:
        return json.dumps(
            {
                "format": FORMAT_VERSION,
                "split": self.split,
                "seeds": self.seeds,
                "frames_per_scene": self.frames_per_scene,
                "privileged": self.privileged,
                "settings": self.settings,
                "shards": self.shards,
            },
            indent=1,
            sort_keys=True,
        )

    @classmethod
    def load(cls, directory: Path) -> Manifest:
        path = Path(directory) / "manifest.json"
        if not path.is_file():
            raise FileNotFoundError(f"no dataset manifest at {path}")
        d = json.loads(path.read_text())
        if d.get("format") != FORMAT_VERSION:
            raise ValueError(f"{path}: dataset format {d.get('format')!r} is not {FORMAT_VERSION}")
        return cls(d["split"], d["seeds"], d["frames_per_scene"], d["privileged"], d["settings"], d["shards"])


class ShardWriter:
    """Writes a dataset one scene at a time; re-opening a directory resumes it.

    A shard is written to a temporary file and renamed, then the manifest is
    rewritten the same way, so an interrupted run loses at most the scene it
    was rendering and never leaves a half-written file behind.
    """

    def __init__(
        self,
        directory: Path,
        split: str,
        seeds: list[int],
        frames_per_scene: int,
        privileged: bool,
        settings: dict,
    ):
        self.dir = Path(directory)
        if (self.dir / "manifest.json").exists():
            m = Manifest.load(self.dir)
            mine = (split, frames_per_scene, privileged, settings)
            theirs = (m.split, m.frames_per_scene, m.privileged, m.settings)
            if mine != theirs:
                raise ValueError(
                    f"{self.dir} holds a different dataset (split/frames/privileged/settings "
                    f"{theirs}); use another --out to make a new one"
                )
            m.seeds = sorted(set(m.seeds) | set(seeds))
            self.manifest = m
        else:
            self.manifest = Manifest(split, sorted(seeds), frames_per_scene, privileged, settings, [])

    def pending(self, seeds: list[int], fingerprints: dict[int, str] | None = None) -> list[int]:
        """Seeds still to render: not on disk, or (given ``fingerprints``, seed -> a digest of
        the scene as generated now) rendered from a scene that has since changed."""
        have = {s["seed"]: s.get("scene") for s in self.manifest.shards}
        return [
            s for s in seeds if s not in have or (fingerprints is not None and have[s] != fingerprints[s])
        ]

    def write_scene(self, seed: int, frames: dict[str, np.ndarray], fingerprint: str | None = None) -> None:
        fields = PUBLIC_FIELDS + ((PRIVILEGED_FIELD,) if self.manifest.privileged else ())
        missing = [f for f in fields if f not in frames]
        extra = [f for f in frames if f not in fields]
        if missing or extra:
            raise ValueError(f"scene {seed}: missing fields {missing}, unexpected fields {extra}")
        name = f"scene_{seed:06d}.npz"
        buf = io.BytesIO()
        np.savez_compressed(buf, scene_seed=np.int64(seed), **frames)
        atomic_write_bytes(self.dir / name, buf.getvalue())
        n = len(frames["depth_mm"])
        self.manifest.shards = [s for s in self.manifest.shards if s["seed"] != seed]
        shard = {"file": name, "seed": seed, "frames": int(n)}
        if fingerprint is not None:
            shard["scene"] = fingerprint
        self.manifest.shards.append(shard)
        self.manifest.shards.sort(key=lambda s: s["seed"])
        atomic_write_bytes(self.dir / "manifest.json", self.manifest.to_json().encode())


class FrameDataset:
    """Random access to the frames of a dataset directory (shards loaded on first use).

    ``privileged=True`` also returns the privileged RGB target; by default it is
    never read, so deployment code cannot depend on it.
    """

    def __init__(self, directory: Path, privileged: bool = False):
        self.dir = Path(directory)
        self.manifest = Manifest.load(self.dir)
        if privileged and not self.manifest.privileged:
            raise ValueError(f"{self.dir} was written without the privileged RGB field")
        self.privileged = privileged
        self._index = [(k, i) for k, s in enumerate(self.manifest.shards) for i in range(s["frames"])]
        self._cache: dict[int, dict[str, np.ndarray]] = {}

    def __len__(self) -> int:
        return len(self._index)

    @property
    def seeds(self) -> list[int]:
        return [s["seed"] for s in self.manifest.shards]

    def _shard(self, k: int) -> dict[str, np.ndarray]:
        if k not in self._cache:
            path = self.dir / self.manifest.shards[k]["file"]
            with np.load(path) as z:
                keys = PUBLIC_FIELDS + ((PRIVILEGED_FIELD,) if self.privileged else ())
                self._cache[k] = {f: z[f] for f in keys}
                self._cache[k]["scene_seed"] = z["scene_seed"]
        return self._cache[k]

    def __getitem__(self, i: int) -> dict[str, np.ndarray]:
        k, j = self._index[i]
        s = self._shard(k)
        out = {f: s[f][j] for f in PUBLIC_FIELDS}
        out["depth"] = mm_to_depth(out.pop("depth_mm"))
        out["scene_seed"] = int(s["scene_seed"])
        if self.privileged:
            out[PRIVILEGED_FIELD] = s[PRIVILEGED_FIELD][j]
        return out

    def __iter__(self) -> Iterator[dict[str, np.ndarray]]:
        for i in range(len(self)):
            yield self[i]


def check_disjoint(*datasets: FrameDataset) -> None:
    """Raise ``ValueError`` when two datasets share a scene seed (splits must not overlap)."""
    for a in range(len(datasets)):
        for b in range(a + 1, len(datasets)):
            common = set(datasets[a].seeds) & set(datasets[b].seeds)
            if common:
                raise ValueError(
                    f"{datasets[a].dir} and {datasets[b].dir} share scene seeds {sorted(common)[:10]}"
                )


def parse_seeds(text: str, flag: str = "--seeds") -> list[int]:
    """``"0-99"`` or ``"3,5,9"`` or ``"0-9,20-29"`` -> sorted unique seeds; errors name ``flag``."""
    seeds: set[int] = set()
    try:
        for part in text.split(","):
            if "-" in part:
                a, b = (int(x) for x in part.split("-", 1))
                if b < a:
                    raise ValueError
                seeds.update(range(a, b + 1))
            else:
                seeds.add(int(part))
    except ValueError:
        raise ValueError(f"{flag}: expected 'A-B' or comma-separated integers, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise ValueError(f"{flag}: need non-negative seeds, got {text!r}")
    return sorted(seeds)
