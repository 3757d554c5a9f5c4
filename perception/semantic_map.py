"""SemanticMap: per-frame 2D predictions lifted into one sparse metric voxel map.

Two ways in, as in the paper:

* ``integrate`` (feature lifting): every valid pixel (every ``stride``-th) is
  back-projected and assigned to its voxel, which accumulates what the paper
  keeps per voxel: mean and variance of the 2D features, mean class
  probability, entropy, per-class votes (agreement = share of views whose
  argmax is the voxel's), observation statistics (count, viewing-angle cosine,
  distance), geometry (normal, height above the floor), the 16x12 colour at the
  pixel; a voxel is valid once observed.
* ``fuse_view`` (the 3D baselines' fusion): a view's probabilities are projected
  onto the voxels it sees and averaged with weights from prediction confidence,
  depth consistency (a voxel off the observed surface, e.g. behind it, is
  occluded and gets nothing) and viewing angle.

Storage is hashed and sparse: rows are appended as voxels are first seen, and a
sorted index of packed voxel coordinates finds them, so memory grows with the
observed surface, not with the room's volume.
"""

from __future__ import annotations

import numpy as np
import torch

from sim.classes import IGNORE, NUM_CLASSES

_BITS = 21  # per axis: +-2^20 voxels (+-52 km at 5 cm)
_OFFSET = 1 << (_BITS - 1)


def pack(ijk: np.ndarray) -> np.ndarray:
    """(N, 3) integer voxel coordinates -> (N,) int64 keys."""
    v = ijk.astype(np.int64) + _OFFSET
    return (v[:, 0] << (2 * _BITS)) | (v[:, 1] << _BITS) | v[:, 2]


def unpack(keys: np.ndarray) -> np.ndarray:
    mask = (1 << _BITS) - 1
    return np.stack([(keys >> (2 * _BITS)) & mask, (keys >> _BITS) & mask, keys & mask], 1) - _OFFSET


def camera_normals(points: np.ndarray) -> np.ndarray:
    """Unit normals (H, W, 3) of an organised camera-frame point image, facing the camera
    (central differences inside, one-sided at the image border)."""
    dx = np.gradient(points, axis=1)
    dy = np.gradient(points, axis=0)
    n = np.cross(dy, dx)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 1e-12)
    flip = (n * points).sum(-1) > 0
    n[flip] *= -1
    return n


