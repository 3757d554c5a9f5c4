"""The ``privnav`` command line: every capability of the testbed, one subcommand each.

Commands that measure something take ``--json`` and print one JSON object on
stdout; progress and messages go to stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np


def _scene_config(args: argparse.Namespace):
    from sim.config import from_dict
    from sim.scenes import SceneConfig, preset

    base = preset(args.preset) if args.preset else SceneConfig()
    fields = {}
    if args.config:
        from sim.config import load_yaml_mapping

        fields.update(load_yaml_mapping(args.config, "--config"))
    if args.rooms is not None:
        fields["num_rooms"] = args.rooms
    if not fields:
        return base
    from sim.config import to_dict

    return from_dict(SceneConfig, {**to_dict(base), **fields}, where=str(args.config or "--rooms"))


def _out_dir(path, flag: str = "--out") -> Path:
    """An output folder: refused (before any work) when the path is an existing file."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out} is an existing file; give a folder")
    return out


def _add_scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, required=True, help="scene seed")
    p.add_argument("--preset", help="scene preset (assets/presets/NAME.yaml), e.g. lab")
    p.add_argument("--rooms", type=int, help="number of rooms (1..6), overrides the preset")
    p.add_argument("--config", help="YAML file of SceneConfig fields, overrides the preset")


def cmd_scene_gen(args: argparse.Namespace) -> dict:
    from sim.scenes import generate_from_seed
    from sim.scenes.export import atomic_write_bytes, topdown_png, write_ply

    out = _out_dir(args.out)
    scene = generate_from_seed(_scene_config(args), args.seed)
    atomic_write_bytes(out / "scene.json", scene.to_json().encode())
    write_ply(scene, out / "scene.ply")
    topdown_png(scene, out / "topdown.png")
    counts: dict[str, int] = {}
    for o in scene.objects:
        if o.category and o.kind not in ("wall", "floor"):
            counts[o.category] = counts.get(o.category, 0) + 1
    return {
        "seed": args.seed,
        "rooms": [r.kind for r in scene.rooms],
        "objects": counts,
        "files": [str(out / f) for f in ("scene.json", "scene.ply", "topdown.png")],
    }


def cmd_scene_tour(args: argparse.Namespace) -> dict:
    from sim.classes import colorize
    from sim.scenes import generate_from_seed
    from sim.scenes.export import atomic_write_bytes, topdown_labels
    from sim.sensors import Sensor, SensorConfig
    from sim.tour import drive_route, tour_route
    from sim.viz import contact_sheet, depth_to_rgb, enlarge, write_png
    from sim.world import World

    scene = generate_from_seed(_scene_config(args), args.seed)
    world = World(scene)
    out = Path(args.out)
    with Sensor(world, SensorConfig(backend=args.backend)) as sensor:
        route = tour_route(scene, np.random.default_rng(args.seed))
        print(f"driving {len(route)} waypoints through {len(scene.rooms)} rooms", file=sys.stderr)
        tour = drive_route(world, sensor, route)
    keep = np.unique(np.linspace(0, len(tour.frames) - 1, min(args.frames, len(tour.frames))).astype(int))
    tiles, labels = [], []
    for n, k in enumerate(keep):
        obs = tour.frames[k]
        depth_img = depth_to_rgb(obs.depth)
        rgb_img = enlarge(obs.rgb, 20)  # 16x12 shown as 320x240 blocks: nothing finer exists
        write_png(out / "frames" / f"depth_{n:03d}.png", depth_img)
        write_png(out / "frames" / f"rgb_{n:03d}.png", rgb_img)
        half = depth_img[::2, ::2]
        tiles.append(np.concatenate([half, rgb_img], axis=1))
        x, y = obs.pose[0, 3], obs.pose[1, 3]
        labels.append(f"frame {n}  x={x:.2f} y={y:.2f}  depth | 16x12 RGB")
    write_png(out / "contact_sheet.png", contact_sheet(tiles, cols=2, labels=labels))
    # the route on the ground-truth map
    res = 0.02
    td, origin = topdown_labels(scene, res)
    img = colorize(td)
    for x, y, _ in tour.trajectory:
        r = td.shape[0] - 1 - int((y - origin[1]) / res)
        c = int((x - origin[0]) / res)
        img[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2] = (0, 0, 0)
    write_png(out / "route.png", img)
    summary = {
        "seed": args.seed,
        "frames": int(len(keep)),
        "steps": int(len(tour.trajectory)),
        "collisions": int(tour.collisions),
        "backend": args.backend,
        "out": str(out),
    }
    atomic_write_bytes(
        out / "tour.json",
        json.dumps({**summary, "trajectory": tour.trajectory.round(4).tolist()}, indent=1).encode(),
    )
    return summary


