"""`privnav train2d|eval2d|export2d|fixture2d|curves2d|report2d` and `bench perception`: the 2D models."""

from __future__ import annotations

import argparse
from pathlib import Path

from envs.cli.common import add_backend, at_least, check_model, out_dir, positive_float, unit_interval
from perception.datasets import COLOUR_INPUTS


def cmd_train2d(args: argparse.Namespace) -> dict:
    """`privnav train2d`: train a 2D model (seeded, checkpoints each epoch, resumes)."""
    from perception.train import TrainArgs, train

    out_dir(args.out)  # the run folder's path, as given, is part of the resumable arguments
    return train(
        TrainArgs(
            model=args.model,
            data=args.data,
            out=args.out,
            val=args.val,
            epochs=args.epochs,
            batch_size=args.batch_size,
            lr=args.lr,
            seed=args.seed,
            max_frames=args.max_frames,
            threads=args.threads,
            patience=args.patience,
            depth_noise=args.depth_noise,
            rgb_dropout=args.rgb_dropout,
            class_balance=args.class_balance,
            ss_weight=args.ss_weight,
            separable=args.separable,
        )
    )


def cmd_eval2d(args: argparse.Namespace) -> dict:
    """`privnav eval2d`: mIoU / mAcc of a 2D model on a dataset (ScanNet protocol)."""
    from perception.evaluate import evaluate

    check_model(args.model, "--model")
    out = out_dir(args.out) if args.out else None
    data = Path(args.data)
    return evaluate(args.model, data, out, args.max_frames, backend=args.backend, colour=args.colour)


def cmd_curves2d(args: argparse.Namespace) -> dict:
    """`privnav curves2d`: train2d runs' validation mIoU and loss per epoch, overlaid."""
    from perception.curves import plot_curves

    out = Path(args.out)
    if out.suffix.lower() != ".png" or out.is_dir():
        raise ValueError(f"--out {out}: give a .png file to write")
    labels = args.labels.split(",") if args.labels else None
    return plot_curves([Path(r) for r in args.runs], out, labels)


def cmd_bench_perception(args: argparse.Namespace) -> dict:
    """`privnav bench perception`: ms per frame of the 2D model's predict at 480x640."""
    from perception.evaluate import bench_perception

    return bench_perception(args.frames, args.model, args.separable)


def cmd_export2d(args: argparse.Namespace) -> dict:
    """`privnav export2d`: strip a training run's last checkpoint for shipping (fp16)."""
    from perception.train import export_checkpoint

    return export_checkpoint(Path(args.run), Path(args.out))


def cmd_report2d(args: argparse.Namespace) -> dict:
    """`privnav report2d`: evaluate every 2D model and write the Table I markdown."""
    from perception.report import report2d

    figures = out_dir(args.figures, "--figures") if args.figures else None
    zero_shot = Path(args.zero_shot) if args.zero_shot else None
    models = Path(args.models) if args.models else None
    return report2d(Path(args.data), Path(args.out), figures, zero_shot, models)


