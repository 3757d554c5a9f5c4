"""A probe, not part of privnav: can ONNX Runtime's int8 quantisation make the shipped `ours`
fast enough (issue 13)? Run from the repository root with the venv:
`python docs/results/probes/int8_probe.py > docs/results/probes/int8_probe.json`."""

import glob
import time

import numpy as np
import onnxruntime as ort
from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static
from onnxruntime.quantization.shape_inference import quant_pre_process

from perception.models import load_checkpoint
from perception.models.backend import cache_dir, weights_digest

m = load_checkpoint("assets/models/ours.pt")
m = m[0] if isinstance(m, tuple) else m
dg = weights_digest(m)
src = [p for p in glob.glob(str(cache_dir() / f"ours-{dg}*.onnx"))][0]


def frames(paths, n):
    out = []
    for p in paths:
        z = np.load(p)
        for i in range(len(z["depth_mm"])):
            out.append(
                (
                    z["depth_mm"][i].astype(np.float32)[None, None] / 1000,
                    (z["rgb_ulr"][i].astype(np.float32) / 255).transpose(2, 0, 1)[None].copy(),
                )
            )
    rng = np.random.default_rng(0)
    idx = rng.choice(len(out), n, replace=False)
    return [out[i] for i in idx]


calib = frames(sorted(glob.glob("out/data/train/scene_*.npz"))[:30], 64)
val = frames(sorted(glob.glob("out/data/val/scene_*.npz")), 60)


class R(CalibrationDataReader):
    def __init__(s):
        s.it = iter(calib)

    def get_next(s):
        x = next(s.it, None)
        return None if x is None else {"depth": x[0], "rgb_ulr": x[1]}


import json
import os
import tempfile

tmp = tempfile.mkdtemp()
pre = os.path.join(tmp, "ours_pre.onnx")
quant_pre_process(src, pre)
q = os.path.join(tmp, "ours_int8.onnx")
quantize_static(
    pre,
    q,
    R(),
    quant_format=QuantFormat.QDQ,
    per_channel=True,
    activation_type=QuantType.QUInt8,
    weight_type=QuantType.QInt8,
)


def sess(p):
    o = ort.SessionOptions()
    o.intra_op_num_threads = 1
    o.inter_op_num_threads = 1
    o.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(p, o, providers=["CPUExecutionProvider"])


a, b = sess(src), sess(q)
for s in (a, b):
    s.run(None, {"depth": val[0][0], "rgb_ulr": val[0][1]})
ta = tb = 0
agree = []
for rep in range(2):
    for d, r in val:
        t = time.perf_counter()
        la = a.run(None, {"depth": d, "rgb_ulr": r})[0]
        ta += time.perf_counter() - t
        t = time.perf_counter()
        lb = b.run(None, {"depth": d, "rgb_ulr": r})[0]
        tb += time.perf_counter() - t
        if rep == 0:
            agree.append((la.argmax(1) == lb.argmax(1)).mean())
n = 2 * len(val)
out = {
    "probe": "int8 ONNX of the shipped ours (static, QDQ, per-channel int8 weights, uint8 activations; 64 calibration frames of train scenes 0-29)",
    "frames": len(val),
    "val_scenes": "1000-1009",
    "fp32_ms": round(ta / n * 1000, 2),
    "int8_ms": round(tb / n * 1000, 2),
    "ratio": round(tb / ta, 3),
    "argmax_agreement_60x80": round(float(np.mean(agree)), 4),
    "argmax_agreement_min": round(float(np.min(agree)), 4),
}
print(json.dumps(out))
