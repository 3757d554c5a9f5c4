"""SemanticMap invariants: geometry, occlusion, normalisation, sparsity."""

from __future__ import annotations

import numpy as np
import pytest

from perception.semantic_map import SemanticMap, pack, unpack
from sim.world import BasePose, RobotConfig, camera_pose

K = np.array([[577.870605, 0.0, 319.5], [0.0, 577.870605, 239.5], [0.0, 0.0, 1.0]])


def _plane_depth(pose: np.ndarray, x_wall: float) -> np.ndarray:
    """Depth image of the plane x = x_wall seen from ``pose`` (0 where not hit in front)."""
    v, u = np.mgrid[0:480, 0:640]
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1)
    dirs = rays @ pose[:3, :3].T
    t = (x_wall - pose[0, 3]) / dirs[..., 0]
    depth = np.where(t > 0, t, 0.0)  # z-depth = t, since rays have z = 1 in the camera frame
    return depth.astype(np.float32)


def _onehot(cls: int) -> np.ndarray:
    p = np.zeros((20, 480, 640), np.float32)
    p[cls] = 1.0
    return p


def test_pack_round_trips():
    ijk = np.array([[0, 0, 0], [-5, 7, 123456], [-(2**19), 2**19, -1]])
    assert np.array_equal(unpack(pack(ijk)), ijk)


def test_a_plane_seen_from_two_poses_lands_in_the_same_voxels():
    robot = RobotConfig()
    a = camera_pose(BasePose(0.0, 0.0, 0.0), robot)
    b = camera_pose(BasePose(0.5, 0.3, 0.15), robot)
    m = SemanticMap()
    m.integrate(_plane_depth(a, 3.0), K, a, _onehot(0))
    first = set(m.keys.tolist())
    m2 = SemanticMap()
    m2.integrate(_plane_depth(b, 3.0), K, b, _onehot(0))
    overlap = first & set(m2.keys.tolist())
    assert len(overlap) > 0.3 * min(len(first), len(m2))
    # every voxel centre lies within one voxel of the plane
    assert np.abs(m.centres()[:, 0] - 3.0).max() <= m.voxel_size
    m.integrate(_plane_depth(b, 3.0), K, b, _onehot(0))
    assert len(m) == len(first | set(m2.keys.tolist()))


def test_occlusion_rejects_voxels_behind_a_nearer_surface():
    robot = RobotConfig()
    pose = camera_pose(BasePose(0.0, 0.0, 0.0), robot)
    m = SemanticMap()
    m.integrate(_plane_depth(pose, 4.0), K, pose, _onehot(0))  # a far wall, class 0
    n_far = len(m)
    # now the same view sees a nearer surface at 2 m: the far voxels are hidden behind it
    assert m.fuse_view(_plane_depth(pose, 2.0), K, pose, _onehot(5)) == 0
    assert (m.labels("fused") == 255).all()
    # seen again at their true depth they are fused
    assert m.fuse_view(_plane_depth(pose, 4.0), K, pose, _onehot(5)) > 0.9 * n_far
    assert (m.labels("fused")[m.labels("fused") != 255] == 5).all()


def test_probabilities_stay_normalised():
    robot = RobotConfig()
    rng = np.random.default_rng(0)
    m = SemanticMap()
    for k in range(3):
        pose = camera_pose(BasePose(0.1 * k, 0.0, 0.1 * k), robot)
        p = rng.random((20, 480, 640)).astype(np.float32)
        p /= p.sum(0)
        depth = _plane_depth(pose, 3.0)
        m.integrate(depth, K, pose, p, rng.standard_normal((16, 480, 640)).astype(np.float32))
        m.fuse_view(depth, K, pose, p)
    for source in ("lifted", "fused"):
        np.testing.assert_allclose(m.probabilities(source).sum(1), 1.0, atol=1e-5)
    stats = m.statistics()
    assert (stats["agreement"] <= 1).all() and (stats["agreement"] > 0).all()
    assert (stats["feat_var"] >= 0).all() and stats["valid"].all()
    np.testing.assert_allclose(np.linalg.norm(stats["normal"], axis=1), 1.0, atol=1e-4)
    # the plane x = 3 faces the camera: normals point along -x
    assert np.median(stats["normal"][:, 0]) < -0.99


