"""2D models: the predict contract, privacy of the input path, training reduces the loss."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from perception.datasets import FrameDataset
from perception.models import TRAINABLE, build
from perception.models.oracle import oracle_predict
from perception.train import TrainArgs, batch_tensors, load_arrays, losses


@pytest.fixture(scope="module")
def frame(tiny_dataset):
    return FrameDataset(tiny_dataset, privileged=True)[0]


@pytest.mark.parametrize("name", TRAINABLE)
def test_predict_contract(name, frame):
    torch.manual_seed(0)
    model = build(name)
    probs, feats = model.predict(frame["depth"], frame["rgb_ulr"])
    assert probs.shape == (20, 480, 640) and probs.dtype == np.float32
    assert feats.shape[1:] == (480, 640) and feats.shape[0] == model.feature_dim
    np.testing.assert_allclose(probs.sum(0), 1.0, atol=1e-4)
    again, _ = model.predict(frame["depth"], frame["rgb_ulr"])
    # oneDNN may pick other kernels for other buffer alignments: equal to float precision, not bits
    np.testing.assert_allclose(probs, again, atol=1e-6)


def test_predict_rejects_hr_rgb(frame):
    with pytest.raises(ValueError, match="12, 16, 3"):
        build("ours").predict(frame["depth"], frame["privileged_rgb"])


@pytest.mark.parametrize("name", ["ours", "ulr_only", "depth_only", "rgbd_fusion"])
def test_private_models_never_use_hr_rgb(name, frame):
    """The 16x12 path: handing a private model the privileged image changes nothing."""
    torch.manual_seed(0)
    model = build(name).eval()
    b = {k: torch.from_numpy(np.asarray(v))[None] for k, v in frame.items() if k != "scene_seed"}
    depth = b["depth"][:, None].float()
    rgb = b["rgb_ulr"].permute(0, 3, 1, 2).float() / 255
    hr = b["privileged_rgb"].permute(0, 3, 1, 2).float() / 255

    class Untouchable:
        """Stands in for the privileged image: any use of it raises."""

        def __getattr__(self, name):
            raise AssertionError(f"a private model touched the privileged RGB ({name})")

    with torch.no_grad():
        a = model(depth, rgb, None)["logits"]
        c = model(depth, rgb, hr)["logits"]
        model(depth, rgb, Untouchable())  # never read, not even its shape
    torch.testing.assert_close(a, c, atol=1e-6, rtol=0)
    assert model.private


def test_the_hr_reference_is_marked_non_private(frame):
    model = build("rgbd_hr").eval()
    assert not model.private
    depth = torch.from_numpy(frame["depth"])[None, None]
    rgb = torch.from_numpy(frame["rgb_ulr"]).permute(2, 0, 1)[None].float() / 255
    hr = torch.from_numpy(frame["privileged_rgb"]).permute(2, 0, 1)[None].float() / 255
    with torch.no_grad():
        assert not torch.equal(model(depth, rgb, hr)["logits"], model(depth, rgb, None)["logits"])


@pytest.mark.parametrize("name", ["ours", "depth_only"])
def test_a_few_steps_reduce_the_loss(name, tiny_dataset):
    torch.manual_seed(0)
    data = load_arrays(FrameDataset(tiny_dataset, privileged=True))
    model = build(name)
    opt = torch.optim.AdamW(model.parameters(), lr=2e-3)
    batch = batch_tensors(data, np.arange(4))
    model.train()
    first = None
    for _ in range(6):
        terms = losses(model, model(batch["depth"], batch["rgb"], batch["hr"]), batch)
        first = float(terms["total"].detach()) if first is None else first
        opt.zero_grad()
        terms["total"].backward()
        opt.step()
    assert float(terms["total"].detach()) < first


def test_training_checkpoints_and_resumes(tmp_path, tiny_dataset):
    from perception.models import load_checkpoint
    from perception.train import train

    args = TrainArgs(model="depth_only", data=str(tiny_dataset), out=str(tmp_path), epochs=1, batch_size=2)
    train(args, progress=False)
    model, meta = load_checkpoint(tmp_path / "last.pt")  # weights_only=True inside
    assert meta["data"]["train_seeds"] == [500, 501] and meta["model"]["name"] == "depth_only"
    assert (tmp_path / "log.csv").read_text().startswith("epoch,")
    longer = TrainArgs(model="depth_only", data=str(tiny_dataset), out=str(tmp_path), epochs=2, batch_size=2)
    with pytest.raises(ValueError, match="other arguments"):
        train(longer, progress=False)


def test_the_separable_ours_trains_reloads_as_itself_and_is_ours_only(tmp_path, tiny_dataset, monkeypatch):
    """``--separable`` (issue 13's cheaper ``ours``): the same outputs' shapes with 0.63x the
    parameters; its checkpoint names the option and reloads into the separable network (and
    into ONNX Runtime, with the same argmax as torch); the shipped ``ours`` config does not
    name it; no other model has it."""
    from perception.models import load_checkpoint
    from perception.models.backend import OnnxModel
    from perception.train import train

    plain, separable = build("ours"), build("ours", separable=True)
    assert "separable" not in plain.config and separable.config["separable"] is True
    ratio = sum(p.numel() for p in separable.parameters()) / sum(p.numel() for p in plain.parameters())
    assert 0.55 < ratio < 0.7
    args = TrainArgs(
        model="ours", data=str(tiny_dataset), out=str(tmp_path), epochs=1, batch_size=2, separable=True
    )
    train(args, progress=False)
    model, meta = load_checkpoint(tmp_path / "last.pt")
    assert meta["model"]["separable"] is True and model.separable
    frame = FrameDataset(tiny_dataset)[0]
    probs, _ = model.predict(frame["depth"], frame["rgb_ulr"], stride=3)
    assert probs.shape == (20, 160, 214)
    monkeypatch.setenv("PRIVNAV_CACHE", str(tmp_path / "cache"))
    onnx_probs, _ = OnnxModel(model).predict(frame["depth"], frame["rgb_ulr"], stride=3)
    assert (onnx_probs.argmax(0) == probs.argmax(0)).mean() > 0.999
    with pytest.raises(ValueError, match="only ours has the separable variant"):
        build("depth_only", separable=True)
    with pytest.raises(ValueError, match="only ours has the separable variant"):
        TrainArgs(model="rgbd_fusion", data=str(tiny_dataset), out=str(tmp_path), separable=True)


def test_oracle_is_one_hot():
    label = np.array([[0, 3], [255, 19]], dtype=np.uint8)
    probs, _ = oracle_predict(label)
    assert probs.shape == (20, 2, 2)
    assert probs[0, 0, 0] == 1 and probs[3, 0, 1] == 1 and probs[19, 1, 1] == 1
    np.testing.assert_allclose(probs[:, 1, 0], 1 / 20)


def test_the_plateau_schedule_drops_the_rate_twice_then_stops():
    from perception.train import MIN_GAIN, PLATEAU_FACTOR, Plateau

    p = Plateau()
    steps = [p.update(m, e, patience=2) for e, m in enumerate([0.30, 0.35, 0.35, 0.35 + MIN_GAIN / 2], 1)]
    assert steps == [(True, False), (True, False), (False, False), (False, False)]
    assert p.drops == 1 and p.scale == PLATEAU_FACTOR and p.best_epoch == 2  # a tiny gain is none
    assert p.update(0.40, 5, 2) == (True, False) and p.waited == 0
    rest = [p.update(0.40, e, 2) for e in range(6, 10)]
    assert rest[-1] == (False, True) and p.drops == 2 and p.best_epoch == 5


def test_a_plateau_run_stops_ships_its_best_epoch_and_resumes_as_stopped(tmp_path, tiny_dataset):
    from envs.datagen import generate_dataset
    from perception.train import export_checkpoint, train

    val = generate_dataset(tmp_path / "val", [510], 2, "val", progress=False)["out"]
    args = TrainArgs(
        model="depth_only",
        data=str(tiny_dataset),
        val=val,
        out=str(tmp_path / "run"),
        epochs=10,
        batch_size=2,
        lr=1e-9,  # nothing moves: no epoch after the first is a gain
        patience=1,
        max_frames=2,
        threads=1,
    )
    last = train(args, progress=False)
    assert last["epoch"] == 4  # 1: the best; 2 and 3: a drop each; 4: the plateau after them
    log = (tmp_path / "run" / "log.csv").read_text().splitlines()
    assert len(log) == 5 and "lr" in log[0]
    record = export_checkpoint(tmp_path / "run", tmp_path / "m.pt")
    assert record["epochs"] == 1 and record["epochs_trained"] == 4 and record["train_style"] == "home"
    assert train(args, progress=False)["epoch"] == 4  # resuming a stopped run trains nothing
    ck = torch.load(tmp_path / "run" / "last.pt", weights_only=False)
    assert ck["data"]["val_style"] == "home" and record["code_commit"] == ck["code_commit"]
    assert ck["code_commit"] is None or len(ck["code_commit"].split("+")[0]) == 40
    classic_val = generate_dataset(
        tmp_path / "classic_val", [511], 2, "val", style="classic", progress=False
    )["out"]
    with pytest.raises(ValueError, match="style 'classic', the training data in 'home'"):
        train(dataclasses.replace(args, val=classic_val, out=str(tmp_path / "mixed")), progress=False)
    # a run not yet stopped (killed, or still training) is refused, and so is a best.pt of another run
    running = tmp_path / "running"
    running.mkdir()
    ck = torch.load(tmp_path / "run" / "last.pt", weights_only=False)
    torch.save({**ck, "stopped": False, "epoch": 2, "history": ck["history"][:3]}, running / "last.pt")
    with pytest.raises(ValueError, match="has not finished .*epoch 3 of at most 10"):
        export_checkpoint(running, tmp_path / "x.pt")
    torch.save(ck, running / "last.pt")
    best = torch.load(tmp_path / "run" / "best.pt", weights_only=False)
    torch.save({**best, "args": {**best["args"], "lr": 1e-3}}, running / "best.pt")
    with pytest.raises(ValueError, match="best.pt: not an epoch of the run"):
        export_checkpoint(running, tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()
    with pytest.raises(ValueError, match="validation set"):
        TrainArgs(model="depth_only", data="d", out="o", patience=2)


def test_a_plateau_run_that_reached_its_cap_goes_on_under_a_higher_one(tmp_path, tiny_dataset):
    from dataclasses import replace

    from envs.datagen import generate_dataset
    from perception.train import train

    val = generate_dataset(tmp_path / "val", [510], 2, "val", progress=False)["out"]
    base = dict(model="depth_only", data=str(tiny_dataset), val=val, batch_size=2, patience=3, threads=1)
    capped = TrainArgs(out=str(tmp_path / "a"), epochs=1, **base)
    train(capped, progress=False)
    train(replace(capped, epochs=2), progress=False)  # raised: resumes at epoch 2
    whole = train(TrainArgs(out=str(tmp_path / "b"), epochs=2, **base), progress=False)

    def curve(run):
        return [r.split(",")[:-1] for r in (tmp_path / run / "log.csv").read_text().splitlines()]

    assert curve("a") == curve("b") and len(curve("a")) == 3 and whole["epoch"] == 2  # no seconds
    one_cycle = TrainArgs(
        model="depth_only", data=str(tiny_dataset), out=str(tmp_path / "c"), epochs=1, batch_size=2
    )
    train(one_cycle, progress=False)
    with pytest.raises(ValueError, match="other arguments"):  # its schedule spans the cap
        train(replace(one_cycle, epochs=2), progress=False)


def test_depth_noise_augmentation_is_the_sensors_model_and_repeats(tiny_dataset):
    data = load_arrays(FrameDataset(tiny_dataset))
    idx = np.arange(2)
    clean = batch_tensors(data, idx)["depth"]
    noisy = [
        batch_tensors(data, idx, noisy=np.array([True, False]), rng=np.random.default_rng(3))["depth"]
        for _ in range(2)
    ]
    assert torch.equal(noisy[0], noisy[1])
    assert not torch.equal(noisy[0][0], clean[0]) and torch.equal(noisy[0][1], clean[1])
    assert torch.all(noisy[0][0][clean[0] == 0] == 0)  # no return stays no return
    kept = noisy[0][0] > 0  # edge dropout reads some pixels as no return; the rest move a little
    assert 0.9 < float(kept.float().mean()) < 1.0
    assert float((noisy[0][0] - clean[0])[kept].abs().max()) < 0.5


def test_batchnorm_recalibration_gives_the_statistics_of_the_frames(tiny_dataset):
    from perception.train import recalibrate_batchnorm

    torch.manual_seed(0)
    data = load_arrays(FrameDataset(tiny_dataset))
    model = build("depth_only")
    norms = [m for m in model.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    first, inputs = norms[0], []
    first.register_forward_hook(lambda m, x, y: inputs.append(x[0].detach()))
    for m in norms:  # stale statistics, as momentum leaves them behind moving weights
        m.running_mean.fill_(5.0)
        m.running_var.fill_(50.0)
    model.eval()
    idx = np.arange(6)
    recalibrate_batchnorm(model, data, idx, 4, feed_hr=False)
    assert not model.training and first.momentum == 0.1  # the model is left as it was
    x = torch.cat(inputs)  # two batches (4 + 2 frames) of the first layer's input
    assert x.shape[0] == 6
    # a cumulative average over the two batches, each weighted equally
    mean = (inputs[0].mean((0, 2, 3)) + inputs[1].mean((0, 2, 3))) / 2
    var = (inputs[0].var((0, 2, 3)) + inputs[1].var((0, 2, 3))) / 2  # unbiased, as BatchNorm's
    torch.testing.assert_close(first.running_mean, mean, rtol=1e-4, atol=1e-6)
    torch.testing.assert_close(first.running_var, var, rtol=1e-4, atol=1e-6)
    assert all(float(m.running_var.mean()) != 50.0 for m in norms)


def _model_set(folder: Path, ours_noise: float = 0.0, ours_data: dict | None = None) -> Path:
    """A --models folder of the shipped checkpoints, its ``ours`` with its weights jittered
    (so that a row that read the shipped file scores otherwise) and its data record changed."""
    import shutil

    from perception.models import ASSET_DIR, PROTOCOLS

    folder.mkdir()
    for ckpt in {c for c, _ in PROTOCOLS.values()}:
        shutil.copyfile(ASSET_DIR / f"{ckpt}.pt", folder / f"{ckpt}.pt")
    ck = torch.load(folder / "ours.pt", weights_only=True)
    g = torch.Generator().manual_seed(0)
    for k, v in ck["state_dict"].items():
        if v.is_floating_point() and ours_noise:
            ck["state_dict"][k] = v + ours_noise * v.abs().mean() * torch.randn(v.shape, generator=g).to(
                v.dtype
            )
    ck["data"] |= ours_data or {}
    torch.save(ck, folder / "ours.pt")
    return folder


def test_table_one_has_a_zero_shot_column_from_the_shifted_split(tmp_path, tiny_dataset):
    from envs.datagen import generate_dataset
    from perception.evaluate import evaluate
    from perception.report import ROWS, report2d

    # the test split's viewpoints in the style no model was trained on
    shifted = generate_dataset(tmp_path / "shifted", [500, 501], 3, "test", style="shifted", progress=False)[
        "out"
    ]
    out = tmp_path / "table.md"
    models = _model_set(tmp_path / "models", ours_noise=0.5)
    summary = report2d(tiny_dataset, out, zero_shot=Path(shifted), models_dir=models)
    text = out.read_text()
    assert f"checkpoints from `{models}`" in text and f"--models {models}" in text
    # the ours row ran the folder's checkpoint, not the shipped one of its name
    assert summary["ours"]["miou"] == evaluate(str(models / "ours.pt"), tiny_dataset)["miou"]
    assert summary["ours"]["miou"] != evaluate("ours", tiny_dataset)["miou"]
    assert "zero-shot mIoU" in text and "style `shifted`" in text and "style `home`" in text
    assert f"--zero-shot {shifted}" in text and "--style shifted" in text
    for name, *_ in ROWS:
        r = summary[name]
        assert 0.0 <= r["zero_shot_miou"] <= 1.0 and r["miou"] <= r["miou_present"]
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}` |"))
        assert f"| {100 * r['miou']:.1f} | {100 * r['miou_present']:.1f} | {100 * r['macc']:.1f} |" in row
        assert row.endswith(f" {100 * r['zero_shot_miou']:.1f} | {100 * r['zero_shot_macc']:.1f} |")
    # the columns are two measurements: a split unlike training scores otherwise
    assert any(summary[n]["zero_shot_miou"] != summary[n]["miou"] for n, *_ in ROWS)


def test_table_one_refuses_splits_it_would_not_measure_held_out(tmp_path, tiny_dataset):
    """Before any model runs: a checkpoint trained on a test scene, a zero-shot split in a
    checkpoint's own style or of other scenes, and a file that holds another model."""
    import shutil

    from perception.evaluate import evaluate
    from perception.models import ASSET_DIR
    from perception.report import report2d

    seen = _model_set(tmp_path / "seen", ours_data={"train_seeds": [3, 501]})
    with pytest.raises(ValueError, match=r"ours.pt: trained or chosen on scenes of the test split .*\[501\]"):
        report2d(tiny_dataset, tmp_path / "t.md", models_dir=seen)
    shipped = _model_set(tmp_path / "shipped")
    with pytest.raises(ValueError, match="trained or chosen on the zero-shot split's style 'home'"):
        report2d(tiny_dataset, tmp_path / "t.md", zero_shot=tiny_dataset, models_dir=shipped)
    fewer = tmp_path / "fewer"
    from envs.datagen import generate_dataset

    generate_dataset(fewer, [500], 3, "test", style="shifted", progress=False)
    with pytest.raises(ValueError, match="not the test split's scenes and frames"):
        report2d(tiny_dataset, tmp_path / "t.md", zero_shot=fewer, models_dir=shipped)
    same = tmp_path / "same"
    generate_dataset(same, [500, 501], 3, "train", style="shifted", progress=False)
    elsewhere = tmp_path / "elsewhere"  # the same scenes and frame count, other viewpoints
    shutil.copytree(same, elsewhere)
    shard = next(elsewhere.glob("*.npz"))
    with np.load(shard) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["pose"][:, 0, 3] += 0.5
    np.savez(shard, **arrays)
    with pytest.raises(ValueError, match="the test split's scenes, but not its viewpoints"):
        report2d(tiny_dataset, tmp_path / "t.md", zero_shot=elsewhere, models_dir=shipped)
    chosen = _model_set(tmp_path / "chosen", ours_data={"val_style": "shifted"})  # epochs chosen on it
    with pytest.raises(
        ValueError, match="ours.pt: trained or chosen on the zero-shot split's style 'shifted'"
    ):
        report2d(tiny_dataset, tmp_path / "t.md", zero_shot=same, models_dir=chosen)
    unrecorded = _model_set(tmp_path / "unrecorded")
    ck = torch.load(unrecorded / "depth_only.pt", weights_only=True)
    torch.save({k: v for k, v in ck.items() if k != "data"}, unrecorded / "depth_only.pt")
    with pytest.raises(ValueError, match="depth_only.pt: records no training scenes"):
        report2d(tiny_dataset, tmp_path / "t.md", zero_shot=same, models_dir=unrecorded)
    assert not (tmp_path / "t.md").exists()
    shutil.copyfile(ASSET_DIR / "depth_only.pt", shipped / "ours.pt")  # misnamed
    with pytest.raises(ValueError, match="ours.pt: holds a depth_only model, not ours"):
        evaluate("ours", tiny_dataset, models_dir=shipped)


def test_class_weights_lift_rare_classes_by_the_power_of_their_rarity():
    from perception.train import class_weights
    from sim.classes import NUM_CLASSES

    labels = np.array([0] * 600 + [1] * 100 + [4] * 100 + [16] * 25 + [255] * 50, np.uint8)
    w = class_weights(labels, 0.5)
    assert w.shape == (NUM_CLASSES,)
    assert w[1] == pytest.approx(1.0) and w[4] == pytest.approx(1.0)  # the median frequency
    assert w[0] == pytest.approx((100 / 600) ** 0.5) and w[16] == pytest.approx(2.0)
    assert w[2] == 1.0  # absent from training: no pixel to weigh
    assert torch.equal(class_weights(labels, 0.0), torch.ones(NUM_CLASSES))
    with pytest.raises(ValueError, match="class_balance"):
        TrainArgs(model="depth_only", data="d", out="o", class_balance=2.0)


def test_a_run_from_before_an_argument_existed_resumes_with_its_default(tmp_path, tiny_dataset):
    from perception.train import train

    args = TrainArgs(model="depth_only", data=str(tiny_dataset), out=str(tmp_path), epochs=1, batch_size=2)
    first = train(args, progress=False)
    ckpt = torch.load(tmp_path / "last.pt", weights_only=True)
    del ckpt["args"]["ss_weight"]  # as written before the argument was added
    torch.save(ckpt, tmp_path / "last.pt")
    assert train(args, progress=False) == first  # resumed: nothing left to train
    other = TrainArgs(
        model="depth_only", data=str(tiny_dataset), out=str(tmp_path), epochs=1, batch_size=2, ss_weight=1.0
    )
    with pytest.raises(ValueError, match="other arguments"):
        train(other, progress=False)


def test_the_ss_weight_scales_the_semantic_terms_against_sr(tiny_dataset):
    torch.manual_seed(0)
    data = load_arrays(FrameDataset(tiny_dataset, privileged=True))
    model = build("ours")
    batch = batch_tensors(data, np.arange(2))
    with torch.no_grad():
        out = model(batch["depth"], batch["rgb"], None)
    paper, equal = losses(model, out, batch), losses(model, out, batch, ss_weight=1.0)
    assert float(paper["total"]) == pytest.approx(float(paper["sr"] + 0.1 * paper["ss"]), rel=1e-6)
    assert float(equal["total"]) == pytest.approx(float(equal["sr"] + equal["ss"]), rel=1e-6)


def test_rgb_dropout_greys_the_colour_input_and_is_not_scored_for_sr(tiny_dataset):
    from perception.losses import sr_loss
    from perception.models.nets import RGB_MEAN

    torch.manual_seed(0)
    data = load_arrays(FrameDataset(tiny_dataset, privileged=True))
    idx = np.arange(3)
    plain = batch_tensors(data, idx)
    grey = batch_tensors(data, idx, grey=np.array([True, False, True]))
    assert torch.all(grey["rgb"][[0, 2]] == RGB_MEAN) and torch.equal(grey["rgb"][1], plain["rgb"][1])
    assert torch.equal(grey["hr"], plain["hr"])  # the SR target is not an input: kept
    assert torch.equal(grey["depth"], plain["depth"]) and grey["grey"].tolist() == [True, False, True]
    hr_input = batch_tensors(data, idx, grey=np.array([True, False, False]), grey_hr=True)
    assert torch.all(hr_input["hr"][0] == RGB_MEAN) and torch.equal(hr_input["hr"][1], plain["hr"][1])
    model = build("ours")
    with torch.no_grad():
        out = model(grey["depth"], grey["rgb"], None)
    # SR is scored on the frame that kept its colour only
    assert float(losses(model, out, grey)["sr"]) == pytest.approx(
        float(sr_loss(out["sr"][1:2], grey["hr"][1:2]))
    )
    every = batch_tensors(data, idx, grey=np.ones(3, bool))
    assert float(losses(model, out, every)["sr"]) == 0.0
    with pytest.raises(ValueError, match="rgb_dropout"):
        TrainArgs(model="ours", data="d", out="o", rgb_dropout=1.5)


def test_upsample_at_is_the_bilinear_resize_at_every_strideth_pixel():
    import torch.nn.functional as F

    from perception.models.nets import _bilinear_axis, upsample_at

    x = np.random.default_rng(0).random((5, 60, 80), dtype=np.float32)
    full = F.interpolate(torch.from_numpy(x)[None], size=(480, 640), mode="bilinear", align_corners=False)[0]
    for stride in (1, 3, 4):
        got = upsample_at(x, stride)
        assert got.shape == (5, -(-480 // stride), -(-640 // stride)) and got.dtype == np.float32
        assert np.allclose(got, full.numpy()[:, ::stride, ::stride], atol=1e-6)
        # the same floats as the plain two-pass formula (np.take only changes the speed)
        r0, r1, h0, h1 = _bilinear_axis(60, 480, stride)
        c0, c1, w0, w1 = _bilinear_axis(80, 640, stride)
        cols = w0 * x[:, :, c0] + w1 * x[:, :, c1]
        assert np.array_equal(got, h0[:, None] * cols[:, r0] + h1[:, None] * cols[:, r1])


class _Recorder:
    """A stand-in 2D model for ``evaluate``: records the colour inputs it is given."""

    def __init__(self):
        self.rgb, self.hr = [], []

    def __call__(self, depth, rgb, hr):
        self.rgb.append(rgb.clone())
        self.hr.append(None if hr is None else hr.clone())
        return {"logits": torch.zeros(len(depth), 20, 120, 160)}


@pytest.mark.parametrize("feed_hr", [False, True])
def test_eval2d_colour_ablation_gives_grey_or_another_frames_colour(tiny_dataset, monkeypatch, feed_hr):
    import perception.evaluate as ev
    import perception.models.backend as backend
    from perception.models.nets import RGB_MEAN

    recorder = _Recorder()
    monkeypatch.setattr(ev, "resolve", lambda name, models_dir=None: (None, {}, feed_hr))
    monkeypatch.setattr(backend, "with_backend", lambda model, name, hr=False: recorder)
    ds = FrameDataset(tiny_dataset, privileged=True)
    n = len(ds)
    own = torch.stack([torch.from_numpy(ds[i]["rgb_ulr"]).permute(2, 0, 1).float() / 255 for i in range(n)])
    for colour in ("own", "grey", "other"):
        recorder.rgb.clear(), recorder.hr.clear()
        result = ev.evaluate("depth_only", tiny_dataset, batch_size=4, colour=colour)
        assert result["colour"] == colour and result["frames"] == n
        rgb = torch.cat(recorder.rgb)
        hr = torch.cat(recorder.hr) if feed_hr else None
        if colour == "own":
            assert torch.equal(rgb, own)
        elif colour == "grey":
            assert torch.all(rgb == RGB_MEAN) and (hr is None or torch.all(hr == RGB_MEAN))
        else:  # frame i gets frame (i + n // 2) % n's colour, across batch boundaries
            assert torch.equal(rgb, own[(torch.arange(n) + n // 2) % n])
            assert not torch.equal(rgb, own)
        if feed_hr and colour != "grey":
            assert hr.shape[-2:] == (120, 160)
    with pytest.raises(ValueError, match="colour must be one of"):
        ev.evaluate("depth_only", tiny_dataset, colour="shuffled")
    with pytest.raises(ValueError, match="two frames"):
        ev.evaluate("depth_only", tiny_dataset, max_frames=1, colour="other")


def test_a_model_that_reads_no_colour_scores_the_same_without_it(tiny_dataset):
    from perception.evaluate import evaluate

    scores = {
        c: evaluate("depth_only", tiny_dataset, colour=c)["per_class_iou"] for c in ("own", "grey", "other")
    }
    assert scores["own"] == scores["grey"] == scores["other"]


def _log(path: Path, rows: list[dict]) -> Path:
    from perception.train import _write_log

    _write_log(rows, path)
    return path


def test_curves2d_overlays_runs_and_names_the_epoch_best_pt_holds(tmp_path):
    from perception.curves import plot_curves

    def row(epoch, miou, lr):
        return {
            "epoch": epoch,
            "loss_ss": 2.0 / epoch,
            "loss_total": 1.0,
            "val_miou": miou,
            "val_macc": 0.5,
            "lr": lr,
        }

    a = tmp_path / "a"
    a.mkdir()
    # epoch 3 rises by less than MIN_GAIN over epoch 2: best.pt stays at epoch 2
    _log(a / "log.csv", [row(1, 0.30, 2e-3), row(2, 0.40, 2e-3), row(3, 0.401, 4e-4), row(4, 0.39, 8e-5)])
    b = _log(tmp_path / "b.csv", [row(1, 0.20, 2e-3), row(2, 0.25, 2e-3)])
    out = tmp_path / "fig" / "curves.png"
    result = plot_curves([a, b], out, ["with", "without"])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert result["runs"]["with"] == {
        "epochs": 4,
        "best_val_miou": 0.40,
        "best_epoch": 2,
        "last_val_miou": 0.39,
        "rate_cut_at": [3, 4],
    }
    assert result["runs"]["without"]["best_epoch"] == 2 and result["runs"]["without"]["rate_cut_at"] == []


def test_curves2d_refuses_bad_runs_before_writing(tmp_path):
    from perception.curves import plot_curves

    out = tmp_path / "c.png"
    good = _log(tmp_path / "good.csv", [{"epoch": 1, "loss_ss": 1.0, "val_miou": 0.1, "lr": 1e-3}])
    no_val = _log(tmp_path / "noval.csv", [{"epoch": 1, "loss_ss": 1.0, "lr": 1e-3}])
    with pytest.raises(ValueError, match="no train2d log.csv"):
        plot_curves([good, tmp_path / "missing"], out)
    with pytest.raises(ValueError, match="without --val"):
        plot_curves([good, no_val], out)
    with pytest.raises(ValueError, match="1 labels for 2 runs"):
        plot_curves([good, good], out, ["one"])
    assert not out.exists()


def test_a_seed_gives_the_initial_weights_the_shipped_runs_started_from():
    """The modules are built in the order the shipped ``ours`` was trained with (round 21's
    separable option had moved the SR branch's last conv first, and the seed no longer gave
    those weights): a fingerprint of seed 0's initial parameters, recorded from the code
    before that change (commit c763379's parent)."""
    recorded = {"ours": 2560550.652468646, "ulr_only": 813306.599774717, "rgbd_fusion": 766843.3723130635}
    for name, fingerprint in recorded.items():
        torch.manual_seed(0)
        params = build(name).named_parameters()
        got = sum((i + 1) * float(p.detach().double().abs().sum()) for i, (_, p) in enumerate(params))
        assert got == pytest.approx(fingerprint, rel=1e-12), name
