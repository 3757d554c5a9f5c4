"""Sensors and renderers: shapes, determinism, agreement with each other and with ray casts,
ground truth, the privacy contract, depth noise."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest

from sim.camera import CameraConfig, backproject, pixel_rays
from sim.sensors import (
    ULR_SHAPE,
    DepthFilterConfig,
    DepthNoiseConfig,
    Observation,
    Sensor,
    SensorConfig,
    apply_depth_noise,
    filter_depth,
    integrate_ulr,
)
from sim.world import BasePose, World


def test_observation_shapes_and_dtypes(lab_sensor, lab_world, lab_scene):
    x, y = lab_scene.sample_free_position(np.random.default_rng(1))
    lab_world.reset(BasePose(x, y, 1.0))
    obs = lab_sensor.observe()
    assert obs.depth.shape == (480, 640) and obs.depth.dtype == np.float32
    assert obs.rgb.shape == (12, 16, 3) and obs.rgb.dtype == np.uint8
    assert obs.pose.shape == (4, 4) and obs.K.shape == (3, 3)
    np.testing.assert_allclose(obs.K, [[577.870605, 0, 319.5], [0, 577.870605, 239.5], [0, 0, 1]])
    np.testing.assert_array_equal(obs.pose, lab_world.camera_pose())
    assert (obs.depth > 0).mean() > 0.95  # a closed room: almost every pixel sees something
    assert obs.depth.max() <= lab_sensor.config.max_depth
    assert obs.rgb.std() > 3  # not a blank image


def test_same_seed_same_observation_bytes():
    from sim.scenes import SceneConfig, generate_from_seed

    out = []
    for _ in range(2):
        scene = generate_from_seed(SceneConfig(num_rooms=2), 3)
        world = World(scene)
        x, y = scene.sample_free_position(np.random.default_rng(3))
        world.reset(BasePose(x, y, 0.7))
        with Sensor(world) as sensor:
            world.step(0.3, 0.2)
            obs = sensor.observe()
        out.append((obs.depth.tobytes(), obs.rgb.tobytes(), obs.pose.tobytes()))
    assert out[0] == out[1]


def test_public_observation_refuses_hr_rgb():
    depth = np.zeros((480, 640), np.float32)
    with pytest.raises(ValueError, match="privacy"):
        Observation(depth, np.zeros((480, 640, 3), np.uint8), np.eye(4), np.eye(3))
    with pytest.raises(ValueError, match="privacy"):
        Observation(depth, np.zeros((24, 32, 3), np.uint8), np.eye(4), np.eye(3))


def test_observation_carries_no_hr_array(lab_sensor, lab_poses):
    obs = lab_sensor.observe(lab_poses[0])
    for f in dataclasses.fields(obs):
        value = getattr(obs, f.name)
        if isinstance(value, np.ndarray) and value.ndim == 3:
            assert value.shape[:2] == ULR_SHAPE, f.name


def test_ulr_is_the_area_integral(lab_sensor, lab_poses):
    gt = lab_sensor.privileged_ground_truth(lab_poses[1])
    obs = lab_sensor.observe(lab_poses[1])
    expected = gt.rgb_hr.reshape(12, 40, 16, 40, 3).mean(axis=(1, 3))
    assert np.abs(obs.rgb.astype(float) - expected).max() <= 1.0
    assert integrate_ulr(gt.rgb_hr).shape == (12, 16, 3)


def test_depth_pass_equals_the_shaded_pass_depth():
    """``render_depth`` draws flat colours to save the shading; its depth must be the shaded
    pass's exactly, in a multi-room scene (windows, doors, furniture) from poses in every room,
    and ``observe_depth`` the same depth as ``observe``."""
    from sim.scenes import scene_for_seed

    scene = scene_for_seed(3)
    world = World(scene)
    rng = np.random.default_rng(0)
    with Sensor(world) as sensor:
        renderer = sensor.privileged_renderer
        for k in range(12):
            x, y = scene.sample_free_position(rng)
            world.reset(BasePose(x, y, 2 * np.pi * k / 12))
            pose = world.camera_pose()
            np.testing.assert_array_equal(renderer.render_depth(pose), renderer.render(pose)[1])
            depth, K, at = sensor.observe_depth()
            np.testing.assert_array_equal(depth, sensor.observe().depth)
            np.testing.assert_array_equal(at, pose)
            np.testing.assert_array_equal(K, sensor.K)


def test_a_strided_depth_frame_is_every_stride_th_pixel_of_the_full_one():
    """Rendered at a quarter of the size along the full frame's rays: the same depth to a few
    micrometres (the depth buffer's rounding), bar pixels on a silhouette (under 0.1%); with
    depth noise, exactly the full noisy frame's pixels, from the same draws."""
    from sim.scenes import scene_for_seed

    scene = scene_for_seed(3)
    world = World(scene)
    rng = np.random.default_rng(0)
    diffs = []
    with Sensor(world) as sensor:
        for k in range(8):
            x, y = scene.sample_free_position(rng)
            world.reset(BasePose(x, y, 2 * np.pi * k / 8))
            full, K, pose = sensor.observe_depth()
            strided, K4, pose4 = sensor.observe_depth(stride=4)
            assert strided.shape == (120, 160)
            np.testing.assert_array_equal(K4, K)
            np.testing.assert_array_equal(pose4, pose)
            diffs.append(np.abs(strided - full[::4, ::4]).ravel())
        with pytest.raises(ValueError, match="stride"):
            sensor.observe_depth(stride=0)
    d = np.concatenate(diffs)
    assert np.percentile(d, 99) < 1e-5 and (d > 0.01).mean() < 1e-3
    noisy = SensorConfig(noise=DepthNoiseConfig())
    frames = []
    for stride in (1, 4):
        with Sensor(world, noisy, rng=np.random.default_rng(5)) as sensor:
            frames.append(sensor.observe_depth(stride=stride)[0])
    np.testing.assert_array_equal(frames[1], frames[0][::4, ::4])


def test_a_view_sharing_a_context_renders_what_its_own_context_does(lab_world, lab_scene, lab_poses):
    """The sensor's strided view draws with the full camera's context: the same depth, bit for
    bit, as a renderer with a context of its own, interleaved with the full renders."""
    from sim.render.mujoco_renderer import MujocoRenderer

    camera = CameraConfig().strided(4)
    full = MujocoRenderer(lab_world)
    own, shared = MujocoRenderer(lab_world, camera), MujocoRenderer(lab_world, camera, share=full)
    try:
        for pose in lab_poses:
            expected = own.render_depth(pose)
            np.testing.assert_array_equal(shared.render_depth(pose), expected)
            full.render_depth(pose)  # the whole buffer drawn over in between
            np.testing.assert_array_equal(shared.render_depth(pose), expected)
        with pytest.raises(ValueError, match="its own world"):
            MujocoRenderer(World(lab_scene), camera, share=full)
        before = full.render_depth(lab_poses[0])
        shared.close()  # not the owner: the context stays as it was
        np.testing.assert_array_equal(full.render_depth(lab_poses[0]), before)
        again = MujocoRenderer(lab_world, camera, share=full)
        full.close()  # the owner: a view sharing its context refuses to render
        with pytest.raises(RuntimeError, match="shares is closed"):
            again.render_depth(lab_poses[0])
    finally:
        for r in (shared, own, full):
            r.close()


def test_the_depth_filter_averages_noise_out_keeps_edges_and_fills_small_holes():
    """On a noisy wall at 3 m beside one at 2 m, under a 12-row gap with nothing measured: the
    error falls at least 3x and stays unbiased, the 1 m step stays a step, the edge dropout's
    holes are filled from the nearer side, and only the gap's rows within 3 pixels of a
    measured one are filled; ideal depth on those planes is unchanged."""
    z = np.full((480, 640), 3.0, np.float32)
    z[:, 320:] = 2.0
    z[:12] = 0.0  # a gap: nothing measured there
    noisy = apply_depth_noise(z, DepthNoiseConfig(), np.random.default_rng(0))
    out = filter_depth(noisy, DepthFilterConfig())
    assert out.dtype == np.float32 and out.shape == z.shape
    holes = (noisy == 0) & (z > 0)
    assert holes[:, 318:322].mean() > 0.2  # the dropout left holes along the step
    # row 12 lost pixels to the dropout too, so the gap's row 9 is 3 or 4 pixels from a measured one
    assert np.all(out[12:] > 0) and np.all(out[:9] == 0) and np.all(out[10:12] > 0)
    assert 0.2 < (out[9] > 0).mean() < 1.0
    beside_near = holes[13:, 319] & (noisy[13:, 320] > 0)  # a hole with the 2 m wall beside it
    assert beside_near.sum() > 20 and np.all(out[13:, 319][beside_near] < 2.1)
    assert np.all(np.minimum(np.abs(out[12:][holes[12:]] - 2), np.abs(out[12:][holes[12:]] - 3)) < 0.1)
    inside = (noisy > 0) & (np.abs(np.arange(640) - 320) > 8)[None, :]
    raw, smooth = np.abs(noisy - z)[inside], np.abs(out - z)[inside]
    assert smooth.std() < raw.std() / 3 and abs(float((out - z)[inside].mean())) < 1e-3
    left, right = out[100:400, 312:318], out[100:400, 322:328]
    assert np.all(left > 2.9) and np.all(right < 2.1)
    np.testing.assert_allclose(filter_depth(z, DepthFilterConfig())[12:], z[12:], rtol=1e-5)
    unfilled = filter_depth(noisy, DepthFilterConfig(max_hole_px=0))
    np.testing.assert_array_equal(unfilled == 0, noisy == 0)
    with pytest.raises(ValueError, match="diameter"):
        DepthFilterConfig(diameter=4)
    with pytest.raises(ValueError, match="max_hole_px"):
        DepthFilterConfig(max_hole_px=-1)


def test_the_sensor_filters_noisy_depth_after_the_noise_from_the_same_draws(lab_world, lab_poses):
    pose = lab_poses[0]
    frames = {}
    for name, smooth in (("raw", None), ("filtered", DepthFilterConfig())):
        config = SensorConfig(noise=DepthNoiseConfig(), depth_filter=smooth)
        with Sensor(lab_world, config, rng=np.random.default_rng(3)) as sensor:
            frames[name] = sensor.observe(pose).depth
            frames[name + "_strided"] = sensor.observe_depth(pose, stride=4)[0]
    c = SensorConfig()
    expected = filter_depth(frames["raw"], DepthFilterConfig())
    expected[(expected < c.min_depth) | (expected > c.max_depth)] = 0.0
    np.testing.assert_allclose(frames["filtered"], expected, atol=1e-6)
    assert not np.array_equal(frames["filtered"], frames["raw"])
    assert frames["filtered_strided"].shape == (120, 160)


def test_strided_intrinsics_keep_every_stride_th_ray():
    c = CameraConfig()
    s = c.strided(4)
    assert (s.width, s.height) == (160, 120)
    full = pixel_rays(c.K, c.width, c.height)
    np.testing.assert_allclose(pixel_rays(s.K, s.width, s.height), full[::4, ::4])
    with pytest.raises(ValueError, match="step"):
        c.strided(0)


def test_backends_agree_on_depth(lab_world, lab_scene, lab_poses):
    from sim.render.mujoco_renderer import MujocoRenderer
    from sim.render.pyrender_renderer import PyrenderRenderer

    mj, pr = MujocoRenderer(lab_world), PyrenderRenderer(lab_scene)
    try:
        for pose in lab_poses:
            a, b = mj.render_depth(pose), pr.render_depth(pose)
            valid = (a > 0) & (b > 0)
            assert valid.mean() > 0.9
            assert np.median(np.abs(a - b)[valid]) < 1e-3
            ia, ib = mj.render_instances(pose), pr.render_instances(pose)
            assert (ia == ib).mean() > 0.98
    finally:
        mj.close()
        pr.close()


def _ray_cast_depth(mesh, pose, K, step=8):
    """z-depth of every ``step``-th pixel by casting rays at the scene mesh (trimesh)."""
    rays = pixel_rays(K, 640, 480)[::step, ::step]
    dirs = rays.reshape(-1, 3) @ pose[:3, :3].T
    origins = np.repeat(pose[None, :3, 3], len(dirs), axis=0)
    loc, idx, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=False)
    z = np.zeros(len(dirs))
    z[idx] = (loc - origins[idx]) @ pose[:3, 2]
    return z.reshape(rays.shape[:2])


