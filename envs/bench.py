"""``privnav bench env`` (ObjectNav-v0 throughput with random actions), and a background load
of busy-looping processes for measuring, and testing, behaviour on a loaded machine."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

from sim.scenes.config import DEFAULT_STYLE


def _make(depth_size: tuple[int, int] = (640, 480)):
    import envs  # noqa: F401  (registers the ids)

    return gym.make("privnav/ObjectNav-v0", scene_seed=3, depth_size=depth_size)


def _render_fps(env, frames: int) -> dict[str, float]:
    """The bare renders of the env's scene at its resolution, from its current pose."""
    from sim.bench import render_fps

    e = env.unwrapped
    return render_fps(e._world, e._camera, frames)


#: Habitat's random agent: a uniform choice of MOVE_FORWARD, TURN_LEFT and TURN_RIGHT (it stops
#: only at the goal, which a benchmark never checks), so episodes run to ``max_steps``
MOVE_ACTIONS = (1, 2, 3)


def _steps_per_s(env, steps: int, actions) -> float:
    rng = np.random.default_rng(0)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(int(rng.choice(actions)))
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t)


def _reset_ms(env, resets: int) -> float:
    """A reset in the loaded scene: an episode drawn, the base placed, the first observation."""
    t = time.perf_counter()
    for _ in range(resets):
        env.reset()
    return 1000 * (time.perf_counter() - t) / resets


