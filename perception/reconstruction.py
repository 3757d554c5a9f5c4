"""open3d for what it does well: TSDF fusion of the same depth frames into a mesh,
and writing the semantic map as a PLY point cloud any viewer opens."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.classes import colorize


def _o3d():
    import open3d as o3d  # imported on use: it needs libusb-1.0 on the system

    return o3d


class TSDFReconstruction:
    """Truncated signed distance fusion (open3d's VoxelBlockGrid) of metric depth frames.

    voxel_size: TSDF voxel edge (m); block_count: hash capacity in 16^3 blocks;
    max_depth: farther pixels are not fused.
    """

    def __init__(self, voxel_size: float = 0.02, block_count: int = 40000, max_depth: float = 6.0):
        o3d = _o3d()
        self._o3c = o3d.core
        self.max_depth = max_depth
        self.grid = o3d.t.geometry.VoxelBlockGrid(
            attr_names=("tsdf", "weight", "color"),
            attr_dtypes=(o3d.core.float32, o3d.core.float32, o3d.core.float32),
            attr_channels=((1), (1), (3)),
            voxel_size=voxel_size,
            block_resolution=16,
            block_count=block_count,
            device=o3d.core.Device("CPU:0"),
        )

    def integrate(
        self, depth: np.ndarray, K: np.ndarray, pose: np.ndarray, rgb_ulr: np.ndarray | None = None
    ) -> None:
        """Fuse one depth image (H, W) metres with intrinsics K and camera-to-world pose; the
        mesh is coloured from the 16x12 image (enlarged: no finer colour exists on this path)."""
        o3d, o3c = _o3d(), self._o3c
        h, w = depth.shape
        if rgb_ulr is None:
            colour = np.full((h, w, 3), 0.5, np.float32)
        else:
            colour = np.repeat(np.repeat(rgb_ulr, h // rgb_ulr.shape[0], 0), w // rgb_ulr.shape[1], 1) / 255.0
        image = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(depth, dtype=np.float32)))
        colour_image = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(colour, dtype=np.float32)))
        intrinsic = o3c.Tensor(np.asarray(K, dtype=np.float64))
        extrinsic = o3c.Tensor(np.linalg.inv(pose).astype(np.float64))  # world-to-camera
        blocks = self.grid.compute_unique_block_coordinates(image, intrinsic, extrinsic, 1.0, self.max_depth)
        self.grid.integrate(blocks, image, colour_image, intrinsic, intrinsic, extrinsic, 1.0, self.max_depth)

    def mesh(self, weight_threshold: float = 0.5):
        """The fused surface as an open3d legacy TriangleMesh, from voxels whose fusion weight
        exceeds ``weight_threshold`` (open3d's default of 3 drops surfaces seen once)."""
        return self.grid.extract_triangle_mesh(weight_threshold=weight_threshold).to_legacy()

    def write_ply(self, path: Path, weight_threshold: float = 0.5) -> None:
        """The fused mesh as a PLY file (written to a temporary file, then renamed)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp.ply")
        if not _o3d().io.write_triangle_mesh(str(tmp), self.mesh(weight_threshold)):
            raise OSError(f"open3d could not write {path}")
        tmp.replace(path)


def write_semantic_ply(
    points: np.ndarray, labels: np.ndarray, path: Path, instances: np.ndarray | None = None
) -> None:
    """Points coloured in ScanNet colours with ``label`` (and ``instance``) as per-point attributes."""
    o3d = _o3d()
    o3c = o3d.core
    pcd = o3d.t.geometry.PointCloud(o3c.Tensor(np.asarray(points, dtype=np.float32)))
    pcd.point.colors = o3c.Tensor(colorize(labels).astype(np.float32) / 255.0)
    pcd.point.label = o3c.Tensor(np.asarray(labels, dtype=np.int32)[:, None])
    if instances is not None:
        pcd.point.instance = o3c.Tensor(np.asarray(instances, dtype=np.int32)[:, None])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.ply")  # open3d picks the format from the suffix
    if not o3d.t.io.write_point_cloud(str(tmp), pcd):
        raise OSError(f"open3d could not write {path}")
    tmp.replace(path)
