"""Reading checkpoint files: a file that is not the checkpoint asked for is refused in one line
that says what the file is and what was expected.

Every privnav checkpoint is a ``torch.save``d dict with ``format`` (``CHECKPOINT_FORMAT``);
a 2D segmentation checkpoint holds ``model`` (``{"name": ...}``), a 3D refinement one
``kind == "refine3d"``. Files are loaded with ``weights_only=True``.
"""

from __future__ import annotations

from pathlib import Path

import torch

CHECKPOINT_FORMAT = 1
SEGMENTATION_2D = "a 2D segmentation checkpoint (train2d / export2d)"
REFINEMENT_3D = "a 3D refinement checkpoint (train3d / export3d)"


def kind_of(ckpt: dict) -> str | None:
    """Which privnav checkpoint a loaded dict is: ``SEGMENTATION_2D``, ``REFINEMENT_3D`` or None."""
    if ckpt.get("kind") == "refine3d":
        return REFINEMENT_3D
    model = ckpt.get("model")
    if isinstance(model, dict) and "name" in model:
        return SEGMENTATION_2D
    return None


def describe_unreadable(path: Path) -> str:
    """What a file that ``torch.load`` cannot read looks like, in a few words."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(4096)
    if head.startswith(b"PK\x03\x04"):  # torch's zip container, cut short or damaged
        return f"a truncated or damaged torch file ({size:,} bytes)"
    if size == 0:
        return "an empty file"
    if b"\x00" not in head:  # text has no NUL bytes; every torch file does
        return f"a text file ({size:,} bytes)"
    return f"a binary file that is not a torch checkpoint ({size:,} bytes)"


def read_checkpoint(path: Path | str, expected: str) -> dict:
    """The dict of a checkpoint file of kind ``expected`` (``SEGMENTATION_2D`` or ``REFINEMENT_3D``).

    ``FileNotFoundError`` when there is no file; ``ValueError`` in one line naming the file,
    what it is and what was expected, for a file torch cannot read, a torch file of another
    kind, or another checkpoint format."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}; expected {expected}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:  # by the damage: OSError, RuntimeError, KeyError, EOFError, UnpicklingError
        raise ValueError(f"{path} is {describe_unreadable(path)}; expected {expected}") from None
    if not isinstance(ckpt, dict):
        raise ValueError(f"{path} is a torch file holding a {type(ckpt).__name__}; expected {expected}")
    kind = kind_of(ckpt)
    if kind != expected:
        what = kind or "a torch file that is no privnav checkpoint"
        raise ValueError(f"{path} is {what}; expected {expected}")
    if ckpt.get("format") != CHECKPOINT_FORMAT:
        found = ckpt.get("format")
        raise ValueError(
            f"{path} is checkpoint format {found!r}; expected {expected}, format {CHECKPOINT_FORMAT}"
        )
    return ckpt