def cmd_bench_sensors(args: argparse.Namespace) -> dict:
    from sim.bench import bench_sensors

    return bench_sensors(
        seed=args.seed, preset_name=args.preset, backend=args.backend, frames=args.frames, rounds=args.rounds
    )


def cmd_data_gen(args: argparse.Namespace) -> dict:
    from envs.datagen import generate_dataset
    from perception.datasets import parse_seeds

    return generate_dataset(
        Path(args.out),
        parse_seeds(args.seeds),
        args.frames_per_scene,
        args.split,
        privileged=not args.public,
        depth_noise=args.depth_noise,
    )


def cmd_data_scannet(args: argparse.Namespace) -> dict:
    from perception.scannet import import_scenes

    return import_scenes(
        [Path(p) for p in args.scenes],
        Path(args.out),
        args.split,
        args.every,
        Path(args.label_map) if args.label_map else None,
    )


def cmd_data_lift(args: argparse.Namespace) -> dict:
    from perception.datasets import parse_seeds
    from perception.train3d import lift_scenes

    return lift_scenes(parse_seeds(args.seeds), args.model2d, Path(args.cache))


def cmd_train2d(args: argparse.Namespace) -> dict:
    from perception.train import TrainArgs, train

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
        )
    )


def cmd_eval2d(args: argparse.Namespace) -> dict:
    from perception.evaluate import evaluate

    return evaluate(args.model, Path(args.data), Path(args.out) if args.out else None, args.max_frames)


def cmd_bench_perception(args: argparse.Namespace) -> dict:
    from perception.evaluate import bench_perception

    return bench_perception(args.frames, args.model)


def cmd_export2d(args: argparse.Namespace) -> dict:
    from perception.train import export_checkpoint

    return export_checkpoint(Path(args.run), Path(args.out))


def cmd_report2d(args: argparse.Namespace) -> dict:
    from perception.report import report2d

    return report2d(Path(args.data), Path(args.out), Path(args.figures) if args.figures else None)


def cmd_fixture2d(args: argparse.Namespace) -> dict:
    from perception.datasets import FrameDataset
    from perception.report import record_fixture

    ds = FrameDataset(Path(args.data))
    return record_fixture(Path(args.data), ds.seeds, ds.manifest.frames_per_scene)


def cmd_eval3d(args: argparse.Namespace) -> dict:
    from perception.datasets import parse_seeds
    from perception.evaluate3d import evaluate3d

    return evaluate3d(args.model, parse_seeds(args.scenes), args.mapping)


def cmd_map3d(args: argparse.Namespace) -> dict:
    from perception.evaluate3d import map_scene

    return map_scene(args.seed, args.model, args.mapping, Path(args.out))


def cmd_report3d(args: argparse.Namespace) -> dict:
    from perception.datasets import parse_seeds
    from perception.evaluate3d import report3d

    results = report3d(parse_seeds(args.scenes), Path(args.out))
    return {name: {"miou": r["miou"], "macc": r["macc"]} for name, r in results.items()}


def cmd_train3d(args: argparse.Namespace) -> dict:
    from perception.datasets import parse_seeds
    from perception.train3d import Train3DArgs, train3d

    return train3d(
        Train3DArgs(
            out=args.out,
            train_seeds=tuple(parse_seeds(args.train_seeds)),
            val_seeds=tuple(parse_seeds(args.val_seeds)) if args.val_seeds else (),
            variant=args.variant,
            model2d=args.model2d,
            cache=args.cache,
            epochs=args.epochs,
            lr=args.lr,
            seed=args.seed,
            threads=args.threads,
        )
    )


def cmd_export3d(args: argparse.Namespace) -> dict:
    from perception.train3d import export_refiner

    return export_refiner(Path(args.run), Path(args.out))


def cmd_bench_mapping(args: argparse.Namespace) -> dict:
    from perception.evaluate3d import bench_mapping

    return bench_mapping(args.seed)


