"""The ``privnav`` command line: every capability of the testbed, one subcommand each.

Commands that measure something take ``--json`` and print one JSON object on
stdout; progress and messages go to stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from envs.cli import agents, audit, data, mapping, navigation, perception, runs, scene
from envs.cli.common import Parser

# Top-level commands in the order `privnav --help` lists them, and the `bench`
# measurements in theirs.
_AREAS = (scene, data, perception, mapping, navigation, agents, audit, runs)
_BENCH_AREAS = (runs, scene, perception, mapping, navigation, agents)


def build_parser() -> argparse.ArgumentParser:
    """The `privnav` parser: each area module registers its commands and its `bench` measurements."""
    parser = Parser(prog="privnav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for area in _AREAS:
        area.add_commands(sub)
    bench = sub.add_parser("bench", help="performance measurements").add_subparsers(
        dest="action", required=True
    )
    for area in _BENCH_AREAS:
        area.add_bench(bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; exit 0, 1 (`regress` found a regression, or missions of a `run`
    failed), 2 (bad input) or 130 (Ctrl-C)."""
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
    if args.command == "run" and result["failed"]:
        return 1
    return 0