def cmd_fixture2d(args: argparse.Namespace) -> dict:
    """`privnav fixture2d`: state every shipped model's mIoU on a small fixed set in the manifest."""
    from perception.datasets import FrameDataset
    from perception.report import record_fixture

    ds = FrameDataset(Path(args.data))
    return record_fixture(Path(args.data), ds.seeds, ds.manifest.frames_per_scene)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    tr = sub.add_parser("train2d", help="train a 2D model (seeded, checkpoints each epoch, resumes)")
    tr.add_argument("--model", required=True, help="ours, ulr_only, depth_only, rgbd_fusion, rgbd_hr")
    tr.add_argument("--data", required=True, help="training dataset directory")
    tr.add_argument("--val", help="validation dataset directory: val mIoU per epoch (default: none)")
    tr.add_argument("--out", required=True, help="run directory: checkpoints and log.csv; re-run to resume")
    tr.add_argument("--epochs", type=at_least(1), default=12, help="training epochs")
    tr.add_argument("--batch-size", type=at_least(1), default=8, help="frames per batch")
    tr.add_argument("--lr", type=positive_float, default=2e-3, help="learning rate")
    tr.add_argument("--seed", type=at_least(0), default=0, help="seeds initialisation and batch order")
    tr.add_argument("--max-frames", type=at_least(0), default=0, help="use at most this many frames; 0: all")
    tr.add_argument("--threads", type=at_least(1), default=2, help="torch threads")
    tr.add_argument(
        "--patience",
        type=at_least(0),
        default=0,
        help="0: one-cycle over --epochs; P: constant rate, cut by 5 after P epochs without a "
        "validation gain, twice, then stop at the next plateau (--epochs the most); needs --val",
    )
    tr.add_argument(
        "--depth-noise",
        type=unit_interval,
        default=0.0,
        help="share of training frames given the sensor's depth noise, drawn every epoch (0 to 1)",
    )
    tr.add_argument(
        "--rgb-dropout",
        type=unit_interval,
        default=0.0,
        help="share of training frames whose RGB input is a flat grey, drawn every epoch "
        "(modality dropout; 0 to 1): the colour models must learn the depth pathway too",
    )
    tr.add_argument(
        "--class-balance",
        type=unit_interval,
        default=0.0,
        help="weight the main and auxiliary CE terms per class by (median frequency / class "
        "frequency) ** P, from the training labels (0, the paper's loss, to 1)",
    )
    tr.add_argument(
        "--ss-weight",
        type=positive_float,
        default=0.1,
        help="weight of the segmentation terms against super-resolution, for the models with an "
        "SR branch (ours, ulr_only; default: the paper's 0.1)",
    )
    tr.add_argument(
        "--separable",
        action="store_true",
        help="ours only: depthwise-separable convs at 60x80 and 120x160 and a 1x1 fusion share, "
        "about half the network's CPU time",
    )
    tr.add_argument("--json", action="store_true", help="print the last epoch's record as JSON")
    tr.set_defaults(func=cmd_train2d)

    ev = sub.add_parser("eval2d", help="mIoU / mAcc of a 2D model on a dataset (ScanNet protocol)")
    ev.add_argument(
        "--model",
        required=True,
        help="ours, ulr_only, depth_only, rgbd_fusion, rgbd_fusion_hr, "
        "rgbd_hr (NOT privacy-preserving), oracle, or a checkpoint path",
    )
    ev.add_argument("--data", required=True, help="dataset directory")
    ev.add_argument(
        "--out", help="also write confusion.png, examples.png and result.json here (default: write nothing)"
    )
    ev.add_argument(
        "--max-frames", type=at_least(0), default=0, help="evaluate at most this many frames; 0: all"
    )
    add_backend(ev, default="torch")  # Table I scores the model itself, not a runtime
    ev.add_argument(
        "--colour",
        choices=COLOUR_INPUTS,
        default="own",
        help="the modality ablation: give colour models each frame's own 16x12 colour (default), "
        "a flat grey (what --rgb-dropout trains on), or another scene's frame's",
    )
    ev.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ev.set_defaults(func=cmd_eval2d)

    ex = sub.add_parser("export2d", help="strip a training run's last checkpoint for shipping (fp16)")
    ex.add_argument("--run", required=True, help="run directory of train2d")
    ex.add_argument("--out", required=True, help="checkpoint file to write, e.g. assets/models/ours.pt")
    ex.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ex.set_defaults(func=cmd_export2d)
    fx = sub.add_parser(
        "fixture2d", help="state every shipped model's mIoU on a small fixed set in the manifest"
    )
    fx.add_argument("--data", required=True, help="the fixture dataset directory")
    fx.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    fx.set_defaults(func=cmd_fixture2d)
    cv = sub.add_parser("curves2d", help="train2d runs' validation mIoU and loss per epoch, overlaid")
    cv.add_argument("--runs", nargs="+", required=True, help="train2d run folders (or their log.csv files)")
    cv.add_argument("--labels", help="comma-separated legend labels, one per run (default: the folder names)")
    cv.add_argument("--out", required=True, help="the PNG to write")
    cv.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    cv.set_defaults(func=cmd_curves2d)
    rp = sub.add_parser("report2d", help="evaluate every 2D model and write the Table I markdown")
    rp.add_argument("--data", required=True, help="test dataset directory")
    rp.add_argument("--out", required=True, help="markdown file to write")
    rp.add_argument(
        "--figures", help="directory for each model's confusion matrix and examples (default: none)"
    )
    rp.add_argument(
        "--zero-shot",
        help="a test split in a style no model was trained on (e.g. --style shifted): "
        "Table I's zero-shot column (default: none)",
    )
    rp.add_argument(
        "--models",
        help="a folder of checkpoints named as the shipped ones (export2d --out DIR/NAME.pt), "
        "e.g. a retrained set before it is shipped (default: assets/models)",
    )
    rp.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    rp.set_defaults(func=cmd_report2d)


def add_bench(bench: argparse._SubParsersAction) -> None:
    """Register this area's `bench` measurements."""
    bp = bench.add_parser(
        "perception",
        help="ms per frame of the 2D model's predict, per backend, at 480x640 and every 3rd pixel",
    )
    bp.add_argument("--model", default="ours", help="2D model (protocol name)")
    bp.add_argument("--frames", type=at_least(1), default=50, help="timed frames, the median reported")
    bp.add_argument(
        "--separable",
        action="store_true",
        help="also time ours' separable variant (random weights) in the same rounds: separable_* variants",
    )
    bp.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bp.set_defaults(func=cmd_bench_perception)