def _mission_scene(args: argparse.Namespace):
    from sim.scenes import generate_from_seed, preset

    if (args.scene_seed is None) == (args.preset is None):
        raise ValueError("give exactly one of --scene-seed S or --preset NAME")
    if args.preset:
        return generate_from_seed(preset(args.preset), args.seed)
    from sim.scenes import scene_for_seed

    return scene_for_seed(args.scene_seed)


def cmd_navigate(args: argparse.Namespace) -> dict:
    from envs.mission import MissionConfig, run_mission
    from envs.report import write_run
    from nav.planner import PlannerConfig

    targets = tuple(t.strip() for t in args.targets.split(",") if t.strip())
    config = MissionConfig(
        perception=args.perception,
        mapping=args.mapping,
        targets=targets,
        exploration=args.exploration,
        seed=args.plan_seed,
        min_confidence=args.min_confidence,
        planner=PlannerConfig(planner=args.planner),
    )
    out = None if args.out is None else _out_dir(args.out)
    scene = _mission_scene(args)
    absent = [t for t in targets if not scene.objects_of(t)]
    if absent:  # before any work: a query that cannot be scored is worth a line
        print(
            f"privnav: warning: the scene has no {', '.join(absent)}: reported as absent, not scored",
            file=sys.stderr,
        )
    result = run_mission(scene, config)
    if out is not None:
        result.metrics["report"] = str(write_run(result, out, scene))
    return result.metrics


def cmd_demo(args: argparse.Namespace) -> dict:
    from envs.mission import DEFAULT_TARGETS, MissionConfig, run_mission
    from envs.report import format_table, write_run
    from sim.scenes import generate_from_seed, preset

    out = _out_dir(args.out)
    config = MissionConfig(perception=args.perception, targets=DEFAULT_TARGETS)
    scene = generate_from_seed(preset("lab"), 0)
    result = run_mission(scene, config)
    report = write_run(result, out, scene)
    print(format_table(result.metrics), file=sys.stderr)
    print(f"report: {report}", file=sys.stderr)
    m = result.metrics
    from envs.runner import TABLE_COLUMNS

    return {k: m[k] for k in (*TABLE_COLUMNS, "stop_recall", "seconds")} | {"report": str(report)}


def cmd_bench_planner(args: argparse.Namespace) -> dict:
    from nav.bench import bench_planner

    if args.pairs < 1:
        raise ValueError(f"--pairs must be >= 1, got {args.pairs}")

    return bench_planner(args.pairs, planner=args.planner)


def cmd_run(args: argparse.Namespace) -> dict:
    from envs.runner import load_experiment, run_experiment

    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    _out_dir(args.out)
    load_experiment(Path(args.experiment))  # the whole file is checked before any mission

    return run_experiment(
        Path(args.experiment), Path(args.out), args.resume, args.workers, args.executor, args.ray_address
    )


def cmd_choose_confidence(args: argparse.Namespace) -> dict:
    from envs.tuning import choose_from_run
    from sim.scenes.export import atomic_write_bytes

    if not Path(args.results).is_file():
        raise FileNotFoundError(f"no results file at {args.results}")
    if args.out and Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a folder; give a JSON file path")
    result = choose_from_run(Path(args.results))
    if args.out:
        atomic_write_bytes(Path(args.out), (json.dumps(result, indent=1) + "\n").encode())
    return result


def cmd_regress(args: argparse.Namespace) -> dict:
    from envs.runner import METRICS, regress

    tolerances = {}
    for t in args.tolerance or []:
        metric, _, value = t.partition("=")
        if metric not in METRICS:
            raise ValueError(f"--tolerance {t!r}: metric must be one of {', '.join(METRICS)}")
        try:
            tolerances[metric] = float(value)
        except ValueError:
            raise ValueError(f"--tolerance {t!r}: expected METRIC=VALUE") from None
        if not tolerances[metric] >= 0:
            raise ValueError(f"--tolerance {t!r}: a tolerance must be >= 0")
    docs = []
    for flag, p in (("--baseline", args.baseline), ("--current", args.current)):
        if not Path(p).is_file():
            raise FileNotFoundError(f"{flag}: no summary at {p}")
        try:
            doc = json.loads(Path(p).read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise ValueError(f"{flag}: {p} is not a JSON summary") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("models"), dict):
            raise ValueError(f"{flag}: {p} is not a run's summary.json (no 'models')")
        docs.append(doc)
    failures = regress(docs[0], docs[1], tolerances)
    if failures:
        print(f"{'model':<16}{'metric':<22}{'baseline':>10}{'current':>10}{'tolerance':>11}", file=sys.stderr)
        for model, metric, b, c, tol in failures:
            cur = "missing" if c is None else f"{c:.3f}"
            print(f"{model:<16}{metric:<22}{b:>10.3f}{cur:>10}{tol:>11.3f}", file=sys.stderr)
    return {"regressions": len(failures), "ok": not failures}


