"""A probe, not part of privnav: where one of `bench mission`'s missions spends its time
(issue 13). Run from the repository root with the venv and one thread:
`OMP_NUM_THREADS=1 python docs/results/probes/profile_mission.py SEED [--plans]`.

It runs a warm-up mission (scene seed 1), then the mission of scene seed SEED (`ours`, the
onnx backend, the default targets) under cProfile, and prints the wall time, the mission's
own stage split and the 40 functions of most own time. With `--plans` it runs the mission
without the profiler instead and prints each planner query: status, milliseconds, length."""

import cProfile
import json
import pstats
import sys
import time

import nav.planner
from envs.mission import MissionConfig, run_mission
from sim.scenes import scene_for_seed

seed, plans = int(sys.argv[1]), "--plans" in sys.argv[2:]
config = MissionConfig(perception="ours", backend="onnx")
run_mission(scene_for_seed(1), config, progress=False)  # warm: the ONNX export, the caches
if plans:
    queries, plan = [], nav.planner.Planner.plan

    def logged(self, start, goal):
        r = plan(self, start, goal)
        queries.append({"status": r.status, "ms": round(r.plan_ms, 1), "length_m": round(r.length, 2)})
        return r

    nav.planner.Planner.plan = logged
    run_mission(scene_for_seed(seed), config, progress=False)
    total = round(sum(q["ms"] for q in queries))
    print(json.dumps({"scene_seed": seed, "queries": queries, "plan_ms": total}))
    sys.exit(0)
profile = cProfile.Profile()
t = time.perf_counter()
profile.enable()
result = run_mission(scene_for_seed(seed), config, progress=False)
profile.disable()
print(f"scene seed {seed}: wall {time.perf_counter() - t:.1f} s")
print(json.dumps(result.metrics["stage_seconds"]))
pstats.Stats(profile).sort_stats("tottime").print_stats(40)
