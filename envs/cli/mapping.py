"""`privnav eval3d|stage-confusion|map3d|report3d|train3d|export3d` and `bench mapping`: 3D semantic
mapping."""

from __future__ import annotations

import argparse
from pathlib import Path

from envs.cli.common import MAPPING_HELP, MAPPINGS, add_style, at_least, check_model, out_dir, positive_float


def cmd_eval3d(args: argparse.Namespace) -> dict:
    """`privnav eval3d`: 3D mIoU / mAcc over mesh vertices of surveyed scenes."""
    from perception.datasets import parse_seeds
    from perception.evaluate3d import evaluate3d

    scenes = parse_seeds(args.scenes, "--scenes")
    check_model(args.model, "--model")
    return evaluate3d(args.model, scenes, args.mapping)


def cmd_stage_confusion(args: argparse.Namespace) -> dict:
    """`privnav stage-confusion`: where one class goes in 2D, lifted and refined."""
    from perception.datasets import parse_seeds
    from perception.evaluate3d import stage_confusion
    from sim.classes import class_index

    class_index(args.cls)  # names an unknown class before any work
    scenes = parse_seeds(args.scenes, "--scenes")
    check_model(args.model, "--model")
    return stage_confusion(args.cls, scenes, args.model)


def cmd_map3d(args: argparse.Namespace) -> dict:
    """`privnav map3d`: map one surveyed scene: semantic PLY, TSDF mesh, vertex figure."""
    from perception.evaluate3d import map_scene

    check_model(args.model, "--model")
    return map_scene(args.seed, args.model, args.mapping, out_dir(args.out))


def cmd_report3d(args: argparse.Namespace) -> dict:
    """`privnav report3d`: the 3D methods table and ablation as markdown."""
    from perception.datasets import parse_seeds
    from perception.evaluate3d import report3d

    models = Path(args.models) if args.models else None
    results = report3d(
        parse_seeds(args.scenes, "--scenes"), Path(args.out), style=args.style, models_dir=models
    )
    return {name: {"miou": r["miou"], "macc": r["macc"]} for name, r in results.items()}


def cmd_train3d(args: argparse.Namespace) -> dict:
    """`privnav train3d`: train the 3D refinement on lifted maps (resumes)."""
    from perception.datasets import parse_seeds
    from perception.train3d import Train3DArgs, train3d

    train_seeds = tuple(parse_seeds(args.train_seeds, "--train-seeds"))
    val_seeds = tuple(parse_seeds(args.val_seeds, "--val-seeds")) if args.val_seeds else ()
    check_model(args.model2d, "--model2d", oracle=False, private=True)
    out_dir(args.out)  # the paths, as given, are part of the resumable arguments
    if args.cache:
        out_dir(args.cache, "--cache")
    return train3d(
        Train3DArgs(
            out=args.out,
            train_seeds=train_seeds,
            val_seeds=val_seeds,
            variant=args.variant,
            model2d=args.model2d,
            cache=args.cache,
            epochs=args.epochs,
            lr=args.lr,
            seed=args.seed,
            threads=args.threads,
            style=args.style,
        )
    )


def cmd_export3d(args: argparse.Namespace) -> dict:
    """`privnav export3d`: strip a train3d run's last checkpoint for shipping (fp16)."""
    from perception.train3d import export_refiner

    return export_refiner(Path(args.run), Path(args.out))


def cmd_bench_mapping(args: argparse.Namespace) -> dict:
    """`privnav bench mapping`: SemanticMap.integrate ms per frame and 3D refinement s per scene."""
    from perception.evaluate3d import bench_mapping

    return bench_mapping(args.seed)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    e3 = sub.add_parser("eval3d", help="3D mIoU / mAcc over mesh vertices of surveyed scenes")
    e3.add_argument("--model", required=True, help="2D model (protocol name or checkpoint) or oracle")
    e3.add_argument("--scenes", required=True, help="scene seeds, e.g. 2000-2011")
    e3.add_argument("--mapping", choices=MAPPINGS, help=MAPPING_HELP)
    e3.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    e3.set_defaults(func=cmd_eval3d)
    sc = sub.add_parser(
        "stage-confusion",
        help="where one class's ground truth goes in 2D, in the lifted map and after the 3D refinement",
    )
    sc.add_argument("--class", dest="cls", required=True, help="the class, e.g. sofa")
    sc.add_argument("--scenes", required=True, help="scene seeds, e.g. 2000-2011")
    sc.add_argument("--model", default="ours", help="2D model (the refined stage: ours only) or oracle")
    sc.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    sc.set_defaults(func=cmd_stage_confusion)
    m3 = sub.add_parser("map3d", help="map one surveyed scene: semantic PLY, TSDF mesh, vertex figure")
    m3.add_argument("--seed", type=at_least(0), required=True, help="scene seed")
    m3.add_argument("--model", default="ours", help="2D model or oracle")
    m3.add_argument("--mapping", choices=MAPPINGS, help=MAPPING_HELP)
    m3.add_argument("--out", required=True, help="output directory")
    m3.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    m3.set_defaults(func=cmd_map3d)
    r3 = sub.add_parser("report3d", help="the 3D methods table and ablation as markdown")
    r3.add_argument("--scenes", required=True, help="held-out scene seeds, e.g. 2000-2011")
    r3.add_argument("--out", required=True, help="markdown file to write")
    add_style(r3, "the scenes' appearance")
    r3.add_argument(
        "--models", help="directory of the checkpoints to evaluate (default: the shipped ones, assets/models)"
    )
    r3.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    r3.set_defaults(func=cmd_report3d)
    t3 = sub.add_parser("train3d", help="train the 3D refinement on lifted maps (resumes)")
    t3.add_argument("--out", required=True, help="run directory: checkpoints and log.csv; re-run to resume")
    t3.add_argument("--train-seeds", required=True, help="training scene seeds, e.g. 3000-3079")
    t3.add_argument("--val-seeds", help="validation scene seeds (default: none, no validation)")
    t3.add_argument(
        "--variant",
        default="full",
        choices=("full", "nolift"),
        help="full: adapter + lifted statistics; nolift: fused probabilities only",
    )
    t3.add_argument("--model2d", default="ours", help="frozen 2D model whose predictions are lifted")
    t3.add_argument(
        "--cache", help="directory for the lifted maps, reused across runs (default: none, survey each run)"
    )
    t3.add_argument("--epochs", type=at_least(1), default=30, help="training epochs")
    t3.add_argument("--lr", type=positive_float, default=2e-3, help="learning rate")
    t3.add_argument("--seed", type=at_least(0), default=0, help="seeds initialisation and scene order")
    t3.add_argument("--threads", type=at_least(1), default=2, help="torch threads")
    add_style(t3, "the scenes' appearance, as the 2D model's training data")
    t3.add_argument("--json", action="store_true", help="print the last epoch's record as JSON")
    t3.set_defaults(func=cmd_train3d)
    x3 = sub.add_parser("export3d", help="strip a train3d run's last checkpoint for shipping (fp16)")
    x3.add_argument("--run", required=True, help="run directory of train3d")
    x3.add_argument("--out", required=True, help="checkpoint file to write, e.g. assets/models/refine3d.pt")
    x3.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    x3.set_defaults(func=cmd_export3d)


def add_bench(bench: argparse._SubParsersAction) -> None:
    """Register this area's `bench` measurements."""
    bm = bench.add_parser("mapping", help="SemanticMap.integrate ms per frame and 3D refinement s per scene")
    bm.add_argument("--seed", type=at_least(0), default=2001, help="scene seed of the survey")
    bm.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bm.set_defaults(func=cmd_bench_mapping)
