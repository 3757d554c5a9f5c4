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
    """A small audit, one view of each kind of content, with the sweep's two ends: the OCR works
    on the HR reference (and at 640x480 of the sweep, the same image), and recovers nothing
    exactly from depth, 16x12 RGB, either SR or the learned attacker; matched SR is not closer
    to the truth than shuffled SR; the known-box reader scores the HR sheet near 1."""
    from envs.privacy import INPUTS, audit, write_report
    from sim.sensitive import TEXT_KINDS

    r = audit(5, seed=0, figure=tmp_path / "inputs.png", resolutions=((16, 12), (640, 480)))
    write_report(r, tmp_path)
    md = (tmp_path / "privacy.md").read_text()
    assert "exact recovery" in md and "Resolution sweep" in md and "learned attacker" in md
    assert "chat window on a monitor" in (tmp_path / "report.html").read_text()
    assert list(r["by_kind"]) == list(TEXT_KINDS)
    assert r["hr_rgb"]["exact"] >= 0.75 * r["hr_rgb"]["total"]
    assert r["hr_rgb"]["box_similarity"] >= 0.9  # the known-box reader works
    for kind, rows in r["by_kind"].items():
        assert rows["hr_rgb"]["exact"] >= 0.5 * rows["hr_rgb"]["total"], kind
    for k in ("hr_depth", "ulr_rgb", "matched_sr", "shuffled_sr", "learned_attacker"):
        assert r[k]["exact"] == 0 and r[k]["box_exact"] == 0, k
        assert r[k]["char_similarity"] < 0.5 and r[k]["box_similarity"] < 0.35, k
    # at any OCR confidence too: what a less careful attacker would take
    assert r["matched_sr"]["char_similarity_any"] <= r["shuffled_sr"]["char_similarity_any"] + 0.1
    assert r["hr_rgb"]["char_similarity_any"] >= r["hr_rgb"]["char_similarity"]
    assert sum(rows["hr_rgb"]["total"] for rows in r["by_kind"].values()) == r["hr_rgb"]["total"]
    assert set(INPUTS) <= set(r) and (tmp_path / "inputs.png").stat().st_size > 0
    low, full = r["resolution_sweep"]
    assert (low["resolution"], full["resolution"]) == ("16x12", "640x480")
    assert low["exact"] == 0 and low["box_similarity"] < 0.2
    assert {k: full[k] for k in ("exact", "total", "box_exact")} == {
        k: r["hr_rgb"][k] for k in ("exact", "total", "box_exact")
    }
    assert low["learned_attacker"]["exact"] == 0 and "learned_attacker" not in full
    assert full["pixels_across_sheet"] == pytest.approx(40 * low["pixels_across_sheet"], rel=0.01)
    assert r["sweep_summary"]["first_over_half"] == "640x480"
    assert (tmp_path / "sweep.png").stat().st_size > 0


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
            renderer = env.unwrapped._sensor.privileged_renderer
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
    "envs/attacker.py",
    "envs/mission.py",
    "perception/mapping.py",
}


