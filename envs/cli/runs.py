"""`privnav run|choose-confidence|misses|regress` and `bench mission`: experiment sweeps and regression."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from envs.cli.common import add_backend, add_style, at_least, out_dir


def cmd_run(args: argparse.Namespace) -> dict:
    """`privnav run`: an experiment sweep of closed-loop missions (resumable)."""
    from envs.runner import load_experiment, run_experiment

    out_dir(args.out)
    load_experiment(Path(args.experiment))  # the whole file is checked before any mission

    summary = run_experiment(
        Path(args.experiment), Path(args.out), args.resume, args.workers, args.executor, args.ray_address
    )
    if summary["failed"]:
        print(
            f'privnav: {len(summary["failed"])} missions failed (summary.json\'s "failed" names '
            "them and why); the summary holds the others; --resume runs the failed ones again",
            file=sys.stderr,
        )
    return summary


def cmd_choose_confidence(args: argparse.Namespace) -> dict:
    """`privnav choose-confidence`: each mapping's min_confidence, from validation missions with no bar."""
    from envs.runner import read_results
    from envs.tuning import choose_min_confidence
    from sim.scenes.export import atomic_write_bytes

    if not Path(args.results).is_file():
        raise FileNotFoundError(f"no results file at {args.results}")
    if args.out and Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a folder; give a JSON file path")
    try:
        results = read_results(Path(args.results))
    except UnicodeDecodeError:
        raise ValueError(f"{args.results} is a binary file; expected a run's results.jsonl") from None
    need = {"per_class", "candidates", "scene", "perception", "min_confidence"}
    if not results or not all(isinstance(r, dict) and need <= set(r) for r in results):
        raise ValueError(f"{args.results} holds no mission records; expected a run's results.jsonl")
    # as the summary: the missions of the experiment the run last ran (run.json beside the
    # file; a resumed, edited run keeps older results), each once
    run = Path(args.results).with_name("run.json")
    source = f"privnav choose-confidence {args.results}"
    if run.is_file():
        try:
            recorded = json.loads(run.read_text())
            current = set(recorded["missions"])
        except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
            raise ValueError(f"{run} is not the run.json `privnav run` writes") from None
        results = [r for r in results if r.get("key") in current]
        source += f", the missions of {recorded.get('experiment')}"
    results = list({r.get("key", id(r)): r for r in results}.values())
    result = choose_min_confidence(results)
    # where each bar was chosen: a set's file may gather entries from several sweeps
    result["sources"] = {mapping: source for mapping in result["mappings"]}
    if args.out:
        atomic_write_bytes(Path(args.out), (json.dumps(result, indent=1) + "\n").encode())
    return result


def cmd_misses(args: argparse.Namespace) -> dict:
    """`privnav misses`: why a sweep's row missed each instance it missed."""
    from envs.misses import row_misses

    return row_misses(Path(args.out), args.row)


def cmd_regress(args: argparse.Namespace) -> dict:
    """`privnav regress`: exit 1 when a metric fell below the baseline beyond its tolerance."""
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
    failed = docs[1].get("failed") or []
    if failed:  # missions left out of the current table: nothing says they would have held
        failures.append(("(sweep)", "failed missions", 0.0, float(len(failed)), 0.0))
    if failures:
        print(f"{'model':<16}{'metric':<22}{'baseline':>10}{'current':>10}{'tolerance':>11}", file=sys.stderr)
        for model, metric, b, c, tol in failures:
            cur = "missing" if c is None else f"{c:.3f}"
            print(f"{model:<16}{metric:<22}{b:>10.3f}{cur:>10}{tol:>11.3f}", file=sys.stderr)
    return {"regressions": len(failures), "ok": not failures}


def cmd_bench_mission(args: argparse.Namespace) -> dict:
    """`privnav bench mission`: median seconds of fixed multi-room missions and their stages."""
    from envs.bench import bench_mission

    return bench_mission(load=args.load, backend=args.backend, models=args.models, style=args.style)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register this area's commands on the top-level subparsers."""
    rn = sub.add_parser("run", help="an experiment sweep of closed-loop missions (resumable)")
    rn.add_argument("experiment", help="EXPERIMENT.yaml")
    rn.add_argument("--out", required=True, help="run folder: results.jsonl, summary.json, report.html")
    rn.add_argument(
        "--resume",
        action="store_true",
        help="run only the missions whose key is not in results.jsonl (after an edit: the changed ones)",
    )
    rn.add_argument("--workers", type=at_least(1), default=1, help="local worker processes")
    rn.add_argument(
        "--executor",
        default="local",
        choices=("local", "ray"),
        help="where missions run: worker processes or Ray",
    )
    rn.add_argument("--ray-address", help="Ray cluster address (default: RAY_ADDRESS, else a local Ray)")
    rn.add_argument("--json", action="store_true", help="print the summary JSON on stdout")
    rn.set_defaults(func=cmd_run)
    cc = sub.add_parser(
        "choose-confidence",
        help="choose each mapping's min_confidence on validation missions run with no bar",
    )
    cc.add_argument("results", help="results.jsonl of `run assets/experiments/validation.yaml`")
    cc.add_argument("--out", help="also write the choice to this JSON file (default: write nothing)")
    cc.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    cc.set_defaults(func=cmd_choose_confidence)
    ms = sub.add_parser(
        "misses",
        help="why a sweep's row missed each instance it missed (scoring only: reads the answer key)",
    )
    ms.add_argument("out", help="the folder `privnav run --out` wrote (results.jsonl, run.json)")
    ms.add_argument("--row", required=True, help='a table row, e.g. "ours" or "ours + depth noise"')
    ms.add_argument("--json", action="store_true", help="print the result JSON on stdout")
    ms.set_defaults(func=cmd_misses)
    rg = sub.add_parser("regress", help="exit 1 when a metric fell below the baseline beyond its tolerance")
    rg.add_argument(
        "--baseline", required=True, help="the reference summary.json, e.g. assets/baselines/small.json"
    )
    rg.add_argument("--current", required=True, help="the summary.json of the run to check")
    rg.add_argument(
        "--tolerance",
        action="append",
        help="METRIC=VALUE (absolute; defaults: precision, recall 0.05, success 0.2, spl 0.15)",
    )
    rg.add_argument("--json", action="store_true", help="print the verdict JSON on stdout")
    rg.set_defaults(func=cmd_regress)


def add_bench(bench: argparse._SubParsersAction) -> None:
    """Register this area's `bench` measurements."""
    bm = bench.add_parser(
        "mission", help="median seconds of fixed multi-room missions (scenes 1-3, ours) and their stages"
    )
    bm.add_argument(
        "--load", type=at_least(0), default=0, help="also run them beside N busy-looping processes"
    )
    add_backend(bm)
    bm.add_argument(
        "--models",
        help="the checkpoint folder of the model set to time, with its min_confidence.json "
        "(default: the shipped assets/models)",
    )
    add_style(bm, "the missions' scene appearance, the model set's training dress")
    bm.add_argument("--json", action="store_true", help="print the JSON result (always printed)")
    bm.set_defaults(func=cmd_bench_mission)
