"""The privacy audit's learned attacker: a network that inverts a low-resolution RGB view of a
sheet of private text into a high-resolution image of the sheet.

A privileged tool of the audit (``envs.privacy``), never a public path: it is trained on pairs
of (low-resolution view, HR view) that only ``Sensor.privileged_ground_truth()`` gives. It is
the strongest adversary that knows the scene distribution:

* it is told where the sheet is: the sheet's corners in the image (from the scene's ground
  truth), so its input is the public image, bicubically enlarged to 640x480 and rectified onto
  the sheet (``envs.privacy.rectify``), grey, ``SHEET_WIDTH`` pixels wide;
* it sees training sheets of every kind with other random strings, rendered and viewed as the
  audit renders and views its own (``close_views`` of other ``privacy`` preset scenes);
* it is trained for one input resolution (16x12, the robot's; 32x24 and 64x48 for the curve).

Depth is not an input: the text is a texture, flat in depth (the audit's ``hr_depth`` row reads
nothing), and the sheet's geometry, all that depth could add, is given to it exactly.

The network is fully convolutional: the enlarged, rectified input is folded 4x4 into channels
(``PixelUnshuffle``), run through dilated residual blocks at a quarter of the sheet's
resolution, and unfolded back (``PixelShuffle``) into a correction of the input. It trains on
crops around the text lines with an L1 loss; the checkpoint is fp16 weights (about 0.4 MB).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

#: the audit's own scene seed is 0 (``privnav privacy-audit --seed``); training scenes are others
DEFAULT_TRAIN_SEEDS = "100-299"
FORMAT = "privnav-privacy-attacker-1"


@dataclass(frozen=True)
class TrainConfig:
    """How an attacker is trained (``privnav train-attacker``)."""

    resolution: tuple[int, int]
    """(width, height) of the public image it inverts, area-integrated from the 640x480 render."""
    train_seeds: tuple[int, ...]
    """``privacy`` preset scene seeds whose sheets it trains on (never the audit's)."""
    views_per_scene: int = 10
    """close views per training scene (cycling through the five kinds of text)."""
    steps: int = 2000
    """optimiser steps."""
    batch_size: int = 16
    """crops per step."""
    crop: int = 96
    """side of the square training crops, in sheet pixels."""
    lr: float = 2e-3
    """Adam's learning rate (cosine decay to 0)."""
    channels: int = 48
    """width of the residual blocks."""
    seed: int = 0
    """seeds the network's initialisation and the crops."""

    def __post_init__(self) -> None:
        w, h = self.resolution
        if not (1 <= w <= 640 and 1 <= h <= 480):
            raise ValueError(f"resolution must be within 640x480, got {w}x{h}")
        for name in ("views_per_scene", "steps", "batch_size", "channels"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.crop < 32 or self.crop % 4:
            raise ValueError(f"crop must be a multiple of 4 and >= 32, got {self.crop}")
        if not self.train_seeds:
            raise ValueError("train_seeds: give at least one scene seed")


def build_model(channels: int = 48):
    """The attacker network: grey rectified sheet (N, 1, H, W) in [0, 1] -> the same, sharper.
    H and W must be multiples of 4."""
    import torch
    from torch import nn

    class Block(nn.Module):
        def __init__(self, c: int, dilation: int) -> None:
            super().__init__()
            self.a = nn.Conv2d(c, c, 3, padding=dilation, dilation=dilation)
            self.b = nn.Conv2d(c, c, 3, padding=1)

        def forward(self, x):
            return x + self.b(torch.relu(self.a(x)))

    class Attacker(nn.Module):
        def __init__(self, c: int) -> None:
            super().__init__()
            self.down = nn.PixelUnshuffle(4)
            self.stem = nn.Conv2d(16, c, 3, padding=1)
            self.blocks = nn.Sequential(*(Block(c, d) for d in (1, 2, 4, 8, 1)))
            self.head = nn.Conv2d(c, 16, 3, padding=1)
            self.up = nn.PixelShuffle(4)

        def forward(self, x):
            y = self.blocks(torch.relu(self.stem(self.down(x - 0.5))))
            return (x + self.up(self.head(torch.relu(y)))).clamp(0.0, 1.0)

    return Attacker(channels)


def attacker_input(rgb_low: np.ndarray, corners: np.ndarray, kind: str) -> np.ndarray:
    """The attacker's input from a public low-resolution RGB view: bicubic to 640x480,
    rectified onto the sheet whose image corners are ``corners``, grey uint8."""
    from envs.privacy import enlarge, grey, rectify

    return grey(rectify(enlarge(rgb_low), corners, kind))


def _pad4(a: np.ndarray) -> tuple[np.ndarray, int]:
    pad = (-a.shape[0]) % 4
    return (np.pad(a, ((0, pad), (0, 0)), mode="edge") if pad else a), pad


def run_attacker(model, sheet_in: np.ndarray) -> np.ndarray:
    """The attacker's reading of one grey uint8 rectified input: a grey uint8 sheet."""
    import torch

    x, pad = _pad4(sheet_in)
    with torch.no_grad():
        y = model(torch.from_numpy(x.astype(np.float32) / 255.0)[None, None])[0, 0].numpy()
    y = y[: y.shape[0] - pad] if pad else y
    return (y * 255.0 + 0.5).astype(np.uint8)


def render_training_views(
    seeds: tuple[int, ...],
    views_per_scene: int,
    resolutions: tuple[tuple[int, int], ...],
    progress: bool = True,
) -> list[dict]:
    """PRIVILEGED (HR renders): per close view of each scene's sheets, the grey rectified HR
    sheet (the target), the view area-integrated to each of ``resolutions``, the sheet's image
    corners, its kind and its text seed."""
    import sys

    from envs.privacy import close_views, grey, integrate_to, rectify, sheet_corners
    from sim.scenes import generate_from_seed, preset
    from sim.sensors import Sensor
    from sim.world import World

    views = []
    for k, s in enumerate(seeds):
        scene = generate_from_seed(preset("privacy"), s)
        with Sensor(World(scene)) as sensor:
            for pose, item in close_views(scene, views_per_scene, np.random.default_rng([s, 18])):
                hr = sensor.privileged_ground_truth(pose).rgb_hr  # PRIVILEGED: the training target
                kind = item.materials["face"].kind
                corners = sheet_corners(pose, item)
                views.append(
                    {
                        "kind": kind,
                        "text_seed": int(item.materials["face"].seed),
                        "scene_seed": int(s),
                        "corners": corners,
                        "target": grey(rectify(hr, corners, kind)),
                        "low": {r: integrate_to(hr, r) for r in resolutions},
                    }
                )
        if progress and (k + 1) % 20 == 0:
            print(f"train-attacker: rendered {k + 1}/{len(seeds)} scenes", file=sys.stderr)
    return views


def _text_rows(view: dict) -> list[tuple[int, int, int, int]]:
    from envs.privacy import sheet_boxes

    return sheet_boxes(view["kind"], view["text_seed"])


def train_attacker(config: TrainConfig, views: list[dict] | None = None, progress: bool = True) -> tuple:
    """Train one attacker; ``(model, meta)``. ``views``: training views already rendered
    (``render_training_views``) holding ``config.resolution``; rendered here when ``None``."""
    import sys

    import torch

    t0 = time.perf_counter()
    if views is None:
        views = render_training_views(
            config.train_seeds, config.views_per_scene, (config.resolution,), progress
        )
    inputs = [attacker_input(v["low"][config.resolution], v["corners"], v["kind"]) for v in views]
    targets = [v["target"] for v in views]
    boxes = [_text_rows(v) for v in views]
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    model = build_model(config.channels)
    opt = torch.optim.Adam(model.parameters(), lr=config.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, config.steps)
    c = config.crop
    losses = []
    for step in range(config.steps):
        xs, ys = [], []
        for _ in range(config.batch_size):
            i = int(rng.integers(len(views)))
            h, w = targets[i].shape
            if rng.random() < 0.8:  # most crops around a text line: that is what is scored
                x0, y0, x1, y1 = boxes[i][int(rng.integers(len(boxes[i])))]
                cx = rng.uniform(x0, x1) + rng.normal(0, 8)
                cy = (y0 + y1) / 2 + rng.normal(0, 8)
            else:
                cx, cy = rng.uniform(0, w), rng.uniform(0, h)
            top = int(np.clip(cy - c / 2, 0, max(h - c, 0)))
            left = int(np.clip(cx - c / 2, 0, max(w - c, 0)))
            xs.append(inputs[i][top : top + c, left : left + c])
            ys.append(targets[i][top : top + c, left : left + c])
        x = torch.from_numpy(np.stack(xs).astype(np.float32) / 255.0)[:, None]
        y = torch.from_numpy(np.stack(ys).astype(np.float32) / 255.0)[:, None]
        loss = (model(x) - y).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        losses.append(loss.item())
        if progress and (step + 1) % 100 == 0:
            print(
                f"train-attacker {config.resolution[0]}x{config.resolution[1]}: "
                f"step {step + 1}/{config.steps} L1 {np.mean(losses[-100:]):.4f} "
                f"({time.perf_counter() - t0:.0f} s)",
                file=sys.stderr,
            )
    model.eval()
    meta = {
        "config": {
            **asdict(config),
            "resolution": list(config.resolution),
            "train_seeds": _seed_text(config.train_seeds),
        },
        "resolution": f"{config.resolution[0]}x{config.resolution[1]}",
        "train_views": len(views),
        "train_sheets": len({v["text_seed"] for v in views}),
        "final_l1": round(float(np.mean(losses[-100:])), 5),
        "train_minutes": round((time.perf_counter() - t0) / 60, 1),
        "made_by": (
            f"privnav train-attacker --resolutions {config.resolution[0]}x{config.resolution[1]} "
            f"--train-seeds {_seed_text(config.train_seeds)} --views-per-scene {config.views_per_scene} "
            f"--steps {config.steps} --batch-size {config.batch_size} --lr {config.lr} --seed {config.seed} "
            "--out DIR"
        ),
    }
    return model, meta


def _seed_text(seeds: tuple[int, ...]) -> str:
    """``(100, 101, 102, 200)`` -> ``"100-102,200"``."""
    parts, start = [], None
    for k, s in enumerate(seeds):
        if start is None:
            start = s
        if k + 1 == len(seeds) or seeds[k + 1] != s + 1:
            parts.append(f"{start}-{s}" if s != start else f"{s}")
            start = None
    return ",".join(parts)


def save_attacker(model, meta: dict, path) -> None:
    """fp16 weights and ``meta`` (no optimiser state), written atomically."""
    import io

    import torch

    from sim.scenes.export import atomic_write_bytes

    state = {k: v.half() for k, v in model.state_dict().items()}
    buf = io.BytesIO()
    torch.save({"format": FORMAT, "meta": json.dumps(meta), "state": state}, buf)
    atomic_write_bytes(Path(path), buf.getvalue())


def load_attacker(path) -> tuple:
    """``(model, meta)`` of an attacker checkpoint; ``ValueError`` naming a file of another kind."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no attacker checkpoint at {path} (make attacker trains the shipped ones)")
    try:
        raw = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unreadable file is one message
        raise ValueError(f"{path} is not a privacy attacker checkpoint ({type(e).__name__})") from None
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise ValueError(f"{path} is not a privacy attacker checkpoint")
    meta = json.loads(raw["meta"])
    model = build_model(meta["config"]["channels"])
    model.load_state_dict({k: v.float() for k, v in raw["state"].items()})
    model.eval()
    return model, meta