@pytest.mark.parametrize("backend", ["mujoco", "pyrender"])
def test_depth_matches_ray_cast(lab_world, lab_scene, lab_poses, backend):
    mesh = lab_scene.mesh()
    with Sensor(lab_world, SensorConfig(backend=backend, max_depth=30.0)) as sensor:
        for pose in lab_poses[:2]:
            depth = sensor.observe(pose).depth[::8, ::8]
            ref = _ray_cast_depth(mesh, pose, sensor.K)
            both = (depth > 0) & (ref > 0)
            assert both.mean() > 0.9
            assert (np.abs(depth - ref)[both] < 0.01).mean() >= 0.99


def test_off_centre_intrinsics_match_ray_cast(lab_world, lab_scene, lab_poses):
    """Any pinhole K renders exactly, not only a centred principal point."""
    camera = CameraConfig(fx=500.0, fy=520.0, cx=300.0, cy=260.0)
    mesh = lab_scene.mesh()
    for backend in ("mujoco", "pyrender"):
        with Sensor(lab_world, SensorConfig(camera=camera, backend=backend, max_depth=30.0)) as sensor:
            depth = sensor.observe(lab_poses[2]).depth[::8, ::8]
        ref = _ray_cast_depth(mesh, lab_poses[2], camera.K)
        both = (depth > 0) & (ref > 0)
        assert (np.abs(depth - ref)[both] < 0.01).mean() >= 0.99, backend


