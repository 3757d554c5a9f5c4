"""privnav's environments, missions and command line.

Importing ``envs`` registers the Gymnasium environments (lazy entry points, so
nothing heavy is imported until one is made):

    import gymnasium as gym
    import envs  # noqa: F401  (or gym.make("envs:privnav/ObjectNav-v0"))
    env = gym.make("privnav/ObjectNav-v0", scene_seed=3)
    vec = envs.make_vec(2, depth_size=(160, 120), depth_format="uint8")  # AsyncVectorEnv, spawn
"""

from gymnasium.envs.registration import register, registry

for _id, _kwargs in (
    ("privnav/ObjectNav-v0", {}),
    ("privnav/ObjectNavContinuous-v0", {"continuous": True}),
):
    if _id not in registry:
        register(id=_id, entry_point="envs.objectnav:ObjectNavEnv", kwargs=_kwargs, max_episode_steps=None)


def make_vec(n: int, env_id: str = "privnav/ObjectNav-v0", **kwargs):
    """``n`` copies of ``env_id`` (with ``kwargs``) in a gymnasium ``AsyncVectorEnv`` of spawned
    worker processes: a forked worker inherits the parent's GL and OpenMP state and can hang.
    Each worker runs one torch thread (``perception.threads``), so workers, not threads, use
    the cores."""
    import functools

    import gymnasium as gym

    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"make_vec: n must be a positive integer, got {n!r}")
    if env_id not in registry:
        raise ValueError(f"make_vec: unknown env id {env_id!r}")
    return gym.vector.AsyncVectorEnv(
        [functools.partial(_make_worker_env, env_id, kwargs)] * n, context="spawn"
    )


def _make_worker_env(env_id: str, kwargs: dict):
    import gymnasium as gym

    from perception.threads import configure_threads

    configure_threads()
    return gym.make(env_id, **kwargs)