class SemanticMap:
    """Sparse voxel map of semantic observations (world frame, z up, metres).

    voxel_size: voxel edge. num_classes, feature_dim: sizes of the 2D outputs.
    max_depth: farther pixels are not integrated (depth noise grows with z^2).
    stride: integrate every ``stride``-th pixel per axis (at stride 2 a 5 cm voxel
    at 3 m still gets several pixels; more adds time, not information).
    floor_z: floor height, for the height-above-floor statistic.
    """

    def __init__(
        self,
        voxel_size: float = 0.05,
        num_classes: int = NUM_CLASSES,
        feature_dim: int = 16,
        max_depth: float = 6.0,
        stride: int = 2,
        floor_z: float = 0.0,
    ):
        if voxel_size <= 0 or max_depth <= 0 or stride < 1:
            raise ValueError(
                f"need voxel_size > 0, max_depth > 0, stride >= 1; got {voxel_size}, {max_depth}, {stride}"
            )
        self.voxel_size, self.max_depth, self.stride, self.floor_z = voxel_size, max_depth, stride, floor_z
        self.num_classes, self.feature_dim = num_classes, feature_dim
        c, f = num_classes, feature_dim
        self._widths = {
            "count": 1,
            "prob": c,
            "votes": c,
            "entropy": 1,
            "feat": f,
            "feat_sq": f,
            "cos": 1,
            "dist": 1,
            "normal": 3,
            "color": 3,
            "point": 3,
            "fused_w": 1,
            "fused_prob": c,
        }
        self._store = {k: torch.zeros(0, n) for k, n in self._widths.items()}  # the sums, with spare rows
        self._keys = np.zeros(0, np.int64)  # row order
        self._sorted_keys = np.zeros(0, np.int64)
        self._sorted_rows = np.zeros(0, np.int64)

    # ------------------------------------------------------------------ storage
    def __len__(self) -> int:
        return len(self._keys)

    @property
    def nbytes(self) -> int:
        """Memory held by the map's arrays."""
        return sum(t.numel() for t in self._store.values()) * 4 + 3 * self._keys.nbytes

    @property
    def _f(self) -> dict[str, torch.Tensor]:
        """The per-voxel sums, as views of the used rows."""
        n = len(self._keys)
        return {k: t[:n] for k, t in self._store.items()}

    @property
    def keys(self) -> np.ndarray:
        return self._keys

    def _lookup(self, keys: np.ndarray) -> np.ndarray:
        """Row of each key, -1 where the map does not hold it."""
        pos = np.searchsorted(self._sorted_keys, keys)
        pos_c = np.minimum(pos, max(len(self._sorted_keys) - 1, 0))
        hit = (
            (pos < len(self._sorted_keys)) & (self._sorted_keys[pos_c] == keys)
            if len(self)
            else (np.zeros(len(keys), bool))
        )
        return np.where(hit, self._sorted_rows[pos_c] if len(self) else -1, -1)

    def _rows(self, unique_keys: np.ndarray) -> np.ndarray:
        """Rows of sorted unique keys, appending the keys the map has not seen."""
        rows = self._lookup(unique_keys)
        new = rows < 0
        if new.any():
            fresh = unique_keys[new]
            n0 = len(self._keys)
            ids = np.arange(n0, n0 + len(fresh))
            rows[new] = ids
            self._keys = np.concatenate([self._keys, fresh])
            at = np.searchsorted(self._sorted_keys, fresh)
            self._sorted_keys = np.insert(self._sorted_keys, at, fresh)
            self._sorted_rows = np.insert(self._sorted_rows, at, ids)
            needed = n0 + len(fresh)
            capacity = next(iter(self._store.values())).shape[0]
            if needed > capacity:  # grow geometrically: appending per frame would copy every frame
                capacity = max(needed, 2 * capacity, 1024)
                for k, t in self._store.items():
                    grown = torch.zeros(capacity, t.shape[1])
                    grown[:n0] = t[:n0]
                    self._store[k] = grown
        return rows

    # ------------------------------------------------------------------ integration
    def integrate(
        self,
        depth: np.ndarray,
        K: np.ndarray,
        pose: np.ndarray,
        probs: np.ndarray,
        features: np.ndarray | None = None,
        rgb_ulr: np.ndarray | None = None,
    ) -> int:
        """Lift one frame: depth (H, W) m, K 3x3, pose 4x4 camera-to-world, probs (C, H, W),
        optional features (F, H, W) and rgb_ulr (12, 16, 3). Returns the pixels integrated."""
        h, w = depth.shape
        if probs.shape != (self.num_classes, h, w):
            raise ValueError(f"probs must be ({self.num_classes}, {h}, {w}), got {probs.shape}")
        if features is not None and features.shape != (self.feature_dim, h, w):
            raise ValueError(f"features must be ({self.feature_dim}, {h}, {w}), got {features.shape}")
        s = self.stride
        d = depth[::s, ::s].astype(np.float32)
        v_img, u_img = np.mgrid[0:h:s, 0:w:s].astype(np.float32)
        cam_img = np.stack([(u_img - K[0, 2]) / K[0, 0] * d, (v_img - K[1, 2]) / K[1, 1] * d, d], -1)
        valid = (d > 0) & (d < self.max_depth)
        if not valid.any():
            return 0
        cam = cam_img[valid]
        normals = camera_normals(cam_img)[valid]
        v, u = v_img[valid].astype(np.int64), u_img[valid].astype(np.int64)
        rot, t = pose[:3, :3].astype(np.float32), pose[:3, 3].astype(np.float32)
        world = cam @ rot.T + t
        ray = cam / np.linalg.norm(cam, axis=1, keepdims=True)
        keys, inverse = np.unique(pack(np.floor(world / self.voxel_size)), return_inverse=True)
        rows = torch.from_numpy(self._rows(keys)[inverse])
        p = torch.from_numpy(np.ascontiguousarray(probs[:, v, u].T, dtype=np.float32))
        m, c = p.shape
        add = self._add
        add("count", rows, torch.ones(m, 1))
        add("prob", rows, p)
        self._store["votes"].view(-1).index_add_(0, rows * c + p.argmax(1), torch.ones(m))
        add("entropy", rows, -torch.special.xlogy(p, p).sum(1, keepdim=True))
        if features is not None:
            f = torch.from_numpy(np.ascontiguousarray(features[:, v, u].T, dtype=np.float32))
            add("feat", rows, f)
            add("feat_sq", rows, f * f)
        add("cos", rows, torch.from_numpy(np.abs((normals * ray).sum(1, keepdims=True))))
        add("dist", rows, torch.from_numpy(cam[:, 2:3].copy()))
        add("normal", rows, torch.from_numpy(normals @ rot.T))
        add("point", rows, torch.from_numpy(world))
        if rgb_ulr is not None:
            by, bx = h // rgb_ulr.shape[0], w // rgb_ulr.shape[1]
            add("color", rows, torch.from_numpy(rgb_ulr[v // by, u // bx].astype(np.float32) / 255.0))
        return m

    def _add(self, name: str, rows: torch.Tensor, values: torch.Tensor) -> None:
        self._store[name].index_add_(0, rows, values.float())

    def fuse_view(
        self,
        depth: np.ndarray,
        K: np.ndarray,
        pose: np.ndarray,
        probs: np.ndarray,
        tolerance: float | None = None,
    ) -> int:
        """Project the map's voxels into one view and fuse its probabilities into the voxels it
        sees: within ``tolerance`` (default one voxel) of the observed depth at their pixel.
        Weight = confidence (max probability) x |cos| of the viewing angle. Returns voxels updated."""
        if len(self) == 0:
            return 0
        tol = self.voxel_size if tolerance is None else tolerance
        h, w = depth.shape
        centres = self.centres()
        inv = np.linalg.inv(pose)
        cam = centres @ inv[:3, :3].T + inv[:3, 3]
        z = cam[:, 2]
        zs = np.maximum(z, 1e-6)
        u = np.round(cam[:, 0] / zs * K[0, 0] + K[0, 2]).astype(np.int64)
        v = np.round(cam[:, 1] / zs * K[1, 1] + K[1, 2]).astype(np.int64)
        idx = np.flatnonzero((z > 1e-3) & (u >= 0) & (u < w) & (v >= 0) & (v < h))
        observed = depth[v[idx], u[idx]]
        idx = idx[(observed > 0) & (np.abs(observed - z[idx]) <= tol)]  # occlusion / free-space test
        if len(idx) == 0:
            return 0
        p = torch.from_numpy(np.ascontiguousarray(probs[:, v[idx], u[idx]].T, dtype=np.float32))
        normal = self._f["normal"][idx].numpy().astype(np.float64)
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9)
        ray = cam[idx] / np.linalg.norm(cam[idx], axis=1, keepdims=True)
        cos = np.abs((normal * (ray @ inv[:3, :3])).sum(1))  # ray back in world frame
        weight = p.max(1).values * torch.from_numpy(np.clip(cos, 0.1, 1.0)).float()
        rows = torch.from_numpy(idx)
        self._add("fused_w", rows, weight[:, None])
        self._add("fused_prob", rows, weight[:, None] * p)
        return len(idx)

    # ------------------------------------------------------------------ queries
    def _mean(self, name: str) -> np.ndarray:
        return (self._f[name] / self._f["count"].clamp_min(1.0)).numpy()

    def probabilities(self, source: str = "lifted") -> np.ndarray:
        """(N, C) class probabilities: ``lifted`` (mean over integrated pixels) or ``fused``
        (the baselines' weighted projection). Rows sum to one; uniform where nothing was fused."""
        if source == "lifted":
            p = self._f["prob"]
        elif source == "fused":
            p = self._f["fused_prob"]
        else:
            raise ValueError(f"source must be 'lifted' or 'fused', got {source!r}")
        total = p.sum(1, keepdim=True)
        uniform = torch.full_like(p, 1.0 / self.num_classes)
        return torch.where(total > 0, p / total.clamp_min(1e-12), uniform).numpy()

    def labels(self, source: str = "lifted") -> np.ndarray:
        """(N,) class per voxel; 255 where the source holds nothing for it."""
        held = (self._f["count"] if source == "lifted" else self._f["fused_w"])[:, 0] > 0
        return np.where(held.numpy(), self.probabilities(source).argmax(1), IGNORE).astype(np.uint8)

    def centres(self) -> np.ndarray:
        """(N, 3) voxel centres (world)."""
        return (unpack(self._keys) + 0.5) * self.voxel_size

    def points(self) -> np.ndarray:
        """(N, 3) mean observed surface point per voxel (world)."""
        return self._mean("point")

    def statistics(self) -> dict[str, np.ndarray]:
        """Per-voxel statistics of the lifted observations."""
        count = self._f["count"][:, 0].numpy()
        feat = self._mean("feat")
        normal = self._f["normal"].numpy()
        return {
            "count": count,
            "prob_mean": self._mean("prob"),
            "entropy": self._mean("entropy")[:, 0],
            "agreement": self._f["votes"].max(1).values.numpy() / np.maximum(count, 1.0),
            "feat_mean": feat,
            "feat_var": np.maximum(self._mean("feat_sq") - feat**2, 0.0),
            "view_cos": self._mean("cos")[:, 0],
            "distance": self._mean("dist")[:, 0],
            "normal": normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-9),
            "height": self.points()[:, 2] - self.floor_z,
            "color": self._mean("color"),
            "valid": count > 0,
        }

    def query(self, cls: int, source: str = "lifted") -> np.ndarray:
        """Indices of the voxels labelled ``cls``."""
        return np.flatnonzero(self.labels(source) == cls)

    def write_ply(self, path, source: str = "lifted") -> None:
        """The map as a PLY point cloud: mean surface points in ScanNet colours, ``label`` attribute."""
        from perception.reconstruction import write_semantic_ply

        write_semantic_ply(self.points(), self.labels(source), path)

    def topdown(
        self, resolution: float = 0.05, source: str = "lifted"
    ) -> tuple[np.ndarray, tuple[float, float]]:
        """Top-down class map for navigation: per cell the label of the highest labelled
        voxel; rows run from +y (top) to -y as in an image. Returns (labels, xy of the
        lower-left cell's corner)."""
        lab = self.labels(source)
        keep = lab != IGNORE
        if not keep.any():
            return np.full((1, 1), IGNORE, np.uint8), (0.0, 0.0)
        c, lab = self.centres()[keep], lab[keep]
        x0, y0 = c[:, 0].min() - resolution / 2, c[:, 1].min() - resolution / 2
        col = ((c[:, 0] - x0) / resolution).astype(int)
        row = ((c[:, 1] - y0) / resolution).astype(int)
        out = np.full((row.max() + 1, col.max() + 1), IGNORE, np.uint8)
        order = np.argsort(c[:, 2])  # higher voxels written last win
        out[row[order], col[order]] = lab[order]
        return out[::-1], (float(x0), float(y0))
