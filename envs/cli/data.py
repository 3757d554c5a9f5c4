"""`privnav data gen|scannet|lift`: frame datasets and lifted-map caches."""

from __future__ import annotations

import argparse
from pathlib import Path

from envs.cli.common import add_style, at_least, check_model, out_dir


def cmd_data_gen(args: argparse.Namespace) -> dict:
    """`privnav data gen`: render frames along collision-free viewpoints (resumable)."""
    from envs.datagen import generate_dataset
    from perception.datasets import parse_seeds

    seeds = parse_seeds(args.seeds)
    return generate_dataset(
        out_dir(args.out),
        seeds,
        args.frames_per_scene,
        args.split,
        privileged=not args.public,
        depth_noise=args.depth_noise,
        style=args.style,
    )


def cmd_data_scannet(args: argparse.Namespace) -> dict:
    """`privnav data scannet`: import exported ScanNet scenes (paper protocol: 640x480, bicubic 16x12)."""
    from perception.scannet import import_scenes

    return import_scenes(
        [Path(p) for p in args.scenes],
        out_dir(args.out),
        args.split,
        args.every,
        Path(args.label_map) if args.label_map else None,
    )


def cmd_data_colour_cue(args: argparse.Namespace) -> dict:
    """`privnav data colour-cue`: how well the 16x12 colour alone tells the class."""
    from perception.colour_cue import colour_cue
    from perception.datasets import FrameDataset, check_disjoint

    train, test = FrameDataset(Path(args.train)), FrameDataset(Path(args.test))
    check_disjoint(train, test)
    return {"train": args.train, "test": args.test, **colour_cue(train, test, args.bins)}


def cmd_data_lift(args: argparse.Namespace) -> dict:
    """`privnav data lift`: survey scenes and cache their lifted maps for train3d (resumable)."""
    from perception.datasets import parse_seeds
    from perception.train3d import lift_scenes

    seeds = parse_seeds(args.seeds)
    check_model(args.model2d, "--model2d", oracle=False, private=True)
    return lift_scenes(seeds, args.model2d, out_dir(args.cache, "--cache"), args.style)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    data = sub.add_parser("data", help="render frame datasets").add_subparsers(dest="action", required=True)
    dg = data.add_parser("gen", help="render frames along collision-free viewpoints (resumable)")
    dg.add_argument("--seeds", required=True, help="scene seeds, e.g. 0-99 or 3,5,9")
    dg.add_argument("--frames-per-scene", type=at_least(1), default=20, help="frames rendered per scene")
    dg.add_argument("--split", required=True, help="split name recorded in the manifest (train, val, test)")
    dg.add_argument("--out", required=True, help="dataset directory (re-running resumes it)")
    dg.add_argument(
        "--public",
        action="store_true",
        help="leave out the privileged RGB target (a dataset fit for deployment)",
    )
    dg.add_argument("--depth-noise", action="store_true", help="apply the depth noise model")
    add_style(dg)
    dg.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    dg.set_defaults(func=cmd_data_gen)
    ds = data.add_parser(
        "scannet", help="import exported ScanNet scenes (paper protocol: 640x480, bicubic 16x12)"
    )
    ds.add_argument("--scenes", nargs="+", required=True, help="sceneXXXX_YY folders of ScanNet's 2D export")
    ds.add_argument("--split", required=True, help="split name recorded in the manifest (train, val, test)")
    ds.add_argument("--out", required=True, help="dataset directory to write")
    ds.add_argument("--every", type=at_least(1), default=10, help="keep every n-th frame")
    ds.add_argument(
        "--label-map",
        help="scannetv2-labels.combined.tsv, when label-filt holds raw ScanNet ids "
        "(default: none, label-filt holds NYU40 ids)",
    )
    ds.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ds.set_defaults(func=cmd_data_scannet)

    dc = data.add_parser(
        "colour-cue", help="accuracy of a class-from-16x12-colour classifier (perception.colour_cue)"
    )
    dc.add_argument("--train", required=True, help="dataset the colour classifier is fit on")
    dc.add_argument("--test", required=True, help="dataset of other scenes it is scored on")
    dc.add_argument("--bins", type=at_least(2), default=8, help="colour cells per channel (default 8)")
    dc.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    dc.set_defaults(func=cmd_data_colour_cue)

    dl = data.add_parser("lift", help="survey scenes and cache their lifted maps for train3d (resumable)")
    dl.add_argument("--seeds", required=True, help="scene seeds, e.g. 3000-3079")
    dl.add_argument("--model2d", default="ours", help="frozen 2D model whose predictions are lifted")
    dl.add_argument("--cache", required=True, help="cache directory (train3d --cache)")
    add_style(dl, "the scenes' appearance, as the 2D model's training data")
    dl.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    dl.set_defaults(func=cmd_data_lift)