def bench_env(steps: int = 300, sizes=((640, 480), (160, 120))) -> dict:
    """Per depth size, in steady state (after as many untimed warm-up steps: the first episodes
    of each class compute its goal regions, once per scene):

    - ``steps_per_s``: ObjectNav-v0 driven as Habitat's random agent (``MOVE_ACTIONS``), the
      episode's own steps;
    - ``steps_per_s_with_stop``: uniform over all four actions, STOP included, so that an
      episode ends, and the env resets, every fourth step or so;
    - ``reset_ms``: one reset in the loaded scene;
    - in the same run at the same size, ``render_fps``, the bare shaded render pass that gives
      an observation's depth and colour (the ceiling: every step and every reset needs one),
      with ``ratio`` = steps_per_s / render_fps, and ``depth_render_fps``, depth alone (the
      flat pass missions use while driving);

    then an AsyncVectorEnv with 2 (spawned) workers at the first size, all four actions."""
    if steps < 2:
        raise ValueError(f"--steps must be >= 2, got {steps}")
    out = {
        "benchmark": "env",
        "env": "privnav/ObjectNav-v0",
        "scene_seed": 3,
        "steps": steps,
        "actions": "MOVE_FORWARD, TURN_LEFT, TURN_RIGHT uniformly (Habitat's random agent)",
        "sizes": {},
    }
    for size in sizes:
        env = _make(tuple(size))
        env.reset(seed=0)
        _steps_per_s(env, steps, (0, 1, 2, 3))  # warm-up, resets included
        render = _render_fps(env, steps)
        rate = _steps_per_s(env, steps, MOVE_ACTIONS)
        with_stop = _steps_per_s(env, steps, (0, 1, 2, 3))
        reset_ms = _reset_ms(env, max(1, steps // 10))
        env.close()
        out["sizes"][f"{size[0]}x{size[1]}"] = {
            "steps_per_s": round(rate, 2),
            "steps_per_s_with_stop": round(with_stop, 2),
            "reset_ms": round(reset_ms, 2),
            "render_fps": round(render["render_fps"], 2),
            "depth_render_fps": round(render["depth_render_fps"], 2),
            "ratio": round(rate / render["render_fps"], 3),
        }
    import envs

    vec = envs.make_vec(2, scene_seed=3, depth_size=tuple(sizes[0]))
    vec.reset(seed=[0, 1])
    rng = np.random.default_rng(0)
    t = time.perf_counter()
    for _ in range(steps // 2):
        vec.step(rng.integers(0, 4, size=2))  # autoreset keeps both running
    out["vector_workers"] = 2
    out["vector_steps_per_s"] = round(2 * (steps // 2) / (time.perf_counter() - t), 2)
    first = out["sizes"][f"{sizes[0][0]}x{sizes[0][1]}"]
    out["vector_speedup"] = round(out["vector_steps_per_s"] / first["steps_per_s_with_stop"], 3)
    vec.close()
    out["steps_per_s"], out["render_fps"] = first["steps_per_s"], first["render_fps"]
    out["targets"] = {"ratio_640x480": 0.75, "steps_per_s_160x120": 300}
    return out


@contextlib.contextmanager
def busy_load(processes: int):
    """Run ``processes`` busy-looping Python processes for the duration of the block: the
    load of other users' jobs on a shared machine."""
    if processes < 0:
        raise ValueError(f"load must be >= 0 processes, got {processes}")
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(processes)]
    try:
        yield procs
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


#: the fixed set of ``bench mission``: 2-, 3- and 4-room apartments (scene seeds 1, 2, 3) with
#: the paper's pipeline and the default targets
MISSION_SEEDS = (1, 2, 3)


def _mission_run(seed: int, config, style: str) -> dict:
    from envs.mission import run_mission
    from sim.scenes import scene_for_seed

    return run_mission(scene_for_seed(seed, style), config, progress=False).metrics


#: the machine reference of ``bench mission`` on round 23's machine (``machine_reference``;
#: ``docs/results/bench_perception_round23.json`` and ``bench_env_round23.json``), the kind of
#: 2-core machine the mission target (15 s) was set on: eager torch 74.3 ms, render 5.82 ms
ROUND23_REFERENCE_MS = 80.1


def machine_reference(frames: int = 10) -> dict[str, float]:
    """One surveyed frame's work as the code before the speed work did it, timed here: the
    eager-torch ``ours`` at the full 480x640 frame (``bench perception``'s reference, on its
    synthetic frame) and a bare 640x480 shaded render of bench scene 1 (``sim.bench.render_fps``),
    medians over ``frames``. A mission's seconds divided by it compare machines: a wall time
    alone says as much about the CPU as about the code."""
    from perception.evaluate import reference_predict_ms
    from sim.bench import render_fps
    from sim.camera import CameraConfig
    from sim.scenes import scene_for_seed
    from sim.world import BasePose, World

    torch_ms = reference_predict_ms(frames)
    scene = scene_for_seed(MISSION_SEEDS[0], "classic")  # the scene the reference was measured on
    world = World(scene)
    x, y = scene.sample_free_position(np.random.default_rng(0))
    world.reset(BasePose(x, y, 0.0))
    render_ms = 1000 / render_fps(world, CameraConfig(), frames)["render_fps"]
    ms = torch_ms + render_ms
    return {"torch_2d_ms": round(torch_ms, 2), "render_ms": round(render_ms, 2), "ms": round(ms, 2)}


def bench_mission(
    seeds=MISSION_SEEDS,
    load: int = 0,
    backend: str = "onnx",
    models: str | None = None,
    style: str = DEFAULT_STYLE,
) -> dict:
    """Median wall time of the fixed missions and where it goes (``envs.timing.STAGES``, summed
    over the missions); with ``load``, the same missions again beside that many busy-looping
    processes: ``loaded_ratio`` of the medians, and whether the results were the same.
    ``models``: the checkpoint folder of the model set to time (default: the shipped one), on
    scenes in ``style`` (its training dress: ``classic`` for ``assets/models/classic``)."""
    from envs.mission import TIMING_FIELDS, MissionConfig
    from envs.timing import STAGES

    if not seeds:
        raise ValueError("bench mission needs at least one scene seed")
    config = MissionConfig(perception="ours", backend=backend, models=models)  # checks the set first

    def measure() -> tuple[list[float], dict, list[dict]]:
        seconds, stages, results = [], dict.fromkeys(STAGES, 0.0), []
        for s in seeds:
            t = time.perf_counter()
            m = _mission_run(s, config, style)
            seconds.append(time.perf_counter() - t)
            for k, v in m["stage_seconds"].items():
                stages[k] += v
            results.append({k: v for k, v in m.items() if k not in TIMING_FIELDS})
        return seconds, stages, results

    before = machine_reference()
    quiet, stages, results = measure()
    after = machine_reference()  # either side of the missions: the machine may change under them
    reference = {k: round((before[k] + after[k]) / 2, 2) for k in before}
    median = float(np.median(quiet))
    total = sum(stages.values())
    out = {
        "benchmark": "mission",
        "scene_seeds": list(seeds),
        "perception": "ours",
        "backend": backend,
        "models": models or "assets/models",
        "seconds": [round(s, 2) for s in quiet],
        "median_s": round(median, 2),
        "stage_seconds": {k: round(v, 2) for k, v in stages.items()},
        "stage_share": {k: round(v / total, 3) for k, v in stages.items()},
        "targets": {"median_s": 15.0, "loaded_ratio": 2.5},
        # the median in units of this machine's reference frame, and what that comes to on the
        # machine the target was set on (round 23's)
        "reference": reference,
        "median_in_references": round(median * 1000 / reference["ms"], 1),
        "median_s_round23_machine": round(median * ROUND23_REFERENCE_MS / reference["ms"], 2),
    }
    if load:
        with busy_load(load):
            loaded, _, loaded_results = measure()
        out |= {
            "load": load,
            "loaded_seconds": [round(s, 2) for s in loaded],
            "loaded_median_s": round(float(np.median(loaded)), 2),
            "loaded_ratio": round(float(np.median(loaded) / np.median(quiet)), 2),
            "same_results_loaded": loaded_results == results,
        }
    return out