def test_memory_grows_with_the_observed_surface_not_the_room():
    robot = RobotConfig()
    pose = camera_pose(BasePose(0.0, 0.0, 0.0), robot)
    near, far = SemanticMap(max_depth=30.0), SemanticMap(max_depth=30.0)
    near.integrate(_plane_depth(pose, 2.0), K, pose, _onehot(0))
    far.integrate(_plane_depth(pose, 20.0), K, pose, _onehot(0))
    # the wall 20 m away is 100x larger in area than the one at 2 m: the map grows with it,
    # but never past one voxel per integrated pixel, and never with the 20 m of free space
    assert len(near) < len(far) <= len(range(0, 480, far.stride)) * len(range(0, 640, far.stride))
    width, height = 20.0 * 640 / K[0, 0], 20.0 * 480 / K[1, 1]
    volume_voxels = (20.0 / 0.05) * (width / 0.05) * (height / 0.05)
    assert len(far) < volume_voxels / 100
    assert far.nbytes / len(far) == near.nbytes / len(near)  # constant bytes per voxel


def test_topdown_projection_and_query():
    robot = RobotConfig()
    pose = camera_pose(BasePose(0.0, 0.0, 0.0), robot)
    m = SemanticMap()
    m.integrate(_plane_depth(pose, 2.0), K, pose, _onehot(4))
    assert len(m.query(4)) == len(m) and len(m.query(3)) == 0
    top, origin = m.topdown(0.05)
    assert (top[top != 255] == 4).all() and top.shape[1] == 1  # a plane at x = 2: one column
    assert origin[0] == pytest.approx(2.0, abs=0.06)


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match="probs"):
        SemanticMap().integrate(np.ones((480, 640), np.float32), K, np.eye(4), np.ones((3, 480, 640)))


def test_ply_export_and_tsdf_mesh(tmp_path):
    import open3d as o3d

    from perception.reconstruction import TSDFReconstruction

    robot = RobotConfig()
    pose = camera_pose(BasePose(0.0, 0.0, 0.0), robot)
    depth = _plane_depth(pose, 3.0)
    m = SemanticMap()
    m.integrate(depth, K, pose, _onehot(7))
    m.write_ply(tmp_path / "map.ply")
    pcd = o3d.t.io.read_point_cloud(str(tmp_path / "map.ply"))
    assert len(pcd.point.positions) == len(m)
    assert set(np.unique(pcd.point.label.numpy())) == {7}
    tsdf = TSDFReconstruction(voxel_size=0.04)
    tsdf.integrate(depth, K, pose)
    mesh = tsdf.mesh()
    v = np.asarray(mesh.vertices)
    assert len(v) > 100 and np.abs(v[:, 0] - 3.0).max() < 0.05  # the fused surface is the plane


def test_a_colour_image_that_does_not_tile_the_frame_is_refused():
    pose = camera_pose(BasePose(0.0, 0.0, 0.0), RobotConfig())
    depth = np.full((480, 656), 2.0, np.float32)  # 656 columns: 41 per colour cell, 16 cells
    probs = np.full((20, 480, 656), 0.05, np.float32)
    m = SemanticMap()
    m.integrate(depth, K, pose, probs, None, np.zeros((12, 16, 3), np.uint8))
    with pytest.raises(ValueError, match="does not tile"):  # 650 columns: the last 10 in no cell
        m.integrate(depth[:, :650], K, pose, probs[:, :, :650], None, np.zeros((12, 16, 3), np.uint8))
