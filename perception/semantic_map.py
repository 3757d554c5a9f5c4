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
PACK_LIMIT = 1 << (_BITS - 1)  # |coordinate| below this packs (each axis its own field)


def pack(ijk: np.ndarray) -> np.ndarray:
    """(N, 3) integer voxel coordinates -> (N,) int64 keys."""
    v = ijk.astype(np.int64) + PACK_LIMIT
    return (v[:, 0] << (2 * _BITS)) | (v[:, 1] << _BITS) | v[:, 2]


def unpack(keys: np.ndarray) -> np.ndarray:
    mask = (1 << _BITS) - 1
    return np.stack([(keys >> (2 * _BITS)) & mask, (keys >> _BITS) & mask, keys & mask], 1) - PACK_LIMIT


def depth_normals(depth: np.ndarray, rays: np.ndarray, valid: np.ndarray, K: np.ndarray, step: int = 1):
    """Unit camera-frame normals (M, 3) at the ``valid`` pixels of a depth grid (a boolean
    mask, or the mask's flat indices in ascending order), facing the camera. ``rays``
    (H, W, 3) are the grid's z = 1 rays, ``step`` its pixel spacing.

    P = z r with r = ((u - cx) / fx, (v - cy) / fy, 1), so dP/du = z_u r + z (1/fx, 0, 0)
    and dP/dv = z_v r + z (0, 1/fy, 0): the normal is their cross product, from two
    single-channel depth gradients (central differences, one-sided at the border)
    evaluated only where needed, instead of gradients of a 3-channel point image.
    """
    z_v, z_u = np.gradient(depth)
    idx = np.flatnonzero(valid) if valid.dtype == bool else valid
    # gathers by flat index: a boolean mask's gather is several times slower (the same values)
    z, zu, zv = np.take(depth, idx), np.take(z_u, idx) / step, np.take(z_v, idx) / step
    r = np.take(rays.reshape(-1, 3), idx, axis=0)
    rx, ry = r[:, 0], r[:, 1]
    a = (zu * rx + z / np.float32(K[0, 0]), zu * ry, zu)  # dP/du
    b = (zv * rx, zv * ry + z / np.float32(K[1, 1]), zv)  # dP/dv
    n = np.stack([b[1] * a[2] - b[2] * a[1], b[2] * a[0] - b[0] * a[2], b[0] * a[1] - b[1] * a[0]], 1)
    n /= np.maximum(np.sqrt(np.einsum("ij,ij->i", n, n)), 1e-12)[:, None]
    facing = n[:, 0] * rx + n[:, 1] * ry + n[:, 2] > 0  # n . ray, ray = (rx, ry, 1)
    n[facing] *= -1
    return n


def _argmax0(x: np.ndarray) -> np.ndarray:
    """argmax over axis 0 of a (C, M) array as a running maximum over its rows: numpy's
    ``argmax(0)`` (and torch's) walk the array with stride M and are several times slower."""
    best, arg = x[0].copy(), np.zeros(x.shape[1], np.int64)
    for k in range(1, len(x)):
        better = x[k] > best
        best[better] = x[k][better]
        arg[better] = k
    return arg


def _take_columns(x: np.ndarray, columns: torch.Tensor) -> np.ndarray:
    """``np.take(x, columns, axis=1)`` of a 2D array, C-contiguous as that is (the sums over
    classes below depend on the layout): torch's ``index_select``, in 0.7x the time (numpy's
    fancy indexing is faster still, but lays the result out column-major)."""
    return torch.from_numpy(np.ascontiguousarray(x)).index_select(1, columns).numpy()