def cmd_episodes_gen(args: argparse.Namespace) -> dict:
    from envs.episodes import generate_episodes, write_episodes
    from perception.datasets import parse_seeds

    targets = tuple(t.strip() for t in args.targets.split(",") if t.strip())
    data = generate_episodes(parse_seeds(args.scene_seeds), args.per_scene, targets, seed=args.seed)
    write_episodes(data, Path(args.out))
    return {"episodes": len(data["episodes"]), "out": args.out}


def cmd_eval_agent(args: argparse.Namespace) -> dict:
    from envs.agents import evaluate_agent

    return evaluate_agent(args.episodes, args.agent, args.perception, args.limit, args.max_steps)


def cmd_bench_mission(args: argparse.Namespace) -> dict:
    from envs.bench import bench_mission

    if args.load < 0:
        raise ValueError(f"--load must be >= 0 busy processes, got {args.load}")
    return bench_mission(load=args.load)


def cmd_bench_env(args: argparse.Namespace) -> dict:
    from envs.bench import bench_env

    return bench_env(args.steps)


def cmd_privacy_audit(args: argparse.Namespace) -> dict:
    from envs.privacy import audit, write_report

    if args.out is None:
        return audit(args.frames, args.seed)
    result = audit(args.frames, args.seed, Path(args.out) / "inputs.png")
    write_report(result, Path(args.out))
    return result


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="privnav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    scene = sub.add_parser("scene", help="generate and tour procedural scenes").add_subparsers(
        dest="action", required=True
    )
    gen = scene.add_parser("gen", help="write scene.json, the labelled PLY and the top-down PNG")
    _add_scene_args(gen)
    gen.add_argument("--out", required=True, help="output directory")
    gen.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    gen.set_defaults(func=cmd_scene_gen)
    tour = scene.add_parser("tour", help="drive a route through every room; write frames and a contact sheet")
    _add_scene_args(tour)
    tour.add_argument("--out", required=True, help="output directory")
    tour.add_argument("--frames", type=int, default=12, help="frames to write")
    tour.add_argument("--backend", default="mujoco", choices=("mujoco", "pyrender"))
    tour.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    tour.set_defaults(func=cmd_scene_tour)

    data = sub.add_parser("data", help="render frame datasets").add_subparsers(dest="action", required=True)
    dg = data.add_parser("gen", help="render frames along collision-free viewpoints (resumable)")
    dg.add_argument("--seeds", required=True, help="scene seeds, e.g. 0-99 or 3,5,9")
    dg.add_argument("--frames-per-scene", type=int, default=20)
    dg.add_argument("--split", required=True, help="split name recorded in the manifest (train, val, test)")
    dg.add_argument("--out", required=True, help="dataset directory (re-running resumes it)")
    dg.add_argument(
        "--public",
        action="store_true",
        help="leave out the privileged RGB target (a dataset fit for deployment)",
    )
    dg.add_argument("--depth-noise", action="store_true", help="apply the depth noise model")
    dg.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    dg.set_defaults(func=cmd_data_gen)
    ds = data.add_parser(
        "scannet", help="import exported ScanNet scenes (paper protocol: 640x480, bicubic 16x12)"
    )
    ds.add_argument("--scenes", nargs="+", required=True, help="sceneXXXX_YY folders of ScanNet's 2D export")
    ds.add_argument("--split", required=True)
    ds.add_argument("--out", required=True)
    ds.add_argument("--every", type=int, default=10, help="keep every n-th frame")
    ds.add_argument(
        "--label-map", help="scannetv2-labels.combined.tsv, when label-filt holds raw ScanNet ids"
    )
    ds.add_argument("--json", action="store_true")
    ds.set_defaults(func=cmd_data_scannet)

    dl = data.add_parser("lift", help="survey scenes and cache their lifted maps for train3d (resumable)")
    dl.add_argument("--seeds", required=True, help="scene seeds, e.g. 3000-3079")
    dl.add_argument("--model2d", default="ours", help="frozen 2D model whose predictions are lifted")
    dl.add_argument("--cache", required=True, help="cache directory (train3d --cache)")
    dl.add_argument("--json", action="store_true")
    dl.set_defaults(func=cmd_data_lift)

    tr = sub.add_parser("train2d", help="train a 2D model (seeded, checkpoints each epoch, resumes)")
    tr.add_argument("--model", required=True, help="ours, ulr_only, depth_only, rgbd_fusion, rgbd_hr")
    tr.add_argument("--data", required=True, help="training dataset directory")
    tr.add_argument("--val", help="validation dataset directory (val mIoU per epoch)")
    tr.add_argument("--out", required=True, help="run directory: checkpoints and log.csv; re-run to resume")
    tr.add_argument("--epochs", type=int, default=12)
    tr.add_argument("--batch-size", type=int, default=8)
    tr.add_argument("--lr", type=float, default=2e-3)
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--max-frames", type=int, default=0, help="use at most this many frames (0: all)")
    tr.add_argument("--threads", type=int, default=2, help="torch threads")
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
    ev.add_argument("--out", help="also write confusion.png, examples.png and result.json here")
    ev.add_argument("--max-frames", type=int, default=0)
    ev.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ev.set_defaults(func=cmd_eval2d)

    ex = sub.add_parser("export2d", help="strip a training run's last checkpoint for shipping (fp16)")
    ex.add_argument("--run", required=True, help="run directory of train2d")
    ex.add_argument("--out", required=True, help="checkpoint file to write, e.g. assets/models/ours.pt")
    ex.add_argument("--json", action="store_true")
    ex.set_defaults(func=cmd_export2d)
    fx = sub.add_parser(
        "fixture2d", help="state every shipped model's mIoU on a small fixed set in the manifest"
    )
    fx.add_argument("--data", required=True, help="the fixture dataset directory")
    fx.add_argument("--json", action="store_true")
    fx.set_defaults(func=cmd_fixture2d)
    rp = sub.add_parser("report2d", help="evaluate every 2D model and write the Table I markdown")
    rp.add_argument("--data", required=True, help="test dataset directory")
    rp.add_argument("--out", required=True, help="markdown file to write")
    rp.add_argument("--figures", help="directory for each model's confusion matrix and examples")
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(func=cmd_report2d)

    e3 = sub.add_parser("eval3d", help="3D mIoU / mAcc over mesh vertices of surveyed scenes")
    e3.add_argument("--model", required=True, help="2D model (protocol name or checkpoint) or oracle")
    e3.add_argument("--scenes", required=True, help="scene seeds, e.g. 2000-2011")
    e3.add_argument(
        "--mapping",
        choices=("fused", "lifted", "refine3d", "refine3d_nolift"),
        help="how frames become voxel labels (default: refine3d for ours, lifted for oracle, else fused)",
    )
    e3.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    e3.set_defaults(func=cmd_eval3d)
    m3 = sub.add_parser("map3d", help="map one surveyed scene: semantic PLY, TSDF mesh, vertex figure")
    m3.add_argument("--seed", type=int, required=True, help="scene seed")
    m3.add_argument("--model", default="ours", help="2D model or oracle")
    m3.add_argument("--mapping", choices=("fused", "lifted", "refine3d", "refine3d_nolift"))
    m3.add_argument("--out", required=True, help="output directory")
    m3.add_argument("--json", action="store_true")
    m3.set_defaults(func=cmd_map3d)
    r3 = sub.add_parser("report3d", help="the 3D methods table and ablation as markdown")
    r3.add_argument("--scenes", required=True, help="held-out scene seeds, e.g. 2000-2011")
    r3.add_argument("--out", required=True, help="markdown file to write")
    r3.add_argument("--json", action="store_true")
    r3.set_defaults(func=cmd_report3d)
    t3 = sub.add_parser("train3d", help="train the 3D refinement on lifted maps (resumes)")
    t3.add_argument("--out", required=True, help="run directory")
    t3.add_argument("--train-seeds", required=True, help="training scene seeds, e.g. 3000-3079")
    t3.add_argument("--val-seeds", help="validation scene seeds")
    t3.add_argument("--variant", default="full", choices=("full", "nolift"))
    t3.add_argument("--model2d", default="ours", help="frozen 2D model whose predictions are lifted")
    t3.add_argument("--cache", help="directory for the lifted maps (reused across runs)")
    t3.add_argument("--epochs", type=int, default=30)
    t3.add_argument("--lr", type=float, default=2e-3)
    t3.add_argument("--seed", type=int, default=0)
    t3.add_argument("--threads", type=int, default=2)
    t3.add_argument("--json", action="store_true")
    t3.set_defaults(func=cmd_train3d)
    x3 = sub.add_parser("export3d", help="strip a train3d run's last checkpoint for shipping (fp16)")
    x3.add_argument("--run", required=True)
    x3.add_argument("--out", required=True, help="e.g. assets/models/refine3d.pt")
    x3.add_argument("--json", action="store_true")
    x3.set_defaults(func=cmd_export3d)

    nv = sub.add_parser("navigate", help="one closed-loop object-goal mission, scored against ground truth")
    nv.add_argument("--scene-seed", type=int, help="a generated scene (1 + seed %% 4 rooms)")
    nv.add_argument("--preset", help="a scene preset, e.g. lab (with --seed)")
    nv.add_argument("--seed", type=int, default=0, help="scene seed for --preset")
    nv.add_argument("--targets", default="chair,sofa,table,door", help="comma-separated classes")
    nv.add_argument(
        "--perception",
        default="ours",
        help="ours (the paper's pipeline), a 2D baseline, or oracle (privileged: ground-truth labels)",
    )
    nv.add_argument("--mapping", choices=("fused", "lifted", "refine3d", "refine3d_nolift"))
    nv.add_argument("--planner", default="rrtconnect", help="rrtconnect, rrtstar, bitstar, informedrrtstar")
    nv.add_argument("--exploration", default="survey", choices=("survey", "frontier"), help="how to map")
    nv.add_argument("--plan-seed", type=int, default=0, help="seeds the planners: a run repeats exactly")
    nv.add_argument(
        "--min-confidence", type=float, help="drop less sure clusters (default: per mapping, from validation)"
    )
    nv.add_argument("--out", help="run folder: metrics.json, semantic_map.ply, report.html, pictures")
    nv.add_argument("--json", action="store_true")
    nv.set_defaults(func=cmd_navigate)
    dm = sub.add_parser("demo", help="the lab mission with the shipped perception; prints the table")
    dm.add_argument(
        "--perception", default="ours", help="the 2D model (default ours), or oracle (privileged)"
    )
    dm.add_argument("--out", default="out/demo")
    dm.add_argument("--json", action="store_true")
    dm.set_defaults(func=cmd_demo)

    ep = sub.add_parser("episodes", help="ObjectNav episode datasets").add_subparsers(
        dest="action", required=True
    )
    eg = ep.add_parser("gen", help="sample episodes in Habitat's layout (json.gz)")
    eg.add_argument("--scene-seeds", required=True, help="e.g. 2000-2009")
    eg.add_argument("--per-scene", type=int, default=5)
    eg.add_argument("--targets", default="chair,sofa,table,bed,toilet,door,cabinet,bookshelf")
    eg.add_argument("--seed", type=int, default=0)
    eg.add_argument("--out", required=True, help="FILE.json.gz")
    eg.add_argument("--json", action="store_true")
    eg.set_defaults(func=cmd_episodes_gen)
    ea = sub.add_parser("eval-agent", help="an agent on an episode file through ObjectNav-v0")
    ea.add_argument("--episodes", required=True)
    ea.add_argument("--agent", default="modular", choices=("modular", "random"))
    ea.add_argument("--perception", default="ours", help="the modular agent's 2D model")
    ea.add_argument("--limit", type=int, default=0, help="at most this many episodes (0: all)")
    ea.add_argument("--max-steps", type=int, default=500)
    ea.add_argument("--json", action="store_true")
    ea.set_defaults(func=cmd_eval_agent)
    pa = sub.add_parser("privacy-audit", help="OCR on each input form of close views of private text")
    pa.add_argument("--frames", type=int, default=10, help="close views, cycling through the 5 kinds of text")
    pa.add_argument("--seed", type=int, default=0)
    pa.add_argument("--out", help="write privacy.json, privacy.md, report.html and inputs.png here")
    pa.add_argument("--json", action="store_true")
    pa.set_defaults(func=cmd_privacy_audit)
    rn = sub.add_parser("run", help="an experiment sweep of closed-loop missions (resumable)")
    rn.add_argument("experiment", help="EXPERIMENT.yaml")
    rn.add_argument("--out", required=True, help="run folder: results.jsonl, summary.json, report.html")
    rn.add_argument("--resume", action="store_true", help="run only the missions missing from results.jsonl")
    rn.add_argument("--workers", type=int, default=1, help="local worker processes")
    rn.add_argument("--executor", default="local", choices=("local", "ray"))
    rn.add_argument("--ray-address", help="Ray cluster address (default: RAY_ADDRESS, else a local Ray)")
    rn.add_argument("--json", action="store_true")
    rn.set_defaults(func=cmd_run)
    cc = sub.add_parser(
        "choose-confidence",
        help="choose each mapping's min_confidence on validation missions run with no bar",
    )
    cc.add_argument("results", help="results.jsonl of `run assets/experiments/validation.yaml`")
    cc.add_argument("--out", help="also write the choice to this JSON file")
    cc.add_argument("--json", action="store_true")
    cc.set_defaults(func=cmd_choose_confidence)
    rg = sub.add_parser("regress", help="exit 1 when a metric fell below the baseline beyond its tolerance")
    rg.add_argument("--baseline", required=True)
    rg.add_argument("--current", required=True)
    rg.add_argument(
        "--tolerance",
        action="append",
        help="METRIC=VALUE (absolute; defaults: precision, recall 0.05, success 0.2, spl 0.15)",
    )
    rg.add_argument("--json", action="store_true")
    rg.set_defaults(func=cmd_regress)

    bench = sub.add_parser("bench", help="performance measurements").add_subparsers(
        dest="action", required=True
    )
    bm = bench.add_parser(
        "mission", help="median seconds of fixed multi-room missions (scenes 1-3, ours) and their stages"
    )
    bm.add_argument("--load", type=int, default=0, help="also run them beside N busy-looping processes")
    bm.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bm.set_defaults(func=cmd_bench_mission)
    bs = bench.add_parser("sensors", help="depth render vs full Observation frame rate, measured in one run")
    bs.add_argument("--seed", type=int, default=0)
    bs.add_argument("--preset", default="lab")
    bs.add_argument("--backend", default="mujoco", choices=("mujoco", "pyrender"))
    bs.add_argument("--frames", type=int, default=40, help="frames per round and measurement")
    bs.add_argument("--rounds", type=int, default=5, help="alternating rounds (the median is reported)")
    bs.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bs.set_defaults(func=cmd_bench_sensors)
    bp = bench.add_parser("perception", help="ms per frame of the 2D model's predict at 480x640")
    bp.add_argument("--model", default="ours")
    bp.add_argument("--frames", type=int, default=50)
    bp.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bp.set_defaults(func=cmd_bench_perception)
    bm = bench.add_parser("mapping", help="SemanticMap.integrate ms per frame and 3D refinement s per scene")
    bm.add_argument("--seed", type=int, default=2001, help="scene seed of the survey")
    bm.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bm.set_defaults(func=cmd_bench_mapping)
    bl = bench.add_parser("planner", help="OMPL plan time and length vs the grid geodesic, generated scenes")
    bl.add_argument("--pairs", type=int, default=100)
    bl.add_argument("--planner", default="rrtconnect")
    bl.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bl.set_defaults(func=cmd_bench_planner)
    be = bench.add_parser("env", help="ObjectNav-v0 steps per second, one process and 2 vector workers")
    be.add_argument(
        "--steps", type=int, default=300, help="timed steps per size (after as many warm-up steps)"
    )
    be.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    be.set_defaults(func=cmd_bench_env)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from perception.threads import configure_threads

    args = build_parser().parse_args(argv)
    configure_threads()  # one torch thread, no OpenMP spinning (perception.threads)
    try:
        result = args.func(args)
    except (ValueError, FileNotFoundError) as e:
        print(f"privnav: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # what finished is already on disk (results.jsonl, shards)
        print(f"privnav: interrupted: {args.command} stopped; finished work is kept", file=sys.stderr)
        return 130
    if getattr(args, "json", False) or args.command == "bench":
        print(json.dumps(result, indent=None, sort_keys=True))
    else:
        print(json.dumps(result, indent=1), file=sys.stderr)
    if args.command == "regress" and not result["ok"]:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
