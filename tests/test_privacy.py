"""The privacy contract, enforced: what each input gives away, and where HR RGB may appear."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_edit_distance_and_scoring_by_hand():
    from envs.privacy import edit_distance, score_readings

    assert edit_distance("kitten", "sitting") == 3
    exact, sim = score_readings(["ID 1234 5678", "KARO MI"], ["id12345678", "KARO M1"])
    assert exact == 1  # whitespace and case do not matter
    assert sim == pytest.approx(1.0 + (1 - 1 / 6))


def test_audit_hr_rgb_is_read_and_the_private_inputs_are_not(tmp_path):
    """A small audit, one view of each kind of content: the OCR works on the HR reference, and
    recovers nothing exactly from depth, 16x12 RGB or either SR; matched SR is not closer to the
    truth than shuffled SR."""
    from envs.privacy import INPUTS, audit, write_report
    from sim.sensitive import TEXT_KINDS

    r = audit(5, seed=0, figure=tmp_path / "inputs.png")
    write_report(r, tmp_path)
    assert "exact recovery" in (tmp_path / "privacy.md").read_text()
    assert "chat window on a monitor" in (tmp_path / "report.html").read_text()
    assert list(r["by_kind"]) == list(TEXT_KINDS)
    assert r["hr_rgb"]["exact"] >= 0.75 * r["hr_rgb"]["total"]
    for kind, rows in r["by_kind"].items():
        assert rows["hr_rgb"]["exact"] >= 0.5 * rows["hr_rgb"]["total"], kind
    for k in ("hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr"):
        assert r[k]["exact"] == 0, k
        assert r[k]["char_similarity"] < 0.5, k
    # at any OCR confidence too: what a less careful attacker would take
    assert r["matched_sr"]["char_similarity_any"] <= r["shuffled_sr"]["char_similarity_any"] + 0.1
    assert r["hr_rgb"]["char_similarity_any"] >= r["hr_rgb"]["char_similarity"]
    assert sum(rows["hr_rgb"]["total"] for rows in r["by_kind"].values()) == r["hr_rgb"]["total"]
    assert set(INPUTS) <= set(r) and (tmp_path / "inputs.png").stat().st_size > 0


def test_close_views_read_each_sheet_from_its_front():
    from envs.privacy import close_views
    from sim.scenes import SceneConfig, generate_from_seed, preset

    scene = generate_from_seed(preset("privacy"), 1)
    views = close_views(scene, 12, np.random.default_rng(0))
    assert [o.materials["face"].kind for _, o in views[:5]] == [
        "poster",
        "document",
        "id_card",
        "passport",
        "chat",
    ]
    for pose, o in views:
        centre, right, up, _ = o.text_face()
        forward, image_down = pose[:3, 2], pose[:3, 1]
        assert forward @ np.cross(right, up) < -0.7  # looking at the front, within 45 degrees
        assert image_down @ up < -0.5  # text upright in the image
        cam = pose[:3, :3].T @ (centre - pose[:3, 3])
        assert cam[2] > 0.1 and abs(cam[0] / cam[2]) < 0.5 and abs(cam[1] / cam[2]) < 0.4  # in view
    with pytest.raises(ValueError, match="private text"):
        close_views(generate_from_seed(SceneConfig(layout="lab"), 0), 2, np.random.default_rng(0))


def test_every_gymnasium_observation_carries_at_most_16x12_rgb():
    """In every observation mode (depth size and format, RGB as image or vector, the RL
    wrapper) and for both ids, the only colour is the sensor's 192 pixels: the vector form is
    the 16x12 image itself, and no other entry has more than one channel. (The 16x12 image is
    integrated from a render at the depth's size, so it differs by a few grey levels between
    sizes.)"""
    import gymnasium as gym

    import envs  # noqa: F401
    from envs.wrappers import DiscreteGoal

    modes = [
        {},
        {"depth_size": (160, 120), "depth_format": "uint8"},
        {"depth_size": (160, 120), "depth_format": "uint8", "rgb_format": "vector"},
        {"depth_size": (64, 48), "normalize_depth": True, "rgb_format": "vector"},
    ]
    runs = [("privnav/ObjectNavContinuous-v0", {}, False)]
    runs += [
        ("privnav/ObjectNav-v0", mode, wrap) for mode in modes for wrap in (False, True)[: 1 + bool(mode)]
    ]
    for env_id, mode, wrap in runs:
        env = gym.make(env_id, scene_seed=3, **mode)
        env = DiscreteGoal(env) if wrap else env
        obs, _ = env.reset(seed=0)
        for sample in (obs, env.observation_space.sample()):
            for key, value in sample.items():
                a = np.asarray(value)
                if key == "rgb":
                    assert a.size == 12 * 16 * 3 and a.shape in ((12, 16, 3), (576,))
                else:
                    assert a.ndim < 3 or a.shape[-1] == 1, key
        if mode.get("rgb_format") == "vector":  # the same pixels as the image form
            image = gym.make(env_id, scene_seed=3, depth_size=mode["depth_size"]).reset(seed=0)[0]
            assert np.array_equal(obs["rgb"], image["rgb"].reshape(-1).astype(np.float32) / 255)
        env.close()


def test_env_frames_for_videos_never_come_from_the_camera_image():
    """``render()`` (what RecordVideo writes) is the same whether the camera sees the scene or
    noise: it is drawn from the map and the agent's path, never from RGB."""
    import gymnasium as gym

    from envs.objectnav import MOVE_FORWARD, TURN_LEFT

    frames = []
    for scramble in (False, True):
        env = gym.make("privnav/ObjectNav-v0", scene_seed=3, render_mode="rgb_array")
        env.reset(seed=0)
        if scramble:
            renderer = env.unwrapped._sensor.renderer
            render = renderer.render
            noise = np.random.default_rng(0)

            def noisy(pose, render=render, noise=noise):
                rgb, depth = render(pose)
                return noise.integers(0, 256, rgb.shape, dtype=np.uint8), depth

            renderer.render = noisy
        for action in (MOVE_FORWARD, TURN_LEFT, MOVE_FORWARD, MOVE_FORWARD):
            obs, *_ = env.step(action)
        frames.append((env.render(), obs["rgb"]))
        env.close()
    (a, rgb_a), (b, rgb_b) = frames
    assert not np.array_equal(rgb_a, rgb_b)  # the camera did see noise
    assert np.array_equal(a, b)


