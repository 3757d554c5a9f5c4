"""Experiments (``privnav run``) and regression checks (``privnav regress``).

An experiment YAML sweeps scenes x perception models x planners; each combination is one
closed-loop mission (``envs.mission``) over the experiment's target classes:

    name: small
    scenes: {seeds: [2000, 2001], presets: [lab]}
    targets: [chair, sofa, table, door]
    perception: [oracle, ours]
    planners: [rrtconnect]
    exploration: frontier    # the default (the robot's own maps); survey is PRIVILEGED
    depth_noise: [false, true]  # optional: a row per model with the sensor's depth noise on
    depth_filter: false      # optional: read noisy depth raw, not through the driver's filter
    plan_seed: 0
    min_confidence: 0.5      # optional: every mapping's cluster bar (default: the set's own, confidence_bars)
    backend: onnx            # the default, or torch: the 2D models' inference (perception.models.backend)
    style: classic           # optional: the scenes' appearance (default home; sim.scenes.styles)
    models: assets/models/classic  # optional: the checkpoint folder model names read, and its bars
    tight_margin: null       # optional: the thin-margin fallback past narrow gaps (default 0.04 m; null: off)
    second_look: null        # optional: the second look's floor (default 0.5; null: off)
    look_back: false         # optional: look at floor only driven through (default true)
    go_again: false          # optional: drive again to goals whose drive failed (default true)

Each finished mission is appended to ``results.jsonl`` at once (one line, flushed and
fsynced), so a run that is killed loses nothing finished and ``--resume`` runs only the
missions missing from it. A mission's key holds every parameter of the experiment that
changes its result, and ``run.json`` records the experiment's sha256: ``--resume`` on an
edited experiment runs exactly the missions whose key changed and summarises only the
experiment's current missions and classes. At the end ``summary.json`` (per perception model and class:
counts; precision, stop precision, chance, recall, success, SPL), ``summary.md`` (the table
as markdown) and ``report.html``.
Missions run in this process, in ``--workers N`` local processes (spawned: each has its
own GL context), or as Ray tasks (``--executor ray``, ``--ray-address``).
"""

from __future__ import annotations

import hashlib
import html
import itertools
import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from sim.scenes.config import DEFAULT_STYLE, UNNAMED_STYLE
from sim.scenes.export import atomic_write_bytes
from sim.scenes.generate import LAYOUT_VERSION

METRICS = ("grounding_precision", "grounding_recall", "success", "spl")
#: the columns of every navigation table: identity-checked precision, the paper's stop rule,
#: what a random stop scores by it, recall, Habitat's success and SPL
TABLE_COLUMNS = (
    "grounding_precision",
    "stop_precision",
    "chance_stop_precision",
    "grounding_recall",
    "success",
    "spl",
)