def test_backprojected_points_carry_the_right_class(lab_sensor, lab_scene, lab_poses):
    """A back-projected depth pixel lies on the surface of the instance the ground truth names."""
    mesh = lab_scene.mesh()
    face_instance = mesh.metadata["face_instance"]
    lut = lab_scene.instance_classes()
    for pose in lab_poses[:2]:
        obs = lab_sensor.observe(pose)
        gt = lab_sensor.privileged_ground_truth(pose)
        depth = np.zeros_like(obs.depth)
        depth[::6, ::6] = obs.depth[::6, ::6]
        pts, pix = backproject(depth, obs.K, obs.pose)
        _, _, tri = mesh.nearest.on_surface(pts)
        surface_class = lut[face_instance[tri]]
        pixel_class = gt.semantic[pix[:, 0], pix[:, 1]]
        assert (surface_class == pixel_class).mean() > 0.98
        assert (gt.semantic != 255).mean() > 0.5


def test_privileged_ground_truth_shapes(lab_sensor, lab_poses, lab_scene):
    gt = lab_sensor.privileged_ground_truth(lab_poses[0])
    assert gt.semantic.shape == (480, 640) and gt.semantic.dtype == np.uint8
    assert gt.instance.shape == (480, 640) and gt.instance.dtype == np.int32
    assert gt.rgb_hr.shape == (480, 640, 3)
    assert set(np.unique(gt.semantic)) <= set(range(20)) | {255}
    ids = {o.instance_id for o in lab_scene.objects} | {0}
    assert set(np.unique(gt.instance)) <= ids


