"""`privnav navigate|demo` and `bench planner`: closed-loop object-goal missions."""

from __future__ import annotations

import argparse
import sys

from envs.cli.common import MAPPING_HELP, MAPPINGS, add_backend, add_style, at_least, classes, out_dir


def _or_off(what: str, high: float, unit: str = ""):
    """An argparse type: a number in [0, ``high``], or ``off`` (None)."""

    def parse(text: str) -> float | None:
        if text == "off":
            return None
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {what} in [0, {high:g}] or off, got {text!r}"
            ) from None
        if not 0.0 <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [0, {high:g}]{unit} or off, got {text}")
        return value

    return parse


def _mission_scene(args: argparse.Namespace):
    from sim.scenes import dressed_preset, generate_from_seed

    if (args.scene_seed is None) == (args.preset is None):
        raise ValueError("give exactly one of --scene-seed S or --preset NAME")
    if args.preset:
        return generate_from_seed(dressed_preset(args.preset, args.style), args.seed)
    from sim.scenes import scene_for_seed

    return scene_for_seed(args.scene_seed, args.style)


def cmd_navigate(args: argparse.Namespace) -> dict:
    """`privnav navigate`: one closed-loop object-goal mission, scored against ground truth."""
    from envs.mission import MissionConfig, run_mission
    from envs.report import write_run
    from nav.planner import PlannerConfig

    targets = classes(args.targets)
    config = MissionConfig(
        perception=args.perception,
        mapping=args.mapping,
        targets=targets,
        exploration=args.exploration,
        depth_noise=args.depth_noise,
        depth_filter=args.depth_filter,
        seed=args.plan_seed,
        min_confidence=args.min_confidence,
        backend=args.backend,
        models=args.models,
        tight_margin=args.tight_margin,
        second_look=args.second_look,
        look_back=args.look_back,
        go_again=args.go_again,
        planner=PlannerConfig(planner=args.planner),
    )
    out = None if args.out is None else out_dir(args.out)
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
    """`privnav demo`: the lab mission with the shipped perception; prints the table."""
    from envs.mission import DEFAULT_TARGETS, MissionConfig, run_mission
    from envs.report import format_table, write_run
    from sim.scenes import generate_from_seed, preset

    out = out_dir(args.out)
    config = MissionConfig(perception=args.perception, targets=DEFAULT_TARGETS, backend=args.backend)
    scene = generate_from_seed(preset("lab"), 0)
    result = run_mission(scene, config)
    report = write_run(result, out, scene)
    print(format_table(result.metrics), file=sys.stderr)
    print(f"report: {report}", file=sys.stderr)
    m = result.metrics
    from envs.runner import TABLE_COLUMNS

    return {k: m[k] for k in (*TABLE_COLUMNS, "stop_recall", "seconds")} | {"report": str(report)}


def cmd_bench_planner(args: argparse.Namespace) -> dict:
    """`privnav bench planner`: OMPL plan time and length vs the grid geodesic, generated scenes."""
    from nav.bench import bench_planner

    return bench_planner(args.pairs, planner=args.planner)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    nv = sub.add_parser("navigate", help="one closed-loop object-goal mission, scored against ground truth")
    nv.add_argument(
        "--scene-seed",
        type=at_least(0),
        help="a generated scene (1 + seed %% 4 rooms) (default: none; give this or --preset)",
    )
    nv.add_argument(
        "--preset", help="a scene preset, e.g. lab, with --seed (default: none; give this or --scene-seed)"
    )
    nv.add_argument("--seed", type=at_least(0), default=0, help="scene seed for --preset")
    add_style(nv)
    nv.add_argument("--targets", default="chair,sofa,table,door", help="comma-separated classes")
    nv.add_argument(
        "--perception",
        default="ours",
        help="ours (the paper's pipeline), a 2D baseline, or oracle (privileged: ground-truth labels)",
    )
    nv.add_argument(
        "--models",
        help="the checkpoint folder model names read, with its min_confidence.json, e.g. "
        "assets/models/classic for --style classic (default: the shipped assets/models)",
    )
    nv.add_argument("--mapping", choices=MAPPINGS, help=MAPPING_HELP)
    nv.add_argument("--planner", default="rrtconnect", help="rrtconnect, rrtstar, bitstar, informedrrtstar")
    nv.add_argument(
        "--exploration",
        default="frontier",
        choices=("frontier", "survey"),
        help="frontier: from a sampled start, on the robot's own maps; survey: PRIVILEGED scripted "
        "stand points from the ground-truth rooms",
    )
    nv.add_argument(
        "--tight-margin",
        type=_or_off("metres", 0.5, " m"),
        default=0.04,
        help="past a gap the usual inflation closes: the map inflated by the base's radius plus this "
        "only (m), planned on the grid; off: never",
    )
    nv.add_argument(
        "--second-look",
        type=_or_off("a confidence", 1.0),
        default=0.5,
        help="before grounding, look again from close by at each cluster the bar would drop that is "
        "at least this confident; off: never",
    )
    nv.add_argument(
        "--no-look-back",
        dest="look_back",
        action="store_false",
        help="frontier exploration ends when no frontier is left, without going back to look at floor "
        "it has only driven through",
    )
    nv.add_argument(
        "--no-go-again",
        dest="go_again",
        action="store_false",
        help="a drive that failed far from its goal stops where it ended, without a second drive "
        "to that object after the other goals",
    )
    nv.add_argument("--depth-noise", action="store_true", help="the sensor's depth noise model on")
    nv.add_argument(
        "--no-depth-filter",
        dest="depth_filter",
        action="store_false",
        help="with --depth-noise: read the raw noisy depth, not through the driver's edge-preserving filter",
    )
    nv.add_argument(
        "--plan-seed",
        type=at_least(0),
        default=0,
        help="seeds the start, the depth noise and the planners: a run repeats",
    )
    nv.add_argument(
        "--min-confidence", type=float, help="drop less sure clusters (default: per mapping, from validation)"
    )
    nv.add_argument(
        "--out",
        help="run folder: metrics.json, semantic_map.ply, report.html, pictures (default: write nothing)",
    )
    add_backend(nv)
    nv.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    nv.set_defaults(func=cmd_navigate)
    dm = sub.add_parser("demo", help="the lab mission with the shipped perception; prints the table")
    dm.add_argument(
        "--perception",
        default="ours",
        help="ours (the paper's pipeline), a 2D baseline, or oracle (privileged: ground-truth labels)",
    )
    dm.add_argument("--out", default="out/demo", help="run folder: report.html, metrics.json, pictures")
    add_backend(dm)
    dm.add_argument("--json", action="store_true", help="print the table's metrics as JSON on stdout")
    dm.set_defaults(func=cmd_demo)


def add_bench(bench: argparse._SubParsersAction) -> None:
    """Register this area's `bench` measurements."""
    bl = bench.add_parser("planner", help="OMPL plan time and length vs the grid geodesic, generated scenes")
    bl.add_argument("--pairs", type=at_least(1), default=100, help="start/goal pairs to plan")
    bl.add_argument("--planner", default="rrtconnect", help="rrtconnect, rrtstar, bitstar, informedrrtstar")
    bl.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bl.set_defaults(func=cmd_bench_planner)
