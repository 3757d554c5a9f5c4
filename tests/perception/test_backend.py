"""Inference at the consumers' resolution, and the ONNX Runtime backend against eager torch."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.models import PROTOCOLS, build, resolve
from perception.models.backend import OnnxModel, weights_digest, with_backend
from perception.semantic_map import SemanticMap


@pytest.fixture(scope="module")
def held_out_frames():
    """Frames of a scene no model was trained or validated on (seed 9100), from four poses."""
    from sim.scenes import scene_for_seed
    from sim.sensors import Sensor
    from sim.world import BasePose, World

    scene = scene_for_seed(9100)
    world = World(scene)
    rng = np.random.default_rng(0)
    frames = []
    with Sensor(world) as sensor:
        for k in range(4):
            x, y = scene.sample_free_position(rng)
            world.reset(BasePose(x, y, k * np.pi / 2))
            frames.append(sensor.observe())
    return frames


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PRIVNAV_CACHE", str(tmp_path))
    return tmp_path / "onnx"


def test_strided_prediction_is_the_full_one_at_those_pixels(held_out_frames):
    torch.manual_seed(0)
    model = build("ours")
    obs = held_out_frames[0]
    probs, feats = model.predict(obs.depth, obs.rgb)
    for stride in (2, 3, 4):
        p, f = model.predict(obs.depth, obs.rgb, stride=stride)
        assert p.shape == (20, -(-480 // stride), -(-640 // stride))
        np.testing.assert_allclose(p, probs[:, ::stride, ::stride], atol=1e-6, rtol=0)
        np.testing.assert_allclose(f, feats[:, ::stride, ::stride], atol=1e-5, rtol=0)
    with pytest.raises(ValueError, match="stride"):
        model.predict(obs.depth, obs.rgb, stride=0)


def test_a_map_from_strided_predictions_is_the_map_from_full_ones(held_out_frames):
    torch.manual_seed(0)
    model = build("ours")
    full, strided = SemanticMap(), SemanticMap()
    for obs in held_out_frames:
        full.integrate(obs.depth, obs.K, obs.pose, *model.predict(obs.depth, obs.rgb), obs.rgb)
        p, f = model.predict(obs.depth, obs.rgb, stride=strided.stride)
        strided.integrate(obs.depth, obs.K, obs.pose, p, f, obs.rgb)
    assert len(full) == len(strided) > 1000
    np.testing.assert_array_equal(full.labels("lifted"), strided.labels("lifted"))
    np.testing.assert_allclose(full.probabilities("lifted"), strided.probabilities("lifted"), atol=1e-5)
    with pytest.raises(ValueError, match="probs must be"):
        strided.integrate(obs.depth, obs.K, obs.pose, p[:, :-1], f, obs.rgb)


def _agreement(a: np.ndarray, b: np.ndarray) -> float:
    return float((a.argmax(0) == b.argmax(0)).mean())


def _check_agreement(name: str, frames) -> None:
    net, _, feed_hr = resolve(name)
    onnx = with_backend(net, "onnx", feed_hr)
    assert isinstance(onnx, OnnxModel) and onnx.path.is_file()
    for obs in frames:
        hr = np.zeros((120, 160, 3), np.uint8) if feed_hr else None
        for stride in (1, 3):
            p_torch, _ = net.predict(obs.depth, obs.rgb, hr, stride=stride)
            p_onnx, f_onnx = onnx.predict(obs.depth, obs.rgb, hr, stride=stride)
            assert p_onnx.shape == p_torch.shape and f_onnx.dtype == np.float32
            assert _agreement(p_torch, p_onnx) >= 0.999, name
            np.testing.assert_allclose(p_onnx, p_torch, atol=1e-4)


def test_onnx_agrees_with_torch_on_held_out_frames(cache, held_out_frames):
    _check_agreement("ours", held_out_frames)
    # batches, as eval2d feeds them: the exported graph's batch is dynamic
    net, _, _ = resolve("ours")
    onnx = with_backend(net, "onnx")
    depth = torch.from_numpy(np.stack([o.depth for o in held_out_frames]))[:, None]
    rgb = torch.from_numpy(np.stack([o.rgb for o in held_out_frames])).permute(0, 3, 1, 2).float() / 255
    with torch.no_grad():
        expected = net(depth, rgb)["logits"].argmax(1)
    assert (onnx(depth, rgb)["logits"].argmax(1) == expected).float().mean() >= 0.999


def test_the_export_is_cached_by_weights(cache, held_out_frames):
    net, _, _ = resolve("depth_only")
    first = OnnxModel(net)
    stamp = first.path.stat().st_mtime_ns
    again = OnnxModel(resolve("depth_only")[0])
    assert again.path == first.path and again.path.stat().st_mtime_ns == stamp  # not exported again
    with torch.no_grad():
        next(net.parameters()).add_(1.0)  # a retrained checkpoint is another file, never stale
    assert weights_digest(net) not in first.path.name
    changed = OnnxModel(net)
    assert changed.path != first.path and len(list(cache.glob("*.onnx"))) == 2
    with pytest.raises(ValueError, match="backend must be one of torch, onnx"):
        with_backend(net, "tensorrt")


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PROTOCOLS))
def test_every_protocol_agrees_on_onnx(name, cache, held_out_frames):
    _check_agreement(name, held_out_frames)


class _ExportForms(torch.nn.Module):
    """The two ops written out for export: the coarse cells' mean depth and a softmax over
    channels."""

    def forward(self, depth, logits):
        from perception.models.blocks import channel_softmax
        from perception.models.nets import token_points

        return token_points(depth, (15, 20)), channel_softmax(logits)


def _exported(args, path, monkeypatch, plain: bool):
    """(outputs under ONNX Runtime, op types) of ``_ExportForms`` exported to ``path``; with
    ``plain``, the plain ops, as before they were written out."""
    import contextlib
    import io

    import onnx
    import onnxruntime as ort

    with monkeypatch.context() as m:
        if plain:
            m.setattr(torch.onnx, "is_in_onnx_export", lambda: False)
        with torch.no_grad(), contextlib.redirect_stdout(io.StringIO()):
            torch.onnx.export(_ExportForms(), args, str(path), dynamo=True, external_data=False)
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    feeds = {i.name: a.numpy() for i, a in zip(session.get_inputs(), args, strict=True)}
    return session.run(None, feeds), {n.op_type for n in onnx.load(str(path)).graph.node}


def test_the_export_forms_give_onnx_runtime_the_plain_ops_floats(tmp_path, monkeypatch, held_out_frames):
    # ONNX Runtime's AveragePool and its Softmax over channels are several times slower than
    # the forms written out for export, which must add and divide as they do
    depth = torch.from_numpy(np.stack([o.depth for o in held_out_frames]).astype(np.float32))[:, None]
    depth[:, :, :40, :50] = 0  # a hole: a cell with no valid pixel, and cells with few
    depth[:, :, 64:96, 64:96] = 0
    depth[:, :, 70, 70] = 1.5  # a cell with one: the mean valid share's clamp
    logits = torch.randn(len(depth), 2, 120, 160, generator=torch.Generator().manual_seed(0)) * 4
    fast, fast_ops = _exported((depth, logits), tmp_path / "fast.onnx", monkeypatch, plain=False)
    plain, plain_ops = _exported((depth, logits), tmp_path / "plain.onnx", monkeypatch, plain=True)
    assert {"AveragePool", "Softmax"} <= plain_ops and not {"AveragePool", "Softmax"} & fast_ops
    for a, b in zip(fast, plain, strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(fast, _ExportForms()(depth, logits), strict=True):  # eager torch: to rounding
        np.testing.assert_allclose(a, b.numpy(), rtol=1e-5, atol=1e-6)
