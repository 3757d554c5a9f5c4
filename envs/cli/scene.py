"""`privnav scene gen|tour` and `bench sensors`: procedural scenes and the sensors (sim)."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from envs.cli.common import at_least, out_dir
from sim.scenes.config import DEFAULT_STYLE, STYLES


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
    if getattr(args, "style", None) is not None:
        fields["style"] = args.style
    if not fields:
        return base
    from sim.config import to_dict

    return from_dict(SceneConfig, {**to_dict(base), **fields}, where=str(args.config or "--rooms"))


def _add_scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=at_least(0), required=True, help="scene seed")
    p.add_argument(
        "--preset", help="scene preset (assets/presets/NAME.yaml), e.g. lab (default: SceneConfig()'s fields)"
    )
    p.add_argument(
        "--rooms", type=int, help="number of rooms (1..6), overrides the preset (default: the preset's)"
    )
    p.add_argument("--config", help="YAML file of SceneConfig fields, overrides the preset (default: none)")
    p.add_argument(
        "--style",
        choices=STYLES,
        help="appearance (sim.scenes.styles): home, classic, or shifted (the zero-shot style "
        f"training never sees); overrides the preset (default: the preset's, else {DEFAULT_STYLE})",
    )


def cmd_scene_gen(args: argparse.Namespace) -> dict:
    """`privnav scene gen`: write scene.json, the labelled PLY and the top-down PNG."""
    from sim.scenes import generate_from_seed
    from sim.scenes.export import atomic_write_bytes, topdown_png, write_ply

    out = out_dir(args.out)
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
    """`privnav scene tour`: drive a route through every room; write frames and a contact sheet."""
    from sim.scenes import generate_from_seed
    from sim.scenes.export import atomic_write_bytes
    from sim.sensors import Sensor, SensorConfig
    from sim.tour import drive_route, route_picture, tour_route
    from sim.viz import contact_sheet, depth_to_rgb, enlarge, with_depth_colorbar, write_png
    from sim.world import World

    out = out_dir(args.out)
    scene = generate_from_seed(_scene_config(args), args.seed)
    world = World(scene)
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
    write_png(out / "contact_sheet.png", with_depth_colorbar(contact_sheet(tiles, cols=2, labels=labels)))
    where = {
        n: (float(tour.frames[k].pose[0, 3]), float(tour.frames[k].pose[1, 3])) for n, k in enumerate(keep)
    }
    write_png(out / "route.png", route_picture(scene, tour.trajectory, where))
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
    """`privnav bench sensors`: depth render vs full Observation frame rate, measured in one run."""
    from sim.bench import bench_sensors

    return bench_sensors(
        seed=args.seed, preset_name=args.preset, backend=args.backend, frames=args.frames, rounds=args.rounds
    )


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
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
    tour.add_argument("--frames", type=at_least(1), default=12, help="frames to write")
    tour.add_argument("--backend", default="mujoco", choices=("mujoco", "pyrender"), help="depth renderer")
    tour.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    tour.set_defaults(func=cmd_scene_tour)


def add_bench(bench: argparse._SubParsersAction) -> None:
    """Register this area's `bench` measurements."""
    bs = bench.add_parser("sensors", help="depth render vs full Observation frame rate, measured in one run")
    bs.add_argument("--seed", type=at_least(0), default=0, help="scene seed")
    bs.add_argument("--preset", default="lab", help="scene preset")
    bs.add_argument("--backend", default="mujoco", choices=("mujoco", "pyrender"), help="depth renderer")
    bs.add_argument("--frames", type=at_least(1), default=40, help="frames per round and measurement")
    bs.add_argument("--rounds", type=at_least(1), default=5, help="alternating rounds, the median reported")
    bs.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bs.set_defaults(func=cmd_bench_sensors)