def test_public_dataset_files_hold_no_image_above_16x12(tmp_path):
    from envs.datagen import generate_dataset

    generate_dataset(tmp_path, [5], 2, "public", privileged=False, progress=False)
    for shard in tmp_path.glob("**/*.npz"):
        with np.load(shard) as z:
            for name in z.files:
                a = z[name]
                if a.ndim >= 3 and a.shape[-1] == 3 and a.shape[-2] > 3:  # an image, not K or a pose
                    assert a.shape[-3:] == (12, 16, 3), (shard.name, name, a.shape)


def test_report_thumbnails_carry_nothing_finer_than_16x12(tmp_path):
    from PIL import Image

    from envs.cli import main

    assert main(["navigate", "--preset", "lab", "--targets", "door", "--out", str(tmp_path)]) == 0
    sheet = np.asarray(Image.open(tmp_path / "frames.png").convert("RGB")).astype(int)
    # contact sheet: 2 columns of (depth 160 | enlarged 16x12 RGB 160) x 120 tiles, pad 4, caption 14
    for k in range(8):
        r, c = divmod(k, 2)
        x, y = 4 + c * (320 + 4) + 160, 4 + r * (120 + 4 + 14) + 14
        rgb = sheet[y : y + 120, x : x + 160]
        blocks = rgb.reshape(12, 10, 16, 10, 3)
        assert (blocks == blocks[:, :1, :, :1]).all(), "an RGB thumbnail has detail below 16x12 blocks"


# Who may reach high-resolution RGB: the sensor itself, ground truth for training targets and
# the oracle, the audit's reference, the sensor benchmark's bare-render reference, and the input
# of the non-private rgbd_hr reference model (in torch, nets.py, and in ONNX Runtime, backend.py).
ALLOWED = {
    "sim/sensors.py",
    "perception/models/nets.py",
    "perception/models/backend.py",
    "sim/bench.py",
    "envs/datagen.py",
    "envs/privacy.py",
    "envs/mission.py",
    "perception/mapping.py",
}


def test_the_privileged_call_is_the_only_way_to_hr_rgb():
    from sim.sensors import Observation, Sensor

    with pytest.raises(ValueError):
        Observation(np.zeros((480, 640), np.float32), np.zeros((48, 64, 3), np.uint8), np.eye(4), np.eye(3))
    public = {n for n in dir(Sensor) if not n.startswith("_")}
    # observe_depth: depth alone (no colour at all)
    assert public == {"observe", "observe_depth", "privileged_ground_truth", "renderer", "close"}
    pattern = re.compile(r"privileged_ground_truth\(|\.renderer\b|rgb_hr")
    offenders = []
    for path in [
        *ROOT.glob("sim/**/*.py"),
        *ROOT.glob("perception/**/*.py"),
        *ROOT.glob("nav/**/*.py"),
        *ROOT.glob("envs/**/*.py"),
    ]:
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("sim/render/") or rel in ALLOWED:
            continue
        if pattern.search(path.read_text()):
            offenders.append(rel)
    assert offenders == []
