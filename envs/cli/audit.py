"""`privnav privacy-audit`: what OCR reads from each input form of private text; and
`privnav train-attacker`: the audit's learned attacker (a privileged tool of the audit)."""

from __future__ import annotations

import argparse
from pathlib import Path

from envs.cli.common import at_least, out_dir, positive_float


def resolutions(text: str) -> tuple[tuple[int, int], ...]:
    """An argparse ``type``: ``16x12,32x24,...`` (``envs.privacy.parse_resolutions``)."""
    from envs.privacy import parse_resolutions

    try:
        return parse_resolutions(text, flag="")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).lstrip(": ")) from None


def _attacker_files(items: list[str] | None) -> dict[tuple[int, int], Path] | None:
    """``--attacker FILE`` (repeatable): each checkpoint by the resolution it inverts, checked
    before any work."""
    if not items:
        return None
    from envs.attacker import load_attacker

    files: dict[tuple[int, int], Path] = {}
    for item in items:
        _, meta = load_attacker(item)  # FileNotFoundError / ValueError: named, exit 2
        size = tuple(int(v) for v in meta["resolution"].split("x"))
        if size in files:
            raise ValueError(f"--attacker: two checkpoints for {meta['resolution']} ({files[size]}, {item})")
        files[size] = Path(item)
    if (16, 12) not in files:
        raise ValueError("--attacker: give a 16x12 attacker too (the learned_attacker row)")
    return files


def cmd_privacy_audit(args: argparse.Namespace) -> dict:
    """`privnav privacy-audit`: OCR on each input form of close views of private text."""
    from envs.privacy import audit, write_report

    attackers = _attacker_files(args.attacker)
    sweep = args.resolutions or ()
    if args.out is None:
        return audit(args.frames, args.seed, resolutions=sweep, attackers=attackers)
    out = out_dir(args.out)
    result = audit(args.frames, args.seed, out / "inputs.png", resolutions=sweep, attackers=attackers)
    write_report(result, out)
    return result


def cmd_train_attacker(args: argparse.Namespace) -> dict:
    """`privnav train-attacker`: train the audit's learned attacker for each input resolution
    (the training views are rendered once for all of them)."""
    from envs.attacker import TrainConfig, render_training_views, save_attacker, train_attacker
    from perception.datasets import parse_seeds

    seeds = tuple(parse_seeds(args.train_seeds, "--train-seeds"))
    if args.audit_seed in seeds:
        raise ValueError(f"--train-seeds: {args.audit_seed} is the audit's scene; train on other seeds")
    out = out_dir(args.out)
    configs = [
        TrainConfig(
            resolution=size,
            train_seeds=seeds,
            views_per_scene=args.views_per_scene,
            steps=args.steps,
            batch_size=args.batch_size,
            lr=args.lr,
            seed=args.seed,
        )
        for size in args.resolutions
    ]
    views = render_training_views(seeds, args.views_per_scene, args.resolutions)
    result = {}
    for config in configs:
        model, meta = train_attacker(config, views)
        name = f"attacker_{meta['resolution']}.pt"
        save_attacker(model, meta, out / name)
        result[meta["resolution"]] = {**meta, "file": str(out / name), "bytes": (out / name).stat().st_size}
    return result


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    from envs.attacker import DEFAULT_TRAIN_SEEDS

    pa = sub.add_parser("privacy-audit", help="OCR on each input form of close views of private text")
    pa.add_argument(
        "--frames", type=at_least(1), default=10, help="close views, cycling through the 5 kinds of text"
    )
    pa.add_argument("--seed", type=at_least(0), default=0, help="seeds the scenes and the private text")
    pa.add_argument(
        "--resolutions",
        type=resolutions,
        help="also the resolution sweep (positive control), e.g. 16x12,32x24,64x48,640x480: the HR render "
        "area-integrated to each size and read like the 16x12 image (default: no sweep)",
    )
    pa.add_argument(
        "--attacker",
        action="append",
        metavar="FILE",
        help="a learned attacker checkpoint (repeatable; one must be 16x12); default: the shipped "
        "assets/models/attacker_{16x12,32x24,64x48}.pt",
    )
    pa.add_argument(
        "--out",
        help="write privacy.json, privacy.md, report.html, inputs.png (and sweep.png) here "
        "(default: write nothing)",
    )
    pa.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    pa.set_defaults(func=cmd_privacy_audit)

    ta = sub.add_parser(
        "train-attacker", help="train the privacy audit's learned attacker (privileged: HR pairs)"
    )
    ta.add_argument(
        "--resolutions",
        type=resolutions,
        default="16x12,32x24,64x48,96x72,128x96",
        help="one attacker per input resolution",
    )
    ta.add_argument(
        "--train-seeds",
        default=DEFAULT_TRAIN_SEEDS,
        help="privacy-preset scene seeds of its training sheets (never the audit's seed 0)",
    )
    ta.add_argument("--views-per-scene", type=at_least(1), default=10, help="close views per training scene")
    ta.add_argument("--steps", type=at_least(1), default=2000, help="optimiser steps")
    ta.add_argument("--batch-size", type=at_least(1), default=16, help="crops per step")
    ta.add_argument("--lr", type=positive_float, default=2e-3, help="Adam's learning rate (cosine decay)")
    ta.add_argument("--seed", type=at_least(0), default=0, help="seeds the initialisation and the crops")
    ta.add_argument(
        "--out", default="assets/models", help="folder for attacker_WxH.pt (fp16 weights, no optimiser state)"
    )
    ta.add_argument("--json", action="store_true", help="print the training summary JSON on stdout")
    ta.set_defaults(func=cmd_train_attacker, audit_seed=0)
