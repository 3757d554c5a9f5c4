"""A probe, not part of privnav: can ONNX Runtime's int8 quantisation make the shipped `ours`
fast enough for issue 13's 25 ms? Run from the repository root with the venv and one thread:
`OMP_NUM_THREADS=1 python docs/results/probes/int8_probe.py > docs/results/probes/int8_probe.json`.
It times the fp32 export (the `onnx` backend's cached one) and a static int8 quantisation of it
on validation frames, alternating, and compares their argmax at the network's 60x80 output."""

import glob
import json
import os
import tempfile
import time

import numpy as np
import onnxruntime as ort
from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static
from onnxruntime.quantization.shape_inference import quant_pre_process

from perception.models import load_checkpoint
from perception.models.backend import OnnxModel


def frames(paths: list[str], n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """n frames drawn (seed 0) from the shards: (depth (1, 1, 480, 640) m, rgb (1, 3, 12, 16))."""
    out = []
    for p in paths:
        z = np.load(p)
        for depth, rgb in zip(z["depth_mm"], z["rgb_ulr"], strict=True):
            d = depth.astype(np.float32)[None, None] / 1000
            out.append((d, (rgb.astype(np.float32) / 255).transpose(2, 0, 1)[None].copy()))
    return [out[i] for i in np.random.default_rng(0).choice(len(out), n, replace=False)]


class Calibration(CalibrationDataReader):
    def __init__(self, batches):
        self.it = iter(batches)

    def get_next(self):
        x = next(self.it, None)
        return None if x is None else {"depth": x[0], "rgb_ulr": x[1]}


def session(path: str) -> ort.InferenceSession:
    o = ort.SessionOptions()
    o.intra_op_num_threads = o.inter_op_num_threads = 1
    return ort.InferenceSession(path, o, providers=["CPUExecutionProvider"])


model = load_checkpoint("assets/models/ours.pt")
fp32 = str(OnnxModel(model[0] if isinstance(model, tuple) else model).path)
calib = frames(sorted(glob.glob("out/data/train/scene_*.npz"))[:30], 64)
val = frames(sorted(glob.glob("out/data/val/scene_*.npz")), 60)
tmp = tempfile.mkdtemp()
pre, int8 = os.path.join(tmp, "pre.onnx"), os.path.join(tmp, "int8.onnx")
quant_pre_process(fp32, pre)
quantize_static(
    pre,
    int8,
    Calibration(calib),
    quant_format=QuantFormat.QDQ,
    per_channel=True,
    activation_type=QuantType.QUInt8,
    weight_type=QuantType.QInt8,
)
a, b = session(fp32), session(int8)
seconds, agree = [0.0, 0.0], []
for rep in range(2):
    for d, r in val:
        logits = []
        for k, s in enumerate((a, b)):
            t = time.perf_counter()
            logits.append(s.run(None, {"depth": d, "rgb_ulr": r})[0])
            seconds[k] += time.perf_counter() - t
        if rep == 0:
            agree.append(float((logits[0].argmax(1) == logits[1].argmax(1)).mean()))
n = 2 * len(val)
print(
    json.dumps(
        {
            "probe": "int8 ONNX of the shipped ours: static, QDQ, per-channel int8 weights, uint8 "
            "activations, 64 calibration frames of train scenes 0-29",
            "frames": len(val),
            "val_scenes": "1000-1009",
            "fp32_ms": round(seconds[0] / n * 1000, 2),
            "int8_ms": round(seconds[1] / n * 1000, 2),
            "ratio": round(seconds[1] / seconds[0], 3),
            "argmax_agreement_60x80": round(float(np.mean(agree)), 4),
            "argmax_agreement_min": round(float(np.min(agree)), 4),
        }
    )
)
