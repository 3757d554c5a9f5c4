"""Model registry, checkpoints and evaluation protocols.

Trained models: ``ours``, ``ulr_only``, ``depth_only``, ``rgbd_fusion`` (trained on
bicubically upsampled 16x12 RGB) and ``rgbd_hr`` (trained on 120x160 RGB: the
non-private reference). Evaluation protocols add ``rgbd_fusion_hr`` (the
``rgbd_hr`` weights fed 16x12 input, the paper's "trained on HR, tested on ULR")
and ``oracle`` (ground-truth labels, for testing navigation apart from perception).
"""

from __future__ import annotations

from pathlib import Path

from perception.checkpoints import CHECKPOINT_FORMAT, SEGMENTATION_2D, read_checkpoint
from perception.models.nets import DepthOnly, Ours, RGBDFusion, SegmentationModel, UlrOnly

ASSET_DIR = Path(__file__).resolve().parents[2] / "assets" / "models"

TRAINABLE = ("ours", "ulr_only", "depth_only", "rgbd_fusion", "rgbd_hr")
#: evaluation name -> (checkpoint, whether the model is fed the privileged 120x160 RGB)
PROTOCOLS = {
    "ours": ("ours", False),
    "ulr_only": ("ulr_only", False),
    "depth_only": ("depth_only", False),
    "rgbd_fusion": ("rgbd_fusion", False),
    "rgbd_fusion_hr": ("rgbd_hr", False),
    "rgbd_hr": ("rgbd_hr", True),
}
#: models whose evaluation needs HR RGB: NOT privacy-preserving
NON_PRIVATE = ("rgbd_hr",)


def build(name: str, separable: bool = False) -> SegmentationModel:
    """A freshly initialised model by registry name; ``separable``: ``Ours``' cheaper convs
    (``ours`` only)."""
    if separable and name != "ours":
        raise ValueError(f"separable: only ours has the separable variant, not {name!r}")
    if name == "ours":
        return Ours(separable=separable)
    if name == "ulr_only":
        return UlrOnly()
    if name == "depth_only":
        return DepthOnly()
    if name == "rgbd_fusion":
        return RGBDFusion(rgb="ulr")
    if name == "rgbd_hr":
        m = RGBDFusion(rgb="hr")
        m.name = "rgbd_hr"
        return m
    raise ValueError(f"unknown model {name!r}; trainable: {', '.join(TRAINABLE)}")


def load_checkpoint(path: Path) -> tuple[SegmentationModel, dict]:
    """Model and metadata from a checkpoint file (loaded with ``weights_only=True``); a file
    that is not a 2D checkpoint is a ``ValueError`` saying what it is (``read_checkpoint``)."""
    ckpt = read_checkpoint(path, SEGMENTATION_2D)
    model = build(ckpt["model"]["name"], bool(ckpt["model"].get("separable", False)))
    try:
        model.load_state_dict(ckpt["state_dict"])
    except (KeyError, RuntimeError) as e:  # weights of another shape or none at all
        reason = str(e).strip().splitlines()[0]
        raise ValueError(f"{path}: its weights do not fit the {model.name} model ({reason})") from None
    model.eval()
    return model, {k: v for k, v in ckpt.items() if k not in ("state_dict", "optimizer")}


def require_files(models_dir: Path, files) -> None:
    """ValueError naming every one of ``files`` that the checkpoint folder ``models_dir``
    (``--models``) lacks, so that a run fails before any work rather than at the first."""
    missing = sorted({f for f in files if not (Path(models_dir) / f).is_file()})
    if missing:
        raise ValueError(f"--models: {models_dir} has no {', '.join(missing)}")


def resolve(name_or_path: str, models_dir: Path | None = None) -> tuple[SegmentationModel, dict, bool]:
    """An evaluation protocol name (a checkpoint of ``models_dir``, by default the shipped
    ones of ``ASSET_DIR``) or a checkpoint path -> (model, metadata, feed_hr)."""
    if name_or_path in PROTOCOLS:
        ckpt, feed_hr = PROTOCOLS[name_or_path]
        path = Path(models_dir or ASSET_DIR) / f"{ckpt}.pt"
        model, meta = load_checkpoint(path)
        if model.name != ckpt:  # a misnamed file would be scored, silently, in another's row
            raise ValueError(f"{path}: holds a {model.name} model, not {ckpt}")
        return model, meta, feed_hr
    path = Path(name_or_path)
    if path.suffix == ".pt" or path.exists():
        model, meta = load_checkpoint(path)
        return model, meta, model.name in NON_PRIVATE
    raise ValueError(
        f"unknown model {name_or_path!r}: not a protocol ({', '.join(PROTOCOLS)}, oracle) "
        "nor a checkpoint file"
    )


__all__ = [
    "ASSET_DIR",
    "CHECKPOINT_FORMAT",
    "NON_PRIVATE",
    "PROTOCOLS",
    "TRAINABLE",
    "SegmentationModel",
    "build",
    "load_checkpoint",
    "require_files",
    "resolve",
]
