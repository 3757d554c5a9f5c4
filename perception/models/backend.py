"""Inference backends for the 2D models: eager torch, or ONNX Runtime (``--backend onnx``).

ONNX Runtime runs the same network in about 0.6x of eager torch's time on one CPU thread
(``privnav bench perception --backend``). The model is exported with torch's dynamo exporter
at first use and cached under ``$PRIVNAV_CACHE`` (default ``~/.cache/privnav``), keyed by a
digest of its weights, its class, the torch version and ``EXPORT_REVISION``: a retrained
checkpoint, or a change to how models are written out for export, is exported again, never
served stale; a process keeps one session per exported file. The graph is exported for one
frame: with a dynamic batch ONNX Runtime ran it 1.6x slower (shape-specialised kernels and
folding are lost), so a batch (``eval2d``) runs frame by frame.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import logging
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
import torch

from perception.models.nets import SegmentationModel, predict_frame

BACKENDS = ("torch", "onnx")
# the exported graph's own revision, in the cache key: a change to how a model is written out
# for export (``channel_softmax``, ``token_points``) must not be served an older export
EXPORT_REVISION = 2


def cache_dir() -> Path:
    """Where exported models are kept: ``$PRIVNAV_CACHE/onnx`` (default ``~/.cache/privnav``)."""
    return Path(os.environ.get("PRIVNAV_CACHE", Path.home() / ".cache" / "privnav")) / "onnx"


def weights_digest(model: torch.nn.Module) -> str:
    """A digest of a model's class, every parameter and buffer in order, and ``EXPORT_REVISION``."""
    h = hashlib.sha256(f"{type(model).__name__}|{model.name}|{torch.__version__}|{EXPORT_REVISION}".encode())
    for name, t in model.state_dict().items():
        h.update(name.encode())
        h.update(t.detach().float().contiguous().numpy().tobytes())
    return h.hexdigest()[:20]


class _Outputs(torch.nn.Module):
    """The traced part of a model: (depth, rgb_ulr[, rgb_hr]) -> (logits, features)."""

    def __init__(self, model: SegmentationModel, feed_hr: bool):
        super().__init__()
        self.model, self.feed_hr = model, feed_hr

    def forward(self, depth, rgb_ulr, rgb_hr=None):
        out = self.model(depth, rgb_ulr, rgb_hr if self.feed_hr else None)
        return out["logits"], out["features"]


def export_onnx(model: SegmentationModel, path: Path, feed_hr: bool = False) -> Path:
    """Export a model's inference outputs to ``path`` (written atomically: parallel workers
    may export the same model at once)."""
    model = model.float().eval()
    args = (torch.zeros(1, 1, 480, 640), torch.zeros(1, 3, 12, 16))
    names = ["depth", "rgb_ulr"]
    if feed_hr:
        args, names = (*args, torch.zeros(1, 3, 120, 160)), [*names, "rgb_hr"]
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".onnx", dir=path.parent)
    os.close(fd)
    # the exporter reports its progress on stdout and through logging; a cache fill is not news
    quiet = logging.getLogger("torch.onnx")
    level, quiet.level = quiet.level, logging.ERROR
    try:
        with torch.no_grad(), contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(
                _Outputs(model, feed_hr),
                args,
                tmp,
                input_names=names,
                output_names=["logits", "features"],
                dynamo=True,
                external_data=False,
                verbose=False,
            )
        os.replace(tmp, path)
    finally:
        quiet.setLevel(level)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


@functools.lru_cache(maxsize=4)
def _session(path: str):
    """ONNX Runtime's session of an exported file, kept for the process: building one (graph
    optimisation, kernel choice) takes 35-65 ms, which a sweep's worker paid on every mission,
    and a session runs its graph the same way every time. A file's name holds its weights'
    digest, so a path never stands for another model."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    # one thread, as torch (perception.threads): parallelism comes from processes
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    options.log_severity_level = 3
    return ort.InferenceSession(path, options, providers=["CPUExecutionProvider"])


class OnnxModel:
    """A 2D model run by ONNX Runtime on one thread, with the torch model's interface for
    inference: ``model(depth, rgb_ulr, rgb_hr)`` on batched tensors returns ``logits`` and
    ``features``, and ``predict`` is the same as ``SegmentationModel.predict``."""

    def __init__(self, model: SegmentationModel, feed_hr: bool = False):
        self.name, self.num_classes, self.feature_dim = model.name, model.num_classes, model.feature_dim
        self.private, self.feed_hr = model.private, feed_hr
        path = cache_dir() / f"{model.name}-{weights_digest(model)}{'-hr' if feed_hr else ''}-b1.onnx"
        if not path.is_file():
            export_onnx(model, path, feed_hr)
        self.path = path
        self._session = _session(str(path))
        self._inputs = [i.name for i in self._session.get_inputs()]

    def __call__(self, depth: torch.Tensor, rgb_ulr: torch.Tensor, rgb_hr: torch.Tensor | None = None):
        feeds = {"depth": depth, "rgb_ulr": rgb_ulr, "rgb_hr": rgb_hr}
        if "rgb_hr" in self._inputs and rgb_hr is None:
            raise ValueError(f"{self.name} reads HR RGB: rgb_hr is required")
        arrays = {k: np.ascontiguousarray(feeds[k].numpy(), dtype=np.float32) for k in self._inputs}
        outs = [
            self._session.run(["logits", "features"], {k: a[i : i + 1] for k, a in arrays.items()})
            for i in range(len(arrays["depth"]))
        ]
        return {
            "logits": torch.from_numpy(np.concatenate([o[0] for o in outs])),
            "features": torch.from_numpy(np.concatenate([o[1] for o in outs])),
        }

    def predict(
        self, depth: np.ndarray, rgb_ulr: np.ndarray, rgb_hr: np.ndarray | None = None, stride: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """As ``SegmentationModel.predict``."""
        return predict_frame(self, depth, rgb_ulr, rgb_hr, stride)


def with_backend(model: SegmentationModel, backend: str, feed_hr: bool = False):
    """The model itself for ``torch``, or its ``OnnxModel`` for ``onnx``."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    return model if backend == "torch" else OnnxModel(model, feed_hr)