class SemanticMap:
    """Sparse voxel map of semantic observations (world frame, z up, metres).

    voxel_size: voxel edge. num_classes, feature_dim: sizes of the 2D outputs.
    max_depth: farther pixels are not integrated (depth noise grows with z^2).
    stride: integrate every ``stride``-th pixel per axis (at stride 3 a 5 cm voxel
    still gets about 3 x 3 pixels of a view 3 m away; more adds time, little information).
    floor_z: floor height, for the height-above-floor statistic.
    """

    def __init__(
        self,
        voxel_size: float = 0.05,
        num_classes: int = NUM_CLASSES,
        feature_dim: int = 16,
        max_depth: float = 6.0,
        stride: int = 3,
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
        # one tensor of per-voxel sums (spare rows at the end), a column range per field: a
        # frame is then lifted by a single index_add_ instead of one per field
        self._cols, start = {}, 0
        for k, n in self._widths.items():
            self._cols[k] = slice(start, start + n)
            start += n
        self._lifted_width = self._cols["point"].stop  # fields integrate() fills (fused_* follow)
        self._data = torch.zeros(0, start)
        self._ray_cache = None
        self._keys = np.zeros(0, np.int64)  # row order
        self._sorted_keys = np.zeros(0, np.int64)
        self._sorted_rows = np.zeros(0, np.int64)

    # ------------------------------------------------------------------ storage
    def __len__(self) -> int:
        return len(self._keys)

    @property
    def nbytes(self) -> int:
        """Memory held by the map's arrays."""
        return self._data.numel() * 4 + 3 * self._keys.nbytes

    @property
    def _f(self) -> dict[str, torch.Tensor]:
        """The per-voxel sums, as views of the used rows."""
        n = len(self._keys)
        return {k: self._data[:n, c] for k, c in self._cols.items()}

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
            capacity = self._data.shape[0]
            if needed > capacity:  # grow geometrically: appending per frame would copy every frame
                grown = torch.zeros(max(needed, 2 * capacity, 1024), self._data.shape[1])
                grown[:n0] = self._data[:n0]
                self._data = grown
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
        optional features (F, H, W) and rgb_ulr (12, 16, 3). Returns the pixels integrated.
        probs and features may also be given at the integrated pixels only, (C, ceil(H / stride),
        ceil(W / stride)) (``predict(..., stride=m.stride)``), as only those are read."""
        h, w = depth.shape
        s = self.stride
        grid = (h, w) if probs.shape[1:] == (h, w) else (-(-h // s), -(-w // s))
        if probs.shape != (self.num_classes, *grid):
            raise ValueError(f"probs must be ({self.num_classes}, {h}, {w}) or strided, got {probs.shape}")
        if features is not None and features.shape != (self.feature_dim, *grid):
            raise ValueError(f"features must be ({self.feature_dim}, *{grid}), got {features.shape}")
        px = self._backproject(depth, K, pose, normals=True)
        if px is None:
            return 0
        keys, v, u, cam, world, normals = px
        # Sum the frame's pixels per voxel first (sort by voxel, then segment sums over
        # channel-major rows), and only then add the few thousand voxel rows to the map:
        # building a pixels x fields matrix instead costs several times more memory traffic.
        order = np.argsort(keys)  # grouping only: no need for a stable sort
        sorted_keys = np.take(keys, order)  # np.take rather than fancy indexing: the same, faster
        starts = np.flatnonzero(np.r_[True, sorted_keys[1:] != sorted_keys[:-1]])
        voxel = np.cumsum(np.r_[0, sorted_keys[1:] != sorted_keys[:-1]])  # per sorted pixel
        rows = self._rows(sorted_keys[starts])
        v, u = np.take(v, order), np.take(u, order)
        flat = v * w + u if grid == (h, w) else (v // s) * grid[1] + u // s
        c, m = self.num_classes, len(keys)

        def seg(x: np.ndarray) -> np.ndarray:  # (k, M) per pixel -> (k, U) per voxel
            return np.add.reduceat(x, starts, axis=1)

        columns = torch.from_numpy(flat)
        p = _take_columns(probs.reshape(c, -1), columns).astype(np.float32, copy=False)
        votes = np.bincount(voxel * c + _argmax0(p), minlength=len(starts) * c).reshape(-1, c).T
        entropy = torch.special.entr(torch.from_numpy(p)).sum(0).numpy()
        if features is None:
            feat = np.zeros((2 * self.feature_dim, len(starts)), np.float32)
        else:
            f = _take_columns(features.reshape(self.feature_dim, -1), columns).astype(np.float32, copy=False)
            feat = np.concatenate([seg(f), seg(f * f)])
        if rgb_ulr is None:
            colour = np.zeros((3, len(starts)), np.float32)
        else:
            by, bx = h // rgb_ulr.shape[0], w // rgb_ulr.shape[1]
            row, col = v // by, u // bx
            if row.max() >= rgb_ulr.shape[0] or col.max() >= rgb_ulr.shape[1]:
                raise ValueError(f"rgb_ulr {rgb_ulr.shape[:2]} does not tile a {h}x{w} depth frame")
            cell = row * rgb_ulr.shape[1] + col
            colour = seg(np.take(rgb_ulr.reshape(-1, 3), cell, axis=0).T.astype(np.float32) / 255.0)
        cam, normals = np.take(cam, order, axis=0), np.take(normals, order, axis=0)
        ray_len = np.sqrt(np.einsum("ij,ij->i", cam, cam))
        geometry = np.concatenate(
            [
                np.abs(np.einsum("ij,ij->i", normals, cam) / ray_len)[None],  # viewing-angle cosine
                cam[:, 2][None],  # distance along the optical axis
                (normals @ pose[:3, :3].T.astype(np.float32)).T,  # world-frame normal
            ]
        )
        sums = np.concatenate(
            [
                np.diff(np.r_[starts, m])[None].astype(np.float32),  # count
                seg(p),
                votes.astype(np.float32),
                seg(entropy[None]),
                feat,
                seg(geometry),
                colour,
                seg(np.take(world, order, axis=0).T),
            ]
        )
        self._data[:, : self._lifted_width].index_add_(0, torch.from_numpy(rows), torch.from_numpy(sums.T))
        return m

    def _backproject(self, depth: np.ndarray, K: np.ndarray, pose: np.ndarray, normals: bool = False):
        """The integrated pixels (every ``stride``-th, valid depth) of a frame: (voxel keys,
        v, u, camera-frame points, world points, camera-frame normals or None); None if none."""
        s = self.stride
        d = depth[::s, ::s].astype(np.float32)
        rays, v_img, u_img = self._rays(depth.shape, K)
        cam_img = rays * d[..., None]
        # the valid pixels' flat indices, gathered with np.take: the same values as a boolean
        # mask's gather, in a fifth of the time
        valid = np.flatnonzero((d > 0) & (d < self.max_depth))
        if len(valid) == 0:
            return None
        cam = np.take(cam_img.reshape(-1, 3), valid, axis=0)
        rot, t = pose[:3, :3].astype(np.float32), pose[:3, 3].astype(np.float32)
        world = cam @ rot.T + t
        keys = pack(np.floor(world / self.voxel_size))
        v, u = np.take(v_img, valid).astype(np.int64), np.take(u_img, valid).astype(np.int64)
        return keys, v, u, cam, world, depth_normals(d, rays, valid, K, s) if normals else None

    def _rays(self, shape: tuple[int, int], K: np.ndarray):
        """Camera rays (z = 1) of the integrated pixels and their (v, u) grids, cached per
        image size and intrinsics (they are the same every frame)."""
        key = (shape, np.asarray(K, np.float64).tobytes())
        if self._ray_cache is None or self._ray_cache[0] != key:
            h, w = shape
            v_img, u_img = np.mgrid[0 : h : self.stride, 0 : w : self.stride].astype(np.float32)
            rays = np.stack(
                [(u_img - K[0, 2]) / K[0, 0], (v_img - K[1, 2]) / K[1, 1], np.ones_like(u_img)], -1
            ).astype(np.float32)
            self._ray_cache = (key, (rays, v_img, u_img))
        return self._ray_cache[1]

    def pixel_rows(self, depth: np.ndarray, K: np.ndarray, pose: np.ndarray):
        """The map row of each pixel ``integrate`` would lift from this frame (-1 where the
        map holds no voxel for it), with the pixels' (v, u): for per-voxel targets."""
        px = self._backproject(depth, K, pose)
        if px is None:
            empty = np.zeros(0, np.int64)
            return empty, empty, empty
        keys, v, u = px[:3]
        return self._lookup(keys), v, u

    def _add(self, name: str, rows: torch.Tensor, values: torch.Tensor) -> None:
        self._data[:, self._cols[name]].index_add_(0, rows, values.float())

    def fuse_view(
        self,
        depth: np.ndarray,
        K: np.ndarray,
        pose: np.ndarray,
        probs: np.ndarray,
        tolerance: float | None = None,
    ) -> int:
        """Project the map's voxels (their mean surface points) into one view and fuse its
        probabilities into the voxels it sees: within ``tolerance`` (default one voxel) of the
        observed depth at their pixel.
        Weight = confidence (max probability) x |cos| of the viewing angle. Returns voxels updated."""
        if len(self) == 0:
            return 0
        tol = self.voxel_size if tolerance is None else tolerance
        h, w = depth.shape
        # the voxels' mean observed points lie on the surface; their centres can be half a
        # voxel off it, which at grazing angles (floors, table tops) fails the depth test
        inv = np.linalg.inv(pose)
        cam = self.points() @ inv[:3, :3].T + inv[:3, 3]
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

    def observed(self) -> np.ndarray:
        """(N,) whether each voxel holds a lifted observation: the statistics' ``valid``, for
        callers that need no other statistic."""
        return self._f["count"][:, 0].numpy() > 0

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
            "valid": self.observed(),
        }

    def query(self, cls: int, source: str = "lifted") -> np.ndarray:
        """Indices of the voxels labelled ``cls``."""
        return np.flatnonzero(self.labels(source) == cls)

    def write_ply(self, path, source: str = "lifted") -> None:
        """The map as a PLY point cloud: mean surface points in ScanNet colours, ``label`` attribute."""
        from perception.reconstruction import write_semantic_ply

        write_semantic_ply(self.points(), self.labels(source), path)

    def topdown(
        self, resolution: float = 0.05, source: str = "lifted", max_height: float = 2.0
    ) -> tuple[np.ndarray, tuple[float, float]]:
        """Top-down class map for navigation: per cell the label of the highest labelled
        voxel below ``max_height`` above the floor (the ceiling would cover everything); rows
        run from +y (top) to -y as in an image. Returns (labels, xy of the lower-left corner)."""
        from sim.scenes.navigability import GridSpec

        lab = self.labels(source)
        keep = (lab != IGNORE) & (self.centres()[:, 2] < self.floor_z + max_height)
        if not keep.any():
            return np.full((1, 1), IGNORE, np.uint8), (0.0, 0.0)
        c = self.centres()[keep]
        x0, y0 = c[:, 0].min() - resolution / 2, c[:, 1].min() - resolution / 2
        cols = int((c[:, 0].max() - x0) / resolution) + 1
        rows = int((c[:, 1].max() - y0) / resolution) + 1
        spec = GridSpec((float(x0), float(y0)), resolution, (rows, cols))
        return self.topdown_on(spec, lab, max_height)[::-1], (float(x0), float(y0))

    def topdown_on(self, spec, labels: np.ndarray | None = None, max_height: float = 2.0) -> np.ndarray:
        """The same projection onto a given ``GridSpec`` (rows along +y), e.g. a nav map's, with
        per-voxel ``labels`` (default: the lifted ones); 255 where no labelled voxel is."""
        labels = self.labels() if labels is None else np.asarray(labels)
        centres = self.centres()
        keep = (labels != IGNORE) & (centres[:, 2] < self.floor_z + max_height)
        c, lab = centres[keep], labels[keep]
        cells = spec.to_cell(c[:, :2])
        inside = spec.contains(cells)
        order = np.argsort(c[inside, 2])  # higher voxels written last win
        out = np.full(spec.shape, IGNORE, np.uint8)
        out[cells[inside][order, 0], cells[inside][order, 1]] = lab[inside][order]
        return out