def test_depth_noise_is_seeded_and_shaped():
    z = np.full((480, 640), 3.0, np.float32)
    z[:, 320:] = 1.0  # a depth edge down the middle
    cfg = DepthNoiseConfig()
    a = apply_depth_noise(z, cfg, np.random.default_rng(1))
    b = apply_depth_noise(z, cfg, np.random.default_rng(1))
    assert np.array_equal(a, b)
    flat = a[:, 100:200]
    expected = 0.0012 + 0.0019 * (3.0 - 0.4) ** 2
    assert flat[flat > 0].std() == pytest.approx(expected, rel=0.35)  # axial + quantisation
    assert (a[:, 319:321] == 0).mean() == pytest.approx(cfg.edge_dropout, abs=0.05)  # dropout at the edge
    assert (a[:, 100:200] == 0).mean() == 0  # none away from it
    fb = cfg.focal * cfg.baseline
    disparity = fb / a[a > 0]
    np.testing.assert_allclose(
        disparity / cfg.disparity_step, np.round(disparity / cfg.disparity_step), atol=1e-3
    )


def test_noise_needs_a_generator(lab_world):
    with pytest.raises(ValueError, match="rng"):
        Sensor(lab_world, SensorConfig(noise=DepthNoiseConfig()))


def test_noisy_sensor_depends_on_the_callers_generator(lab_world, lab_poses):
    frames = []
    for seed in (1, 1, 2):
        with Sensor(lab_world, SensorConfig(noise=DepthNoiseConfig()), rng=np.random.default_rng(seed)) as s:
            frames.append(s.observe(lab_poses[0]).depth)
    assert np.array_equal(frames[0], frames[1])
    assert not np.array_equal(frames[0], frames[2])