def test_no_hr_frame_stays_in_the_renderer_and_no_public_attribute_holds_the_answer_key():
    """The renderer reads each frame into a buffer it keeps; the HR colour leaves it with the
    copy the sensor integrates to 16x12, and the buffer holds nothing an agent could read. The
    env's scene (the answer key), world and sensor are private attributes (``env.scene`` was
    public: a scene's textures hold the private text at 512x512)."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the env ids)

    env = gym.make("privnav/ObjectNav-v0", scene_seed=3)
    obs, _ = env.reset(seed=0)
    renderer = env.unwrapped._sensor.privileged_renderer
    if hasattr(renderer, "_rgb"):  # the MuJoCo backend (pyrender returns fresh arrays)
        assert not renderer._rgb.any()
    assert obs["rgb"].shape == (12, 16, 3) and obs["rgb"].any()
    # nor does any public attribute of the env hold the answer key, the world or the sensor
    from sim.scenes import Scene
    from sim.sensors import Sensor
    from sim.world import World

    base = env.unwrapped
    public = {
        n: getattr(base, n)
        for n in dir(base)
        if not n.startswith("_") and n not in ("np_random", "unwrapped")
    }
    assert not [n for n, v in public.items() if isinstance(v, Scene | World | Sensor)]
    env.close()


def test_the_privileged_call_is_the_only_way_to_hr_rgb():
    from sim.sensors import Observation, Sensor

    with pytest.raises(ValueError):
        Observation(np.zeros((480, 640), np.float32), np.zeros((48, 64, 3), np.uint8), np.eye(4), np.eye(3))
    public = {n for n in dir(Sensor) if not n.startswith("_")}
    # observe_depth: depth alone (no colour at all)
    assert public == {"observe", "observe_depth", "privileged_ground_truth", "privileged_renderer", "close"}
    pattern = re.compile(r"privileged_ground_truth\(|\.privileged_renderer\b|\._renderer\b|\._rgb\b|rgb_hr")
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


# The audit's privileged tools beyond the HR reference: the resolution sweep (it integrates the HR
# render to sizes above 16x12) and the learned attacker (trained on HR pairs). Only the audit's
# modules and its command name them.
AUDIT_ONLY = re.compile(
    r"\b(integrate_to|_sweep_point|sweep_summary|train_attacker|load_attacker|render_training_views)\b"
    r"|envs\.attacker|envs import attacker"
)
AUDIT_MODULES = {"envs/privacy.py", "envs/attacker.py", "envs/cli/audit.py"}


def test_the_sweep_and_the_attacker_stay_in_the_audit():
    offenders = []
    for path in [
        *ROOT.glob("sim/**/*.py"),
        *ROOT.glob("perception/**/*.py"),
        *ROOT.glob("nav/**/*.py"),
        *ROOT.glob("envs/**/*.py"),
    ]:
        rel = path.relative_to(ROOT).as_posix()
        if rel not in AUDIT_MODULES and AUDIT_ONLY.search(path.read_text()):
            offenders.append(rel)
    assert offenders == []
    assert AUDIT_ONLY.search("from envs.attacker import load_attacker")  # the pattern can fail


def test_resolutions_are_parsed_and_bad_ones_named():
    from envs.privacy import SWEEP, parse_resolutions

    sizes = parse_resolutions(SWEEP)
    assert sizes[0] == (16, 12) and sizes[-1] == (640, 480) and len(sizes) == 10
    assert parse_resolutions(" 32x24 ,1x1") == ((32, 24), (1, 1))
    for bad, message in [
        ("16x", "not WIDTHxHEIGHT"),
        ("x12", "not WIDTHxHEIGHT"),
        ("16x12x3", "not WIDTHxHEIGHT"),
        ("-16x12", "not WIDTHxHEIGHT"),
        ("", "not WIDTHxHEIGHT"),
        ("0x12", "at least 1x1"),
        ("641x480", "above the 640x480"),
        ("640x481", "above the 640x480"),
        ("16x12,16x12", "listed twice"),
    ]:
        with pytest.raises(ValueError, match=message):
            parse_resolutions(bad)


def test_area_integration_is_the_sensors_at_16x12_and_an_area_mean_elsewhere():
    from envs.privacy import integrate_to
    from sim.sensors import integrate_ulr

    rgb = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    assert np.array_equal(integrate_to(rgb, (16, 12)), integrate_ulr(rgb))  # bit for bit
    assert integrate_to(rgb, (640, 480)) is rgb
    for size in ((24, 18), (96, 72), (48, 36)):  # fractional footprints
        low = integrate_to(rgb, size)
        assert low.shape == (size[1], size[0], 3)
        assert abs(low.astype(float).mean() - rgb.astype(float).mean()) < 0.5  # area preserved
    # one bright pixel block lands in the cell whose footprint holds it, nowhere else
    img = np.zeros((480, 640, 3), np.uint8)
    img[:20, :20] = 255
    low = integrate_to(img, (24, 18))  # footprint 26.7 x 26.7: the block is inside cell (0, 0)
    assert low[0, 0, 0] == pytest.approx(255 * 400 / (640 / 24) ** 2, abs=0.6) and low[1:, 1:].max() == 0


def test_the_known_text_boxes_hold_the_ink_of_each_private_string():
    from sim.sensitive import TEXT_KINDS, sensitive_lines, text_boxes, text_texture

    for kind in TEXT_KINDS:
        img = text_texture(kind, (0.9, 0.9, 0.9), 3)[::-1]  # upright: row 0 at the top
        boxes = text_boxes(kind, 3)
        assert len(boxes) == len(sensitive_lines(kind, 3))
        for x0, y0, x1, y1 in boxes:
            assert 0 <= x0 < x1 <= img.shape[1] and 0 <= y0 < y1 <= img.shape[0]
            assert (img[y0:y1, x0:x1] < 40).any(axis=-1).mean() > 0.05, kind  # ink inside


def test_the_sweep_plot_marks_the_half_point_and_16x12():
    from envs.privacy import margin_text, sweep_plot, sweep_summary

    def point(res, across, exact, box, learned=None):
        p = {
            "resolution": res,
            "pixels_across_sheet": across,
            "exact": exact,
            "total": 10,
            "box_similarity": box,
            "char_similarity": box,
        }
        if learned is not None:
            p["learned_attacker"] = {"exact": learned, "total": 10, "box_similarity": learned / 10}
        return p

    sweep = [
        point("16x12", 8.0, 0, 0.0, 0),
        point("64x48", 32.0, 2, 0.3, 4),
        point("128x96", 64.0, 6, 0.8),
        point("640x480", 320.0, 10, 1.0),
    ]
    summary = sweep_summary(sweep)
    assert summary == {
        "first_over_half": "128x96",
        "first_any_exact": "64x48",
        "first_learned_any_exact": "64x48",
        "linear_margin_16x12": 8.0,
    }
    text = margin_text({"resolution_sweep": sweep, "sweep_summary": summary})
    assert "16x12 gives 8.0 pixels across the sheet and reads 0/10 (the learned attacker 0/10)." in text
    assert "first string read exactly comes at 64x48 (4x the linear resolution: 2/10 plain, 4/10 by" in text
    assert "from 128x96 on (6/10, 8x the linear resolution, 64x the pixels)" in text
    img = sweep_plot(sweep)
    assert img.shape == (620, 980, 3) and img.dtype == np.uint8
    green = (img == np.array([40, 140, 60], np.uint8)).all(axis=-1)
    red = (img == np.array([200, 50, 40], np.uint8)).all(axis=-1)
    assert green.sum() > 100 and red.sum() > 50  # the 50% marker and the attacker's series


def test_the_shipped_attackers_load_run_and_never_saw_the_audits_scene():
    from envs.attacker import load_attacker, run_attacker
    from envs.privacy import sheet_shape, shipped_attackers
    from perception.datasets import parse_seeds
    from sim.scenes import generate_from_seed, preset

    shipped = shipped_attackers()
    assert {(16, 12), (32, 24), (64, 48)} <= set(shipped)
    audit_sheets = {
        o.materials["face"].seed
        for o in generate_from_seed(preset("privacy"), 0).objects
        if o.text_face() is not None
    }
    for size, path in shipped.items():
        assert path.stat().st_size < 2 * 2**20
        model, meta = load_attacker(path)
        assert meta["resolution"] == f"{size[0]}x{size[1]}"
        seeds = parse_seeds(meta["config"]["train_seeds"])
        assert 0 not in seeds and meta["train_views"] >= 1000
        out = run_attacker(model, np.full(sheet_shape("id_card"), 200, np.uint8))
        assert out.shape == sheet_shape("id_card") and out.dtype == np.uint8
    train_sheets = {
        o.materials["face"].seed
        for s in seeds[:10]
        for o in generate_from_seed(preset("privacy"), s).objects
        if o.text_face() is not None
    }
    assert train_sheets and not (train_sheets & audit_sheets)  # other random strings


def test_an_attacker_trains_saves_and_loads_the_same(tmp_path):
    import torch

    from envs.attacker import (
        TrainConfig,
        attacker_input,
        load_attacker,
        run_attacker,
        save_attacker,
        train_attacker,
    )

    config = TrainConfig((32, 24), (101,), views_per_scene=2, steps=3, batch_size=2, crop=32)
    model, meta = train_attacker(config, progress=False)
    save_attacker(model, meta, tmp_path / "a.pt")
    again, meta2 = load_attacker(tmp_path / "a.pt")
    assert (
        meta2 == meta
        and meta["train_views"] == 2
        and "privnav train-attacker --resolutions 32x24" in meta["made_by"]
    )
    x = attacker_input(
        np.full((24, 32, 3), 128, np.uint8),
        np.float32([[200, 150], [440, 150], [440, 330], [200, 330]]),
        "chat",
    )
    half = {k: v.half().float() for k, v in model.state_dict().items()}
    model.load_state_dict(half)  # the checkpoint is fp16: compare at that precision
    assert np.abs(run_attacker(model, x).astype(int) - run_attacker(again, x).astype(int)).max() <= 1
    (tmp_path / "b.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a privacy attacker checkpoint"):
        load_attacker(tmp_path / "b.pt")
    torch.save({"format": "other"}, tmp_path / "c.pt")
    with pytest.raises(ValueError, match="not a privacy attacker checkpoint"):
        load_attacker(tmp_path / "c.pt")


def test_the_audit_command_passes_the_sweep_and_prints_it(monkeypatch, capsys):
    import json

    import envs.privacy
    from envs.cli import main

    seen = {}

    def fake(n, seed, figure=None, resolutions=(), attackers=None):
        seen.update(n=n, seed=seed, resolutions=resolutions, attackers=attackers)
        return {"resolution_sweep": [{"resolution": "16x12"}]}

    monkeypatch.setattr(envs.privacy, "audit", fake)
    assert main(["privacy-audit", "--frames", "3", "--resolutions", "16x12,64x48", "--json"]) == 0
    assert seen == {"n": 3, "seed": 0, "resolutions": ((16, 12), (64, 48)), "attackers": None}
    assert json.loads(capsys.readouterr().out)["resolution_sweep"] == [{"resolution": "16x12"}]


@pytest.mark.slow
def test_make_privacy_reproduces_the_committed_audit():
    """`make privacy`'s numbers (docs/privacy/privacy.json) come back from the same command."""
    import json

    from envs.privacy import SWEEP, audit, parse_resolutions

    committed = json.loads((ROOT / "docs" / "privacy" / "privacy.json").read_text())
    r = audit(committed["frames"], committed["seed"], resolutions=parse_resolutions(SWEEP))
    for k in ("hr_rgb", "ulr_rgb", "learned_attacker"):
        assert r[k] == committed[k], k
    assert r["resolution_sweep"] == committed["resolution_sweep"]
    assert r["sweep_summary"] == committed["sweep_summary"]


@pytest.mark.slow
def test_no_training_scene_of_the_shipped_attackers_holds_an_audit_sheet():
    from envs.attacker import load_attacker
    from envs.privacy import shipped_attackers
    from perception.datasets import parse_seeds
    from sim.scenes import generate_from_seed, preset

    def sheets(seed):
        return {
            o.materials["face"].seed
            for o in generate_from_seed(preset("privacy"), seed).objects
            if o.text_face() is not None
        }

    audit_sheets = sheets(0)
    seeds = set()
    for path in shipped_attackers().values():
        seeds |= set(parse_seeds(load_attacker(path)[1]["config"]["train_seeds"]))
    assert 0 not in seeds and all(not (sheets(s) & audit_sheets) for s in sorted(seeds))