def _bars_digest(models: str | None, perception: str) -> str:
    """8 hex digits of the confidence bar that the model set ``models`` holds for ``perception``
    (``bar_for``: its own, else its mapping's; "none" where the set has none: such a mission
    fails when it runs, naming the missing file)."""
    from envs.mission import bar_for, confidence_bars
    from perception.evaluate3d import default_mapping

    try:
        bar = bar_for(confidence_bars(models), default_mapping(perception), perception)
    except ValueError:
        return "none"
    except KeyError:
        bar = None
    text = json.dumps(None if bar is None else bar.as_json(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def checkpoint_digests(missions) -> dict[str, str]:
    """For each (model set, perception) of ``missions``, 12 hex digits of the sha256 of the
    checkpoint files it reads ("missing" for a file not there: such a mission fails when it
    runs, naming it). ``run.json`` records them, so that ``--resume`` never mixes missions run
    on a retrained checkpoint with missions run on the one before (the mission key names
    the model, not its weights)."""
    from envs.mission import checkpoint_files

    out = {}
    for models, perception in sorted({(m.models, m.perception) for m in missions}, key=str):
        h = hashlib.sha256()
        for f, _ in checkpoint_files(perception, models):
            h.update(f.name.encode())
            h.update(f.read_bytes() if f.is_file() else b"missing")
        out[f"{models or 'shipped'}|{perception}"] = h.hexdigest()[:12]
    return out


def _check_checkpoints(before: dict | None, now: dict[str, str], missions, done: set, out: Path) -> None:
    """``ValueError`` when a checkpoint that finished missions of this run read has changed
    since (a run from before ``run.json`` recorded them is not checked)."""
    was = (before or {}).get("checkpoints")
    if not isinstance(was, dict):
        return
    ran = {f"{m.models or 'shipped'}|{m.perception}" for m in missions if m.key in done}
    changed = sorted(k for k in ran if k in was and was[k] != now[k])
    if changed:
        models, perception = changed[0].split("|", 1)
        raise ValueError(
            f"{out}: the checkpoints of {perception} ({models}) changed since its missions ran "
            f"({len(changed)} model(s) in all): give a new --out, or remove their results"
        )


@dataclass(frozen=True)
class Mission:
    """One cell of the sweep; ``key`` names it in results.jsonl."""

    scene: str  # "seed:2000" or "preset:lab"
    perception: str
    planner: str
    targets: tuple[str, ...]
    exploration: str
    plan_seed: int
    min_confidence: float | None = None
    backend: str = "onnx"  # MissionConfig's
    depth_noise: bool = False
    depth_filter: bool = True  # MissionConfig's: noisy depth through the driver's filter
    style: str = DEFAULT_STYLE  # of the scenes (sim.scenes.styles)
    models: str | None = None  # MissionConfig's: the checkpoint folder (None: shipped)
    tight_margin: float | None = 0.04  # MissionConfig's: the thin-margin fallback (None: off)
    second_look: float | None = 0.5  # MissionConfig's: the floor of the second look (None: off)
    look_back: bool = True  # MissionConfig's: look at floor only driven through
    go_again: bool = True  # MissionConfig's: drive again to goals whose drive failed

    @property
    def key(self) -> str:
        """Every parameter that changes the mission's result, so a resumed run never keeps a
        result of another mission."""
        conf = "default" if self.min_confidence is None else f"{self.min_confidence:g}"
        parts = [
            self.scene,
            self.perception,
            self.planner,
            ",".join(self.targets),
            self.exploration,
            f"seed={self.plan_seed}",
            f"min_confidence={conf}",
        ]
        # keys stay those of results written before backends and noise rows existed
        if self.backend != "torch":
            parts.append(f"backend={self.backend}")
        if self.depth_noise:  # "depth_noise" alone: raw noisy depth, as before the filter
            parts.append("depth_noise|depth_filter" if self.depth_filter else "depth_noise")
        if self.style != UNNAMED_STYLE:  # keys from before styles existed name none
            parts.append(f"style={self.style}")
        if self.models is not None:
            parts.append(f"models={self.models}")
        # always named when on: results from before it was the default never match
        if self.tight_margin is not None:
            parts.append(f"tight_margin={self.tight_margin:g}")
        if self.second_look is not None:
            parts.append(f"second_look={self.second_look:g}")
        if self.look_back:
            parts.append("look_back")
        if self.go_again:
            parts.append("go_again")
        # the model set's bar for the mission's mapping, where grounding or the second look
        # reads it: a re-chosen bar changes the result, so a resumed run must not keep one
        # made under another bar
        if self.min_confidence is None or self.second_look is not None:
            parts.append(f"bars={_bars_digest(self.models, self.perception)}")
        if self.scene.startswith("seed:"):
            parts.append(f"layout={LAYOUT_VERSION}")
        return "|".join(parts)

    @property
    def row(self) -> str:
        """The table row the mission counts in: its model, and whether depth noise was on."""
        if not self.depth_noise:
            return self.perception
        return f"{self.perception} + depth noise" + ("" if self.depth_filter else ", unfiltered")


def load_experiment(path: Path) -> tuple[str, list[Mission]]:
    """(name, missions) of an experiment file; ValueError naming what is wrong."""
    from sim.config import load_yaml_mapping

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no experiment file at {path}")
    spec = load_yaml_mapping(path, "experiment")
    known = {
        "name",
        "scenes",
        "targets",
        "perception",
        "planners",
        "exploration",
        "plan_seed",
        "min_confidence",
        "backend",
        "depth_noise",
        "depth_filter",
        "style",
        "models",
        "tight_margin",
        "second_look",
        "look_back",
        "go_again",
    }
    extra = sorted(set(spec) - known)
    if extra:
        raise ValueError(f"{path}: unknown keys {extra}; known: {sorted(known)}")
    scenes_spec = spec.get("scenes") or {}
    if not isinstance(scenes_spec, dict) or set(scenes_spec) - {"seeds", "presets"}:
        raise ValueError(f"{path}: scenes must be a mapping of seeds and/or presets, got {scenes_spec!r}")
    seeds = _names(path, scenes_spec, "seeds", [], kind=int)
    if any(isinstance(s, bool) or s < 0 for s in seeds):
        raise ValueError(f"{path}: scenes: seeds must be non-negative integers, got {seeds}")
    presets = _names(path, scenes_spec, "presets", [])  # checked with the style, below
    scenes = [f"seed:{s}" for s in seeds] + [f"preset:{p}" for p in presets]
    if not scenes:
        raise ValueError(f"{path}: scenes: give seeds and/or presets")
    from nav.goals import class_id
    from nav.planner import PLANNERS

    targets = tuple(_names(path, spec, "targets", ["chair", "sofa", "table", "door"]))
    for t in targets:
        try:
            class_id(t)
        except ValueError as e:
            raise ValueError(f"{path}: targets: {e}") from None
    planners = _names(path, spec, "planners", ["rrtconnect"])
    for p in planners:
        if p not in PLANNERS:
            raise ValueError(f"{path}: planner {p!r} is not one of {PLANNERS}")
    from sim.scenes.config import STYLES

    style = spec.get("style", Mission.style)
    if style not in STYLES:
        raise ValueError(f"{path}: style must be one of {', '.join(STYLES)}, got {style!r}")
    from sim.scenes import dressed_preset

    for name in presets:  # a known name, and a dress the preset allows
        try:
            dressed_preset(name, style)
        except ValueError as e:
            raise ValueError(f"{path}: scenes: {e}") from None
    models = spec.get("models")
    if models is not None and not (isinstance(models, str) and Path(models).is_dir()):
        raise ValueError(f"{path}: models must be a checkpoint folder, got {models!r}")
    from perception.models import ASSET_DIR

    if models is not None and Path(models).resolve() == ASSET_DIR.resolve():
        models = None  # the shipped set, named: the same missions, so the same keys, as by default
    tight = spec.get("tight_margin", Mission.tight_margin)  # null: off
    if tight is not None and not (
        isinstance(tight, int | float) and not isinstance(tight, bool) and 0.0 <= tight <= 0.5
    ):
        raise ValueError(f"{path}: tight_margin must be a number in [0, 0.5] m, got {tight!r}")
    second_look = spec.get("second_look", Mission.second_look)  # null: off
    if second_look is not None and not (
        isinstance(second_look, int | float)
        and not isinstance(second_look, bool)
        and 0.0 <= second_look <= 1.0
    ):
        raise ValueError(f"{path}: second_look must be a number in [0, 1] or null, got {second_look!r}")
    look_back = spec.get("look_back", Mission.look_back)
    if not isinstance(look_back, bool):
        raise ValueError(f"{path}: look_back must be true or false, got {look_back!r}")
    go_again = spec.get("go_again", Mission.go_again)
    if not isinstance(go_again, bool):
        raise ValueError(f"{path}: go_again must be true or false, got {go_again!r}")
    perception = _names(path, spec, "perception", ["ours"])
    from envs.mission import check_perception

    for name in perception:
        try:
            check_perception(name, models)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None
    from envs.mission import EXPLORATIONS

    exploration = spec.get("exploration", "frontier")
    if exploration not in EXPLORATIONS:
        raise ValueError(f"{path}: exploration must be one of {', '.join(EXPLORATIONS)}, got {exploration!r}")
    noise = spec.get("depth_noise", False)
    noise = noise if isinstance(noise, list) else [noise]
    if not noise or not all(isinstance(n, bool) for n in noise) or len(set(noise)) < len(noise):
        raise ValueError(
            f"{path}: depth_noise must be true, false or a list of both, got {spec['depth_noise']!r}"
        )
    plan_seed = spec.get("plan_seed", 0)
    if isinstance(plan_seed, bool) or not isinstance(plan_seed, int) or plan_seed < 0:
        raise ValueError(f"{path}: plan_seed must be a non-negative integer, got {plan_seed!r}")
    min_confidence = spec.get("min_confidence")
    if min_confidence is not None and not (
        isinstance(min_confidence, int | float)
        and not isinstance(min_confidence, bool)
        and 0.0 <= min_confidence <= 1.0
    ):
        raise ValueError(f"{path}: min_confidence must be a number in [0, 1], got {min_confidence!r}")
    from perception.models.backend import BACKENDS

    backend = spec.get("backend", Mission.backend)
    if backend not in BACKENDS:
        raise ValueError(f"{path}: backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    depth_filter = spec.get("depth_filter", Mission.depth_filter)
    if not isinstance(depth_filter, bool):
        raise ValueError(f"{path}: depth_filter must be true or false, got {depth_filter!r}")
    if models is not None and (min_confidence is None or second_look is not None):
        from envs.mission import confidence_bars

        try:  # the set's bars, read by grounding (no min_confidence) and by the second look
            confidence_bars(models)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None
    missions = [
        Mission(
            s,
            m,
            p,
            targets,
            exploration,
            plan_seed,
            min_confidence,
            backend,
            depth_noise=n,
            depth_filter=depth_filter,
            style=style,
            models=models,
            tight_margin=tight,
            second_look=second_look,
            look_back=look_back,
            go_again=go_again,
        )
        for s, m, p, n in itertools.product(scenes, perception, planners, noise)
    ]
    return str(spec.get("name", path.stem)), missions


def _names(path: Path, spec: dict, key: str, default: list, kind: type = str) -> list:
    """The list under ``key`` (``default`` when absent or empty); a bare value or an item of
    another type is an error naming the key (a bare ``targets: chair`` would otherwise be
    read letter by letter)."""
    value = spec.get(key) or default
    if not isinstance(value, list) or not all(isinstance(v, kind) for v in value):
        raise ValueError(f"{path}: {key} must be a list of {kind.__name__} values, got {value!r}")
    twice = sorted({v for v in value if value.count(v) > 1}, key=str)
    if twice:  # the same mission twice: one key, counted twice in the summary
        raise ValueError(f"{path}: {key} lists {', '.join(map(str, twice))} more than once")
    return value


class MissionFailed(RuntimeError):
    """A fault inside one mission (not bad input): its key and the cause."""

    def __init__(self, key: str, cause: str):
        super().__init__(f"mission {key} failed: {cause}")
        self.key, self.cause = key, cause

    def __reduce__(self):  # raised in a worker process, re-raised in the parent
        return MissionFailed, (self.key, self.cause)


def mission_scene(scene: str, style: str = DEFAULT_STYLE):
    """The scene a mission's ``scene`` names (``seed:N`` or ``preset:NAME``), in ``style``."""
    from sim.scenes import dressed_preset, generate_from_seed, scene_for_seed

    kind, value = scene.split(":", 1)
    if kind == "preset":
        return generate_from_seed(dressed_preset(value, style), 0)
    return scene_for_seed(int(value), style)


def run_one(mission: Mission) -> dict:
    """Run one mission and return its results line (metrics without bulky fields)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    from perception.threads import configure_threads

    configure_threads()  # a worker process: one torch thread (perception.threads)
    from envs.mission import MissionConfig, run_mission
    from nav.planner import PlannerConfig

    try:
        scene = mission_scene(mission.scene, mission.style)
        config = MissionConfig(
            perception=mission.perception,
            targets=mission.targets,
            exploration=mission.exploration,
            seed=mission.plan_seed,
            min_confidence=mission.min_confidence,
            backend=mission.backend,
            depth_noise=mission.depth_noise,
            depth_filter=mission.depth_filter,
            models=mission.models,
            tight_margin=mission.tight_margin,
            second_look=mission.second_look,
            look_back=mission.look_back,
            go_again=mission.go_again,
            planner=PlannerConfig(planner=mission.planner),
        )
        m = run_mission(scene, config, progress=False).metrics
    except Exception as e:
        # a fault inside a mission is not bad input: say which mission, so that it can be
        # run alone (``privnav navigate``); the sweep records it and goes on (``MissionFailed``)
        raise MissionFailed(mission.key, f"{type(e).__name__}: {e}") from e
    return {
        "key": mission.key,
        "row": mission.row,
        "scene": mission.scene,
        "perception": mission.perception,
        "planner": mission.planner,
    } | {
        k: m[k]
        for k in (
            *METRICS,
            "stop_precision",
            "stop_recall",
            "chance_stop_precision",
            "per_class",
            "per_query",
            "absent_classes",
            "exploration",
            "depth_noise",
            "depth_filter",
            "coverage",
            "semantic_coverage",
            "explore_path_m",
            "second_looks",
            "went_again",
            "retraces",
            "gap_crossings",
            "look_backs",
            "dropped",
            "min_confidence",
            "collisions",
            "plan_ms_median",
            "path_length",
            "seconds",
            "voxel_size",
            "candidates",
        )
    }


def read_results(path: Path) -> list[dict]:
    """The finished missions of a results.jsonl (a torn last line, from a kill, is dropped),
    with SPL as ``envs.scoring.spl`` defines it now (``rescored_spl``)."""
    out = []
    if Path(path).exists():
        for line in Path(path).read_text().splitlines():
            try:
                out.append(rescored_spl(json.loads(line)))
            except json.JSONDecodeError:
                continue
    return out


def rescored_spl(record):
    """A mission record with each query's SPL recomputed from its recorded success, shortest
    path and drive, and the mission's as their mean: a record written before round 23's
    correction of SPL (a query that began in a goal region scored 1 whatever it drove) reads
    as a new one does, so ``--resume`` re-summarises a finished run without running it."""
    from envs.scoring import spl

    queries = record.get("per_query") if isinstance(record, dict) else None
    if not isinstance(queries, list) or not all(
        isinstance(q, dict) and {"success", "shortest", "driven"} <= set(q) for q in queries
    ):
        return record  # not a mission record: the callers say so
    for q in queries:
        q["spl"] = spl(bool(q["success"]), q["shortest"], q["driven"])
    if queries:
        record["spl"] = sum(q["spl"] for q in queries) / len(queries)
    return record


def _append(path: Path, record: dict) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(record) + "\n")
        f.flush()
        os.fsync(f.fileno())


def run_experiment(
    experiment: Path,
    out: Path,
    resume: bool = False,
    workers: int = 1,
    executor: str = "local",
    ray_address: str | None = None,
    progress: bool = True,
) -> dict:
    """Run (or resume) an experiment; returns its summary.

    The run folder's ``run.json`` records the experiment's content hash (sha256 of the file)
    and its mission keys. ``resume`` runs exactly the missions whose key is not in
    results.jsonl: after a change to the experiment, those whose parameters changed (a key
    holds every one); results of missions no longer in the experiment stay in results.jsonl
    but out of the summary, and one stderr line says so."""
    from tqdm import tqdm

    name, missions = load_experiment(experiment)
    digest = hashlib.sha256(Path(experiment).read_bytes()).hexdigest()
    out = Path(out)
    results_path = out / "results.jsonl"
    _check_results_file(results_path)
    finished = read_results(results_path)
    done = {r["key"] for r in finished}
    if done and not resume:
        raise ValueError(f"{results_path} already holds {len(done)} missions: pass --resume, or a new --out")
    todo = [m for m in missions if m.key not in done]
    before = _read_run_record(out / "run.json")
    if resume and before is not None and before.get("experiment_sha256") != digest:
        left_out = done - {m.key for m in missions}
        was = str(before.get("experiment_sha256"))[:12]
        print(
            f"privnav: {experiment} changed since this run began (sha256 {was} -> {digest[:12]}): "
            f"{len(todo)} missions to run, {len(missions) - len(todo)} kept, "
            f"{len(left_out)} earlier results left out of the summary",
            file=sys.stderr,
        )
    checkpoints = checkpoint_digests(missions)
    _check_checkpoints(before, checkpoints, missions, done, out)
    out.mkdir(parents=True, exist_ok=True)
    if results_path.exists():  # drop a line torn by a kill before appending after it
        atomic_write_bytes(results_path, "".join(json.dumps(r) + "\n" for r in finished).encode())
    record = {
        "experiment": str(experiment),
        "experiment_sha256": digest,
        "checkpoints": checkpoints,
        "missions": [m.key for m in missions],
    }
    atomic_write_bytes(out / "run.json", (json.dumps(record, indent=1) + "\n").encode())
    bar = tqdm(
        total=len(missions),
        initial=len(missions) - len(todo),
        desc=name,
        unit="mission",
        disable=not progress,
    )
    failed: list[dict] = []  # one fault does not stop the sweep: recorded, and run again on --resume

    def finish(get, key: str | None = None) -> None:
        try:
            _append(results_path, get())
        except MissionFailed as e:
            failed.append({"key": e.key, "error": e.cause})
            bar.write(f"privnav: {e}")
        except Exception as e:  # noqa: BLE001 (a worker that died: its pool answers every task so)
            if key is None:
                raise
            failed.append({"key": key, "error": f"{type(e).__name__}: {e}"})
            bar.write(f"privnav: mission {key} failed: {type(e).__name__}: {e}")
        bar.update()

    try:
        if executor == "ray":
            _run_ray(todo, finish, ray_address)
        elif executor != "local":
            raise ValueError(f"--executor must be local or ray, got {executor!r}")
        elif workers <= 1:
            for m in todo:
                finish(lambda m=m: run_one(m))
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
                futures = {pool.submit(run_one, m): m.key for m in todo}
                for f in as_completed(futures):
                    finish(f.result, futures[f])
    finally:  # also on Ctrl-C: the bar ends its line, so the message after it has its own
        bar.close()
    keys = {m.key for m in missions}
    results = [r for r in read_results(results_path) if r["key"] in keys]
    summary = summarize(name, results, missions[0].targets) | {"experiment_sha256": digest, "failed": failed}
    for scene, classes in summary["absent_classes"].items():
        print(
            f"privnav: {scene} has no {', '.join(classes)}: reported as absent, not scored", file=sys.stderr
        )
    atomic_write_bytes(out / "summary.json", json.dumps(summary, indent=1).encode())
    atomic_write_bytes(out / "report.html", experiment_html(summary).encode())
    atomic_write_bytes(out / "summary.md", summary_markdown(summary).encode())
    return summary


def _check_results_file(path: Path) -> None:
    """Refuse a results.jsonl that resuming would damage: only its last line may be torn (a
    kill mid-write, dropped on resume); any other line that is not a mission result is."""
    if not path.is_file():
        return
    try:
        lines = path.read_text().splitlines()
    except UnicodeDecodeError:
        raise ValueError(f"{path} is a binary file, not a run's results; give a new --out") from None
    for n, line in enumerate(lines, 1):
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines):
                continue
            record = None
        if not isinstance(record, dict) or not isinstance(record.get("key"), str):
            raise ValueError(f"{path}: line {n} is not a mission result; give a new --out")


def _read_run_record(path: Path) -> dict | None:
    """A run folder's ``run.json``, or None for a new folder (or one made before it existed)."""
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ValueError(f"{path} is not a run record (JSON); give a new --out") from None
    if not isinstance(record, dict):
        raise ValueError(f"{path} is not a run record (a JSON mapping); give a new --out")
    return record


def _run_ray(todo: list[Mission], finish, address: str | None) -> None:
    try:
        import ray
    except ImportError:
        raise ValueError("--executor ray needs the ray package (pip install 'ray[default]')") from None
    address = address or os.environ.get("RAY_ADDRESS")
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(run_one)
    pending = [remote.remote(m) for m in todo]
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        finish(lambda ref=ready[0]: _ray_result(ray, ref))


def _ray_result(ray, ref) -> dict:
    """A finished task's result; its ``MissionFailed`` as itself (ray wraps a task's error)."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as e:
        if isinstance(e.cause, MissionFailed):
            raise e.cause from None
        raise


COUNTS = ("gt", "generated", "valid", "covered", "duplicates", "wrong_object", "stop_valid", "stop_covered")


def summarize(name: str, results: list[dict], targets: tuple[str, ...] | None = None) -> dict:
    """Per row (perception model, with depth noise or not), pooled over its missions: per
    class and total counts, precision (identity-checked and stop rule), recall, the chance
    reference (a random stop's stop precision, weighted as the candidates are), success and
    SPL over every query (and over the queries begun outside a goal region), mean exploration
    coverage and path, and the dropped clusters' reasons.

    ``targets``: the experiment's queried classes; a class outside them is counted nowhere,
    so a summary never reports a class its experiment did not query."""
    queried = (lambda cls: True) if targets is None else (lambda cls: cls in targets)
    by_model: dict[str, dict] = {}
    for r in sorted(results, key=lambda r: r["key"]):
        s = by_model.setdefault(
            r.get("row", r["perception"]),
            {
                "missions": 0,
                "per_class": {},
                "queries": [],
                "chance": [],
                "coverage": [],
                "path": [],
                "dropped": {},
            },
        )
        s["missions"] += 1
        if r.get("coverage") is not None:
            s["coverage"].append(r["coverage"])
        if r.get("explore_path_m") is not None:
            s["path"].append(r["explore_path_m"])
        for d in r.get("dropped", []):
            s["dropped"][d["reason"]] = s["dropped"].get(d["reason"], 0) + 1
        for cls, c in r["per_class"].items():
            if not queried(cls):
                continue
            t = s["per_class"].setdefault(cls, dict.fromkeys(COUNTS, 0))
            for k in COUNTS:
                t[k] += c[k]
            if c["generated"] and c.get("chance_stop_precision") is not None:
                s["chance"].append((c["generated"], c["chance_stop_precision"]))
        s["queries"] += [q for q in r["per_query"] if queried(q["class"])]
    models = {}
    for model, s in by_model.items():
        tot = {k: sum(c[k] for c in s["per_class"].values()) for k in COUNTS}
        weight = sum(g for g, _ in s["chance"])

        def ratio(key: str, total: int, tot=tot) -> float | None:
            return tot[key] / total if total else None

        def mean(key: str, queries=s["queries"]) -> float | None:
            return sum(q[key] for q in queries) / len(queries) if queries else None

        models[model] = {
            "missions": s["missions"],
            "queries": len(s["queries"]),
            "per_class": s["per_class"],
            "grounding_precision": ratio("valid", tot["generated"]),
            "stop_precision": ratio("stop_valid", tot["generated"]),
            "chance_stop_precision": sum(g * c for g, c in s["chance"]) / weight if weight else None,
            "grounding_recall": ratio("covered", tot["gt"]),
            "stop_recall": ratio("stop_covered", tot["gt"]),
            "success": mean("success"),
            "spl": mean("spl"),
            # the queries that began in a goal region of their class (shortest path 0: any
            # drive scores SPL 0), and SPL over the others, the episodes Habitat's own
            # datasets hold (its starts lie at least 1 m from the goals)
            "queries_started_in_goal": sum(q.get("shortest", 1.0) <= 0 for q in s["queries"]),
            "spl_started_outside": mean("spl", [q for q in s["queries"] if q.get("shortest", 0.0) > 0]),
            "coverage": sum(s["coverage"]) / len(s["coverage"]) if s["coverage"] else None,
            "explore_path_m": sum(s["path"]) / len(s["path"]) if s["path"] else None,
            "dropped": dict(sorted(s["dropped"].items())),
        }
    absent = {
        r["scene"]: [c for c in r.get("absent_classes", []) if queried(c)]
        for r in sorted(results, key=lambda r: r["key"])
    }
    return {
        "name": name,
        "targets": None if targets is None else list(targets),
        "missions": len(results),
        "models": models,
        # per scene, the queried classes it does not hold (counted nowhere above)
        "absent_classes": {k: v for k, v in absent.items() if v},
    }


def summary_markdown(summary: dict) -> str:
    """The navigation table of a summary as markdown: per model, valid / generated, the stop
    rule, chance, claimed / instances, success and SPL over every query, SPL over those begun
    outside a goal region (their count), and the classes."""
    head = (
        "| perception | missions | precision (valid / generated) | stop precision | chance "
        "| recall (claimed / instances) | success | SPL | SPL, queries begun outside a goal region "
        "| duplicates | wrong object | coverage |"
    )
    lines = [head, "| --- | ---: | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for model, s in summary["models"].items():
        tot = {k: sum(c[k] for c in s["per_class"].values()) for k in COUNTS}
        spl = "-" if s["spl"] is None else f"{s['spl']:.3f}"
        cells = [
            model,
            str(s["missions"]),
            f"{tot['valid']}/{tot['generated']} = {_pct(s['grounding_precision'])}%",
            f"{_pct(s['stop_precision'])}%",
            f"{_pct(s['chance_stop_precision'])}%",
            f"{tot['covered']}/{tot['gt']} = {_pct(s['grounding_recall'])}%",
            f"{_pct(s['success'])}%",
            spl,
            "-"
            if s.get("spl_started_outside") is None
            else f"{s['spl_started_outside']:.3f} ({s['queries'] - s['queries_started_in_goal']})",
            str(tot["duplicates"]),
            str(tot["wrong_object"]),
            f"{_pct(s.get('coverage'))}%",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    failed = summary.get("failed") or []
    if failed:  # never a table that silently leaves missions out
        lines += ["", f"**{len(failed)} missions failed** and are not in the table (`--resume` runs them):"]
        lines += [f"- `{f['key']}`: {f['error']}" for f in failed]
    return "\n".join(lines) + "\n"


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f}"


#: one colour (Tableau 10) and one marker per model, in the summary's order
PLOT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
PLOT_MARKERS = ("circle", "square", "triangle", "diamond", "down", "cross", "plus", "star")


def _marker_svg(kind: str, x: float, y: float, colour: str, r: float = 6.0) -> str:
    """One marker of ``PLOT_MARKERS`` centred on (x, y), white-edged so overlaps stay visible."""
    style = f'fill="{colour}" fill-opacity="0.85" stroke="#fff" stroke-width="1.2"'
    if kind == "circle":
        return f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r}" {style}/>'
    if kind == "square":
        return f'<rect x="{x - r:.1f}" y="{y - r:.1f}" width="{2 * r}" height="{2 * r}" {style}/>'
    shapes = {
        "triangle": [(0, -1.2), (1.1, 0.8), (-1.1, 0.8)],
        "down": [(0, 1.2), (1.1, -0.8), (-1.1, -0.8)],
        "diamond": [(0, -1.3), (1.1, 0), (0, 1.3), (-1.1, 0)],
        "cross": [(-1, -0.4), (-0.4, -1), (0, -0.6), (0.4, -1), (1, -0.4), (0.6, 0), (1, 0.4), (0.4, 1),
                  (0, 0.6), (-0.4, 1), (-1, 0.4), (-0.6, 0)],
        "plus": [(-0.35, -1), (0.35, -1), (0.35, -0.35), (1, -0.35), (1, 0.35), (0.35, 0.35), (0.35, 1),
                 (-0.35, 1), (-0.35, 0.35), (-1, 0.35), (-1, -0.35), (-0.35, -0.35)],
        "star": [(0.95 * math.sin(k * math.pi / 5) * (1 if k % 2 == 0 else 0.45),
                  -0.95 * math.cos(k * math.pi / 5) * (1 if k % 2 == 0 else 0.45)) for k in range(10)],
    }  # fmt: skip
    pts = " ".join(f"{x + r * dx:.1f},{y + r * dy:.1f}" for dx, dy in shapes[kind])
    return f'<polygon points="{pts}" {style}/>'


def _dodge(xy: list[tuple[float, float]], apart: float = 11.0) -> list[tuple[float, float]]:
    """Spread points that would cover each other (closer than ``apart`` px) along a short
    horizontal row around their mean, so that every marker shows; the legend keeps the values."""
    out = list(xy)
    groups: list[list[int]] = []
    for i, (x, y) in enumerate(xy):
        for g in groups:
            if any(math.dist((x, y), xy[j]) < apart for j in g):
                g.append(i)
                break
        else:
            groups.append([i])
    for g in groups:
        if len(g) > 1:
            cx = sum(xy[j][0] for j in g) / len(g)
            cy = sum(xy[j][1] for j in g) / len(g)
            for k, j in enumerate(g):
                out[j] = (cx + (k - (len(g) - 1) / 2) * apart, cy)
    return out


def precision_recall_svg(points: list[tuple[str, float, float]]) -> str:
    """Grounding precision over recall, one colour and marker per model, on axes with ticks
    every 0.1 and a grid; points that would hide each other are spread apart (the legend
    gives every model's exact values)."""
    size, left, top = 340, 52, 14  # the square plot spans top..top + inner; the axis text sits below
    inner = size - left - top

    def xy(recall: float, precision: float) -> tuple[float, float]:
        return left + recall * inner, top + (1 - precision) * inner

    parts = [f'<rect x="{left}" y="{top}" width="{inner}" height="{inner}" fill="#fff" stroke="#444"/>']
    for k in range(11):
        v = k / 10
        gx, gy = xy(v, v)
        grid = 'stroke="#ddd" stroke-width="1"' if k % 5 else 'stroke="#bbb" stroke-width="1"'
        parts.append(f'<line x1="{gx:.1f}" y1="{top}" x2="{gx:.1f}" y2="{top + inner}" {grid}/>')
        parts.append(f'<line x1="{left}" y1="{gy:.1f}" x2="{left + inner}" y2="{gy:.1f}" {grid}/>')
        parts.append(
            f'<line x1="{gx:.1f}" y1="{top + inner}" x2="{gx:.1f}" y2="{top + inner + 5}" stroke="#444"/>'
        )
        parts.append(f'<line x1="{left - 5}" y1="{gy:.1f}" x2="{left}" y2="{gy:.1f}" stroke="#444"/>')
        if k % 2 == 0:
            parts.append(
                f'<text x="{gx:.1f}" y="{top + inner + 17}" font-size="11" text-anchor="middle">'
                f"{v:.1f}</text>"
            )
            parts.append(
                f'<text x="{left - 8}" y="{gy + 4:.1f}" font-size="11" text-anchor="end">{v:.1f}</text>'
            )
    parts.append(
        f'<text x="{left + inner / 2}" y="{size - 6}" font-size="12" text-anchor="middle">'
        "grounding recall</text>"
        f'<text x="14" y="{top + inner / 2}" font-size="12" text-anchor="middle" '
        f'transform="rotate(-90 14 {top + inner / 2})">grounding precision</text>'
    )
    placed = _dodge([xy(r, p) for _, r, p in points])
    legend = []
    for k, ((model, r, p), (x, y)) in enumerate(zip(points, placed, strict=True)):
        # the marker shifts by one each time the colours wrap: distinct pairs for 64 rows
        colour = PLOT_COLOURS[k % len(PLOT_COLOURS)]
        marker = PLOT_MARKERS[(k + k // len(PLOT_COLOURS)) % len(PLOT_MARKERS)]
        parts.append(_marker_svg(marker, x, y, colour))
        ly = top + 10 + 20 * k
        legend.append(
            _marker_svg(marker, size + 16, ly, colour)
            + f'<text x="{size + 28}" y="{ly + 4}" font-size="12">{html.escape(model)}: '
            f"precision {_pct(p)}%, recall {_pct(r)}%</text>"
        )
    height = max(size, top + 20 * len(points) + 10)
    # the legend is as wide as its longest line (about 7 px a character at 12 px)
    longest = max((len(f"{m}: precision 100.0%, recall 100.0%") for m, _, _ in points), default=0)
    return (
        f'<svg width="{size + 40 + 7 * longest}" height="{height}" xmlns="http://www.w3.org/2000/svg" '
        f'font-family="sans-serif">{"".join(parts)}{"".join(legend)}</svg>'
    )


def _failed_html(summary: dict) -> str:
    """The failed missions, as ``summary_markdown`` lists them: never a report that silently
    leaves missions out."""
    failed = summary.get("failed") or []
    if not failed:
        return ""
    items = "".join(
        f"<li><code>{html.escape(f['key'])}</code>: {html.escape(f['error'])}</li>" for f in failed
    )
    return f"<h2>{len(failed)} missions failed (not in the tables; --resume runs them)</h2><ul>{items}</ul>"


def experiment_html(summary: dict) -> str:
    """Tables per model and class, and a precision / recall plot (inline SVG)."""
    rows, points = [], []
    for model, s in summary["models"].items():
        cells = [s["missions"]] + [_pct(s[k]) for k in TABLE_COLUMNS] + [_pct(s.get("spl_started_outside"))]
        rows.append(f"<tr><td>{html.escape(model)}</td>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        if s["grounding_precision"] is not None and s["grounding_recall"] is not None:
            points.append((model, s["grounding_recall"], s["grounding_precision"]))
    classes = sorted({c for s in summary["models"].values() for c in s["per_class"]})
    head = "".join(f"<th>{html.escape(c)}</th>" for c in classes)
    cls_rows = "".join(
        f"<tr><td>{html.escape(model)}</td>"
        + "".join(
            f"<td>{s['per_class'][c]['valid']}/{s['per_class'][c]['generated']} "
            f"({s['per_class'][c]['covered']}/{s['per_class'][c]['gt']})</td>"
            if c in s["per_class"]
            else "<td>-</td>"
            for c in classes
        )
        + "</tr>"
        for model, s in summary["models"].items()
    )
    svg = precision_recall_svg(points)
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>{html.escape(summary["name"])}</title>
<style>body {{ font-family: sans-serif; margin: 24px; }}
td, th {{ border: 1px solid #bbb; padding: 3px 8px; }}
table {{ border-collapse: collapse; margin-bottom: 16px; }}</style></head><body>
<h1>Experiment {html.escape(summary["name"])}: {summary["missions"]} missions</h1>
<h2>Per model (%)</h2><table><tr><th>perception</th><th>missions</th><th>precision</th>
<th>stop precision</th><th>chance</th><th>recall</th><th>success</th><th>SPL</th>
<th>SPL, queries begun outside a goal region</th></tr>{"".join(rows)}</table>
<h2>Per class: valid/generated (covered/gt)</h2><table><tr><th>perception</th>{head}</tr>{cls_rows}</table>
<h2>Grounding precision and recall</h2>{svg}{_failed_html(summary)}</body></html>
"""


#: absolute tolerances: grounding is what a regression must catch; success and SPL move with
#: the sampled paths (OMPL's sampling repeats only within the same process history)
DEFAULT_TOLERANCES = {"grounding_precision": 0.05, "grounding_recall": 0.05, "success": 0.2, "spl": 0.15}


def regress(baseline: dict, current: dict, tolerances: dict[str, float]):
    """Rows (model, metric, baseline, current, tolerance) where ``current`` fell below
    ``baseline`` by more than the metric's tolerance (absolute; ``DEFAULT_TOLERANCES`` for
    those not given), or lost a model."""
    for name, doc in (("baseline", baseline), ("current", current)):
        for model, entry in doc["models"].items():
            if not isinstance(entry, dict) or any(
                not (entry.get(m) is None or isinstance(entry[m], int | float)) for m in METRICS
            ):
                raise ValueError(f"{name}: model {model!r} is not a summary row of {', '.join(METRICS)}")
    failures = []
    for model, b in baseline["models"].items():
        c = current["models"].get(model)
        for metric in METRICS:
            tol = tolerances.get(metric, DEFAULT_TOLERANCES[metric])
            if metric not in b:
                raise ValueError(f"baseline: model {model!r} has no {metric}")
            bv = b[metric]
            cv = None if c is None else c.get(metric)
            if bv is None:  # undefined in the baseline (no query, no candidate): nothing to hold
                continue
            # a drop of exactly the tolerance passes (floating point: 0.40 - 0.35 > 0.05)
            if cv is None or bv - cv > tol + 1e-9:
                failures.append((model, metric, bv, cv, tol))
    return failures