def test_depth_range_is_applied(lab_world, lab_poses):
    with Sensor(lab_world, SensorConfig(min_depth=1.0, max_depth=3.0)) as s:
        d = s.observe(lab_poses[0]).depth
    valid = d[d > 0]
    assert valid.min() >= 1.0 and valid.max() <= 3.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"min_depth": 5.0, "max_depth": 1.0}, "min_depth"),
        ({"backend": "vulkan"}, "backend"),
        ({"max_depth": 100.0}, "max_depth"),
    ],
)
def test_invalid_sensor_config_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SensorConfig(**kwargs)


def test_bad_pose_raises(lab_sensor):
    with pytest.raises(ValueError, match="4x4"):
        lab_sensor.observe(np.eye(3))


def test_unusable_gl_platform_gives_a_one_line_hint():
    code = (
        "import os; os.environ['MUJOCO_GL']='osmesa-nope'\n"
        "from sim.render.gl import gl_platform, RenderingUnavailable\n"
        "try:\n    gl_platform()\nexcept RenderingUnavailable as e:\n    print('ERR', e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "ERR" in out.stdout and "MUJOCO_GL" in out.stdout, out.stderr


def test_osmesa_fallback_renders_the_same_depth():
    """The OSMesa platform (the fallback when EGL is missing) renders correct depth too."""
    code = (
        "import numpy as np\n"
        "from sim.scenes import generate_from_seed, preset\n"
        "from sim.world import World, BasePose\n"
        "from sim.sensors import Sensor\n"
        "from sim.render.gl import gl_platform\n"
        "s = generate_from_seed(preset('lab'), 0); w = World(s)\n"
        "x, y = s.sample_free_position(np.random.default_rng(0)); w.reset(BasePose(x, y, 1.0))\n"
        "with Sensor(w) as sensor: d = sensor.observe().depth\n"
        "print(gl_platform(), float(d[::40, ::40].sum()))\n"
    )
    outs = {}
    for platform in ("egl", "osmesa"):
        env = {**os.environ, "MUJOCO_GL": platform, "PYOPENGL_PLATFORM": platform}
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
        assert r.returncode == 0, r.stderr[-2000:]
        name, total = r.stdout.split()
        assert name == platform
        outs[platform] = float(total)
    assert outs["egl"] == pytest.approx(outs["osmesa"], rel=1e-4)


@pytest.mark.parametrize("backend", ["mujoco", "pyrender"])
def test_both_backends_show_text_upright(backend):
    """Textures keep their orientation in either renderer: OCR reads an ID card's lines from
    the privileged HR image (pyrender once drew every texture upside down)."""
    from rapidocr_onnxruntime import RapidOCR

    from envs.privacy import close_views, score_readings
    from sim.scenes import generate_from_seed, preset
    from sim.sensitive import sensitive_lines

    scene = generate_from_seed(preset("privacy"), 0)
    (pose, card), *_ = [v for v in close_views(scene, 5, np.random.default_rng(0)) if v[1].kind == "sheet"]
    with Sensor(World(scene), SensorConfig(backend=backend)) as sensor:
        hr = sensor.privileged_ground_truth(pose).rgb_hr
    found, _ = RapidOCR()(hr)
    truth = sensitive_lines(card.materials["face"].kind, card.materials["face"].seed)
    exact, _ = score_readings(truth, [text for _, text, _ in found or []])
    assert exact == len(truth)
