"""`privnav episodes gen|eval-agent|train-agent` and `bench env`: ObjectNav episodes and agents."""

from __future__ import annotations

import argparse
from pathlib import Path

from envs.cli.common import at_least, check_model, classes
from envs.episodes import MAX_GEODESIC, MIN_GEODESIC, check_max_geodesic


def cmd_episodes_gen(args: argparse.Namespace) -> dict:
    """`privnav episodes gen`: sample episodes in Habitat's layout (json.gz)."""
    from envs.episodes import generate_episodes, write_episodes
    from perception.datasets import parse_seeds

    scene_seeds = parse_seeds(args.scene_seeds, "--scene-seeds")
    if args.rooms is not None:
        from sim.scenes import rooms_for_seed

        rooms = parse_seeds(args.rooms, "--rooms")
        scene_seeds = [s for s in scene_seeds if rooms_for_seed(s) in rooms]
        if not scene_seeds:
            raise ValueError(f"--rooms {args.rooms}: none of --scene-seeds {args.scene_seeds} has so many")
    targets = classes(args.targets)
    check_max_geodesic(args.max_geodesic)
    if Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a folder; give a FILE.json.gz path")
    data = generate_episodes(
        scene_seeds, args.per_scene, targets, seed=args.seed, max_geodesic=args.max_geodesic
    )
    write_episodes(data, Path(args.out))
    return {"episodes": len(data["episodes"]), "skipped_scenes": data["skipped_scenes"], "out": args.out}


def cmd_eval_agent(args: argparse.Namespace) -> dict:
    """`privnav eval-agent`: an agent on an episode file through ObjectNav-v0."""
    from envs.agents import evaluate_agent
    from envs.episodes import load_episodes

    load_episodes(args.episodes)  # the whole file is checked before the first episode
    if args.agent == "modular":
        check_model(args.perception, "--perception", oracle=False)
    elif args.agent.startswith("sb3:"):
        run = Path(args.agent[4:])
        if not (run / "model.zip").is_file() or not (run / "config.yaml").is_file():
            raise ValueError(f"--agent {args.agent}: no model.zip and config.yaml of `train-agent` there")
    return evaluate_agent(
        args.episodes, args.agent, args.perception, args.limit, args.max_steps, seed=args.seed
    )


def agent_name(text: str) -> str:
    """`--agent`: modular, random or sb3:DIR."""
    if text in ("modular", "random") or (text.startswith("sb3:") and len(text) > 4):
        return text
    raise argparse.ArgumentTypeError(f"expected modular, random or sb3:DIR, got {text!r}")


def cmd_train_agent(args: argparse.Namespace) -> dict:
    """`privnav train-agent`: PPO on ObjectNav-v0 with Stable-Baselines3."""
    from envs.rl import train_agent

    # train_agent checks the config and the run folder before any worker starts
    return train_agent(args.env_config, args.steps, args.out, seed=args.seed, resume=args.resume)


def cmd_bench_env(args: argparse.Namespace) -> dict:
    """`privnav bench env`: ObjectNav-v0 steps per second, one process and 2 vector workers."""
    from envs.bench import bench_env

    return bench_env(args.steps)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    ep = sub.add_parser("episodes", help="ObjectNav episode datasets").add_subparsers(
        dest="action", required=True
    )
    eg = ep.add_parser("gen", help="sample episodes in Habitat's layout (json.gz)")
    eg.add_argument("--scene-seeds", required=True, help="scene seeds, e.g. 2000-2009")
    eg.add_argument("--per-scene", type=at_least(1), default=5, help="episodes per scene")
    eg.add_argument(
        "--rooms",
        help="keep the scenes with this many rooms, e.g. 1 or 1-2 (seed S has 1 + S %% 4; default: all)",
    )
    eg.add_argument(
        "--targets",
        default="chair,sofa,table,bed,toilet,door,cabinet,bookshelf",
        help="comma-separated goal classes; a scene gets episodes for those it holds",
    )
    eg.add_argument("--seed", type=at_least(0), default=0, help="seeds the sampling of starts and goals")
    eg.add_argument(
        "--max-geodesic",
        type=float,
        default=MAX_GEODESIC,
        help=f"starts at most this far from their goal class, in ({MIN_GEODESIC}, {MAX_GEODESIC}] m",
    )
    eg.add_argument("--out", required=True, help="episode file to write, FILE.json.gz")
    eg.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    eg.set_defaults(func=cmd_episodes_gen)
    ea = sub.add_parser("eval-agent", help="an agent on an episode file through ObjectNav-v0")
    ea.add_argument("--episodes", required=True, help="episode file of `episodes gen` (json.gz)")
    ea.add_argument(
        "--agent",
        default="modular",
        type=agent_name,
        help="modular: map, ground, plan; random: the floor to beat; sb3:DIR: a train-agent run",
    )
    ea.add_argument("--seed", type=at_least(0), default=0, help="seeds the random and sb3 agents' sampling")
    ea.add_argument("--perception", default="ours", help="the modular agent's 2D model")
    ea.add_argument("--limit", type=at_least(0), default=0, help="at most this many episodes; 0: all")
    ea.add_argument("--max-steps", type=at_least(1), default=500, help="steps before an episode is truncated")
    ea.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ea.set_defaults(func=cmd_eval_agent)
    ta = sub.add_parser("train-agent", help="train PPO (Stable-Baselines3) on ObjectNav-v0 from a config")
    ta.add_argument("--algo", default="ppo", choices=("ppo",), help="the RL algorithm")
    ta.add_argument(
        "--env-config", required=True, help="agent config YAML, e.g. assets/agents/curriculum.yaml"
    )
    ta.add_argument("--steps", type=at_least(1), required=True, help="env steps in all, over every worker")
    ta.add_argument("--out", required=True, help="run folder: model.zip, checkpoints, CSV logs, curve.png")
    ta.add_argument("--seed", type=at_least(0), default=0, help="seeds the policy and the workers' episodes")
    ta.add_argument("--resume", action="store_true", help="continue from the last checkpoint in --out")
    ta.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ta.set_defaults(func=cmd_train_agent)


def add_bench(bench: argparse._SubParsersAction) -> None:
    """Register this area's `bench` measurements."""
    be = bench.add_parser("env", help="ObjectNav-v0 steps per second, one process and 2 vector workers")
    be.add_argument(
        "--steps", type=at_least(2), default=300, help="timed steps per size (after as many warm-up steps)"
    )
    be.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    be.set_defaults(func=cmd_bench_env)
