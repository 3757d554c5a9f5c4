"""``privnav bench env``: ObjectNav-v0 throughput with random actions."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np


def _make():
    import envs  # noqa: F401  (registers the ids in a spawned worker)

    return gym.make("privnav/ObjectNav-v0", scene_seed=3)


def bench_env(steps: int = 100) -> dict:
    """Steps per second of one env and of an AsyncVectorEnv with 2 (spawned) workers."""
    env = _make()
    env.reset(seed=0)
    env.action_space.seed(0)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    single = steps / (time.perf_counter() - t)
    env.close()
    vec = gym.vector.AsyncVectorEnv([_make] * 2, context="spawn")
    vec.reset(seed=[0, 1])
    rng = np.random.default_rng(0)
    t = time.perf_counter()
    for _ in range(steps // 2):
        vec.step(rng.integers(0, 4, size=2))  # autoreset keeps both running
    vector = 2 * (steps // 2) / (time.perf_counter() - t)
    vec.close()
    return {
        "benchmark": "env",
        "env": "privnav/ObjectNav-v0",
        "steps": steps,
        "steps_per_s": round(single, 2),
        "vector_workers": 2,
        "vector_steps_per_s": round(vector, 2),
    }
